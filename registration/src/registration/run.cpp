#include "registration/run.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <mutex>

#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "common/atomic_file.h"
#include "common/error.h"
#include "registration/plots.h"

namespace sonar::registration {

namespace fs = std::filesystem;

namespace {

// Serialises progress reports from the workers.
class Progress {
 public:
  Progress(const ProgressCallback& callback, std::size_t total) : callback_(callback), total_(total) {}
  void step() {
    if (!callback_) return;
    std::lock_guard<std::mutex> lock(mutex_);
    callback_(++done_, total_);
  }

 private:
  const ProgressCallback& callback_;
  std::size_t total_, done_ = 0;
  std::mutex mutex_;
};

std::vector<PairResult> register_with(const Registrar& registrar, const std::vector<std::vector<std::uint8_t>>& polar,
                                      const std::vector<DatasetFrame>& frames, std::size_t step, Progress& progress,
                                      StageTimes* stages) {
  const std::size_t n = polar.size();
  std::vector<PairResult> pairs(n > step ? n - step : 0);
  tbb::enumerable_thread_specific<RegistrationWorkspace> workspaces;
  tbb::enumerable_thread_specific<StageTimes> times;
  // Frames are prepared block by block (each once, for every pair it is in),
  // so that memory holds a block's frames, not the dataset's.
  const std::size_t block = 64;
  std::vector<PreparedFrame> prepared;
  for (std::size_t first = 0; first < pairs.size(); first += block) {
    const std::size_t last = std::min(first + block, pairs.size());  // pairs [first, last)
    const std::size_t frames_end = last + step;                       // frames [first, last + step)
    prepared.resize(frames_end - first);
    tbb::parallel_for(first, frames_end, [&](std::size_t k) {
      RegistrationWorkspace& ws = workspaces.local();
      ws.times = stages ? &times.local() : nullptr;
      registrar.prepare(polar[k].data(), prepared[k - first], ws);
    });
    tbb::parallel_for(first, last, [&](std::size_t k) {
      RegistrationWorkspace& ws = workspaces.local();
      ws.times = stages ? &times.local() : nullptr;
      PairResult& r = pairs[k];
      r.i = k;
      r.j = k + step;
      r.frame_i = frames[r.i].frame;
      r.frame_j = frames[r.j].frame;
      r.estimate = registrar.register_pair(prepared[k - first], prepared[k + step - first], ws);
      r.truth = planar_relative_motion(frames[r.i].pose, frames[r.j].pose);
      progress.step();
    });
  }
  if (stages)
    for (const StageTimes& t : times) {
      stages->cartesian += t.cartesian;
      stages->rotation_spectrum += t.rotation_spectrum;
      stages->rotation += t.rotation;
      stages->derotation += t.derotation;
      stages->translation += t.translation;
    }
  return pairs;
}

std::string png(const cv::Mat& image, const fs::path& path) {
  std::vector<unsigned char> bytes;
  if (!cv::imencode(".png", image, bytes)) throw OutputError(path.string() + ": cannot encode PNG");
  return std::string(bytes.begin(), bytes.end());
}

}  // namespace

std::vector<PairResult> register_pairs(const Registrar& registrar, const std::vector<std::vector<std::uint8_t>>& polar,
                                       const std::vector<DatasetFrame>& frames, std::size_t step,
                                       const ProgressCallback& progress, StageTimes* stages) {
  Progress p(progress, polar.size() > step ? polar.size() - step : 0);
  return register_with(registrar, polar, frames, step, p, stages);
}

RunReport run_registration(const Dataset& dataset, const RunSettings& settings, const ProgressCallback& progress) {
  const auto start = std::chrono::steady_clock::now();
  const std::size_t n = dataset.frames.size();
  if (settings.step < 1) throw InputError("", "--step", "must be at least 1");
  if (n < settings.step + 1)
    throw InputError(dataset.manifests.empty() ? dataset.dir.string() : dataset.manifests.front().string(), "",
                     "lists " + std::to_string(n) + " frame(s): pairs with step " + std::to_string(settings.step) +
                         " need at least " + std::to_string(settings.step + 1));

  // Everything this run writes, checked before any work.
  std::vector<std::string> names = {RunFiles::pairs, RunFiles::rmse, RunFiles::rmse_table, RunFiles::trajectory};
  if (settings.figures) names.insert(names.end(), {RunFiles::errors, RunFiles::mosaic});
  std::error_code ec;
  fs::create_directories(settings.out_dir, ec);
  if (ec || !fs::is_directory(settings.out_dir))
    throw OutputError(settings.out_dir.string() + ": cannot create output folder" + (ec ? ": " + ec.message() : ""));
  if (!settings.overwrite)
    for (const std::string& name : names)
      if (fs::exists(settings.out_dir / name))
        throw OutputError((settings.out_dir / name).string() + ": exists (pass --overwrite to replace it)");

  // OpenCV's own threads would compete with ours.
  cv::setNumThreads(1);
  tbb::task_arena arena(settings.threads > 0 ? settings.threads : tbb::task_arena::automatic);
  RunReport report;
  report.frames = n;
  std::vector<std::vector<std::uint8_t>> polar(n);
  std::vector<PairResult> pairs;
  Progress bar(progress, n + (n - settings.step));
  arena.execute([&] {
    std::atomic<long long> reading_ns{0};
    tbb::parallel_for(std::size_t{0}, n, [&](std::size_t k) {
      const auto t0 = std::chrono::steady_clock::now();
      polar[k] = read_polar_frame(dataset.frames[k].polar, dataset.sonar);
      reading_ns += std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - t0).count();
      bar.step();
    });
    report.reading = reading_ns * 1e-9;
    std::vector<const std::uint8_t*> all;
    for (const auto& p : polar) all.push_back(p.data());
    const Registrar registrar(dataset.sonar, settings.options,
                              static_range_profile(all, dataset.sonar.range_bins, dataset.sonar.beams, settings.options,
                                                   empty_pixel_level(dataset.sonar)));
    pairs = register_with(registrar, polar, dataset.frames, settings.step, bar, &report.stages);

    report.pairs = pairs.size();
    report.rmse = rmse(pairs);
    const std::vector<TrajectoryPoint> trajectory = chain(pairs, settings.step);
    const std::string name = dataset.dir.filename().empty() ? dataset.dir.parent_path().filename().string()
                                                            : dataset.dir.filename().string();
    std::vector<std::pair<std::string, std::string>> outputs = {
        {RunFiles::pairs, pairs_csv(pairs)},
        {RunFiles::rmse, rmse_csv(name, settings.step, pairs.size(), report.rmse)},
        {RunFiles::rmse_table, rmse_markdown(name, settings.step, pairs.size(), report.rmse)},
        {RunFiles::trajectory, trajectory_csv(trajectory)}};
    if (settings.figures) {
      outputs.emplace_back(RunFiles::errors, png(error_plot(pairs, settings.step), settings.out_dir / RunFiles::errors));
      outputs.emplace_back(RunFiles::mosaic, png(mosaic(polar, registrar.fan(), trajectory, settings.mosaic_max_size),
                                                 settings.out_dir / RunFiles::mosaic));
    }
    for (const auto& [file, bytes] : outputs) {
      write_file_atomically(settings.out_dir / file, bytes);
      report.files.push_back(settings.out_dir / file);
    }
  });
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

}  // namespace sonar::registration
