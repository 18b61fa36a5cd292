#include "render/render_job.h"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <charconv>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>

#include <nlohmann/json.hpp>

#include "common/atomic_file.h"
#include "common/error.h"
#include "output/frame_products.h"
#include "render/run_checks.h"
#include "trajectory/pose_csv.h"

#ifndef SONAR_VERSION
#define SONAR_VERSION "unknown"
#endif

namespace sonar {

namespace fs = std::filesystem;

namespace {

bool parse_int64(const std::string& s, std::int64_t& out) {
  const char* end = s.data() + s.size();
  auto [ptr, ec] = std::from_chars(s.data(), end, out);
  return ec == std::errc() && ptr == end;
}

std::string range_text(const std::optional<FrameRange>& r) {
  if (!r) return "";
  auto bound = [](std::int64_t v, bool low) {
    const bool open = low ? v == std::numeric_limits<std::int64_t>::min() : v == std::numeric_limits<std::int64_t>::max();
    return open ? std::string() : std::to_string(v);
  };
  return bound(r->first, true) + "-" + bound(r->last, false);
}

std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Per-run files may already be there from another run of the same dataset
// (a split frame range): the same bytes are no overwrite.
void check_run_file(const fs::path& path, const std::string& bytes, bool overwrite) {
  if (overwrite || !fs::exists(path)) return;
  if (read_file(path) != bytes)
    throw OutputError(path.string() + ": exists with other content (pass --overwrite to replace it)");
}

// What the layers' surface_id values stand for: one entry per object (glTF
// node) of the scene, by id, whatever meshes the run cast.
nlohmann::json surface_ids(const Scene& scene) {
  std::map<std::uint32_t, const Mesh*> objects;
  for (const Mesh& m : scene.meshes)
    if (surface_id_of(m) != 0) objects.emplace(surface_id_of(m), &m);
  nlohmann::json list = nlohmann::json::array();
  for (const auto& [id, m] : objects) list.push_back({{"id", id}, {"node", m->node}, {"name", m->node_name}});
  return list;
}

}  // namespace

FrameRange parse_frame_range(const std::string& text, const std::string& source) {
  const auto colon = text.find(':');
  if (colon == std::string::npos || text.find(':', colon + 1) != std::string::npos)
    throw InputError(source, "", "frame range '" + text + "' is not of the form A:B, A: or :B");
  FrameRange r;
  const std::string a = text.substr(0, colon), b = text.substr(colon + 1);
  if (!a.empty() && !parse_int64(a, r.first))
    throw InputError(source, "", "frame range '" + text + "': '" + a + "' is not an integer");
  if (!b.empty() && !parse_int64(b, r.last))
    throw InputError(source, "", "frame range '" + text + "': '" + b + "' is not an integer");
  if (r.first >= r.last) throw InputError(source, "", "frame range '" + text + "' is empty (A must be < B)");
  return r;
}

RunFileNames run_file_names(const std::optional<FrameRange>& frames) {
  RunFileNames n{"poses_gt.csv", "sonar.json", "manifest.json"};
  if (frames) n.manifest = "manifest_frames_" + range_text(frames) + ".json";
  return n;
}

RenderReport run_render_job(const Scene& scene, const Trajectory& trajectory, const SonarDescription& sonar,
                            const RunInputs& inputs, const RenderSettings& settings,
                            const ProgressCallback& progress) {
  const auto start = std::chrono::steady_clock::now();
  std::vector<const Pose*> selected;
  for (const Pose& p : trajectory.poses)
    if (!settings.frames || settings.frames->contains(p.frame)) selected.push_back(&p);
  if (selected.empty())
    throw InputError(inputs.poses, "", "no frame of the trajectory lies in the frame range " +
                                           range_text(settings.frames));

  // Everything this run will write, checked before any work is done.
  std::error_code ec;
  fs::create_directories(settings.out_dir, ec);
  if (ec || !fs::is_directory(settings.out_dir))
    throw OutputError(settings.out_dir.string() + ": cannot create output folder" +
                      (ec ? ": " + ec.message() : std::string()));
  if (!settings.overwrite)
    for (const Pose* p : selected) {
      const FrameFileNames names = frame_file_names(p->frame, settings.outputs);
      for (const std::string* n : {&names.polar, &names.fan, &names.layers})
        if (!n->empty() && fs::exists(settings.out_dir / *n))
          throw OutputError((settings.out_dir / *n).string() + ": exists (pass --overwrite to replace the dataset)");
    }

  // The whole trajectory's ground truth (normalised quaternions), so runs
  // that split one trajectory agree on it.
  const std::string poses_csv = format_pose_csv(trajectory);
  const std::string sonar_json = to_json(sonar).dump(2) + "\n";
  const RunFileNames run_names = run_file_names(settings.frames);
  check_run_file(settings.out_dir / run_names.poses, poses_csv, settings.overwrite);
  check_run_file(settings.out_dir / run_names.sonar, sonar_json, settings.overwrite);
  if (!settings.overwrite && fs::exists(settings.out_dir / run_names.manifest))
    throw OutputError((settings.out_dir / run_names.manifest).string() +
                      ": exists (pass --overwrite to replace the dataset)");

  // What cannot be rendered is refused before the renderer allocates.
  check_fan_size(sonar, settings.outputs);
  // More threads than the machine's make TBB print a warning and give nothing.
  const int threads = std::min(settings.threads > 0 ? settings.threads : tbb::this_task_arena::max_concurrency(),
                               tbb::this_task_arena::max_concurrency());
  const int workers = static_cast<int>(std::min<std::size_t>(selected.size(), threads));
  check_run_memory(estimate_run_memory(scene, sonar, settings.outputs, layers_needed(sonar, !scene.textures.empty()),
                                       workers),
                   settings.memory_available > 0 ? settings.memory_available : available_memory(), inputs.sonar);
  const FrameRenderer renderer(scene, sonar, settings.outputs, &selected, settings.embree_isa);
  check_pose_precision(selected, renderer.caster().origin(), sonar, inputs.poses);
  tbb::task_arena arena(threads);
  tbb::enumerable_thread_specific<FrameBuffers> buffers;
  std::mutex progress_mutex;
  std::size_t done = 0;
  arena.execute([&] {
    tbb::parallel_for(std::size_t{0}, selected.size(), [&](std::size_t i) {
      FrameBuffers& b = buffers.local();
      renderer.render(*selected[i], b);
      renderer.write(*selected[i], b, settings.out_dir);
      std::lock_guard<std::mutex> lock(progress_mutex);
      ++done;
      if (progress) progress(done, selected.size());
    });
  });

  nlohmann::json manifest;
  manifest["program"] = "sonar-render";
  manifest["version"] = SONAR_VERSION;
  manifest["inputs"] = {{"scene", inputs.scene}, {"poses", inputs.poses}, {"sonar", inputs.sonar}};
  manifest["sonar"] = to_json(sonar);
  manifest["meshes"] = {{"in_scene", scene.meshes.size()}, {"within_reach", renderer.caster().meshes_cast()}};
  // Kernels for other instruction sets differ in the last bits of a hit.
  manifest["embree"] = {{"max_isa", embree_isa_name(settings.embree_isa)},
                        {"isa", embree_isa_name(embree_isa_used(settings.embree_isa))}};
  manifest["ground_truth"] = run_names.poses;
  manifest["sonar_description"] = run_names.sonar;
  if (settings.frames) manifest["frame_range"] = range_text(settings.frames);
  manifest["outputs"] = {{"polar_png", true},
                         {"fan_png", settings.outputs.fan},
                         {"layers_exr", renderer.outputs().layers},
                         {"ground_truth_exr", settings.outputs.ground_truth},
                         {"png_compression", settings.outputs.png_compression == PngCompression::None ? "none" : "huffman"}};
  if (renderer.outputs().layers) {
    const LayerRequest& req = renderer.layer_request();
    nlohmann::json rays = nlohmann::json::array(), image = nlohmann::json::array(), truth = nlohmann::json::array();
    for (const FrameProduct& p : frame_products()) {
      const bool written = p.part == ProductPart::Rays ? !p.request || req.*p.request
                                                       : !p.ground_truth || settings.outputs.ground_truth;
      if (!written) continue;
      for (const std::string& c : channel_names(p)) {
        (p.part == ProductPart::Rays ? rays : image).push_back(c);
        if (p.ground_truth) truth.push_back(c);
      }
    }
    manifest["layers"] = {
        {"rays", {{"size", {renderer.pattern().rows, renderer.pattern().columns()}}, {"channels", rays}}},
        {"image", {{"size", {sonar.range_bins, sonar.beams}}, {"channels", image}}}};
    if (settings.outputs.ground_truth) manifest["layers"]["image"]["ground_truth"] = truth;
    if (req.surface_id) manifest["surface_ids"] = surface_ids(scene);
  }
  nlohmann::json frames = nlohmann::json::array();
  for (const Pose* p : selected) {
    const FrameFileNames names = frame_file_names(p->frame, settings.outputs);
    nlohmann::json files = nlohmann::json::array({names.polar});
    if (!names.fan.empty()) files.push_back(names.fan);
    if (!names.layers.empty()) files.push_back(names.layers);
    frames.push_back({{"frame", p->frame}, {"time_s", p->time_s}, {"files", files}});
  }
  manifest["frames"] = frames;

  RenderReport report;
  report.frames = selected.size();
  for (const auto& [name, bytes] : {std::pair<std::string, std::string>{run_names.poses, poses_csv},
                                    {run_names.sonar, sonar_json},
                                    {run_names.manifest, manifest.dump(2) + "\n"}}) {
    write_file_atomically(settings.out_dir / name, bytes);
    report.run_files.push_back(settings.out_dir / name);
  }
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

}  // namespace sonar
