// Geometry of loaded glTF scenes: frames, node hierarchies, topology, layouts.
#include <cmath>

#include <gtest/gtest.h>

#include "common/error.h"
#include "gltf/gltf_scene_loader.h"
#include "support/gltf_writer.h"

namespace sonar {
namespace {

using test::GltfLayout;
using test::GltfWriter;
using test::IndexType;
using test::NodeSpec;
using test::PrimitiveSpec;

void expect_near(const Imath::V3d& a, const Imath::V3d& b, double tol = 1e-9) {
  EXPECT_NEAR(a.x, b.x, tol);
  EXPECT_NEAR(a.y, b.y, tol);
  EXPECT_NEAR(a.z, b.z, tol);
}

Imath::V3d d(const Imath::V3f& v) { return Imath::V3d(v.x, v.y, v.z); }

PrimitiveSpec triangle(Imath::V3f a, Imath::V3f b, Imath::V3f c) {
  PrimitiveSpec p;
  p.positions = {a, b, c};
  p.indices = {0, 1, 2};
  return p;
}

SceneLoadResult write_and_load(const GltfWriter& w, GltfLayout layout = GltfLayout::Embedded) {
  test::TempDir dir;
  return load_gltf_scene(w.write(dir.path(), "scene", layout));
}

TEST(GltfGeometry, YUpBecomesZUp) {
  GltfWriter w;
  PrimitiveSpec p = triangle({1, 2, 3}, {0, 0, 0}, {1, 0, 0});
  p.normals = {{0, 1, 0}, {0, 0, 1}, {1, 0, 0}};
  w.add_node(w.add_mesh({p}));
  const Scene s = write_and_load(w).scene;
  ASSERT_EQ(s.meshes.size(), 1u);
  const Mesh& m = s.meshes[0];
  // (x, y, z)_world = (x, -z, y)_glTF
  EXPECT_EQ(m.positions[0], Imath::V3d(1, -3, 2));
  EXPECT_EQ(m.normals[0], Imath::V3f(0, 0, 1));   // glTF up is world up
  EXPECT_EQ(m.normals[1], Imath::V3f(0, -1, 0));  // glTF +z (towards the viewer) is world -y
  EXPECT_EQ(m.normals[2], Imath::V3f(1, 0, 0));
  EXPECT_EQ(m.indices, (std::vector<std::uint32_t>{0, 1, 2}));
  EXPECT_EQ(m.material, -1);
  EXPECT_TRUE(m.tangents.empty());
  EXPECT_TRUE(m.texcoords.empty());
}

TEST(GltfGeometry, ParentTrsTimesChildMatrix) {
  GltfWriter w;
  const int mesh = w.add_mesh({triangle({1, 1, 1}, {0, 0, 0}, {0, 0, 1})});
  NodeSpec child{mesh, "child"};
  // Column-major: scale x by 3, then translate by (1, 0, 0).
  child.matrix = {3, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 1, 0, 0, 1};
  const int c = w.add_node(child);
  NodeSpec parent;
  parent.children = {c};
  parent.translation = {10, 0, 0};
  parent.rotation = {0, std::sin(M_PI / 4), 0, std::cos(M_PI / 4)};  // 90 deg about glTF +y
  parent.scale = {2, 2, 2};
  w.add_node(parent);
  const Scene s = write_and_load(w).scene;
  ASSERT_EQ(s.meshes.size(), 1u);
  // (1,1,1) -child-> (4,1,1) -scale-> (8,2,2) -Ry(90): (x,y,z)->(z,y,-x)-> (2,2,-8)
  // -translate-> (12,2,-8) -Z up-> (12, 8, 2).
  expect_near(s.meshes[0].positions[0], {12, 8, 2});
  // (0,0,0) -> (1,0,0) -> (2,0,0) -> (0,0,-2) -> (10,0,-2) -> (10, 2, 0)
  expect_near(s.meshes[0].positions[1], {10, 2, 0});
  // (0,0,1) -> (1,0,1) -> (2,0,2) -> (2,0,-2) -> (12,0,-2) -> (12, 2, 0)
  expect_near(s.meshes[0].positions[2], {12, 2, 0});
  EXPECT_EQ(s.meshes[0].name, "nodes[0] 'child' / meshes[0].primitives[0]");
  // The object is the node that carries the mesh, not its parent.
  EXPECT_EQ(s.meshes[0].node, 0);
  EXPECT_EQ(s.meshes[0].node_name, "child");
  EXPECT_EQ(surface_id_of(s.meshes[0]), 1u);
}

TEST(GltfGeometry, NonUniformScaleTransformsNormalsByInverseTranspose) {
  GltfWriter w;
  PrimitiveSpec p = triangle({1, 0, 0}, {0, 1, 0}, {0, 0, 1});
  const float k = static_cast<float>(1 / std::sqrt(3.0));
  p.normals.assign(3, Imath::V3f(k, k, k));
  NodeSpec n{w.add_mesh({p})};
  n.scale = {2, 1, 0.5};
  w.add_node(n);
  const Mesh m = write_and_load(w).scene.meshes.at(0);
  // n' ~ S^-1 n = (1/2, 1, 2), normalised, then (x, -z, y).
  const double len = std::sqrt(0.25 + 1 + 4);
  const Imath::V3d expected(0.5 / len, -2 / len, 1 / len);
  for (const Imath::V3f& nv : m.normals) expect_near(d(nv), expected, 1e-6);
  // And it is the normal of the scaled triangle itself.
  const Imath::V3d geometric = ((m.positions[1] - m.positions[0]) % (m.positions[2] - m.positions[0])).normalized();
  expect_near(geometric, expected, 1e-6);
  expect_near(m.positions[0], {2, 0, 0});
  expect_near(m.positions[2], {0, -0.5, 0});
}

TEST(GltfGeometry, EveryIndexTypeAndNonIndexed) {
  const std::vector<Imath::V3f> quad = {{0, 0, 0}, {1, 0, 0}, {1, 0, -1}, {0, 0, -1}};
  for (IndexType type : {IndexType::UnsignedByte, IndexType::UnsignedShort, IndexType::UnsignedInt}) {
    GltfWriter w;
    PrimitiveSpec p;
    p.positions = quad;
    p.indices = {0, 1, 2, 0, 2, 3};
    p.index_type = type;
    w.add_node(w.add_mesh({p}));
    const Mesh m = write_and_load(w).scene.meshes.at(0);
    EXPECT_EQ(m.indices, p.indices) << static_cast<int>(type);
    EXPECT_EQ(m.positions[2], Imath::V3d(1, 1, 0));
  }
  GltfWriter w;
  PrimitiveSpec p;
  p.positions = {quad[0], quad[1], quad[2], quad[0], quad[2], quad[3]};
  p.index_type = IndexType::None;
  w.add_node(w.add_mesh({p}));
  const Mesh m = write_and_load(w).scene.meshes.at(0);
  EXPECT_EQ(m.indices, (std::vector<std::uint32_t>{0, 1, 2, 3, 4, 5}));
  EXPECT_EQ(m.positions.size(), 6u);
}

TEST(GltfGeometry, LargeIndicesNeedUnsignedInt) {
  GltfWriter w;
  PrimitiveSpec p;
  for (int i = 0; i < 70000; ++i) p.positions.push_back({static_cast<float>(i), 0, 0});
  p.indices = {0, 69999, 65536};
  w.add_node(w.add_mesh({p}));
  EXPECT_EQ(write_and_load(w).scene.meshes.at(0).indices, p.indices);
}

TEST(GltfGeometry, StripsAndFansFollowTheSpecWinding) {
  GltfWriter w;
  PrimitiveSpec strip;
  strip.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}, {0, 2, 0}};
  strip.mode = test::gl::kTriangleStrip;
  strip.index_type = IndexType::None;
  PrimitiveSpec indexed_strip = strip;
  indexed_strip.index_type = IndexType::UnsignedShort;
  indexed_strip.indices = {4, 3, 2, 1};
  PrimitiveSpec fan = strip;
  fan.mode = test::gl::kTriangleFan;
  w.add_node(w.add_mesh({strip, indexed_strip, fan}));
  const Scene s = write_and_load(w).scene;
  ASSERT_EQ(s.meshes.size(), 3u);
  // Strip triangle i = {v_i, v_(i+1+i%2), v_(i+2-i%2)}.
  EXPECT_EQ(s.meshes[0].indices, (std::vector<std::uint32_t>{0, 1, 2, 1, 3, 2, 2, 3, 4}));
  EXPECT_EQ(s.meshes[1].indices, (std::vector<std::uint32_t>{4, 3, 2, 3, 1, 2}));
  // Fan triangle i = {v_(i+1), v_(i+2), v_0}.
  EXPECT_EQ(s.meshes[2].indices, (std::vector<std::uint32_t>{1, 2, 0, 2, 3, 0, 3, 4, 0}));
}

