// Materials, textures and samplers of loaded glTF scenes.
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <fstream>
#include <thread>

#include <gtest/gtest.h>

#include "common/error.h"
#include "gltf/gltf_scene_loader.h"
#include "scene/texture.h"
#include "support/gltf_writer.h"

namespace sonar {
namespace {

using test::GltfLayout;
using test::GltfWriter;
using test::MaterialSpec;
using test::PrimitiveSpec;

// The closed form, in double, of IEC 61966-2-1 for an 8-bit code.
double srgb_code_to_linear(int code) {
  const double c = code / 255.0;
  return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4);
}

Scene load(const GltfWriter& w, GltfLayout layout = GltfLayout::Embedded) {
  test::TempDir dir;
  return load_gltf_scene(w.write(dir.path(), "scene", layout)).scene;
}

TEST(GltfMaterial, FieldsAndTexcoordSets) {
  GltfWriter w;
  const int base = w.add_texture(w.add_image(test::checkerboard_png(2, 2, 1, 10, 20)), test::gl::kClampToEdge,
                                 test::gl::kMirroredRepeat);
  const int normal = w.add_texture(w.add_image(test::png_bytes(1, 1, 3, {128, 128, 255})), 0, 0);
  MaterialSpec spec{"rock", 0.25, {base, 1}, {normal, 0}, 0.5};
  PrimitiveSpec p = test::flat_quad(1, 1, 0, w.add_material(spec));
  p.texcoords.push_back({{0, 0}, {2, 0}, {2, 2}, {0, 2}});  // TEXCOORD_1
  w.add_node(w.add_mesh({p}));
  const Scene s = load(w);
  ASSERT_EQ(s.materials.size(), 1u);
  const Material& m = s.materials[0];
  EXPECT_EQ(m.name, "rock");
  EXPECT_FLOAT_EQ(m.base_color_red, 0.25f);
  EXPECT_EQ(m.base_color_texcoord, 1);
  EXPECT_EQ(m.normal_texcoord, 0);
  EXPECT_FLOAT_EQ(m.normal_scale, 0.5f);
  ASSERT_EQ(s.textures.size(), 2u);
  const Texture& bt = s.textures.at(static_cast<std::size_t>(m.base_color_texture));
  EXPECT_EQ(bt.channels, 1);
  EXPECT_EQ(bt.wrap_s, WrapMode::ClampToEdge);
  EXPECT_EQ(bt.wrap_t, WrapMode::MirroredRepeat);
  EXPECT_EQ(bt.name, "images[0] (embedded)");
  const Texture& nt = s.textures.at(static_cast<std::size_t>(m.normal_texture));
  EXPECT_EQ(nt.channels, 3);
  EXPECT_EQ(nt.wrap_s, WrapMode::Repeat);  // no sampler: repeat
  const Mesh& mesh = s.meshes.at(0);
  EXPECT_EQ(mesh.material, 0);
  ASSERT_EQ(mesh.texcoords.size(), 2u);
  EXPECT_EQ(mesh.texcoords[1][2], Imath::V2f(2, 2));
  EXPECT_EQ(mesh.texcoords[0][2], Imath::V2f(1, 0));
  EXPECT_EQ(mesh.tangents.size(), 4u);  // kept: there is a normal texture
}

TEST(GltfMaterial, BaseColourKeepsLinearRed) {
  GltfWriter w;
  // 3 x 1 RGB: reds 0, 128, 255 with other channels that luminance would mix in.
  const int tex = w.add_texture(w.add_image(test::png_bytes(3, 1, 3, {0, 255, 255, 128, 0, 77, 255, 0, 0})));
  w.add_node(w.add_mesh({test::flat_quad(1, 1, 0, w.add_material({"", 1.0, {tex}}))}));
  const Scene s = load(w);
  ASSERT_EQ(s.textures.size(), 1u);
  const Texture& t = s.textures[0];
  ASSERT_EQ(t.channels, 1);
  ASSERT_EQ(t.texels.size(), 3u);
  EXPECT_EQ(t.texels[0], 0.0f);
  EXPECT_NEAR(t.texels[1], srgb_code_to_linear(128), 1e-6);  // 0.2158605
  EXPECT_NEAR(t.texels[1], 0.2158605, 1e-6);
  EXPECT_NEAR(t.texels[2], 1.0, 1e-6);
}

TEST(GltfMaterial, GreyAndGreyAlphaImagesGiveTheirGrey) {
  GltfWriter w;
  const int grey = w.add_texture(w.add_image(test::png_bytes(2, 1, 1, {50, 200})));
  const int grey_alpha = w.add_texture(w.add_image(test::png_bytes(2, 1, 2, {50, 0, 200, 7})));
  w.add_node(w.add_mesh({test::flat_quad(1, 1, 0, w.add_material({"a", 1.0, {grey}})),
                         test::flat_quad(1, 1, 1, w.add_material({"b", 1.0, {grey_alpha}}))}));
  const Scene s = load(w);
  ASSERT_EQ(s.textures.size(), 2u);
  for (const Texture& t : s.textures) {
    ASSERT_EQ(t.texels.size(), 2u);
    EXPECT_NEAR(t.texels[0], srgb_code_to_linear(50), 1e-6);
    EXPECT_NEAR(t.texels[1], srgb_code_to_linear(200), 1e-6);
  }
}

TEST(GltfMaterial, NormalMapKeepsRawRgb) {
  GltfWriter w;
  const int tex = w.add_texture(w.add_image(test::png_bytes(2, 1, 3, {128, 128, 255, 0, 64, 192})));
  w.add_node(w.add_mesh({test::flat_quad(1, 1, 0, w.add_material({"", 1.0, {}, {tex}}))}));
  const Scene s = load(w);
  ASSERT_EQ(s.textures.size(), 1u);
  const std::vector<float> expected = {128 / 255.0f, 128 / 255.0f, 1.0f, 0.0f, 64 / 255.0f, 192 / 255.0f};
  ASSERT_EQ(s.textures[0].texels.size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) EXPECT_FLOAT_EQ(s.textures[0].texels[i], expected[i]);
  EXPECT_EQ(s.materials[0].base_color_texture, -1);
}

TEST(GltfMaterial, CheckerboardSampledThroughTheScene) {
  GltfWriter w;
  test::CheckerboardSeabed seabed;
  seabed.width = 4;
  seabed.height = 2;
  seabed.z = -1.5;
  seabed.texels = 4;
  seabed.cell = 2;
  seabed.base_color_red = 0.8;
  test::add_checkerboard_seabed(w, seabed);
  const Scene s = load(w, GltfLayout::Glb);
  ASSERT_EQ(s.meshes.size(), 1u);
  // Corner (-W/2, -H/2, z) has uv (0, 1): the bottom-left of the image.
  EXPECT_EQ(s.meshes[0].positions[0], Imath::V3d(-2, -1, -1.5));
  EXPECT_EQ(s.meshes[0].texcoords.at(0)[0], Imath::V2f(0, 1));
  EXPECT_EQ(s.meshes[0].normals[0], Imath::V3f(0, 0, 1));
  const TextureSampler sampler(s.textures.at(0));
  // Cells of 2 x 2 texels: u = 0.25 lies between texels 0 and 1, both white.
  EXPECT_FLOAT_EQ(sampler.red({0.25f, 0.25f}), 1.0f);  // cell (0, 0) = white
  EXPECT_FLOAT_EQ(sampler.red({0.75f, 0.25f}), 0.0f);  // cell (1, 0) = black
  EXPECT_FLOAT_EQ(sampler.red({0.5f, 0.25f}), 0.5f);   // on the cell edge: halfway
  // u = 0.1: 0.9 of texel 0 (white), 0.1 of texel -1 = texel 3 (black, repeat).
  EXPECT_FLOAT_EQ(sampler.red({0.1f, 0.25f}), 0.9f);
  EXPECT_FLOAT_EQ(s.materials[0].base_color_red, 0.8f);
}

TEST(GltfMaterial, SameImageInTwoRolesIsDecodedForEach) {
  GltfWriter w;
  const int tex = w.add_texture(w.add_image(test::png_bytes(1, 1, 3, {128, 0, 255})));
  w.add_node(w.add_mesh({test::flat_quad(1, 1, 0, w.add_material({"", 1.0, {tex}, {tex}}))}));
  const Scene s = load(w);
  ASSERT_EQ(s.textures.size(), 2u);
  const Material& m = s.materials[0];
  EXPECT_NEAR(s.textures[m.base_color_texture].texels.at(0), srgb_code_to_linear(128), 1e-6);
  EXPECT_FLOAT_EQ(s.textures[m.normal_texture].texels.at(0), 128 / 255.0f);
}

TEST(GltfMaterial, UnusedImagesAndMaterialsAreNotDecoded) {
  GltfWriter w;
  const std::vector<unsigned char> garbage = {'n', 'o', 't', ' ', 'a', 'n', ' ', 'i', 'm', 'a', 'g', 'e'};
  const int bad = w.add_texture(w.add_image(garbage));
  w.add_texture(w.add_image({}, "not_there.png"));  // no texture of a material
  w.add_material({"unused", 1.0, {bad}});           // a material no mesh uses
  const int good = w.add_texture(w.add_image(test::checkerboard_png(2, 2, 1, 0, 255)));
  const int used = w.add_material({"used", 1.0, {good}});
  w.add_node(w.add_mesh({test::flat_quad(1, 1, 0, used)}));
  for (GltfLayout layout : {GltfLayout::Embedded, GltfLayout::ExternalBin, GltfLayout::Glb}) {
    const Scene s = load(w, layout);
    ASSERT_EQ(s.materials.size(), 1u);
    EXPECT_EQ(s.materials[0].name, "used");
    EXPECT_EQ(s.meshes.at(0).material, 0);
    ASSERT_EQ(s.textures.size(), 1u);
    EXPECT_EQ(s.textures[0].width, 2);
  }
}

// An external image file that no material samples is not even opened: the
// file is a FIFO, whose open for reading blocks until a writer comes. A
// watcher thread plays the writer whenever a reader waits (an open for
// writing without blocking succeeds only then), so that a loader that opens
// the file fails this test instead of hanging it.
TEST(GltfMaterial, UnusedExternalImageFilesAreNotOpened) {
  for (GltfLayout layout : {GltfLayout::ExternalBin, GltfLayout::Glb}) {
    test::TempDir dir;
    GltfWriter w;
    const int unused = w.add_texture(w.add_image({}, "huge_photo.png"));
    w.add_material({"visual only", 1.0, {unused}});
    const int good = w.add_texture(w.add_image(test::checkerboard_png(2, 2, 1, 0, 255), "sand.png"));
    w.add_node(w.add_mesh({test::flat_quad(1, 1, 0, w.add_material({"used", 1.0, {good}}))}));
    const std::string fifo = (dir.path() / "huge_photo.png").string();
    ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
    const std::string path = w.write(dir.path(), "scene", layout);
    std::atomic<bool> done{false}, opened{false};
    std::thread watcher([&] {
      while (!done) {
        const int fd = ::open(fifo.c_str(), O_WRONLY | O_NONBLOCK);
        if (fd >= 0) {
          opened = true;
          ::close(fd);  // the reader sees an empty file
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
      }
    });
    Scene s;
    try {
      s = load_gltf_scene(path).scene;
    } catch (...) {
    }
    done = true;
    watcher.join();
    EXPECT_FALSE(opened) << "the unused image file was opened";
    ASSERT_EQ(s.textures.size(), 1u);
    EXPECT_EQ(s.textures[0].width, 2);
  }
}

// URIs are RFC 3986 references: %20 is a space, '+' is a plus sign.
TEST(GltfMaterial, ImageUriIsPercentDecoded) {
  test::TempDir dir;
  GltfWriter w;
  const int tex = w.add_texture(w.add_image({}, "sand+1%20b.png"));
  w.add_node(w.add_mesh({test::flat_quad(1, 1, 0, w.add_material({"", 1.0, {tex}}))}));
  const std::vector<unsigned char> png = test::checkerboard_png(4, 4, 1, 0, 255);
  std::ofstream(dir.path() / "sand+1 b.png", std::ios::binary)
      .write(reinterpret_cast<const char*>(png.data()), static_cast<std::streamsize>(png.size()));
  const Scene s = load_gltf_scene(w.write(dir.path(), "scene", GltfLayout::ExternalBin)).scene;
  ASSERT_EQ(s.textures.size(), 1u);
  EXPECT_EQ(s.textures[0].width, 4);
}

TEST(GltfMaterial, UsedCorruptImageIsAnError) {
  GltfWriter w;
  const int bad = w.add_texture(w.add_image({'n', 'o', 't', ' ', 'a', ' ', 'p', 'n', 'g'}, "bad.png"));
  w.add_node(w.add_mesh({test::flat_quad(1, 1, 0, w.add_material({"", 1.0, {bad}}))}));
  test::TempDir dir;
  const std::string path = w.write(dir.path(), "scene", GltfLayout::Embedded);
  try {
    load_gltf_scene(path);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), path);
    EXPECT_EQ(e.location(), "images[0] (bad.png)");
    EXPECT_NE(e.message().find("cannot decode"), std::string::npos) << e.what();
  }
}

