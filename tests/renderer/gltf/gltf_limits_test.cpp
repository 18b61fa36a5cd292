// Sizes a file declares are checked, with overflow-safe arithmetic, before
// anything is allocated from them; every refusal is one located InputError.
#include <sys/stat.h>

#include <chrono>
#include <cstring>
#include <fstream>
#include <functional>
#include <iterator>

#include <gtest/gtest.h>

#include "common/error.h"
#include "gltf/gltf_scene_loader.h"
#include "support/gltf_writer.h"

namespace sonar {
namespace {

using test::GltfLayout;
using test::GltfWriter;
using Json = nlohmann::json;

GltfWriter triangle_scene() {
  test::PrimitiveSpec p;
  p.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  p.indices = {0, 1, 2};
  GltfWriter w;
  w.add_node(w.add_mesh({p}));
  return w;
}

// Loads what `edit` makes of the triangle scene, expecting an InputError at
// `location` whose message holds `words`.
void expect_error(const std::function<void(Json&)>& edit, const std::string& location, const std::string& words,
                  GltfLayout layout = GltfLayout::ExternalBin) {
  test::TempDir dir;
  const std::string path = triangle_scene().write(dir.path(), "scene", layout, edit);
  const auto start = std::chrono::steady_clock::now();
  try {
    load_gltf_scene(path);
    ADD_FAILURE() << "no error, expected " << location;
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), path) << e.what();
    EXPECT_EQ(e.location(), location) << e.what();
    EXPECT_NE(e.message().find(words), std::string::npos) << e.what();
  }
  // Refused from the sizes alone, not after allocating and filling them.
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 2.0);
}

// POSITION (accessors[0]) made bufferView-less with `count` rows, its three
// vertices substituted by a sparse part: indices 0, 1, 2 from the index
// bufferView (UNSIGNED_INT), values from the position bufferView.
std::function<void(Json&)> sparse_positions(std::uint64_t count) {
  return [count](Json& j) {
    Json& a = j["accessors"][0];
    a.erase("bufferView");
    a.erase("min");
    a.erase("max");
    a["count"] = count;
    a["sparse"] = {{"count", 3},
                   {"indices", {{"bufferView", 1}, {"componentType", test::gl::kUnsignedInt}}},
                   {"values", {{"bufferView", 0}}}};
  };
}

// count * 3 wraps to 2 in 64 bits: the output was sized 2 floats and the
// sparse rows were written past it.
TEST(GltfLimits, SparseCountThatWrapsTheSize) {
  expect_error(sparse_positions(6148914691236517206ull), "accessors[0]", "without a bufferView");
}

TEST(GltfLimits, BufferViewLessCountOverTheLimit) {
  expect_error(sparse_positions((std::uint64_t(1) << 24) + 1), "accessors[0]", "limit of 16777216 elements");
}

TEST(GltfLimits, BufferViewLessCountWithinTheLimitLoads) {
  test::TempDir dir;
  const std::string path = triangle_scene().write(dir.path(), "scene", GltfLayout::ExternalBin, sparse_positions(3));
  const SceneLoadResult r = load_gltf_scene(path);
  ASSERT_EQ(r.scene.meshes.size(), 1u);
  EXPECT_EQ(r.scene.meshes[0].positions.size(), 3u);
  EXPECT_FLOAT_EQ(r.scene.meshes[0].positions[1].x, 1.0f);
}

// 300 000 000 VEC3 floats on a 36-byte bufferView: 3.6 GB were allocated
// (48 s) before the bounds check; 2^31 - 1 threw std::bad_alloc.
TEST(GltfLimits, HugeCountOnASmallBufferView) {
  for (const std::uint64_t count : {std::uint64_t(300000000), std::uint64_t(2147483647),
                                    std::uint64_t(6148914691236517206ull), ~std::uint64_t(0) / 2})
    expect_error([count](Json& j) { j["accessors"][0]["count"] = count; }, "accessors[0]", "overrun bufferViews[0]");
}