TEST(GltfGeometry, NonTrianglePrimitivesAreSkippedWithOneWarning) {
  GltfWriter w;
  PrimitiveSpec lines = triangle({0, 0, 0}, {1, 0, 0}, {0, 1, 0});
  lines.mode = test::gl::kLines;
  lines.indices = {0, 1};
  PrimitiveSpec points = lines;
  points.mode = test::gl::kPoints;
  const int mesh = w.add_mesh({lines, triangle({0, 0, 0}, {1, 0, 0}, {0, 1, 0}), points});
  w.add_node(mesh);
  w.add_node(mesh);  // the same mesh twice: still one warning per primitive
  test::TempDir dir;
  const std::string path = w.write(dir.path(), "lines", GltfLayout::Embedded);
  const SceneLoadResult r = load_gltf_scene(path);
  EXPECT_EQ(r.scene.meshes.size(), 2u);
  ASSERT_EQ(r.warnings.size(), 2u);
  EXPECT_EQ(r.warnings[0], path + ": meshes[0].primitives[0]: mode LINES is not triangles, skipped");
  EXPECT_EQ(r.warnings[1], path + ": meshes[0].primitives[2]: mode POINTS is not triangles, skipped");
}

TEST(GltfGeometry, MorphTargetsAreIgnoredWithOneWarning) {
  GltfWriter w;
  const int mesh = w.add_mesh({triangle({0, 0, 0}, {1, 0, 0}, {0, 1, 0})});
  w.add_node(mesh);
  w.add_node(mesh);
  w.doc()["meshes"][0]["primitives"][0]["targets"] = {{{"POSITION", 0}}};
  test::TempDir dir;
  const std::string path = w.write(dir.path(), "morph", GltfLayout::Embedded);
  const SceneLoadResult r = load_gltf_scene(path);
  ASSERT_EQ(r.scene.meshes.size(), 2u);
  EXPECT_EQ(r.scene.meshes[0].positions[1], Imath::V3d(1, 0, 0));
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_EQ(r.warnings[0], path + ": meshes[0].primitives[0]: morph targets ignored: the base shape is used");
}

