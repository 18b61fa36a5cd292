// The table of frame products: names unique, every layer of RayLayers and
// PixelTruth in it, and the README's table of channels the one it gives.
#include <gtest/gtest.h>

#include <fstream>
#include <set>
#include <sstream>

#include "imaging/layer_needs.h"
#include "output/frame_products.h"

namespace sonar {
namespace {

TEST(FrameProducts, NamesAreUniqueAndEveryChannelHasAUnitAndADescription) {
  std::set<std::string> seen;
  for (const FrameProduct& p : frame_products()) {
    for (const std::string& c : channel_names(p)) EXPECT_TRUE(seen.insert(c).second) << c;
    EXPECT_GT(std::string(p.description).size(), 10u) << p.name;
    EXPECT_TRUE(p.components == 1 || p.components == 3) << p.name;
    EXPECT_TRUE(p.part == ProductPart::Rays || !p.request) << p.name;
  }
}

TEST(FrameProducts, EveryFilledLayerIsInTheTable) {
  // A frame with every layer filled: each of its vectors is some product's data.
  RayLayers rays;
  rays.rows = rays.cols = 1;
  rays.range = {1.0f};
  rays.hit = {1};
  rays.reflectivity = rays.incidence = {0.5f};
  rays.normal = {Imath::V3f(1.0f)};
  rays.surface_id = {3};
  IntensityImage intensity{1, 1, {2.0f}};
  FinalImage final_image{1, 1, {3.0f}, {3}};
  PixelTruth truth;
  truth.rows = truth.cols = 1;
  truth.elevation = truth.elevation_spread = truth.object_share = {0.1f};
  truth.point_world = truth.point_sonar = {Imath::V3f(1.0f)};
  truth.object = {4};
  truth.shadow = {1};
  FrameLayers frame{&rays, &intensity, &final_image};
  frame.truth = &truth;
  std::set<const void*> found;
  for (const FrameProduct& p : frame_products()) {
    const ProductData d = p.data(frame);
    ASSERT_TRUE(d.first) << p.name;
    EXPECT_EQ(d.count, 1u) << p.name;
    found.insert(d.first);
  }
  for (const void* layer : std::initializer_list<const void*>{
           rays.range.data(), rays.hit.data(), rays.reflectivity.data(), rays.incidence.data(), rays.normal.data(),
           rays.surface_id.data(), intensity.values.data(), final_image.values.data(), truth.elevation.data(),
           truth.elevation_spread.data(), truth.point_world.data(), truth.point_sonar.data(), truth.object.data(),
           truth.object_share.data(), truth.shadow.data()})
    EXPECT_TRUE(found.count(layer));
  // Without the ground truth, its products are absent.
  frame.truth = nullptr;
  for (const FrameProduct& p : frame_products())
    if (p.ground_truth) EXPECT_FALSE(p.data(frame).first) << p.name;
}

TEST(FrameProducts, TheLayerFileCarriesThePapersMatricesInEveryRun) {
  // The file carries the ray layers a run cast: R (range, hit) always, C and L
  // because every run casts them.
  for (const ElevationScheme scheme : {ElevationScheme::Paper, ElevationScheme::Stratified, ElevationScheme::Footprint})
    for (const bool filter : {false, true})
      for (const bool truth : {false, true}) {
        const LayerRequest r = layer_request(LayerNeeds{scheme, filter, truth});
        EXPECT_TRUE(r.reflectivity && r.incidence);
        EXPECT_EQ(r.surface_id, truth || scheme == ElevationScheme::Footprint);
      }
  for (const FrameProduct& p : frame_products())
    if (p.request) EXPECT_NO_THROW(ray_layer_rule(p.request)) << p.name;
}

TEST(FrameProducts, TheReadmeTableIsTheTables) {
  std::ifstream in(std::string(SONAR_SOURCE_DIR) + "/README.md");
  ASSERT_TRUE(in);
  std::stringstream s;
  s << in.rdbuf();
  EXPECT_NE(s.str().find(frame_products_markdown()), std::string::npos)
      << "README.md's table of layer channels differs from renderer/src/output/frame_products.cpp; it should read:\n"
      << frame_products_markdown();
}

TEST(FrameFiles, TheReadmeTableOfAFramesFilesIsTheTables) {
  std::ifstream in(std::string(SONAR_SOURCE_DIR) + "/README.md");
  ASSERT_TRUE(in);
  std::stringstream s;
  s << in.rdbuf();
  EXPECT_NE(s.str().find(frame_files_markdown()), std::string::npos)
      << "README.md's rows of a frame's files differ from renderer/src/output/frame_products.cpp; they should read:\n"
      << frame_files_markdown();
}

TEST(FrameFiles, NamesFollowTheOptionsAndAreToldApart) {
  FrameOutputs o;
  EXPECT_EQ(frame_file_names_of(7, o), std::vector<std::string>{"frame_000007.png"});
  o.ground_truth = true;  // the ground truth is in the layer file
  EXPECT_EQ(frame_file_names_of(7, o), (std::vector<std::string>{"frame_000007.png", "layers_000007.exr"}));
  o = FrameOutputs{};
  o.labels = true;
  EXPECT_EQ(frame_file_names_of(1234567, o),
            (std::vector<std::string>{"frame_1234567.png", "instances_1234567.png", "classes_1234567.png",
                                      "shadows_1234567.png", "labels_1234567.json"}));
  o.fan = true;
  EXPECT_EQ(frame_file_names_of(0, o).size(), 9u);
  // Every name is a frame file's, of its own row only; others are not.
  std::set<std::string> names;
  for (const FrameFileRule& r : frame_files()) {
    const std::string n = frame_file_name(r.file, -3);
    EXPECT_TRUE(is_frame_file_name(n)) << n;
    EXPECT_TRUE(names.insert(n).second) << n;
    EXPECT_EQ(&frame_file_rule(r.file), &r);
  }
  for (const char* other : {"fan_x_000001.png", "frame_000001.exr", "labels.json", "coco_polar.json", "manifest.json",
                            "frame_.png", "poses_gt.csv", "instances_000001.png.tmp"})
    EXPECT_FALSE(is_frame_file_name(other)) << other;
  // The fan's height: as many rows as range bins unless given.
  EXPECT_EQ(fan_rows(FrameOutputs{}, 512), 512);
  o.fan_height = 300;
  EXPECT_EQ(fan_rows(o, 512), 300);
}

}  // namespace
}  // namespace sonar
