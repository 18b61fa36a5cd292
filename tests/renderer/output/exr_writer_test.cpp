#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputPart.h>
#include <OpenEXR/ImfMultiPartInputFile.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <map>

#include "common/error.h"
#include "output/image_writer.h"
#include "writer_test_support.h"

namespace sonar {
namespace {

namespace fs = std::filesystem;
using ExrWriter = testing::ScratchDir;
using testing::expect_output_error_naming;
using Channels = std::set<std::string>;

// Distinct, exactly representable values per layer and pixel, so a swapped
// channel, a transposed layout or a lossy conversion shows.
RayLayers test_rays(int rows, int cols, bool all_layers) {
  RayLayers r;
  r.rows = rows;
  r.cols = cols;
  for (std::size_t i = 0; i < r.size(); ++i) {
    const float f = static_cast<float>(i);
    r.range.push_back(i % 3 == 0 ? 0.0f : 0.25f + f * 0.125f);
    r.hit.push_back(i % 3 == 0 ? 0 : 1);
    if (!all_layers) continue;
    r.reflectivity.push_back(f / 1024.0f);
    r.incidence.push_back(1.0f - f / 2048.0f);
    r.normal.emplace_back(f, -f - 0.5f, f * 0.0625f);
    r.surface_id.push_back(0xFFFFFF00u + static_cast<std::uint32_t>(i));  // beyond float precision
  }
  return r;
}

IntensityImage test_intensity(int rows, int cols) {
  IntensityImage im;
  im.rows = rows;
  im.cols = cols;
  for (int i = 0; i < rows * cols; ++i) im.values.push_back(1000.5f + 3.0f * static_cast<float>(i));
  return im;
}

FinalImage test_final(int rows, int cols) {
  FinalImage im;
  im.rows = rows;
  im.cols = cols;
  for (int i = 0; i < rows * cols; ++i) {
    im.values.push_back(static_cast<float>(i % 256) + 0.5f);
    im.pixels.push_back(static_cast<std::uint8_t>(i % 256));
  }
  return im;
}

// One part as read back with OpenEXR itself.
struct PartContents {
  int width = 0, height = 0;
  Channels channels;
  std::map<std::string, Imf::PixelType> types;
  std::map<std::string, std::vector<float>> floats;
  std::map<std::string, std::vector<std::uint32_t>> uints;
  std::map<std::string, std::string> strings;
};

std::map<std::string, PartContents> read_exr(const fs::path& path) {
  std::map<std::string, PartContents> parts;
  Imf::MultiPartInputFile file(path.c_str());
  for (int p = 0; p < file.parts(); ++p) {
    const Imf::Header& h = file.header(p);
    PartContents& c = parts[h.name()];
    const Imath::Box2i dw = h.dataWindow();
    c.width = dw.max.x - dw.min.x + 1;
    c.height = dw.max.y - dw.min.y + 1;
    const std::size_t n = static_cast<std::size_t>(c.width) * c.height;
    Imf::FrameBuffer fb;
    for (auto it = h.channels().begin(); it != h.channels().end(); ++it) {
      const std::string name = it.name();
      c.channels.insert(name);
      c.types[name] = it.channel().type;
      if (it.channel().type == Imf::UINT) {
        auto& v = c.uints[name];
        v.resize(n);
        fb.insert(name, Imf::Slice(Imf::UINT, reinterpret_cast<char*>(v.data()), sizeof(std::uint32_t),
                                   sizeof(std::uint32_t) * c.width));
      } else {
        auto& v = c.floats[name];
        v.resize(n);
        fb.insert(name, Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(v.data()), sizeof(float),
                                   sizeof(float) * c.width));
      }
    }
    for (auto a = h.begin(); a != h.end(); ++a)
      if (const auto* s = dynamic_cast<const Imf::StringAttribute*>(&a.attribute()))
        c.strings[a.name()] = s->value();
    Imf::InputPart part(file, p);
    part.setFrameBuffer(fb);
    part.readPixels(dw.min.y, dw.max.y);
  }
  return parts;
}

TEST_F(ExrWriter, AllLayersRoundTripExactlyUnderTheirNames) {
  const auto writer = make_exr_writer();
  EXPECT_EQ(writer->extension(), ".exr");
  // Nr x Nb = 7 x 5 rays, M x Nb = 4 x 5 image: two sizes, two parts.
  const RayLayers rays = test_rays(7, 5, true);
  const IntensityImage intensity = test_intensity(4, 5);
  const FinalImage final_image = test_final(4, 5);
  const fs::path path = dir_ / "layers_000003.exr";
  writer->write(path, FrameLayers{&rays, &intensity, &final_image});
  EXPECT_EQ(entries(dir_), std::set<std::string>{"layers_000003.exr"});

  auto parts = read_exr(path);
  ASSERT_EQ(parts.size(), 2u);
  const PartContents& r = parts.at("rays");
  EXPECT_EQ(r.width, 5);
  EXPECT_EQ(r.height, 7);
  EXPECT_EQ(r.channels, (Channels{"range", "reflectivity", "incidence", "hit", "normal.X", "normal.Y",
                                  "normal.Z", "surface_id"}));
  EXPECT_EQ(r.types.at("range"), Imf::FLOAT);
  EXPECT_EQ(r.types.at("hit"), Imf::FLOAT);
  EXPECT_EQ(r.types.at("surface_id"), Imf::UINT);
  EXPECT_EQ(r.floats.at("range"), rays.range);
  EXPECT_EQ(r.floats.at("reflectivity"), rays.reflectivity);
  EXPECT_EQ(r.floats.at("incidence"), rays.incidence);
  for (std::size_t i = 0; i < rays.size(); ++i) {
    ASSERT_EQ(r.floats.at("hit")[i], static_cast<float>(rays.hit[i]));
    ASSERT_EQ(r.floats.at("normal.X")[i], rays.normal[i].x);
    ASSERT_EQ(r.floats.at("normal.Y")[i], rays.normal[i].y);
    ASSERT_EQ(r.floats.at("normal.Z")[i], rays.normal[i].z);
  }
  EXPECT_EQ(r.uints.at("surface_id"), rays.surface_id);
  EXPECT_EQ(r.strings.at("sonar:range_units"), "m");

  const PartContents& im = parts.at("image");
  EXPECT_EQ(im.width, 5);
  EXPECT_EQ(im.height, 4);
  EXPECT_EQ(im.channels, (Channels{"intensity", "final"}));
  EXPECT_EQ(im.floats.at("intensity"), intensity.values);
  EXPECT_EQ(im.floats.at("final"), final_image.values);
}

TEST_F(ExrWriter, OpenImageIOSeesPartsAsNamedSubimages) {
  const RayLayers rays = test_rays(6, 3, false);
  const IntensityImage intensity = test_intensity(2, 3);
  const fs::path path = dir_ / "layers.exr";
  make_exr_writer()->write(path, FrameLayers{&rays, &intensity, nullptr});

  auto in = OIIO::ImageInput::open(path.string());
  ASSERT_TRUE(in) << OIIO::geterror();
  std::map<std::string, Channels> seen;
  for (int s = 0; in->seek_subimage(s, 0); ++s) {
    const OIIO::ImageSpec& spec = in->spec();
    Channels names(spec.channelnames.begin(), spec.channelnames.end());
    seen[spec.get_string_attribute("oiio:subimagename")] = names;
    if (spec.get_string_attribute("oiio:subimagename") == "rays") {
      EXPECT_EQ(spec.width, 3);
      EXPECT_EQ(spec.height, 6);
      // Channels come back in the file's (alphabetical) order.
      std::vector<float> px(static_cast<std::size_t>(spec.width) * spec.height * spec.nchannels);
      ASSERT_TRUE(in->read_image(s, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, px.data()));
      const int range_ch = spec.channelindex("range");
      ASSERT_GE(range_ch, 0);
      for (std::size_t i = 0; i < rays.size(); ++i)
        ASSERT_EQ(px[i * spec.nchannels + range_ch], rays.range[i]);
    }
  }
  EXPECT_EQ(seen, (std::map<std::string, Channels>{{"rays", {"range", "hit"}}, {"image", {"intensity"}}}));
}

TEST_F(ExrWriter, AbsentLayersAndPartsAreLeftOut) {
  const auto writer = make_exr_writer();
  const RayLayers rays = test_rays(4, 2, false);
  writer->write(dir_ / "rays_only.exr", FrameLayers{&rays, nullptr, nullptr});
  auto parts = read_exr(dir_ / "rays_only.exr");
  ASSERT_EQ(parts.size(), 1u);
  EXPECT_EQ(parts.at("rays").channels, (Channels{"range", "hit"}));

  const FinalImage final_image = test_final(3, 2);
  writer->write(dir_ / "final_only.exr", FrameLayers{nullptr, nullptr, &final_image});
  parts = read_exr(dir_ / "final_only.exr");
  ASSERT_EQ(parts.size(), 1u);
  EXPECT_EQ(parts.at("image").channels, Channels{"final"});
  EXPECT_EQ(parts.at("image").floats.at("final"), final_image.values);

  RayLayers some = test_rays(2, 2, true);
  some.normal.clear();
  some.reflectivity.clear();
  writer->write(dir_ / "some.exr", FrameLayers{&some, nullptr, nullptr});
  EXPECT_EQ(read_exr(dir_ / "some.exr").at("rays").channels,
            (Channels{"range", "hit", "incidence", "surface_id"}));
}

TEST_F(ExrWriter, OverwritesAnExistingFile) {
  const auto writer = make_exr_writer();
  const fs::path path = dir_ / "layers.exr";
  const IntensityImage first = test_intensity(3, 3);
  writer->write(path, FrameLayers{nullptr, &first, nullptr});
  const IntensityImage second = test_intensity(2, 5);
  writer->write(path, FrameLayers{nullptr, &second, nullptr});
  const auto parts = read_exr(path);
  EXPECT_EQ(parts.at("image").width, 5);
  EXPECT_EQ(parts.at("image").floats.at("intensity"), second.values);
  EXPECT_EQ(entries(dir_), std::set<std::string>{"layers.exr"});
}

TEST_F(ExrWriter, UnwritableDestinationsThrowNamingThePathAndLeaveNothing) {
  const RayLayers rays = test_rays(3, 3, true);
  const FrameLayers layers{&rays, nullptr, nullptr};

  const fs::path missing = dir_ / "missing" / "layers.exr";
  expect_output_error_naming(missing, [&] { make_exr_writer()->write(missing, layers); });
  EXPECT_TRUE(entries(dir_).empty());

  const fs::path folder = dir_ / "ro";
  fs::create_directory(folder);
  fs::permissions(folder, fs::perms::owner_read | fs::perms::owner_exec);
  const fs::path read_only = folder / "layers.exr";
  as_unprivileged_user(folder, [&] {
    expect_output_error_naming(read_only, [&] { make_exr_writer()->write(read_only, layers); });
  });
  EXPECT_TRUE(entries(folder).empty());

  // Written in full, then the rename onto a non-empty folder fails.
  const fs::path taken = dir_ / "taken.exr";
  fs::create_directories(taken / "inside");
  expect_output_error_naming(taken, [&] { make_exr_writer()->write(taken, layers); });
  EXPECT_EQ(entries(dir_), (std::set<std::string>{"ro", "taken.exr"}));
}

TEST_F(ExrWriter, FailedWriteThrowsAndLeavesNothing) {
  // A full disk, simulated by a file size limit below the file's size.
  const fs::path path = dir_ / "layers.exr";
  const RayLayers rays = test_rays(700, 96, true);
  {
    const testing::FileSizeLimit disk_full(16 * 1024);
    expect_output_error_naming(path, [&] {
      make_exr_writer()->write(path, FrameLayers{&rays, nullptr, nullptr});
    });
  }
  EXPECT_TRUE(entries(dir_).empty());
}

PixelTruth test_truth(int rows, int cols) {
  PixelTruth t;
  t.rows = rows;
  t.cols = cols;
  for (int i = 0; i < rows * cols; ++i) {
    const float f = static_cast<float>(i);
    t.elevation.push_back(-0.1f + f / 512.0f);
    t.elevation_spread.push_back(f / 4096.0f);
    t.point_world.emplace_back(100.0f + f, -f, 0.5f * f);
    t.point_sonar.emplace_back(f, 2.0f * f, -f);
    t.object.push_back(0xFFFFFF00u + static_cast<std::uint32_t>(i));
    t.object_share.push_back(1.0f - f / 64.0f);
    t.shadow.push_back(static_cast<std::uint8_t>(i % 2));
  }
  return t;
}

TEST_F(ExrWriter, GroundTruthRoundTripsInTheImagePart) {
  const IntensityImage intensity = test_intensity(4, 3);
  const FinalImage final_image = test_final(4, 3);
  const PixelTruth truth = test_truth(4, 3);
  FrameLayers frame{nullptr, &intensity, &final_image};
  frame.truth = &truth;
  const fs::path path = dir_ / "truth.exr";
  make_exr_writer()->write(path, frame);
  const PartContents im = read_exr(path).at("image");
  EXPECT_EQ(im.channels, (Channels{"intensity", "final", "elevation", "elevation_spread", "point_world.X",
                                   "point_world.Y", "point_world.Z", "point_sonar.X", "point_sonar.Y",
                                   "point_sonar.Z", "object_id", "object_share", "shadow"}));
  EXPECT_EQ(im.floats.at("elevation"), truth.elevation);
  EXPECT_EQ(im.floats.at("elevation_spread"), truth.elevation_spread);
  EXPECT_EQ(im.floats.at("object_share"), truth.object_share);
  EXPECT_EQ(im.types.at("object_id"), Imf::UINT);
  EXPECT_EQ(im.uints.at("object_id"), truth.object);
  for (std::size_t i = 0; i < truth.size(); ++i) {
    ASSERT_EQ(im.floats.at("point_world.X")[i], truth.point_world[i].x);
    ASSERT_EQ(im.floats.at("point_world.Y")[i], truth.point_world[i].y);
    ASSERT_EQ(im.floats.at("point_world.Z")[i], truth.point_world[i].z);
    ASSERT_EQ(im.floats.at("point_sonar.Z")[i], truth.point_sonar[i].z);
    ASSERT_EQ(im.floats.at("shadow")[i], static_cast<float>(truth.shadow[i]));
  }
  EXPECT_NE(im.strings.at("sonar:channels").find("elevation (rad)"), std::string::npos);

  PixelTruth other = test_truth(3, 3);
  frame.truth = &other;
  expect_output_error_naming(dir_ / "bad.exr", [&] { make_exr_writer()->write(dir_ / "bad.exr", frame); });
}

TEST_F(ExrWriter, InconsistentOrEmptyLayersThrow) {
  const fs::path path = dir_ / "layers.exr";
  expect_output_error_naming(path, [&] { make_exr_writer()->write(path, FrameLayers{}); });

  RayLayers short_layer = test_rays(3, 3, true);
  short_layer.incidence.pop_back();
  expect_output_error_naming(path, [&] {
    make_exr_writer()->write(path, FrameLayers{&short_layer, nullptr, nullptr});
  });

  const IntensityImage intensity = test_intensity(3, 4);
  const FinalImage final_image = test_final(4, 3);
  expect_output_error_naming(path, [&] {
    make_exr_writer()->write(path, FrameLayers{nullptr, &intensity, &final_image});
  });
  EXPECT_TRUE(entries(dir_).empty());
}

}  // namespace
}  // namespace sonar
