// Registration throughput on one 300-frame DIDSON dataset (96 beams x 512
// bins, 29 x 14 deg, 0-5 m): the bundled example rendered in memory with the
// didson300 preset, then
//   BM_RegisterInMemory: every consecutive pair registered on all cores (TBB),
//       frames already decoded: the registration alone;
//   BM_RunFromFiles:     sonar-register's whole run on the dataset written to
//       disk: PNG decoding, registration, tables, error plot and mosaic;
//   BM_Stage_*:          one frame's preparation and one pair's registration
//       on one thread, with the time of each stage as counters.
//
//   sonar-register-bench [google benchmark flags]
#include <benchmark/benchmark.h>

#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/core/utility.hpp>
#include <tbb/task_arena.h>

#include "gltf/gltf_scene_loader.h"
#include "registration/dataset.h"
#include "registration/run.h"
#include "render/render_job.h"
#include "trajectory/pose_csv.h"

namespace {

namespace fs = std::filesystem;
using namespace sonar::registration;

struct Data {
  sonar::SonarDescription sonar;
  std::vector<std::vector<std::uint8_t>> polar;
  std::vector<DatasetFrame> frames;
  fs::path dir;  // the same dataset as sonar-render writes it
};

const Data& data() {
  static const Data d = [] {
    const fs::path example = fs::path(SONAR_SOURCE_DIR) / "examples" / "default";
    const sonar::Scene scene = sonar::load_gltf_scene((example / "scene.gltf").string()).scene;
    const sonar::Trajectory trajectory = sonar::load_pose_csv((example / "poses.csv").string());
    Data out;
    out.sonar = sonar::resolve_sonar("didson300");
    out.dir = fs::temp_directory_path() / ("sonar_register_bench_" + std::to_string(::getpid()));
    sonar::RenderSettings settings;
    settings.out_dir = out.dir / "dataset";
    settings.overwrite = true;
    sonar::run_render_job(scene, trajectory, out.sonar, {"scene.gltf", "poses.csv", "didson300"}, settings);
    const Dataset dataset = open_dataset(settings.out_dir);
    for (const DatasetFrame& f : dataset.frames) out.polar.push_back(read_polar_frame(f.polar, dataset.sonar));
    out.frames = dataset.frames;
    return out;
  }();
  return d;
}

std::vector<const std::uint8_t*> pointers(const Data& d) {
  std::vector<const std::uint8_t*> p;
  for (const auto& f : d.polar) p.push_back(f.data());
  return p;
}

void BM_RegisterInMemory(benchmark::State& state) {
  const Data& d = data();
  cv::setNumThreads(1);
  std::size_t pairs = 0;
  StageTimes stages;
  for (auto _ : state) {
    const Registrar registrar(d.sonar, {}, static_range_profile(pointers(d), d.sonar.range_bins, d.sonar.beams, {}, empty_pixel_level(d.sonar)));
    pairs += register_pairs(registrar, d.polar, d.frames, 1, {}, &stages).size();
  }
  state.counters["pairs_per_s"] = benchmark::Counter(static_cast<double>(pairs), benchmark::Counter::kIsRate);
  const double per_pair = 1e3 / static_cast<double>(pairs);  // ms of CPU per pair
  state.counters["cpu_ms_cartesian"] = stages.cartesian * per_pair;
  state.counters["cpu_ms_rot_spectrum"] = stages.rotation_spectrum * per_pair;
  state.counters["cpu_ms_rotation"] = stages.rotation * per_pair;
  state.counters["cpu_ms_warp"] = stages.derotation * per_pair;
  state.counters["cpu_ms_translation"] = stages.translation * per_pair;
}

void BM_RunFromFiles(benchmark::State& state) {
  const Data& d = data();
  const Dataset dataset = open_dataset(d.dir / "dataset");
  RunSettings settings;
  settings.out_dir = d.dir / "out";
  settings.overwrite = true;
  std::size_t pairs = 0;
  RunReport last;
  for (auto _ : state) {
    last = run_registration(dataset, settings);
    pairs += last.pairs;
  }
  state.counters["pairs_per_s"] = benchmark::Counter(static_cast<double>(pairs), benchmark::Counter::kIsRate);
  state.counters["cpu_ms_png_read"] = 1e3 * last.reading / last.frames;
  state.counters["rmse_x_mm"] = last.rmse.x_mm;
  state.counters["rmse_y_mm"] = last.rmse.y_mm;
  state.counters["rmse_yaw_deg"] = last.rmse.yaw_deg;
}

// One thread: one frame prepared, one pair registered.
void BM_Stage(benchmark::State& state, bool pair) {
  const Data& d = data();
  cv::setNumThreads(1);
  const Registrar registrar(d.sonar, {}, static_range_profile(pointers(d), d.sonar.range_bins, d.sonar.beams, {}, empty_pixel_level(d.sonar)));
  RegistrationWorkspace ws;
  StageTimes stages;
  PreparedFrame a, b;
  registrar.prepare(d.polar[100].data(), a, ws);
  registrar.prepare(d.polar[101].data(), b, ws);
  ws.times = &stages;
  std::size_t n = 0;
  for (auto _ : state) {
    if (pair)
      benchmark::DoNotOptimize(registrar.register_pair(a, b, ws));
    else
      registrar.prepare(d.polar[100].data(), a, ws);
    ++n;
  }
  const double per = 1e3 / static_cast<double>(n);
  if (pair) {
    state.counters["ms_rotation"] = stages.rotation * per;
    state.counters["ms_warp"] = stages.derotation * per;
    state.counters["ms_translation"] = stages.translation * per;
  } else {
    state.counters["ms_cartesian"] = stages.cartesian * per;
    state.counters["ms_rot_spectrum"] = stages.rotation_spectrum * per;
  }
}

BENCHMARK(BM_RegisterInMemory)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(3.0);
BENCHMARK(BM_RunFromFiles)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(3.0);
BENCHMARK_CAPTURE(BM_Stage, PrepareFrame, false)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Stage, RegisterPair, true)->Unit(benchmark::kMicrosecond);

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  std::error_code ec;
  fs::remove_all(data().dir, ec);
  return 0;
}
