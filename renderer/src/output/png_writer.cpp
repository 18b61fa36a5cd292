// 8- and 16-bit grey PNG through libpng.
#include <png.h>
#include <zlib.h>

#include <cerrno>
#include <csetjmp>
#include <cstdio>
#include <cstring>

#include "common/atomic_file.h"
#include "common/error.h"
#include "output/image_writer.h"

namespace sonar {

namespace {

// Frames are written hundreds per second and are mostly noise, which LZ77
// matching cannot shorten: Huffman coding alone, without row filters, gives
// the size of zlib level 1 (about 26 % below stored) in 60 % of its time on
// 512 x 96 frames of the paper's noise. OpenImageIO does not expose the zlib
// strategy, hence libpng directly.

struct ErrorText {
  char text[256] = "";
};

[[noreturn]] void on_error(png_structp png, png_const_charp message) {
  auto* e = static_cast<ErrorText*>(png_get_error_ptr(png));
  std::strncpy(e->text, message ? message : "unknown libpng error", sizeof e->text - 1);
  std::longjmp(png_jmpbuf(png), 1);
}

void on_warning(png_structp, png_const_charp) {}

void append(png_structp png, png_bytep data, png_size_t size) {
  static_cast<std::string*>(png_get_io_ptr(png))->append(reinterpret_cast<const char*>(data), size);
}

void flush(png_structp) {}

class PngWriter final : public GrayImageWriter {
 public:
  explicit PngWriter(PngCompression compression) : compression_(compression) {}

  std::string extension() const override { return ".png"; }

  void write(const std::filesystem::path& path, const GrayImage& image) const override {
    if (image.width < 1 || image.height < 1 ||
        image.pixels.size() != static_cast<std::size_t>(image.width) * image.height)
      throw OutputError(path.string() + ": image size does not match its pixel buffer");
    // Encoded in memory, then written (atomically) by us, so that a failed
    // write is always reported.
    write_file_atomically(path, encode(path, image.width, image.height, 8, [&](int row, std::vector<png_byte>&) {
      return image.pixels.data() + static_cast<std::size_t>(row) * image.width;
    }));
  }

  void write(const std::filesystem::path& path, const Gray16View& image) const override {
    if (image.width < 1 || image.height < 1 || !image.pixels)
      throw OutputError(path.string() + ": image size does not match its pixel buffer");
    const std::size_t width = static_cast<std::size_t>(image.width);
    write_file_atomically(path, encode(path, image.width, image.height, 16, [&](int row, std::vector<png_byte>& out) {
      // PNG's samples are big-endian, whatever the host. Through locals (the
      // stores could alias the captured ones), so that the loop is vectorised.
      const std::size_t n = width;
      out.resize(2 * n);
      const std::uint16_t* v = image.pixels + static_cast<std::size_t>(row) * n;
      png_byte* o = out.data();
      for (std::size_t x = 0; x < n; ++x) {
        o[2 * x] = static_cast<png_byte>(v[x] >> 8);
        o[2 * x + 1] = static_cast<png_byte>(v[x] & 0xff);
      }
      return static_cast<const png_byte*>(o);
    }));
  }

 private:
  PngCompression compression_;

  // row(r, scratch) gives row r's bytes (in `scratch` or elsewhere).
  template <typename Row>
  std::string encode(const std::filesystem::path& path, int width, int height, int depth, Row&& row) const {
    std::string bytes;
    const std::size_t raw = static_cast<std::size_t>(width) * height * (depth / 8);
    bytes.reserve(depth == 8 ? raw + raw / 8 + 1024 : 1024);
    std::vector<png_byte> scratch;
    ErrorText error;
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &error, on_error, on_warning);
    if (!png) throw OutputError(path.string() + ": cannot create a PNG encoder");
    png_infop info = png_create_info_struct(png);
    if (!info) {
      png_destroy_write_struct(&png, nullptr);
      throw OutputError(path.string() + ": cannot create a PNG encoder");
    }
    // libpng reports errors by longjmp: nothing between here and the end
    // owns resources that a jump would leak, but for `bytes`, declared above.
    if (setjmp(png_jmpbuf(png))) {
      png_destroy_write_struct(&png, &info);
      throw OutputError(path.string() + ": cannot encode PNG: " + error.text);
    }
    png_set_write_fn(png, &bytes, append, flush);
    png_set_IHDR(png, info, static_cast<png_uint_32>(width), static_cast<png_uint_32>(height), depth,
                 PNG_COLOR_TYPE_GRAY, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_set_filter(png, PNG_FILTER_TYPE_BASE, PNG_FILTER_NONE);
    if (compression_ == PngCompression::None)
      png_set_compression_level(png, Z_NO_COMPRESSION);
    else if (depth == 8)
      png_set_compression_strategy(png, Z_HUFFMAN_ONLY);
    else {
      // Masks (mostly zeros in long runs): zlib's fastest matching (level 1)
      // with its smaller buffers (memory level 3). On the 1 800 masks of
      // scripts/bench_labels.sh's run (polar 96 x 512, fan 257 x 512) it
      // executes 15 % fewer instructions than run-length coding (Z_RLE,
      // memory level 4) for files 25 % smaller: the samples of an instance,
      // 00 vv, repeat at a distance of two bytes, which Z_RLE does not see.
      png_set_compression_level(png, 1);
      png_set_compression_mem_level(png, 3);
    }
    png_write_info(png, info);
    for (int r = 0; r < height; ++r) png_write_row(png, row(r, scratch));
    png_write_end(png, nullptr);
    png_destroy_write_struct(&png, &info);
    return bytes;
  }
};

}  // namespace

std::unique_ptr<GrayImageWriter> make_png_writer(PngCompression compression) {
  return std::make_unique<PngWriter>(compression);
}

Gray16Image read_gray16_png(const std::filesystem::path& path) {
  std::FILE* file = std::fopen(path.c_str(), "rb");
  if (!file) throw OutputError(path.string() + ": written but cannot be read back: " + std::strerror(errno));
  ErrorText error;
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &error, on_error, on_warning);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!info) {
    png_destroy_read_struct(&png, nullptr, nullptr);
    std::fclose(file);
    throw OutputError(path.string() + ": cannot create a PNG decoder");
  }
  Gray16Image image;
  std::vector<png_byte> row;
  // As in encode(): nothing between here and the end owns resources a jump would leak but these.
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    std::fclose(file);
    throw OutputError(path.string() + ": cannot be read back: " + error.text);
  }
  png_init_io(png, file);
  png_read_info(png, info);
  if (png_get_bit_depth(png, info) != 16 || png_get_color_type(png, info) != PNG_COLOR_TYPE_GRAY ||
      png_get_interlace_type(png, info) != PNG_INTERLACE_NONE)
    png_error(png, "not a 16-bit grey PNG");
  image.width = static_cast<int>(png_get_image_width(png, info));
  image.height = static_cast<int>(png_get_image_height(png, info));
  image.pixels.resize(static_cast<std::size_t>(image.width) * image.height);
  row.resize(2 * static_cast<std::size_t>(image.width));
  for (int y = 0; y < image.height; ++y) {
    png_read_row(png, row.data(), nullptr);
    std::uint16_t* out = image.pixels.data() + static_cast<std::size_t>(y) * image.width;
    for (int x = 0; x < image.width; ++x) out[x] = static_cast<std::uint16_t>(row[2 * x] << 8 | row[2 * x + 1]);
  }
  png_destroy_read_struct(&png, &info, nullptr);
  std::fclose(file);
  return image;
}

}  // namespace sonar