TEST(GltfGeometry, InstancedMeshGivesOneMeshPerNode) {
  GltfWriter w;
  const int mesh = w.add_mesh({triangle({0, 0, 0}, {1, 0, 0}, {0, 1, 0})});
  for (double x : {0.0, 5.0}) {
    NodeSpec n{mesh};
    n.translation = {x, 0, 0};
    w.add_node(n);
  }
  const Scene s = write_and_load(w).scene;
  ASSERT_EQ(s.meshes.size(), 2u);
  EXPECT_EQ(s.meshes[0].positions[1], Imath::V3d(1, 0, 0));
  EXPECT_EQ(s.meshes[1].positions[1], Imath::V3d(6, 0, 0));
  EXPECT_EQ(s.meshes[1].name, "nodes[1] '' / meshes[0].primitives[0]");
  // Two objects, though one mesh.
  EXPECT_EQ(surface_id_of(s.meshes[0]), 1u);
  EXPECT_EQ(surface_id_of(s.meshes[1]), 2u);
}

TEST(GltfGeometry, SceneSelection) {
  GltfWriter w;
  const int a = w.add_node(w.add_mesh({triangle({0, 0, 0}, {1, 0, 0}, {0, 1, 0})}));
  const int b = w.add_node(w.add_mesh({triangle({0, 0, 0}, {2, 0, 0}, {0, 1, 0})}));
  test::TempDir dir;
  // The default scene...
  const std::string two_scenes = w.write(dir.path(), "two", GltfLayout::Embedded, [&](nlohmann::json& j) {
    j["scenes"] = {{{"nodes", {a}}}, {{"nodes", {b}}}};
    j["scene"] = 1;
  });
  Scene s = load_gltf_scene(two_scenes).scene;
  ASSERT_EQ(s.meshes.size(), 1u);
  EXPECT_EQ(s.meshes[0].positions[1], Imath::V3d(2, 0, 0));
  // ... else scenes[0] ...
  const std::string no_default = w.write(dir.path(), "first", GltfLayout::Embedded, [&](nlohmann::json& j) {
    j["scenes"] = {{{"nodes", {a}}}, {{"nodes", {b}}}};
    j.erase("scene");
  });
  s = load_gltf_scene(no_default).scene;
  ASSERT_EQ(s.meshes.size(), 1u);
  EXPECT_EQ(s.meshes[0].positions[1], Imath::V3d(1, 0, 0));
  // ... else every root node.
  const std::string none = w.write(dir.path(), "none", GltfLayout::Embedded, [&](nlohmann::json& j) {
    j.erase("scenes");
    j.erase("scene");
  });
  EXPECT_EQ(load_gltf_scene(none).scene.meshes.size(), 2u);
}

