// Renderer throughput against bare Embree casting of the same rays, measured
// side by side in one run (the machine is shared: only the ratio is robust).
//
//   sonar-bench [--frames N] [google benchmark flags]
//
// Both render the bundled example over the same N poses on all cores: the
// renderer writes the PNG frames, the ground truth, the sonar description and
// the manifest (no EXR); the baseline casts the same rays in the same 16-ray
// packets (rtcIntersect16) and keeps nothing but a hit count. A second
// baseline casts the paper's rays one at a time (rtcIntersect1). Stage
// benchmarks time each step of one paper-cast frame on one thread.
// Two sonars:
//   Paper:   DIDSON 300 as the paper casts it (didson300_paper: 96 beams x 700
//            equally spaced rays, 512 bins, plain sums);
//   Default: the didson300 preset (footprint splatting over 64 rays with
//            refinement at depth jumps; the baseline casts the 64 rays only);
//   Realism: didson300 with the physically based models in place of the
//            paper's noise (frozen speckle of 1.5 looks, imaging/speckle.h;
//            spherical spreading, Francois-Garrison absorption at the
//            DIDSON's 1.8 MHz and the TVG that undoes them,
//            imaging/propagation.h), timed beside Default to give their cost;
//   Beams:   didson300 with the sinc^2 azimuth pattern at its 0.3 deg beam
//            width (imaging/azimuth_pattern.h) and the water column
//            correlating 0.5 between frames; RealismBeams: both (the
//            pattern then acts on the speckle's complex field).
#include <benchmark/benchmark.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <atomic>
#include <cstdio>
#include <thread>
#include <unistd.h>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "common/process.h"
#include "imaging/image_formation.h"
#include "imaging/noise.h"
#include "imaging/propagation.h"
#include "imaging/speckle.h"
#include "output/image_writer.h"
#include "gltf/gltf_scene_loader.h"
#include "render/render_job.h"
#include "trajectory/pose_csv.h"

