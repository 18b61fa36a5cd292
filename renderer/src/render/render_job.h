#pragma once
// A whole run: the selected frames of a trajectory rendered in parallel into
// an output folder, plus the run's ground truth and manifest.
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "labels/class_catalogue.h"
#include "render/frame_renderer.h"

namespace sonar {

// Half-open range of frame numbers [first, last).
struct FrameRange {
  std::int64_t first = std::numeric_limits<std::int64_t>::min();
  std::int64_t last = std::numeric_limits<std::int64_t>::max();
  bool contains(std::int64_t f) const { return f >= first && f < last; }
};
// "A:B", "A:", ":B" -> FrameRange. Throws InputError(source, "", ...) when malformed.
FrameRange parse_frame_range(const std::string& text, const std::string& source);

// Where the inputs came from, for the manifest.
struct RunInputs {
  std::string scene, poses, sonar;
};

struct RenderSettings {
  std::filesystem::path out_dir;
  FrameOutputs outputs;
  std::optional<FrameRange> frames;  // all when empty
  int threads = 0;                   // 0 = all cores
  bool overwrite = false;            // replace the folder's dataset (removed before anything is written)
  bool resume = false;               // render only the frames the run's manifest does not list as landed
  EmbreeIsa embree_isa = EmbreeIsa::Auto;  // cap on Embree's instruction set
  std::uint64_t memory_available = 0;      // bytes the run may take; 0: what the machine has free
  // The class catalogue the labels name categories from (outputs.labels only; must outlive the call).
  const ClassCatalogue* classes = nullptr;
  // Set (to the signal's number) to stop: workers start no new frame.
  const std::atomic<int>* stop = nullptr;
};

struct RenderReport {
  std::size_t frames = 0;   // rendered by this run
  std::size_t resumed = 0;  // found landed (--resume) and kept
  double seconds = 0.0;
  std::vector<std::filesystem::path> run_files;  // ground truth, sonar description, manifest, COCO files
};

// The run stopped on settings.stop: the frames that landed are in the
// manifest, this process's temporary files are gone.
class Interrupted : public std::runtime_error {
 public:
  Interrupted(int signal, const std::string& what) : std::runtime_error(what), signal_(signal) {}
  int signal() const { return signal_; }

 private:
  int signal_;
};

// Called after each finished frame, from worker threads (serialised).
using ProgressCallback = std::function<void(std::size_t done, std::size_t total)>;

// The ground truth, the sonar description and the manifest are written
// first; the manifest lists each frame as it lands (with its files' sizes)
// and says "complete" once all have. Throws InputError when no frame is
// selected, when the labels are asked for on a scene whose classes the
// catalogue lacks or that has none (labels/label_table.h), when a pose is too far from the scene for float precision, or
// when the run would not fit in memory (render/run_checks.h); OutputError
// when a file would be overwritten without settings.overwrite or
// settings.resume, when the folder holds runs whose bytes would differ from
// this one's (checked before anything is written) or a file cannot be
// written; Interrupted when settings.stop was set.
RenderReport run_render_job(const Scene& scene, const Trajectory& trajectory, const SonarDescription& sonar,
                            const RunInputs& inputs, const RenderSettings& settings,
                            const ProgressCallback& progress = {});

// The names of the per-run files (with a frame range they carry it, so that
// runs splitting one trajectory into one folder do not collide).
struct RunFileNames {
  std::string poses, sonar, manifest;
  // The labels' COCO files (--labels; the fan's with --fan): coco_polar.json,
  // coco_polar_frames_A-B.json for --frames A:B.
  std::string coco_polar, coco_fan;
};
// The COCO files' stems, "coco_polar" and "coco_fan".
const std::vector<std::string>& coco_stems();
RunFileNames run_file_names(const std::optional<FrameRange>& frames);

}  // namespace sonar