TEST(GltfGeometry, MirroringTransformFlipsTangentHandedness) {
  GltfWriter w;
  const int normal_map = w.add_texture(w.add_image(test::png_bytes(1, 1, 3, {128, 128, 255})));
  PrimitiveSpec p = triangle({0, 0, 0}, {1, 0, 0}, {0, 1, 0});
  p.texcoords = {{{0, 0}, {1, 0}, {0, 1}}};
  const float k = static_cast<float>(1 / std::sqrt(2.0));
  p.tangents.assign(3, Imath::V4f(k, -k, 0, 1));
  p.material = w.add_material({"bumpy", 1.0, {}, {normal_map}});
  const int mesh = w.add_mesh({p});
  NodeSpec plain{mesh};
  plain.scale = {2, 1, 1};
  NodeSpec mirrored{mesh};
  mirrored.scale = {-2, 1, 1};
  w.add_node(plain);
  w.add_node(mirrored);
  const Scene s = write_and_load(w).scene;
  ASSERT_EQ(s.meshes.size(), 2u);
  // t' ~ S t = (2, -1, 0)/sqrt(5) -> world (x, -z, y) = (2, 0, -1)/sqrt(5)
  const double r5 = std::sqrt(5.0);
  const Imath::V4f& t0 = s.meshes[0].tangents.at(0);
  expect_near({t0.x, t0.y, t0.z}, {2 / r5, 0, -1 / r5}, 1e-6);
  EXPECT_EQ(t0.w, 1.0f);
  const Imath::V4f& t1 = s.meshes[1].tangents.at(0);
  expect_near({t1.x, t1.y, t1.z}, {-2 / r5, 0, -1 / r5}, 1e-6);
  EXPECT_EQ(t1.w, -1.0f);
}

TEST(GltfGeometry, TangentsDroppedWithoutNormalTexture) {
  GltfWriter w;
  PrimitiveSpec p = triangle({0, 0, 0}, {1, 0, 0}, {0, 1, 0});
  p.tangents.assign(3, Imath::V4f(1, 0, 0, 1));
  p.texcoords = {{{0, 0}, {1, 0}, {0, 1}}};
  w.add_node(w.add_mesh({p}));
  const Mesh m = write_and_load(w).scene.meshes.at(0);
  EXPECT_TRUE(m.tangents.empty());
  EXPECT_TRUE(m.texcoords.empty());  // no material reads TEXCOORD_0
}