namespace {

namespace fs = std::filesystem;

struct Inputs {
  sonar::Scene scene;
  sonar::Trajectory trajectory;
};

int g_frames = 120;

const Inputs& inputs() {
  static const Inputs in = [] {
    const fs::path dir = fs::path(SONAR_SOURCE_DIR) / "examples" / "default";
    Inputs i;
    i.scene = sonar::load_gltf_scene((dir / "scene.gltf").string()).scene;
    i.trajectory = sonar::load_pose_csv((dir / "poses.csv").string());
    if (static_cast<int>(i.trajectory.poses.size()) > g_frames) i.trajectory.poses.resize(g_frames);
    return i;
  }();
  return in;
}

void frames_per_second(benchmark::State& state) {
  state.counters["frames_per_s"] = benchmark::Counter(
      static_cast<double>(inputs().trajectory.poses.size()) * state.iterations(), benchmark::Counter::kIsRate);
}

// A preset id, or "<models>:<id>": the preset with models added, <models>
// one or both of "realism" (the physically based noise and propagation) and
// "beams" (the sinc^2 azimuth pattern at the preset's beam width and a water
// column correlating 0.5 between frames), joined by "+".
sonar::SonarDescription bench_sonar(const std::string& name) {
  const std::size_t colon = name.find(':');
  if (colon == std::string::npos) return sonar::resolve_sonar(name);
  const std::string models = name.substr(0, colon);
  sonar::SonarDescription d = sonar::resolve_sonar(name.substr(colon + 1));
  const bool beams = models.find("beams") != std::string::npos;
  if (beams) {
    d.azimuth_pattern = sonar::AzimuthPattern::Sinc2;
    d.noise.frame_correlation = 0.5;
  }
  if (models.find("realism") == std::string::npos) return d;
  d.noise.model = sonar::NoiseModel::Speckle;
  d.noise.range_resolution_m = 3.0 * (d.range_max_m - d.range_min_m) / d.range_bins;
  d.noise.beam_width_deg = beams ? 0.0 : 2.0 * d.azimuth_aperture_deg / d.beams;  // the pattern is the beams' PSF
  d.noise.receiver_noise = 4.0;
  d.noise.looks = 1.5;
  d.propagation.spreading_exponent = 2.0;
  d.propagation.frequency_khz = 1800.0;
  d.tvg.spreading_db_per_decade = 40.0;
  d.tvg.absorption_db_per_m = sonar::absorption_db_per_m(d.propagation);
  d.gamma = 0.5;
  return d;
}

void BM_Renderer(benchmark::State& state, const char* preset) {
  const Inputs& in = inputs();
  const sonar::SonarDescription sonar = bench_sonar(preset);
  const fs::path out = fs::temp_directory_path() / ("sonar_bench_" + std::to_string(::getpid()));
  sonar::RenderSettings settings;
  settings.out_dir = out;
  settings.overwrite = true;
  for (auto _ : state) {
    const auto report = sonar::run_render_job(in.scene, in.trajectory, sonar, {"scene", "poses", preset}, settings);
    benchmark::DoNotOptimize(report.frames);
  }
  fs::remove_all(out);
  frames_per_second(state);
}

void BM_BareEmbree(benchmark::State& state, const char* preset, bool packets) {
  const Inputs& in = inputs();
  const sonar::SonarDescription sonar = sonar::resolve_sonar(preset);
  sonar::RayCaster caster(in.scene);
  const sonar::RayPattern pattern = sonar::make_ray_pattern(sonar);
  for (auto _ : state) {
    std::atomic<std::size_t> hits{0};
    tbb::parallel_for(std::size_t{0}, in.trajectory.poses.size(),
                      [&](std::size_t i) {
                        hits += packets ? caster.cast_bare(in.trajectory.poses[i], pattern)
                                        : caster.cast_bare_single(in.trajectory.poses[i], pattern);
                      });
    benchmark::DoNotOptimize(hits.load());
  }
  frames_per_second(state);
}

// Where a frame's time goes: each stage of a frame alone, on one thread,
// over the same poses (the renderer's frame loop runs these in
// this order). Casting includes the per-hit shading; BareCast is the
// baseline's casting of the same rays.
// FormImageTruth: image formation recording the per-pixel ground truth
// (--ground-truth), finished as FrameRenderer does.
enum class Stage { BareCast, Cast, FormImage, FormImageTruth, Noise, WritePng };

void BM_Stage(benchmark::State& state, const char* preset, Stage stage) {
  const Inputs& in = inputs();
  const sonar::SonarDescription sonar = bench_sonar(preset);
  const std::unique_ptr<sonar::SpeckleModel> speckle =
      sonar.noise.model == sonar::NoiseModel::Speckle ? std::make_unique<sonar::SpeckleModel>(sonar) : nullptr;
  // Cast and filtered as FrameRenderer does (textures per the description).
  sonar::RayCaster caster(in.scene, nullptr, sonar::EmbreeIsa::Auto, sonar.texture_filter);
  const sonar::RayPattern pattern = sonar::make_ray_pattern(sonar);
  const sonar::LayerRequest request = sonar::layers_needed(sonar, caster.has_reflectivity_textures());
  const sonar::ReflectivityMaps* maps = request.texture_footprint ? &caster.reflectivity_maps() : nullptr;
  sonar::LayerRequest truth_request = request;
  truth_request.surface_id = true;
  const sonar::LayerRequest& cast_request = stage == Stage::FormImageTruth ? truth_request : request;
  // Footprint with edge refinement: casting includes finding the depth jumps
  // and casting their sub-rays; image formation integrates through them.
  const bool refine = sonar.elevation_scheme == sonar::ElevationScheme::Footprint && sonar.edge_subdivisions > 1;
  auto cast = [&](const sonar::Pose& pose, sonar::RayLayers& layers, sonar::EdgeRefinement& refinement) {
    caster.cast(pose, pattern, cast_request, layers);
    if (!refine) return;
    sonar::refine_depth_jumps(
        pattern, layers, sonar, sonar.edge_subdivisions,
        [&](const sonar::RayPattern& r, sonar::RayLayers& l) { caster.cast(pose, r, cast_request, l); }, refinement);
  };
  auto form = [&](const sonar::RayLayers& layers, const sonar::EdgeRefinement& refinement, sonar::IntensityImage& image,
                  sonar::EchoRecorder* echoes = nullptr) {
    if (refine)
      sonar::form_image(pattern, layers, sonar, refinement, image, maps, echoes);
    else
      sonar::form_image(pattern, layers, sonar, image, maps, echoes);
  };
  const std::vector<std::uint32_t> object_ids(in.scene.meshes.size(), 1u);
  const auto writer = sonar::make_png_writer();
  const fs::path out = fs::temp_directory_path() / ("sonar_bench_stage_" + std::to_string(::getpid()));
  fs::create_directories(out);
  const auto& poses = in.trajectory.poses;
  // Every stage's input, for every pose, made beforehand.
  std::vector<sonar::RayLayers> rays(poses.size());
  std::vector<sonar::EdgeRefinement> refinements(poses.size());
  std::vector<sonar::IntensityImage> images(poses.size());
  std::vector<sonar::FinalImage> finals(poses.size());
  sonar::SpeckleBuffers speckle_buffers;
  const auto noise = [&](std::size_t k, sonar::FinalImage& out) {
    if (speckle)
      speckle->apply(images[k], pattern, rays[k], in.trajectory.poses[k], out, speckle_buffers);
    else
      sonar::apply_noise(images[k], sonar, in.trajectory.poses[k].frame, out);
  };
  for (std::size_t i = 0; i < poses.size(); ++i) {
    cast(poses[i], rays[i], refinements[i]);
    form(rays[i], refinements[i], images[i]);
    noise(i, finals[i]);
  }
  tbb::task_arena one(1);
  sonar::RayLayers layers;
  sonar::EdgeRefinement refinement;
  sonar::IntensityImage image;
  sonar::FinalImage final_image;
  sonar::GrayImage gray;
  sonar::EchoRecorder echoes;
  sonar::PixelTruth truth;
  std::size_t i = 0;
  for (auto _ : state) {
    const std::size_t k = i++ % poses.size();
    switch (stage) {
      case Stage::BareCast:
        one.execute([&] { benchmark::DoNotOptimize(caster.cast_bare(poses[k], pattern)); });
        break;
      case Stage::Cast:
        one.execute([&] { cast(poses[k], layers, refinement); });
        break;
      case Stage::FormImage:
        form(rays[k], refinements[k], image);
        break;
      case Stage::FormImageTruth:
        form(rays[k], refinements[k], image, &echoes);
        echoes.finish(pattern, rays[k], sonar, poses[k], object_ids, truth);
        break;
      case Stage::Noise:
        noise(k, final_image);
        break;
      case Stage::WritePng:
        gray.width = finals[k].cols;
        gray.height = finals[k].rows;
        gray.pixels = finals[k].pixels;
        writer->write(out / "frame.png", gray);
        break;
    }
    benchmark::ClobberMemory();
  }
  fs::remove_all(out);
}

// Keeps each benchmark's frames/s to print the ratio at the end.
class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& r : runs) {
      if (r.run_type == Run::RT_Aggregate && r.aggregate_name != "median") continue;
      auto it = r.counters.find("frames_per_s");
      if (it != r.counters.end()) rates[r.run_name.function_name] = it->second.value;
    }
  }
  std::map<std::string, double> rates;
};

