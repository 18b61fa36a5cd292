// The whole frame pipeline on scenes built in code: image orientation,
// reproducibility across threads and frame ranges, and output safety.
#include "render/render_job.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <tuple>

#include <OpenImageIO/imageio.h>

#include <nlohmann/json.hpp>

#include "common/atomic_file.h"
#include "common/error.h"
#include "render/dataset_files.h"
#include "support/analytic_scene.h"

namespace sonar {
namespace {

namespace fs = std::filesystem;
using Imath::V3d;
constexpr double kDeg = 3.14159265358979323846 / 180.0;

fs::path fresh_dir(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("sonar_render_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  return p;
}

std::string bytes_of(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

SonarDescription small_sonar() {
  SonarDescription d;
  d.name = "test";
  d.rays_per_beam = 64;
  d.range_bins = 128;
  d.range_min_m = 0.5;
  d.range_max_m = 6.0;
  return d;
}

// A plate facing the sonar (normal along -x) at distance `x`, centred at
// lateral offset `y`, small enough to stay inside a few beams.
Mesh plate(double x, double y, double size) {
  return test::quad(V3d(x, y, 0.0), V3d(0, 1, 0), V3d(0, 0, 1), size);
}

TEST(FramePipeline, PortObjectIsLeftAndFartherObjectIsHigher) {
  Scene scene;
  const double near_x = 2.0, far_x = 4.5;
  scene.meshes.push_back(plate(near_x, near_x * std::tan(8 * kDeg), 0.1));  // port, 8 deg
  scene.meshes.push_back(plate(far_x, -far_x * std::tan(8 * kDeg), 0.1));   // starboard, 8 deg
  SonarDescription d = small_sonar();
  d.noise.model = NoiseModel::None;
  FrameRenderer renderer(scene, d, FrameOutputs{});
  FrameBuffers b;
  renderer.render(test::pose_at(V3d(0, 0, 0), 0.0), b);

  // Expected bins from eq. 2 with the plates' nearest range (their centre).
  auto expected_row = [&](double range) {
    const int m = static_cast<int>(std::ceil((range - d.range_min_m) / (d.range_max_m - d.range_min_m) * d.range_bins));
    return d.range_bins - m;
  };
  double port_col = 0, port_w = 0, star_col = 0, star_w = 0;
  int port_row = -1, star_row = -1;
  for (int r = 0; r < b.intensity.rows; ++r)
    for (int c = 0; c < b.intensity.cols; ++c) {
      const float v = b.intensity.at(r, c);
      if (v <= 0) continue;
      if (c < d.beams / 2) port_col += c * v, port_w += v, port_row = std::max(port_row, r);
      else star_col += c * v, star_w += v, star_row = std::max(star_row, r);
    }
  ASSERT_GT(port_w, 0);
  ASSERT_GT(star_w, 0);
  // Beam centres: theta_b = A/2 - (b + 0.5) A/Nb, so +8 deg is beam (A/2 - 8)/(A/Nb) - 0.5.
  const double A = d.azimuth_aperture_deg;
  EXPECT_NEAR(port_col / port_w, (A / 2 - 8) / (A / d.beams) - 0.5, 1.0);
  EXPECT_NEAR(star_col / star_w, (A / 2 + 8) / (A / d.beams) - 0.5, 1.0);
  // Nearest hit rows (largest row index = nearest range) within a bin of the analytic one.
  EXPECT_NEAR(port_row, expected_row(near_x / std::cos(8 * kDeg)), 1);
  EXPECT_NEAR(star_row, expected_row(far_x / std::cos(8 * kDeg)), 1);
  EXPECT_LT(star_row, port_row);  // farther is higher up
}

Trajectory line_trajectory(int frames) {
  Trajectory t;
  for (int f = 0; f < frames; ++f) {
    Pose p = test::pose_at(V3d(-1.0 + 0.05 * f, 0.02 * f, 1.5), 30 * kDeg, 0.01 * f, f);
    p.time_s = f / 10.0;
    t.poses.push_back(p);
  }
  return t;
}

Scene seabed_with_box() {
  Scene scene;
  // First in the scene, so that leaving it out would renumber the others:
  // 8.775 m from frames 0-2 of line_trajectory, 8.725 m from frame 3, so
  // within footprint's reach (Rmax + half the window = 8.75 m) of frames 3-7 only.
  scene.meshes.push_back(test::box(V3d(7.875, -0.1, 1.4), V3d(8.075, 0.1, 1.6)));
  scene.meshes.push_back(test::quad(V3d(2, 0, 0), V3d(1, 0, 0), V3d(0, 1, 0), 20.0));
  scene.meshes.push_back(test::box(V3d(2.0, -0.3, 0.0), V3d(2.4, 0.3, 0.3)));
  // Out of reach (Rmax = 6 m) of frames 0-2 of line_trajectory, within reach of the last ones.
  scene.meshes.push_back(test::box(V3d(5.3, -0.1, 1.4), V3d(5.5, 0.1, 1.6)));
  // Objects as a glTF file would number them (not in mesh order): surface_id = 1 + node.
  const std::pair<int, const char*> nodes[] = {{4, "early"}, {7, "seabed"}, {2, "box"}, {9, "far"}};
  for (std::size_t i = 0; i < scene.meshes.size(); ++i)
    std::tie(scene.meshes[i].node, scene.meshes[i].node_name) = nodes[i];
  return scene;
}

// The rays part's surface_id and hit channels of a layer file.
void read_surface_ids(const fs::path& exr, std::vector<std::uint32_t>& ids, std::vector<float>& hit) {
  auto in = OIIO::ImageInput::open(exr.string());
  ASSERT_TRUE(in) << exr;
  const OIIO::ImageSpec& spec = in->spec();
  ASSERT_EQ(spec.get_string_attribute("name"), "rays");
  const int id = spec.channelindex("surface_id"), h = spec.channelindex("hit");
  ASSERT_NE(id, -1);
  ASSERT_NE(h, -1);
  ids.resize(static_cast<std::size_t>(spec.width) * spec.height);
  hit.resize(ids.size());
  ASSERT_TRUE(in->read_image(0, 0, id, id + 1, OIIO::TypeDesc::UINT32, ids.data()));
  ASSERT_TRUE(in->read_image(0, 0, h, h + 1, OIIO::TypeDesc::FLOAT, hit.data()));
}

void expect_same_files(const fs::path& a, const fs::path& b, const std::vector<std::string>& names) {
  for (const auto& n : names) {
    ASSERT_TRUE(fs::exists(a / n)) << a / n;
    ASSERT_TRUE(fs::exists(b / n)) << b / n;
    EXPECT_TRUE(bytes_of(a / n) == bytes_of(b / n)) << n << " differs";  // not the bytes themselves
  }
}

// Every integration scheme: the paper's, and footprint splatting with edge refinement (the presets').
class RenderJobBytes : public ::testing::TestWithParam<ElevationScheme> {};

TEST_P(RenderJobBytes, SameWithOneOrTwoThreadsAndSplitRanges) {
  const Scene scene = seabed_with_box();
  const Trajectory traj = line_trajectory(8);
  SonarDescription d = small_sonar();
  d.elevation_scheme = GetParam();
  if (d.elevation_scheme == ElevationScheme::Footprint) d.edge_subdivisions = 16;
  RenderSettings s;
  s.outputs.layers = true;
  s.outputs.fan = true;

  const std::string tag = std::to_string(static_cast<int>(GetParam()));
  const fs::path one = fresh_dir("one" + tag), two = fresh_dir("two" + tag), split = fresh_dir("split" + tag);
  s.out_dir = one;
  s.threads = 1;
  run_render_job(scene, traj, d, {"scene", "poses", "sonar"}, s);
  s.out_dir = two;
  s.threads = 2;
  run_render_job(scene, traj, d, {"scene", "poses", "sonar"}, s);
  s.out_dir = split;
  s.frames = FrameRange{0, 3};
  run_render_job(scene, traj, d, {"scene", "poses", "sonar"}, s);
  s.frames = FrameRange{3, 100};
  run_render_job(scene, traj, d, {"scene", "poses", "sonar"}, s);

  std::vector<std::string> names = {"poses_gt.csv", "sonar.json"};
  for (int f = 0; f < 8; ++f) {
    const FrameFileNames n = frame_file_names(f, s.outputs);
    names.insert(names.end(), {n.polar, n.fan, n.layers});
  }
  expect_same_files(one, two, names);
  expect_same_files(one, split, names);
  EXPECT_EQ(bytes_of(one / "manifest.json"), bytes_of(two / "manifest.json"));
  ASSERT_TRUE(fs::exists(split / "manifest_frames_0-3.json"));
  ASSERT_TRUE(fs::exists(split / "manifest_frames_3-100.json"));
  // The first part left the far box out of its ray caster, the second did not:
  // the frames are the same bytes all the same.
  const auto within = [&](const fs::path& p) { return nlohmann::json::parse(bytes_of(p))["meshes"]["within_reach"]; };
  if (GetParam() == ElevationScheme::Paper) {  // footprint casts past Rmax (half a window): it keeps the box
    EXPECT_EQ(within(split / "manifest_frames_0-3.json"), 2);
    EXPECT_EQ(within(split / "manifest_frames_3-100.json"), 3);
  } else {  // ... and the first box for frames 3-7 only; its EXRs carry surface ids
    EXPECT_EQ(within(split / "manifest_frames_0-3.json"), 3);
    EXPECT_EQ(within(split / "manifest_frames_3-100.json"), 4);
    // The ids are the objects' (1 + node), listed in every manifest alike.
    const nlohmann::json expected = nlohmann::json::parse(R"([{"id": 3, "node": 2, "name": "box"},
        {"id": 5, "node": 4, "name": "early"}, {"id": 8, "node": 7, "name": "seabed"},
        {"id": 10, "node": 9, "name": "far"}])");
    for (const fs::path& m : {one / "manifest.json", split / "manifest_frames_0-3.json", split / "manifest_frames_3-100.json"})
      EXPECT_EQ(nlohmann::json::parse(bytes_of(m))["surface_ids"], expected) << m;
    std::vector<std::uint32_t> ids;
    std::vector<float> hit;
    read_surface_ids(one / frame_file_names(0, s.outputs).layers, ids, hit);
    std::map<std::uint32_t, int> count;
    for (std::size_t i = 0; i < ids.size(); ++i) {
      EXPECT_EQ(ids[i] != 0, hit[i] == 1.0f) << "ray " << i;
      ++count[ids[i]];
    }
    EXPECT_GT(count[8], 100);  // the seabed
    EXPECT_GT(count[3], 10);   // the box standing on it
    // Pitched 30 deg down at 1.5 m, the fan's least depression (23 deg) meets the seabed at 3.8 m:
    // every ray hits it or the box, nothing else (the first box is out of sight).
    EXPECT_EQ(count.size(), 2u);
  }
  // Frames differ from one another (the noise is seeded per frame).
  EXPECT_NE(bytes_of(one / "frame_000000.png"), bytes_of(one / "frame_000001.png"));
  for (const auto& p : {one, two, split}) fs::remove_all(p);
}

INSTANTIATE_TEST_SUITE_P(Schemes, RenderJobBytes,
                         ::testing::Values(ElevationScheme::Paper, ElevationScheme::Footprint));

TEST(RenderJob, RefusesToOverwriteAndLeavesTheDatasetAlone) {
  const Scene scene = seabed_with_box();
  const Trajectory traj = line_trajectory(2);
  SonarDescription d = small_sonar();
  const fs::path dir = fresh_dir("overwrite");
  RenderSettings s;
  s.out_dir = dir;
  run_render_job(scene, traj, d, {"scene", "poses", "sonar"}, s);
  const std::string before = bytes_of(dir / "frame_000001.png");
  d.seed = 99;  // a different dataset
  EXPECT_THROW(run_render_job(scene, traj, d, {"scene", "poses", "sonar"}, s), OutputError);
  EXPECT_EQ(bytes_of(dir / "frame_000001.png"), before);
  s.overwrite = true;
  run_render_job(scene, traj, d, {"scene", "poses", "sonar"}, s);
  EXPECT_NE(bytes_of(dir / "frame_000001.png"), before);
  // No temporary file is left behind.
  for (const auto& e : fs::directory_iterator(dir)) EXPECT_EQ(e.path().filename().string().find(".tmp-"), std::string::npos);
  fs::remove_all(dir);
}

// The folder's file names, but the run-independent ones a test leaves out.
std::vector<std::string> names_in(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

nlohmann::json manifest_of(const fs::path& p) { return nlohmann::json::parse(bytes_of(p)); }

// A full --overwrite over an earlier --exr --frames 0:5 run left its EXRs and
// its manifest beside the new dataset.
TEST(RenderJob, OverwriteReplacesTheWholeDataset) {
  const Scene scene = seabed_with_box();
  const Trajectory traj = line_trajectory(8);
  SonarDescription d = small_sonar();
  const fs::path dir = fresh_dir("overwrite_all");
  RenderSettings s;
  s.out_dir = dir;
  s.outputs.layers = true;
  s.frames = FrameRange{0, 5};
  run_render_job(scene, traj, d, {"scene", "poses", "sonar"}, s);
  ASSERT_TRUE(fs::exists(dir / "layers_000004.exr"));
  std::ofstream(dir / "notes.txt") << "the user's";  // not the dataset's: stays
  s.outputs.layers = false;
  s.frames.reset();
  s.overwrite = true;
  d.seed = 2;
  run_render_job(scene, traj, d, {"scene", "poses", "sonar"}, s);
  std::vector<std::string> expected = {"manifest.json", "notes.txt", "poses_gt.csv", "sonar.json"};
  for (int f = 0; f < 8; ++f) expected.push_back(frame_file_names(f, s.outputs).polar);
  std::sort(expected.begin(), expected.end());
  EXPECT_EQ(names_in(dir), expected);
  EXPECT_EQ(manifest_of(dir / "manifest.json")["sonar"]["seed"], 2);
  fs::remove_all(dir);
}

// A shard rendered with other options than the folder's others gave a mixed
// dataset; now it is refused before anything is written, naming the field.
TEST(RenderJob, ShardsOfAnotherKindAreRefused) {
  const Scene scene = seabed_with_box();
  const Trajectory traj = line_trajectory(6);
  const SonarDescription d = small_sonar();
  const fs::path dir = fresh_dir("shard_kinds");
  RenderSettings s;
  s.out_dir = dir;
  s.frames = FrameRange{0, 3};
  run_render_job(scene, traj, d, {"scene", "poses", "sonar"}, s);
  const auto before = names_in(dir);
  s.frames = FrameRange{3, 6};
  const auto refused = [&](const RenderSettings& other, const std::string& field) {
    try {
      run_render_job(scene, traj, d, {"scene", "poses", "sonar"}, other);
      ADD_FAILURE() << field << ": accepted";
    } catch (const OutputError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("manifest_frames_0-3.json"), std::string::npos) << what;
      EXPECT_NE(what.find(field), std::string::npos) << what;
      EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    }
    EXPECT_EQ(names_in(dir), before);
  };
  RenderSettings other = s;
  other.outputs.png_compression = PngCompression::None;
  refused(other, "outputs.png_compression");
  other = s;
  other.outputs.fan = true;
  refused(other, "outputs.fan");
  other = s;
  other.embree_isa = EmbreeIsa::Sse2;
  refused(other, "embree.");
  run_render_job(scene, traj, d, {"scene", "poses", "sonar"}, s);  // the same options: accepted
  fs::remove_all(dir);
}

// Shards 0:3 and 3: merged are the whole run, byte for byte, though the first
// box is culled in the first shard only (footprint reaches it from frame 3).
TEST(RenderJob, MergedShardsAreTheWholeRun) {
  const Scene scene = seabed_with_box();
  const Trajectory traj = line_trajectory(8);
  SonarDescription d = small_sonar();
  d.elevation_scheme = ElevationScheme::Footprint;
  d.edge_subdivisions = 16;
  RenderSettings s;
  s.outputs.layers = true;
  const fs::path whole = fresh_dir("merge_whole"), split = fresh_dir("merge_split");
  s.out_dir = whole;
  run_render_job(scene, traj, d, {"scene", "poses", "sonar"}, s);
  s.out_dir = split;
  s.frames = FrameRange{3, std::numeric_limits<std::int64_t>::max()};
  run_render_job(scene, traj, d, {"scene", "poses", "sonar"}, s);
  EXPECT_THROW(merge_shard_manifests(split, false), OutputError);  // frames 0-2 are in no shard yet
  s.frames = FrameRange{0, 3};
  run_render_job(scene, traj, d, {"scene", "poses", "sonar"}, s);
  EXPECT_EQ(manifest_of(split / "manifest_frames_0-3.json")["meshes"]["kept"], nlohmann::json({1, 2, 3}));
  EXPECT_EQ(manifest_of(split / "manifest_frames_3-.json")["meshes"]["kept"], nlohmann::json({0, 1, 2, 3}));
  EXPECT_EQ(merge_shard_manifests(split, false), 8u);
  std::vector<std::string> names = names_in(whole);
  expect_same_files(whole, split, names);
  EXPECT_EQ(manifest_of(split / "manifest.json")["meshes"]["within_reach"], 4);
  // Kept after the merge, the shard manifests are all the merged folder adds.
  std::vector<std::string> extra = {"manifest_frames_0-3.json", "manifest_frames_3-.json"};
  names.insert(names.end(), extra.begin(), extra.end());
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names_in(split), names);
  EXPECT_EQ(merge_shard_manifests(split, false), 8u);  // again: the same bytes, no overwrite

  // A frame whose file went, or a shard whose entry disagrees, is named.
  fs::rename(split / "frame_000005.png", split / "kept.png");
  try {
    merge_shard_manifests(split, true);
    ADD_FAILURE() << "merged without frame 5";
  } catch (const OutputError& e) {
    EXPECT_NE(std::string(e.what()).find("manifest_frames_3-.json: frame 5"), std::string::npos) << e.what();
  }
  fs::rename(split / "kept.png", split / "frame_000005.png");
  nlohmann::json m = manifest_of(split / "manifest_frames_0-3.json");
  m["sonar"]["seed"] = 7;
  std::ofstream(split / "manifest_frames_0-3.json") << m.dump(2);
  try {
    merge_shard_manifests(split, true);
    ADD_FAILURE() << "merged shards of different seeds";
  } catch (const OutputError& e) {
    EXPECT_NE(std::string(e.what()).find("manifest_frames_3-.json: field sonar.seed"), std::string::npos) << e.what();
  }
  for (const auto& p : {whole, split}) fs::remove_all(p);
}

// Stopped between frames (what a signal does), a run leaves a manifest of
// the frames that landed and no temporary file; --resume renders the rest,
// and the folder is then the uninterrupted run's, byte for byte.
TEST(RenderJob, StoppedRunResumesToTheWholeRunsBytes) {
  const Scene scene = seabed_with_box();
  const Trajectory traj = line_trajectory(8);
  const SonarDescription d = small_sonar();
  const fs::path whole = fresh_dir("resume_whole"), part = fresh_dir("resume_part");
  RenderSettings s;
  s.outputs.fan = true;
  s.threads = 1;
  s.out_dir = whole;
  run_render_job(scene, traj, d, {"scene", "poses", "sonar"}, s);
  std::atomic<int> stop{0};
  s.out_dir = part;
  s.stop = &stop;
  fs::create_directories(part);
  // A temporary a killed run of an earlier version left, and one of a live writer.
  const std::string dead = ".frame_000001.tmp-999999999-0.png";
  const std::string live = ".frame_000002.tmp-" + std::to_string(::getppid()) + "-0.png";
  for (const auto& n : {dead, live}) std::ofstream(part / n) << "partial";
  try {
    run_render_job(scene, traj, d, {"scene", "poses", "sonar"}, s, [&](std::size_t done, std::size_t) {
      if (done == 3) stop = SIGTERM;
    });
    ADD_FAILURE() << "not interrupted";
  } catch (const Interrupted& e) {
    EXPECT_EQ(e.signal(), SIGTERM);
  }
  const nlohmann::json m = manifest_of(part / "manifest.json");
  EXPECT_EQ(m["complete"], false);
  ASSERT_EQ(m["frames"].size(), 3u);  // one thread: the frame under way was the third
  for (const auto& e : m["frames"]) EXPECT_TRUE(frame_landed(part, e)) << e;
  EXPECT_EQ(manifest_of(part / "sonar.json"), to_json(d));
  EXPECT_FALSE(fs::exists(part / dead));
  EXPECT_TRUE(fs::exists(part / live));
  fs::remove(part / live);
  // Without --resume the run is refused; a frame file of a frame the manifest
  // does not list is rendered again.
  s.stop = nullptr;
  EXPECT_THROW(run_render_job(scene, traj, d, {"scene", "poses", "sonar"}, s), OutputError);
  std::ofstream(part / "frame_000006.png") << "not a frame";
  s.resume = true;
  SonarDescription other = d;
  other.seed = 5;
  try {
    run_render_job(scene, traj, other, {"scene", "poses", "sonar"}, s);
    ADD_FAILURE() << "resumed with another seed";
  } catch (const OutputError& e) {
    EXPECT_NE(std::string(e.what()).find("sonar.json: field seed (1 against 5)"), std::string::npos) << e.what();
  }
  const RenderReport r = run_render_job(scene, traj, d, {"scene", "poses", "sonar"}, s);
  EXPECT_EQ(r.frames, 5u);
  EXPECT_EQ(r.resumed, 3u);
  EXPECT_EQ(names_in(part), names_in(whole));
  expect_same_files(whole, part, names_in(whole));
  for (const auto& p : {whole, part}) fs::remove_all(p);
}

TEST(RenderJob, EmptyFrameSelectionIsAnInputError) {
  const Scene scene = seabed_with_box();
  RenderSettings s;
  s.out_dir = fresh_dir("empty");
  s.frames = FrameRange{100, 200};
  EXPECT_THROW(run_render_job(scene, line_trajectory(3), small_sonar(), {"scene", "poses", "sonar"}, s), InputError);
}

TEST(FrameRangeParsing, FormsAndErrors) {
  EXPECT_EQ(parse_frame_range("3:7", "--frames").first, 3);
  EXPECT_EQ(parse_frame_range("3:7", "--frames").last, 7);
  EXPECT_TRUE(parse_frame_range(":7", "--frames").contains(-1000));
  EXPECT_TRUE(parse_frame_range("5:", "--frames").contains(1 << 30));
  EXPECT_FALSE(parse_frame_range("5:", "--frames").contains(4));
  for (const char* bad : {"7:3", "3", "a:4", "1:2:3", "3:3"}) EXPECT_THROW(parse_frame_range(bad, "--frames"), InputError) << bad;
}

}  // namespace
}  // namespace sonar
