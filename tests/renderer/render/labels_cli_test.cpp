// sonar-render --labels end to end, on the bundled example with classes given
// to its objects: the files a labelled run writes (and that a run without
// the option does not), the masks against the JSON and the COCO files, the
// shards' merge, --overwrite and --resume, and the bad inputs: one line
// naming the file and field, exit 1, nothing written.
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "output/coco_writer.h"
#include "support/cli_run.h"
#include "support/file_bytes.h"

namespace {

namespace fs = std::filesystem;
using sonar::test::file_bytes;
using Json = nlohmann::json;

sonar::test::CliRun run(const std::string& args) { return sonar::test::run_command(SONAR_RENDER_EXE, args); }

const fs::path kExample = fs::path(SONAR_SOURCE_DIR) / "examples" / "default";


std::set<std::string> files_in(const fs::path& dir) {
  std::set<std::string> names;
  if (fs::exists(dir))
    for (const auto& e : fs::directory_iterator(dir)) names.insert(e.path().filename().string());
  return names;
}

std::vector<std::uint16_t> read_mask(const fs::path& p, int& width, int& height) {
  auto in = OIIO::ImageInput::open(p.string());
  EXPECT_TRUE(in) << p;
  if (!in) return {};
  EXPECT_EQ(in->spec().format, OIIO::TypeDesc::UINT16) << p;
  width = in->spec().width;
  height = in->spec().height;
  std::vector<std::uint16_t> v(static_cast<std::size_t>(width) * height);
  EXPECT_TRUE(in->read_image(0, 0, 0, 1, OIIO::TypeDesc::UINT16, v.data()));
  return v;
}

class LabelsCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("sonar_labels_cli_test_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "in");
    for (const char* f : {"scene.bin", "seabed.png", "poses.csv"}) fs::copy_file(kExample / f, dir_ / "in" / f);
    // The example's twelve objects get classes in turn; the seabed none.
    Json scene = Json::parse(file_bytes(kExample / "scene.gltf"));
    const char* classes[] = {"box", "rock", "barrel", "tyre"};
    for (std::size_t i = 1; i < scene["nodes"].size(); ++i) scene["nodes"][i]["extras"]["sonar_class"] = classes[i % 4];
    write_scene(scene);
  }
  void TearDown() override { fs::remove_all(dir_); }
  void write_scene(const Json& scene) { std::ofstream(dir_ / "in" / "scene.gltf") << scene.dump(); }
  Json scene() { return Json::parse(file_bytes(dir_ / "in" / "scene.gltf")); }
  std::string args(const std::string& out, const std::string& extra) {
    return "--input " + (dir_ / "in").string() + " --sonar didson300 --out " + (dir_ / out).string() + " -q " + extra;
  }
  // Failed with one line naming `file` and `field`, and wrote nothing into `out`.
  void expect_refused(const sonar::test::CliRun& r, const std::string& file, const std::string& field,
                      const std::set<std::string>& before = {}) {
    EXPECT_EQ(r.exit_code, 1) << r.out;
    EXPECT_EQ(sonar::test::count_lines(r.out), 1) << r.out;
    EXPECT_NE(r.out.find(file), std::string::npos) << r.out;
    EXPECT_NE(r.out.find(field), std::string::npos) << r.out;
    EXPECT_EQ(files_in(dir_ / "out"), before) << r.out;
  }
  fs::path dir_;
};