BENCHMARK_CAPTURE(BM_BareEmbree, Paper, "didson300_paper", true)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
BENCHMARK_CAPTURE(BM_Renderer, Paper, "didson300_paper")->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
BENCHMARK_CAPTURE(BM_BareEmbree, Default, "didson300", true)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
BENCHMARK_CAPTURE(BM_Renderer, Default, "didson300")->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
BENCHMARK_CAPTURE(BM_Renderer, Realism, "realism:didson300")->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
BENCHMARK_CAPTURE(BM_Renderer, Beams, "beams:didson300")->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
BENCHMARK_CAPTURE(BM_Renderer, RealismBeams, "realism+beams:didson300")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(2.0);
BENCHMARK_CAPTURE(BM_BareEmbree, PaperOneRayAtATime, "didson300_paper", false)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(2.0);

BENCHMARK_CAPTURE(BM_Stage, Paper_BareCast, "didson300_paper", Stage::BareCast)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Stage, Paper_Cast, "didson300_paper", Stage::Cast)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Stage, Paper_FormImage, "didson300_paper", Stage::FormImage)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Stage, Paper_FormImageTruth, "didson300_paper", Stage::FormImageTruth)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Stage, Paper_Noise, "didson300_paper", Stage::Noise)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Stage, Paper_WritePng, "didson300_paper", Stage::WritePng)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Stage, Default_BareCast, "didson300", Stage::BareCast)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Stage, Default_Cast, "didson300", Stage::Cast)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Stage, Default_FormImage, "didson300", Stage::FormImage)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Stage, Default_FormImageTruth, "didson300", Stage::FormImageTruth)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Stage, Default_Noise, "didson300", Stage::Noise)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Stage, Default_WritePng, "didson300", Stage::WritePng)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Stage, Realism_Noise, "realism:didson300", Stage::Noise)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Stage, RealismBeams_Noise, "realism+beams:didson300", Stage::Noise)->Unit(benchmark::kMicrosecond);

}  // namespace