TEST(GltfLimits, HugeIndexCount) {
  expect_error([](Json& j) { j["accessors"][1]["count"] = 4000000000ull; }, "accessors[1]", "overrun bufferViews[1]");
}

// The loader's InputError for `path`, or a test failure.
InputError load_error(const std::string& path) {
  try {
    load_gltf_scene(path);
  } catch (const InputError& e) {
    return e;
  }
  ADD_FAILURE() << path << ": no error";
  return InputError("", "", "");
}

// 200 000 '[' in extras overflowed the stack, in the data-URI handling
// (nlohmann) and inside tinygltf.
TEST(GltfLimits, DeeplyNestedExtras) {
  for (const GltfLayout layout : {GltfLayout::Embedded, GltfLayout::ExternalBin, GltfLayout::Glb}) {
    test::TempDir dir;
    const std::string path = triangle_scene().write(dir.path(), "scene", layout, [](Json& j) { j["extras"] = 0; });
    // The writer's JSON is compact: put the nesting in place of the 0.
    std::string text;
    {
      std::ifstream in(path, std::ios::binary);
      text.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    }
    const std::string marker = "\"extras\":0";
    const auto at = text.find(marker);
    ASSERT_NE(at, std::string::npos);
    std::string nested = "\"extras\":" + std::string(200000, '[') + std::string(200000, ']');
    if (layout == GltfLayout::Glb) {
      // Keep the GLB layout: the JSON chunk grows by the nesting, padded with spaces.
      nested += std::string((4 - (nested.size() - marker.size()) % 4) % 4, ' ');
      const std::uint32_t grow = static_cast<std::uint32_t>(nested.size() - marker.size());
      for (const std::size_t field : {std::size_t(8), std::size_t(12)}) {
        std::uint32_t v;
        std::memcpy(&v, &text[field], 4);
        v += grow;
        std::memcpy(&text[field], &v, 4);
      }
    }
    text.replace(at, marker.size(), nested);
    test::write_bytes(path, text.data(), text.size());
    const InputError e = load_error(path);
    EXPECT_EQ(e.file(), path);
    EXPECT_NE(e.location().find("line 1, column"), std::string::npos) << e.what();
    EXPECT_NE(e.message().find("nested deeper than 256 levels"), std::string::npos) << e.what();
  }
}

TEST(GltfLimits, SceneThatIsAFolder) {
  test::TempDir dir;
  const InputError e = load_error(dir.path().string());
  EXPECT_EQ(e.file(), dir.path().string());
  EXPECT_NE(e.message().find("is a directory"), std::string::npos) << e.what();
}

// A buffer URI "." named the scene's folder: read as a file, std::bad_alloc.
TEST(GltfLimits, BufferUriThatIsAFolder) {
  test::TempDir dir;
  const std::string path = triangle_scene().write(dir.path(), "scene", GltfLayout::ExternalBin,
                                                  [](Json& j) { j["buffers"][0]["uri"] = "."; });
  const InputError e = load_error(path);
  EXPECT_EQ(e.location(), "buffers[0] (.)") << e.what();
  EXPECT_NE(e.message().find("is a directory"), std::string::npos) << e.what();
}

// A FIFO as a buffer or image file blocked forever in open().
TEST(GltfLimits, BufferUriThatIsAFifo) {
  test::TempDir dir;
  const std::string path = triangle_scene().write(dir.path(), "scene", GltfLayout::ExternalBin,
                                                  [](Json& j) { j["buffers"][0]["uri"] = "fifo.bin"; });
  ASSERT_EQ(::mkfifo((dir.path() / "fifo.bin").c_str(), 0600), 0);
  const InputError e = load_error(path);
  EXPECT_EQ(e.location(), "buffers[0] (fifo.bin)") << e.what();
  EXPECT_NE(e.message().find("not a regular file"), std::string::npos) << e.what();
}

TEST(GltfLimits, SceneThatIsAFifo) {
  test::TempDir dir;
  const std::string path = (dir.path() / "scene.gltf").string();
  ASSERT_EQ(::mkfifo(path.c_str(), 0600), 0);
  EXPECT_NE(load_error(path).message().find("not a regular file"), std::string::npos);
}