TEST(GltfGeometry, ZeroScaleNodeIsSkippedWithWarning) {
  GltfWriter w;
  NodeSpec n{w.add_mesh({triangle({0, 0, 0}, {1, 0, 0}, {0, 1, 0})})};
  n.scale = {1, 0, 1};
  w.add_node(n);
  const SceneLoadResult r = write_and_load(w);
  EXPECT_TRUE(r.scene.meshes.empty());
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_NE(r.warnings[0].find("nodes[0]: singular transform"), std::string::npos);
}

void expect_same_scene(const Scene& a, const Scene& b) {
  ASSERT_EQ(a.meshes.size(), b.meshes.size());
  for (std::size_t i = 0; i < a.meshes.size(); ++i) {
    EXPECT_EQ(a.meshes[i].name, b.meshes[i].name);
    EXPECT_EQ(a.meshes[i].positions, b.meshes[i].positions);
    EXPECT_EQ(a.meshes[i].indices, b.meshes[i].indices);
    EXPECT_EQ(a.meshes[i].normals, b.meshes[i].normals);
    EXPECT_EQ(a.meshes[i].tangents, b.meshes[i].tangents);
    EXPECT_EQ(a.meshes[i].texcoords, b.meshes[i].texcoords);
    EXPECT_EQ(a.meshes[i].material, b.meshes[i].material);
  }
  ASSERT_EQ(a.materials.size(), b.materials.size());
  for (std::size_t i = 0; i < a.materials.size(); ++i) {
    EXPECT_EQ(a.materials[i].name, b.materials[i].name);
    EXPECT_EQ(a.materials[i].base_color_red, b.materials[i].base_color_red);
    EXPECT_EQ(a.materials[i].base_color_texture, b.materials[i].base_color_texture);
  }
  ASSERT_EQ(a.textures.size(), b.textures.size());
  for (std::size_t i = 0; i < a.textures.size(); ++i) {
    EXPECT_EQ(a.textures[i].texels, b.textures[i].texels);
    EXPECT_EQ(a.textures[i].width, b.textures[i].width);
    EXPECT_EQ(a.textures[i].wrap_s, b.textures[i].wrap_s);
  }
}

TEST(GltfGeometry, EmbeddedExternalAndBinaryLayoutsLoadTheSame) {
  GltfWriter w;
  const int tex = w.add_texture(w.add_image(test::checkerboard_png(4, 4, 2, 0, 255)), test::gl::kMirroredRepeat);
  const int mat = w.add_material({"sand", 0.5, {tex}});
  PrimitiveSpec quad = test::flat_quad(4, 2, -1.5, mat);
  quad.index_type = IndexType::UnsignedShort;
  NodeSpec n{w.add_mesh({quad})};
  n.translation = {0.25, 0, 0};
  w.add_node(n);
  test::TempDir dir;
  const Scene embedded = load_gltf_scene(w.write(dir.path(), "e", GltfLayout::Embedded)).scene;
  const Scene external = load_gltf_scene(w.write(dir.path(), "x", GltfLayout::ExternalBin)).scene;
  const Scene binary = load_gltf_scene(w.write(dir.path(), "b", GltfLayout::Glb)).scene;
  ASSERT_EQ(embedded.meshes.size(), 1u);
  expect_near(embedded.meshes[0].positions[0], {-1.75, -1, -1.5});  // the quad's world corner
  ASSERT_EQ(embedded.textures.size(), 1u);
  expect_same_scene(embedded, external);
  expect_same_scene(embedded, binary);
}

std::vector<unsigned char> as_bytes(const void* data, std::size_t size) {
  const auto* p = static_cast<const unsigned char*>(data);
  return std::vector<unsigned char>(p, p + size);
}