int main(int argc, char** argv) {
  sonar::configure_allocator_for_frame_loops();
  for (int i = 1; i + 1 < argc; ++i)
    if (std::strcmp(argv[i], "--frames") == 0) {
      g_frames = std::max(1, std::atoi(argv[i + 1]));
      for (int j = i; j + 2 <= argc; ++j) argv[j] = argv[j + 2];
      argc -= 2;
      break;
    }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  for (const char* sonar : {"Paper", "Default"}) {
    const auto r = reporter.rates.find(std::string("BM_Renderer/") + sonar);
    const auto b = reporter.rates.find(std::string("BM_BareEmbree/") + sonar);
    if (r != reporter.rates.end() && b != reporter.rates.end() && b->second > 0)
      std::printf("%-8s renderer %.1f frames/s, bare Embree %.1f frames/s, ratio %.3f (%u hardware threads)\n", sonar,
                  r->second, b->second, r->second / b->second, std::thread::hardware_concurrency());
  }
  const auto d = reporter.rates.find("BM_Renderer/Default");
  for (const char* sonar : {"Realism", "Beams", "RealismBeams"}) {
    const auto m = reporter.rates.find(std::string("BM_Renderer/") + sonar);
    if (d != reporter.rates.end() && m != reporter.rates.end() && m->second > 0)
      std::printf("%-8s renderer %.1f frames/s, Default %.1f frames/s: its models add %.1f %% to a frame\n", sonar,
                  m->second, d->second, 100.0 * (d->second / m->second - 1.0));
  }
  const auto r = reporter.rates.find("BM_Renderer/Paper");
  const auto s = reporter.rates.find("BM_BareEmbree/PaperOneRayAtATime");
  if (r != reporter.rates.end() && s != reporter.rates.end() && s->second > 0)
    std::printf("Paper    renderer %.1f frames/s, bare Embree one ray at a time (rtcIntersect1) %.1f frames/s, ratio %.3f\n",
                r->second, s->second, r->second / s->second);
  return 0;
}