// 2^64 - 1 was shown as -1.
TEST(GltfLimits, HugeByteLengthOfADataUri) {
  expect_error([](Json& j) { j["buffers"][0]["byteLength"] = ~std::uint64_t(0); }, "buffers[0] (data URI)",
               "byteLength is 18446744073709551615", GltfLayout::Embedded);
}

// Without scenes, nodes in a parent cycle were dropped without a word.
TEST(GltfLimits, ParentCycleIsAWarning) {
  test::TempDir dir;
  const std::string path = triangle_scene().write(dir.path(), "scene", GltfLayout::Embedded, [](Json& j) {
    j.erase("scenes");
    j.erase("scene");
    j["nodes"].push_back({{"children", {2}}});
    j["nodes"].push_back({{"children", {1}}});
  });
  const SceneLoadResult r = load_gltf_scene(path);
  EXPECT_EQ(r.scene.meshes.size(), 1u);
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_EQ(r.warnings[0], path + ": nodes[1]: is in a parent cycle with 1 other nodes (no root reaches them): they are skipped");
}

// "../" in a URI read files outside the scene's folder (../../etc/passwd
// was opened and read), also percent-encoded.
TEST(GltfLimits, UrisAreConfinedToTheScenesFolder) {
  test::TempDir dir;
  std::filesystem::create_directories(dir.path() / "scene");
  const std::string path = triangle_scene().write(dir.path() / "scene", "scene", GltfLayout::ExternalBin);
  std::filesystem::rename(dir.path() / "scene" / "scene.bin", dir.path() / "outside.bin");
  for (const std::string& uri : std::vector<std::string>{"../outside.bin", "%2e%2e/outside.bin", "%2E%2E%2Foutside.bin",
                                (dir.path() / "outside.bin").string()}) {
    Json doc;
    {
      std::ifstream in(path);
      in >> doc;
    }
    doc["buffers"][0]["uri"] = uri;
    std::ofstream(path) << doc.dump();
    const InputError e = load_error(path);
    EXPECT_EQ(e.location(), "buffers[0] (" + uri + ")") << e.what();
    EXPECT_NE(e.message().find("outside the scene's folder"), std::string::npos) << e.what();
    EXPECT_NE(e.message().find("--allow-outside-uris"), std::string::npos) << e.what();
    if (uri[0] != '/')  // (tinygltf joins even absolute URIs to the scene's folder)
      EXPECT_EQ(load_gltf_scene(path, true).scene.meshes.size(), 1u) << uri;  // when allowed
  }
  // A symbolic link inside the folder that leads out of it is outside too.
  std::filesystem::create_symlink(dir.path() / "outside.bin", dir.path() / "scene" / "link.bin");
  Json doc;
  {
    std::ifstream in(path);
    in >> doc;
  }
  doc["buffers"][0]["uri"] = "link.bin";
  std::ofstream(path) << doc.dump();
  EXPECT_EQ(load_error(path).location(), "buffers[0] (link.bin)");
}

TEST(GltfLimits, ImageUrisAreConfinedToo) {
  test::TempDir dir;
  const std::string path = triangle_scene().write(dir.path(), "scene", GltfLayout::Embedded, [](Json& j) {
    j["images"] = Json::array({{{"uri", "../../etc/passwd"}}});
  });
  EXPECT_EQ(load_error(path).location(), "images[0] (../../etc/passwd)");
}

// A scene file of 4 GiB was read whole before its size was refused.
TEST(GltfLimits, SceneFileOver4GiBIsRefusedUnread) {
  test::TempDir dir;
  const std::string path = (dir.path() / "big.glb").string();
  std::ofstream(path).put('g');
  std::filesystem::resize_file(path, std::uint64_t(1) << 32);  // sparse: no disk used
  const auto start = std::chrono::steady_clock::now();
  EXPECT_NE(load_error(path).message().find("4 GiB"), std::string::npos);
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 2.0);
}

}  // namespace
}  // namespace sonar