TEST_F(LabelsCli, WritesMasksBoxesAndCocoFilesThatAgree) {
  const auto r = run(args("out", "--frames 60:64 --labels --fan"));
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const fs::path out = dir_ / "out";
  const Json manifest = Json::parse(file_bytes(out / "manifest_frames_60-64.json"));
  ASSERT_EQ(manifest["labels"]["instances"].size(), 12u);
  EXPECT_EQ(manifest["labels"]["instances"][2],
            Json({{"id", 3}, {"node", 3}, {"name", "object_02"}, {"class", "tyre"}, {"category_id", 5}}));
  EXPECT_EQ(manifest["labels"]["classes"].size(), 14u);
  EXPECT_EQ(
      manifest["frames"][0]["files"],
      Json({"frame_000060.png", "fan_000060.png", "instances_000060.png", "classes_000060.png", "shadows_000060.png",
            "fan_instances_000060.png", "fan_classes_000060.png", "fan_shadows_000060.png", "labels_000060.json"}));
  std::size_t annotated = 0;
  for (const char* geometry : {"polar", "fan"}) {
    const Json coco = Json::parse(file_bytes(out / (std::string("coco_") + geometry + "_frames_60-64.json")));
    EXPECT_EQ(coco["categories"].size(), 14u);
    ASSERT_EQ(coco["images"].size(), 4u);
    for (int f = 60; f < 64; ++f) {
      char n[16];
      std::snprintf(n, sizeof n, "%06d", f);
      const std::string prefix = std::string(geometry) == "fan" ? "fan_" : "";
      int w = 0, h = 0;
      const std::vector<std::uint16_t> inst = read_mask(out / (prefix + "instances_" + n + ".png"), w, h);
      const std::vector<std::uint16_t> cls = read_mask(out / (prefix + "classes_" + n + ".png"), w, h);
      const Json labels = Json::parse(file_bytes(out / (std::string("labels_") + n + ".json")));
      EXPECT_EQ(labels["frame"], f);
      const std::string image = std::string(prefix.empty() ? "frame_" : "fan_") + n + ".png";
      EXPECT_EQ(coco["images"][f - 60], Json({{"id", f}, {"width", w}, {"height", h}, {"file_name", image}}));
      // Per instance: its pixels and extent counted here, against the JSON and the COCO annotation.
      std::map<int, std::array<int, 5>> seen;  // id -> pixels, x0, y0, x1, y1
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
          const int id = inst[static_cast<std::size_t>(y) * w + x];
          if (!id) continue;
          auto [it, fresh] = seen.try_emplace(id, std::array<int, 5>{0, x, y, x, y});
          auto& s = it->second;
          ++s[0], s[1] = std::min(s[1], x), s[2] = std::min(s[2], y), s[3] = std::max(s[3], x),
                  s[4] = std::max(s[4], y);
          // The class mask is the category of the instance.
          EXPECT_EQ(cls[static_cast<std::size_t>(y) * w + x],
                    manifest["labels"]["instances"][id - 1]["category_id"].get<int>());
        }
      std::map<int, Json> in_json;
      for (const Json& e : labels["instances"]) in_json[e["id"].get<int>()] = e[geometry];
      for (const auto& [id, s] : seen) {
        ASSERT_TRUE(in_json.count(id)) << f << " " << id;
        EXPECT_EQ(in_json[id]["pixels"], s[0]);
        EXPECT_EQ(in_json[id]["bbox"], Json({s[1], s[2], s[3] - s[1] + 1, s[4] - s[2] + 1}));
        bool found = false;
        for (const Json& a : coco["annotations"])
          if (a["id"] == std::int64_t(f) * 65536 + id) {
            found = true;
            ++annotated;
            EXPECT_EQ(a["image_id"], f);
            EXPECT_EQ(a["area"], s[0]);
            EXPECT_EQ(a["bbox"], Json({double(s[1]), double(s[2]), double(s[3] - s[1] + 1), double(s[4] - s[2] + 1)}));
            EXPECT_EQ(a["iscrowd"], 0);
            EXPECT_EQ(a["segmentation"]["size"], Json({h, w}));
            // The RLE decodes to the instance's pixels.
            const sonar::RleMask rle{static_cast<std::uint32_t>(h), static_cast<std::uint32_t>(w),
                                     sonar::rle_from_string(a["segmentation"]["counts"].get<std::string>())};
            const std::vector<std::uint8_t> m = sonar::rle_decode(rle);
            for (std::size_t i = 0; i < inst.size(); ++i) ASSERT_EQ(m[i], inst[i] == id ? 1 : 0) << i;
          }
        EXPECT_TRUE(found) << geometry << " " << f << " " << id;
      }
      for (const auto& [id, e] : in_json)
        if (e["pixels"] == 0)
          EXPECT_TRUE(e["bbox"].is_null());
        else
          EXPECT_TRUE(seen.count(id)) << id;
    }
  }
  EXPECT_GT(annotated, 8u);  // the frames see objects
}

TEST_F(LabelsCli, ARunWithoutLabelsWritesNoneOfItAndTheSameImages) {
  ASSERT_EQ(run(args("plain", "--frames 60:63 --fan")).exit_code, 0);
  ASSERT_EQ(run(args("out", "--frames 60:63 --fan --labels")).exit_code, 0);
  const std::set<std::string> plain = files_in(dir_ / "plain");
  EXPECT_EQ(plain, (std::set<std::string>{"frame_000060.png", "frame_000061.png", "frame_000062.png", "fan_000060.png",
                                          "fan_000061.png", "fan_000062.png", "manifest_frames_60-63.json",
                                          "poses_gt.csv", "sonar.json"}));
  for (const std::string& f : plain)
    if (f.rfind("manifest", 0) != 0) EXPECT_EQ(file_bytes(dir_ / "plain" / f), file_bytes(dir_ / "out" / f)) << f;
  const Json manifest = Json::parse(file_bytes(dir_ / "plain" / "manifest_frames_60-63.json"));
  EXPECT_FALSE(manifest.contains("labels"));
  EXPECT_FALSE(manifest.contains("surface_ids"));  // no layers: no ids
}