SceneLoadResult load_result(const GltfWriter& w) {
  test::TempDir dir;
  return load_gltf_scene(w.write(dir.path(), "scene", GltfLayout::Embedded));
}

TEST(GltfMaterial, TextureTransformIsBakedIntoItsTexcoords) {
  GltfWriter w;
  const int tex = w.add_texture(w.add_image(test::checkerboard_png(2, 2, 1, 0, 255)));
  test::TextureRef ref{tex};
  ref.transform = {{"offset", {0.5, 0.25}}, {"rotation", M_PI / 2}, {"scale", {2.0, 3.0}}};
  w.add_node(w.add_mesh({test::flat_quad(1, 1, 0, w.add_material({"", 1.0, ref}))}));
  const SceneLoadResult r = load_result(w);
  EXPECT_TRUE(r.warnings.empty());
  // T R S with rotation pi/2: u' = 3 v + 0.5, v' = -2 u + 0.25.
  const std::vector<Imath::V2f> expected = {{3.5f, 0.25f}, {3.5f, -1.75f}, {0.5f, -1.75f}, {0.5f, 0.25f}};
  const std::vector<Imath::V2f>& uv = r.scene.meshes.at(0).texcoords.at(0);
  ASSERT_EQ(uv.size(), expected.size());
  for (std::size_t i = 0; i < uv.size(); ++i) {
    EXPECT_NEAR(uv[i].x, expected[i].x, 1e-6) << i;
    EXPECT_NEAR(uv[i].y, expected[i].y, 1e-6) << i;
  }
}

