#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <fstream>

#include "common/error.h"
#include "output/image_writer.h"
#include "writer_test_support.h"

namespace sonar {
namespace {

namespace fs = std::filesystem;
using PngWriter = testing::ScratchDir;
using testing::expect_output_error_naming;

// Every byte value appears, in a pattern that is neither constant nor
// symmetric, so a transposed or flipped image would not match.
GrayImage test_pattern(int width, int height, int seed) {
  GrayImage image{width, height, std::vector<std::uint8_t>(static_cast<std::size_t>(width) * height)};
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      image.pixels[static_cast<std::size_t>(y) * width + x] =
          static_cast<std::uint8_t>((x * 7 + y * 13 + x * y + seed) % 256);
  return image;
}

GrayImage read_back(const fs::path& path) {
  auto in = OIIO::ImageInput::open(path.string());
  EXPECT_TRUE(in) << OIIO::geterror();
  if (!in) return {};
  const OIIO::ImageSpec& spec = in->spec();
  EXPECT_EQ(spec.nchannels, 1);
  EXPECT_EQ(spec.format, OIIO::TypeDesc::UINT8);
  GrayImage image{spec.width, spec.height,
                  std::vector<std::uint8_t>(static_cast<std::size_t>(spec.width) * spec.height)};
  EXPECT_TRUE(in->read_image(0, 0, 0, 1, OIIO::TypeDesc::UINT8, image.pixels.data())) << in->geterror();
  in->close();
  return image;
}

void expect_same(const GrayImage& a, const GrayImage& b) {
  EXPECT_EQ(a.width, b.width);
  EXPECT_EQ(a.height, b.height);
  EXPECT_EQ(a.pixels, b.pixels);
}

TEST_F(PngWriter, RoundTripIsExact) {
  const auto writer = make_png_writer();
  EXPECT_EQ(writer->extension(), ".png");
  const GrayImage image = test_pattern(96, 512, 3);
  const fs::path path = dir_ / "frame_000001.png";
  writer->write(path, image);
  expect_same(read_back(path), image);
  EXPECT_EQ(entries(dir_), std::set<std::string>{"frame_000001.png"});  // no temporary left
}

TEST_F(PngWriter, StoredRoundTripIsExactAndHoldsEveryByte) {
  // Without compression the file holds every pixel byte plus each row's
  // filter byte, so it is at least that long; Huffman coding of the same
  // image is shorter (a pattern of repeating byte values).
  const GrayImage image = test_pattern(96, 512, 5);
  const fs::path stored = dir_ / "stored.png", huffman = dir_ / "huffman.png";
  make_png_writer(PngCompression::None)->write(stored, image);
  make_png_writer(PngCompression::Huffman)->write(huffman, image);
  expect_same(read_back(stored), image);
  expect_same(read_back(huffman), image);
  EXPECT_GE(fs::file_size(stored), static_cast<std::uintmax_t>(97 * 512));
  EXPECT_LT(fs::file_size(huffman), fs::file_size(stored));
}

TEST_F(PngWriter, OverwritesAnExistingFile) {
  const auto writer = make_png_writer();
  const fs::path path = dir_ / "frame.png";
  writer->write(path, test_pattern(20, 10, 0));
  const GrayImage second = test_pattern(17, 9, 99);
  writer->write(path, second);
  expect_same(read_back(path), second);
}

TEST_F(PngWriter, MissingFolderThrowsNamingThePath) {
  const fs::path path = dir_ / "missing" / "frame.png";
  expect_output_error_naming(path, [&] { make_png_writer()->write(path, test_pattern(8, 8, 0)); });
  EXPECT_TRUE(entries(dir_).empty());
}

TEST_F(PngWriter, ParentThatIsAFileThrows) {
  std::ofstream(dir_ / "plain").put('x');
  const fs::path path = dir_ / "plain" / "frame.png";
  expect_output_error_naming(path, [&] { make_png_writer()->write(path, test_pattern(8, 8, 0)); });
  EXPECT_EQ(entries(dir_), std::set<std::string>{"plain"});
}

TEST_F(PngWriter, ReadOnlyFolderThrowsAndLeavesNothing) {
  const fs::path folder = dir_ / "ro";
  fs::create_directory(folder);
  fs::permissions(folder, fs::perms::owner_read | fs::perms::owner_exec);
  const fs::path path = folder / "frame.png";
  as_unprivileged_user(folder, [&] {
    expect_output_error_naming(path, [&] { make_png_writer()->write(path, test_pattern(8, 8, 0)); });
  });
  EXPECT_TRUE(entries(folder).empty());
}

TEST_F(PngWriter, FailedRenameRemovesTheTemporary) {
  // The target name is taken by a non-empty folder: the image itself is
  // written, the final rename fails, and the temporary must go.
  const fs::path path = dir_ / "frame.png";
  fs::create_directories(path / "inside");
  expect_output_error_naming(path, [&] { make_png_writer()->write(path, test_pattern(8, 8, 0)); });
  EXPECT_EQ(entries(dir_), std::set<std::string>{"frame.png"});
  EXPECT_TRUE(fs::is_directory(path));
}

TEST_F(PngWriter, FailedWriteThrowsAndLeavesNothing) {
  // A full disk, simulated by a file size limit below the encoded size
  // (random bytes barely compress: about 67 kB).
  const fs::path path = dir_ / "frame.png";
  GrayImage noise = test_pattern(96, 700, 0);
  std::uint32_t state = 1;
  for (auto& p : noise.pixels) p = static_cast<std::uint8_t>((state = state * 1664525u + 1013904223u) >> 24);
  {
    const testing::FileSizeLimit disk_full(16 * 1024);
    expect_output_error_naming(path, [&] { make_png_writer()->write(path, noise); });
  }
  EXPECT_TRUE(entries(dir_).empty());
}

TEST_F(PngWriter, InconsistentImageThrows) {
  const fs::path path = dir_ / "frame.png";
  GrayImage bad{4, 4, std::vector<std::uint8_t>(15)};
  expect_output_error_naming(path, [&] { make_png_writer()->write(path, bad); });
  EXPECT_TRUE(entries(dir_).empty());
}

}  // namespace
}  // namespace sonar