TEST_F(LabelsCli, ShardsMergeIntoTheWholeRunsBytes) {
  // The whole run over the same poses: a trajectory of frames 60..65 only.
  std::ifstream in(dir_ / "in" / "poses.csv");
  std::ostringstream kept;
  std::string line;
  std::getline(in, line);
  kept << line << "\n";
  while (std::getline(in, line)) {
    const long f = std::stol(line.substr(0, line.find(',')));
    if (f >= 60 && f < 66) kept << line << "\n";
  }
  std::ofstream(dir_ / "in" / "poses.csv") << kept.str();
  ASSERT_EQ(run(args("whole", "--labels --fan")).exit_code, 0);
  for (const char* range : {"60:62", "62:66"})
    ASSERT_EQ(run(args("shards", "--labels --fan --frames " + std::string(range))).exit_code, 0);
  const auto m = run("--merge-shards --out " + (dir_ / "shards").string() + " -q");
  ASSERT_EQ(m.exit_code, 0) << m.out;
  for (const char* f :
       {"coco_polar.json", "coco_fan.json", "manifest.json", "labels_000063.json", "instances_000061.png"})
    EXPECT_EQ(file_bytes(dir_ / "shards" / f), file_bytes(dir_ / "whole" / f)) << f;
  // Merging again gives the same; --overwrite removes the COCO files and shards with the rest.
  EXPECT_EQ(run("--merge-shards --out " + (dir_ / "shards").string() + " -q").exit_code, 0);
  ASSERT_EQ(run(args("shards", "--frames 60:61 --overwrite")).exit_code, 0);
  EXPECT_EQ(files_in(dir_ / "shards"),
            (std::set<std::string>{"frame_000060.png", "manifest_frames_60-61.json", "poses_gt.csv", "sonar.json"}));
}

TEST_F(LabelsCli, ResumeFinishesTheCocoFiles) {
  ASSERT_EQ(run(args("out", "--labels --frames 60:63")).exit_code, 0);
  const std::string coco = file_bytes(dir_ / "out" / "coco_polar_frames_60-63.json");
  // A frame lost: --resume renders it again, and the COCO file is the same.
  fs::remove(dir_ / "out" / "instances_000061.png");
  fs::remove(dir_ / "out" / "coco_polar_frames_60-63.json");
  ASSERT_EQ(run(args("out", "--labels --frames 60:63 --resume")).exit_code, 0);
  EXPECT_EQ(file_bytes(dir_ / "out" / "coco_polar_frames_60-63.json"), coco);
}

TEST_F(LabelsCli, AnExistingCocoFileIsNotOverwritten) {
  fs::create_directories(dir_ / "out");
  std::ofstream(dir_ / "out" / "coco_polar_frames_60-62.json") << "mine";
  expect_refused(run(args("out", "--labels --frames 60:62")), "coco_polar_frames_60-62.json", "exists",
                 {"coco_polar_frames_60-62.json"});
  EXPECT_EQ(file_bytes(dir_ / "out" / "coco_polar_frames_60-62.json"), "mine");
  std::ofstream(dir_ / "out" / "labels_000061.json") << "mine";
  fs::remove(dir_ / "out" / "coco_polar_frames_60-62.json");
  expect_refused(run(args("out", "--labels --frames 60:62")), "labels_000061.json", "exists", {"labels_000061.json"});
}

TEST_F(LabelsCli, BadClassesAreOneLineErrorsNamingTheSceneAndNode) {
  Json s = scene();
  s["nodes"][3]["extras"]["sonar_class"] = "barel";
  write_scene(s);
  expect_refused(run(args("out", "--labels --frames 60:61")), "scene.gltf",
                 "nodes[3].extras.sonar_class: unknown class 'barel'");
  s["nodes"][3]["extras"]["sonar_class"] = 7;
  write_scene(s);
  expect_refused(run(args("out", "--labels --frames 60:61")), "scene.gltf",
                 "nodes[3].extras.sonar_class: must be a string (a class name), got a number");
  for (auto& n : s["nodes"]) n.erase("extras");
  write_scene(s);
  expect_refused(run(args("out", "--labels --frames 60:61")), "scene.gltf", "extras.sonar_class: no node has a class");
  // Without --labels, the classes are not read at all.
  EXPECT_EQ(run(args("out", "--frames 60:61")).exit_code, 0);
}

TEST_F(LabelsCli, TheClassesOptionReadsAnotherCatalogue) {
  std::ofstream(dir_ / "classes.json") << R"({"classes": [{"id": 7, "name": "box"}, {"id": 9, "name": "rock"}]})";
  expect_refused(run(args("out", "--labels --frames 60:61 --classes " + (dir_ / "classes.json").string())),
                 "scene.gltf", "unknown class 'barrel' (" + (dir_ / "classes.json").string() + ": box, rock)");
  std::ofstream(dir_ / "classes.json") << R"({"classes": [{"id": 7, "name": "box"}, {"id": "9", "name": "rock"}]})";
  expect_refused(run(args("out", "--labels --frames 60:61 --classes " + (dir_ / "classes.json").string())),
                 "classes.json", "field classes[1].id");
  expect_refused(run(args("out", "--frames 60:61 --classes " + (dir_ / "classes.json").string())), "--classes",
                 "--labels");
}

}  // namespace