TEST(GltfAccessors, SparseAccessorReplacesElements) {
  GltfWriter w;
  w.add_node(w.add_mesh({triangle({0, 0, 0}, {1, 0, 0}, {0, 1, 0})}));
  const std::uint8_t rows[] = {2, 0, 0, 0};
  const float values[] = {7, 8, 9};
  const int idx_view = w.add_buffer_view(as_bytes(rows, sizeof rows));
  const int val_view = w.add_buffer_view(as_bytes(values, sizeof values));
  nlohmann::json sparse = {{"count", 1},
                           {"indices", {{"bufferView", idx_view}, {"componentType", test::gl::kUnsignedByte}}},
                           {"values", {{"bufferView", val_view}}}};
  w.doc()["accessors"][0]["sparse"] = sparse;  // POSITION
  // A second, bufferView-less accessor: zeros except the sparse row.
  w.doc()["accessors"].push_back(
      {{"componentType", test::gl::kFloat}, {"count", 3}, {"type", "VEC3"}, {"sparse", sparse}});
  const int zero_based = static_cast<int>(w.doc()["accessors"].size()) - 1;
  nlohmann::json prim = w.doc()["meshes"][0]["primitives"][0];
  prim["attributes"]["POSITION"] = zero_based;
  w.doc()["meshes"][0]["primitives"].push_back(prim);
  const Scene s = write_and_load(w).scene;
  ASSERT_EQ(s.meshes.size(), 2u);
  EXPECT_EQ(s.meshes[0].positions[0], Imath::V3d(0, 0, 0));
  EXPECT_EQ(s.meshes[0].positions[1], Imath::V3d(1, 0, 0));
  EXPECT_EQ(s.meshes[0].positions[2], Imath::V3d(7, -9, 8));  // (7, 8, 9) glTF
  EXPECT_EQ(s.meshes[1].positions[0], Imath::V3d(0, 0, 0));
  EXPECT_EQ(s.meshes[1].positions[2], Imath::V3d(7, -9, 8));
}

TEST(GltfAccessors, SparseIndexOutOfRangeIsAnError) {
  GltfWriter w;
  w.add_node(w.add_mesh({triangle({0, 0, 0}, {1, 0, 0}, {0, 1, 0})}));
  const std::uint8_t rows[] = {3, 0, 0, 0};
  const float values[] = {7, 8, 9};
  const int idx_view = w.add_buffer_view(as_bytes(rows, sizeof rows));
  const int val_view = w.add_buffer_view(as_bytes(values, sizeof values));
  w.doc()["accessors"][0]["sparse"] = {{"count", 1},
                                       {"indices", {{"bufferView", idx_view}, {"componentType", test::gl::kUnsignedByte}}},
                                       {"values", {{"bufferView", val_view}}}};
  test::TempDir dir;
  const std::string path = w.write(dir.path(), "sparse", GltfLayout::Embedded);
  try {
    load_gltf_scene(path);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.location(), "accessors[0].sparse.indices") << e.what();
  }
}

TEST(GltfAccessors, NormalizedIntegerTexcoords) {
  for (int component : {test::gl::kUnsignedByte, test::gl::kUnsignedShort}) {
    GltfWriter w;
    const int tex = w.add_texture(w.add_image(test::checkerboard_png(2, 2, 1, 0, 255)));
    PrimitiveSpec p = test::flat_quad(1, 1, 0, w.add_material({"", 1.0, {tex}}));
    p.texcoords = {{{0, 1}, {0.5f, 1}, {1, 0.25f}, {0, 0}}};
    p.texcoord_component = component;
    w.add_node(w.add_mesh({p}));
    const std::vector<Imath::V2f> uv = write_and_load(w, GltfLayout::Glb).scene.meshes.at(0).texcoords.at(0);
    const float max = component == test::gl::kUnsignedByte ? 255.0f : 65535.0f;
    ASSERT_EQ(uv.size(), 4u);
    EXPECT_EQ(uv[0], Imath::V2f(0, 1));
    EXPECT_FLOAT_EQ(uv[1].x, std::round(0.5f * max) / max);  // code 128 / 255 or 32768 / 65535
    EXPECT_FLOAT_EQ(uv[2].y, std::round(0.25f * max) / max);
  }
}

}  // namespace
}  // namespace sonar