TEST(GltfMaterial, TextureTransformCanChooseTheTexcoordSet) {
  GltfWriter w;
  const int tex = w.add_texture(w.add_image(test::checkerboard_png(2, 2, 1, 0, 255)));
  test::TextureRef ref{tex, 0};
  ref.transform = {{"offset", {1.0, 0.0}}, {"texCoord", 1}};
  PrimitiveSpec p = test::flat_quad(1, 1, 0, w.add_material({"", 1.0, ref}));
  p.texcoords.push_back({{0, 0}, {0, 0}, {0, 0}, {0, 0}});
  w.add_node(w.add_mesh({p}));
  const SceneLoadResult r = load_result(w);
  EXPECT_EQ(r.scene.materials.at(0).base_color_texcoord, 1);
  const Mesh& m = r.scene.meshes.at(0);
  ASSERT_EQ(m.texcoords.size(), 2u);
  EXPECT_TRUE(m.texcoords[0].empty());  // no texture reads set 0
  EXPECT_EQ(m.texcoords[1][3], Imath::V2f(1, 0));
}

TEST(GltfMaterial, TextureTransformOnASharedSetIsIgnoredWithWarning) {
  GltfWriter w;
  const int tex = w.add_texture(w.add_image(test::checkerboard_png(2, 2, 1, 0, 255)));
  test::TextureRef moved{tex};
  moved.transform = {{"offset", {0.5, 0.0}}};
  w.add_node(w.add_mesh({test::flat_quad(1, 1, 0, w.add_material({"", 1.0, moved, {tex}}))}));
  const SceneLoadResult r = load_result(w);
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_NE(r.warnings[0].find("materials[0].pbrMetallicRoughness.baseColorTexture: KHR_texture_transform ignored"),
            std::string::npos)
      << r.warnings[0];
  EXPECT_EQ(r.scene.meshes.at(0).texcoords.at(0)[3], Imath::V2f(0, 0));  // untouched
}

}  // namespace
}  // namespace sonar
