// The labels' classes in a glTF file: extras.sonar_class of nodes, inherited
// by descendants without one of their own, and its faults located.
#include <gtest/gtest.h>

#include "common/error.h"
#include "gltf/gltf_scene_loader.h"
#include "support/gltf_writer.h"

namespace sonar {
namespace {

using test::GltfLayout;
using test::GltfWriter;
using Json = nlohmann::json;

test::PrimitiveSpec triangle() {
  test::PrimitiveSpec p;
  p.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  p.indices = {0, 1, 2};
  return p;
}

// Nodes: 0 seabed (no class), 1 "cannon" (no mesh) with children 2 (mesh,
// inherits) and 3 (mesh, its own "barrel") whose child 4 (mesh) inherits
// "barrel", 5 a mesh with an empty class (background).
std::string write_scene(const test::TempDir& dir, const std::function<void(Json&)>& edit = {}) {
  GltfWriter w;
  const int mesh = w.add_mesh({triangle()});
  w.add_node(mesh, "seabed");
  test::NodeSpec cannon;
  cannon.name = "cannon";
  cannon.children = {2, 3};
  w.add_node(cannon);
  w.add_node(mesh, "cannon_barrel");
  test::NodeSpec barrel;
  barrel.mesh = mesh;
  barrel.name = "barrel";
  barrel.children = {4};
  w.add_node(barrel);
  w.add_node(mesh, "hoop");
  w.add_node(mesh, "plain");
  return w.write(dir.path(), "scene", GltfLayout::Embedded, [&](Json& doc) {
    doc["nodes"][1]["extras"] = {{"sonar_class", "cannon"}, {"other", 3}};
    doc["nodes"][3]["extras"] = {{"sonar_class", "barrel"}};
    doc["nodes"][5]["extras"] = {{"sonar_class", ""}};
    if (edit) edit(doc);
  });
}

TEST(GltfClasses, ClassedNodesAreInstancesAndTheirDescendantsInheritThem) {
  const test::TempDir dir;
  const Scene s = load_gltf_scene(write_scene(dir)).scene;
  ASSERT_EQ(s.labelled.size(), 2u);
  EXPECT_EQ(s.labelled[0].node, 1);
  EXPECT_EQ(s.labelled[0].name, "cannon");
  EXPECT_EQ(s.labelled[0].class_name, "cannon");
  EXPECT_EQ(s.labelled[0].where, "nodes[1].extras.sonar_class");
  EXPECT_EQ(s.labelled[1].node, 3);
  EXPECT_EQ(s.labelled[1].class_name, "barrel");
  std::map<int, std::uint32_t> instance_of_node;
  for (const Mesh& m : s.meshes) instance_of_node[m.node] = m.instance;
  EXPECT_EQ(instance_of_node, (std::map<int, std::uint32_t>{{0, 0}, {2, 1}, {3, 2}, {4, 2}, {5, 0}}));
}

TEST(GltfClasses, AClassThatIsNotAStringIsAnErrorNamingTheNode) {
  const test::TempDir dir;
  for (const auto& [value, type] : std::vector<std::pair<Json, std::string>>{
           {3, "a number"}, {Json::array({"barrel"}), "an array"}, {true, "a boolean"}}) {
    const std::string path = write_scene(dir, [&](Json& doc) { doc["nodes"][4]["extras"]["sonar_class"] = value; });
    try {
      load_gltf_scene(path);
      ADD_FAILURE() << "no error for " << type;
    } catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()),
                path + ": nodes[4].extras.sonar_class: must be a string (a class name), got " + type);
    }
  }
}

TEST(GltfClasses, ExtrasWithoutAClassOrNotAnObjectAreBackground) {
  // A null class is no class too (tinygltf drops null values of extras).
  const test::TempDir dir;
  const std::string path = write_scene(dir, [](Json& doc) {
    doc["nodes"][1]["extras"] = "a note";
    doc["nodes"][3]["extras"] = {{"kind", "barrel"}, {"sonar_class", nullptr}};
  });
  const Scene s = load_gltf_scene(path).scene;
  EXPECT_TRUE(s.labelled.empty());
  for (const Mesh& m : s.meshes) EXPECT_EQ(m.instance, 0u);
}

}  // namespace
}  // namespace sonar
