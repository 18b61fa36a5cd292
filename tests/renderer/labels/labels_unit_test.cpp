// The labels' parts on inputs made by hand: the class catalogue and its
// errors, the label table, the pixel rule's shares, the shadow rule on a
// beam of four rays, boxes and the frame's JSON.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "common/error.h"
#include "labels/label_masks.h"
#include "support/error_of.h"
#include "support/process_temp_dir.h"

namespace sonar {
namespace {

std::string write_text(const std::string& name, const std::string& text) {
  const std::string path = (test::process_temp_dir() / name).string();
  std::ofstream(path) << text;
  return path;
}

template <class F>
std::string message_of(F&& f) {
  return test::error_of(std::forward<F>(f)).what();
}

TEST(ClassCatalogue, TheProjectsCatalogueHasTheFourteenClasses) {
  const ClassCatalogue c = load_class_catalogue(default_class_catalogue_path());
  ASSERT_EQ(c.classes.size(), 14u);
  EXPECT_EQ(c.find("barrel")->id, 1);
  EXPECT_EQ(c.find("mine_sphere")->id, 13);
  EXPECT_EQ(c.find("box")->id, 14);
  EXPECT_EQ(c.find("background"), nullptr);
  EXPECT_EQ(c.names().substr(0, 22), "barrel, cannon, boat, ");
  EXPECT_EQ(to_json(c)[10], nlohmann::json({{"id", 11}, {"name", "concrete_block"}}));
}

TEST(ClassCatalogue, FaultsAreNamedByField) {
  const auto error = [&](const std::string& text) {
    const std::string path = write_text("c.json", text);
    return message_of([&] { load_class_catalogue(path); });
  };
  const std::string f = (test::process_temp_dir() / "c.json").string() + ": ";
  EXPECT_EQ(error("[1]"),
            f + "field classes: a list of classes is needed ({\"classes\": [{\"id\": 1, \"name\": ...}]})");
  EXPECT_EQ(error("{\"classes\": [{\"id\": 0, \"name\": \"a\"}]}"),
            f + "field classes[0].id: must be an integer from 1 to 65535 (0 is the background)");
  EXPECT_EQ(error("{\"classes\": [{\"id\": 65536, \"name\": \"a\"}]}"),
            f + "field classes[0].id: must be an integer from 1 to 65535 (0 is the background)");
  EXPECT_EQ(error("{\"classes\": [{\"id\": 1, \"name\": \"Barrel\"}]}"),
            f + "field classes[0].name: must be a name of lower-case letters, digits and _, starting with a letter");
  EXPECT_EQ(error("{\"classes\": [{\"id\": 1, \"name\": \"a\"}, {\"id\": 1, \"name\": \"b\"}]}"),
            f + "field classes[1].id: id 1 given twice");
  EXPECT_EQ(error("{\"classes\": [{\"id\": 1, \"name\": \"a\"}, {\"id\": 2, \"name\": \"a\"}]}"),
            f + "field classes[1].name: name 'a' given twice");
  EXPECT_EQ(error("{\"classes\": [}"), f + "not JSON");
  EXPECT_EQ(error("{\"classes\": []}"), f + "field classes: no class");
}

Scene scene_of(const std::vector<std::string>& classes) {
  Scene s;
  for (std::size_t i = 0; i < classes.size(); ++i) {
    Mesh m;
    m.node = static_cast<int>(i);
    if (!classes[i].empty()) {
      s.labelled.push_back(
          {m.node, "n" + std::to_string(i), classes[i], "nodes[" + std::to_string(i) + "].extras.sonar_class"});
      m.instance = static_cast<std::uint32_t>(s.labelled.size());
    }
    s.meshes.push_back(m);
  }
  return s;
}

TEST(LabelTable, InstancesInNodeOrderWithTheirCategories) {
  const ClassCatalogue c = load_class_catalogue(default_class_catalogue_path());
  const LabelTable t = make_label_table(scene_of({"", "rock", "barrel", ""}), c, "scene.gltf");
  ASSERT_EQ(t.instances.size(), 2u);
  EXPECT_EQ(t.instances[0].id, 1);
  EXPECT_EQ(t.instances[0].node, 1);
  EXPECT_EQ(t.instances[1].category_id, 1);
  EXPECT_EQ(t.instance_of_mesh, (std::vector<std::uint16_t>{0, 1, 2, 0}));
  EXPECT_EQ(t.category_of_instance, (std::vector<std::uint16_t>{0, 10, 1}));
  const nlohmann::json m = labels_manifest(t, c);
  EXPECT_EQ(m["instances"][1],
            nlohmann::json({{"id", 2}, {"node", 2}, {"name", "n2"}, {"class", "barrel"}, {"category_id", 1}}));
  EXPECT_EQ(m["classes"].size(), 14u);
}

TEST(LabelTable, UnknownClassesAndScenesWithoutClassesAreErrorsNamingTheScene) {
  const ClassCatalogue c = load_class_catalogue(default_class_catalogue_path());
  EXPECT_EQ(message_of([&] {
              make_label_table(scene_of({"", "", "", "barel"}), c, "scene.gltf");
            }),
            "scene.gltf: nodes[3].extras.sonar_class: unknown class 'barel' (" + c.path + ": " + c.names() + ")");
  EXPECT_EQ(message_of([&] {
              make_label_table(scene_of({"", ""}), c, "scene.gltf");
            }),
            "scene.gltf: extras.sonar_class: no node has a class, so --labels has nothing to label (give objects a "
            "sonar_class)");
}

TEST(EchoShares, AnInstanceNeedsHalfOfAPixelsEchoSummedOverItsMeshes) {
  EchoRecorder r;
  r.begin(1, 4);
  const auto echo = [](double w, std::uint32_t mesh) {
    Echo e;
    e.weight = w;
    e.mesh = mesh;
    return e;
  };
  // Pixel 0: instances 1 and 2 half each: the smaller id. Pixel 1: a third
  // (the seabed, mesh 0, has the rest): none. Pixel 2: instance 1's two
  // meshes (1 and 3) 2 of 3.5, more than instance 2's 1.5. Pixel 3: no echo.
  r.add(0, echo(1.0, 2));
  r.add(0, echo(1.0, 1));
  r.add(1, echo(2.0, 0));
  r.add(1, echo(1.0, 1));
  r.add(2, echo(1.0, 1));
  r.add(2, echo(1.5, 2));
  r.add(2, echo(1.0, 3));
  std::vector<std::uint16_t> out(4, 9);
  r.dominant_groups({0, 1, 2, 1}, 0.5, out.data());
  EXPECT_EQ(out, (std::vector<std::uint16_t>{1, 0, 1, 0}));
  EXPECT_FALSE(r.has_echo(3));
}

TEST(ShadowRule, TheNearestGapInFrontOfAPixelNamesItsCaster) {
  // One beam of four rays, bins of 1 m from 0 to 10 m. From the bottom: the
  // seabed (mesh 0) at 1.5 m, instance 1 at 2.5 m, instance 2 at 4.5 m, then
  // a ray that hits nothing. Echo in bins 1, 2 and 4. Gaps: [1.5, inf) and
  // [1.5, 2.5) behind the seabed, [2.5, 4.5) behind 1, [4.5, inf) behind 2.
  SonarDescription d;
  d.beams = 1;
  d.range_bins = 10;
  d.range_min_m = 0.0;
  d.range_max_m = 10.0;
  RayPattern p;
  p.beams = 1;
  p.rows = 4;
  RayLayers l;
  l.range = {0.0f, 4.5f, 2.5f, 1.5f};  // row 0 the highest
  l.hit = {0, 1, 1, 1};
  l.surface_id = {0, 2, 1, 0};
  EchoRecorder r;
  r.begin(10, 1);
  for (const auto& [bin, mesh] : std::vector<std::pair<int, std::uint32_t>>{{1, 0}, {2, 1}, {4, 2}}) {
    Echo e;
    e.weight = 1.0;
    e.mesh = mesh;
    r.add(static_cast<std::size_t>(9 - bin), e);
  }
  LabelTable t;
  t.instance_of_mesh = {0, 1, 2};
  t.category_of_instance = {0, 7, 8};
  t.instances = {{1, 1, "a", "chain", 7}, {2, 2, "b", "pipe", 8}};
  LabelMasks m;
  label_polar(r, p, l, d, t, m);
  // By bin from the sonar (row = 9 - bin): water before any hit, echo, echo,
  // behind 1, echo, then behind 2 (its gap starts nearer the pixels than the seabed's).
  const std::vector<std::uint16_t> shadow_by_bin{0, 0, 0, 1, 0, 2, 2, 2, 2, 2};
  const std::vector<std::uint16_t> instance_by_bin{0, 0, 1, 0, 2, 0, 0, 0, 0, 0};
  for (int bin = 0; bin < 10; ++bin) {
    EXPECT_EQ(m.shadows.values[static_cast<std::size_t>(9 - bin)], shadow_by_bin[bin]) << bin;
    EXPECT_EQ(m.instances.values[static_cast<std::size_t>(9 - bin)], instance_by_bin[bin]) << bin;
    EXPECT_EQ(m.classes.values[static_cast<std::size_t>(9 - bin)], t.category_of_instance[instance_by_bin[bin]]);
  }
}

TEST(LabelsJson, OnlyInstancesWithPixelsAndANullBoxWhereTheFanHasNone) {
  LabelTable t;
  t.instances = {{1, 4, "a", "rock", 10}, {2, 6, "b", "tyre", 5}};
  LabelMask polar{3, 2, {0, 2, 2, 0, 0, 2}};
  LabelMask fan{2, 2, {0, 0, 0, 0}};
  const std::vector<MaskBox> pb = mask_boxes(polar, 2), fb = mask_boxes(fan, 2);
  EXPECT_EQ(pb[2].pixels, 3u);
  EXPECT_EQ(pb[1].pixels, 0u);
  const nlohmann::json j = nlohmann::json::parse(labels_json(12, t, pb, &fb));
  EXPECT_EQ(j, nlohmann::json::parse(R"({"frame": 12, "instances": [{"id": 2, "node": 6, "name": "b", "class": "tyre",
      "category_id": 5, "polar": {"pixels": 3, "bbox": [1, 0, 2, 2]}, "fan": {"pixels": 0, "bbox": null}}]})"));
}

}  // namespace
}  // namespace sonar
