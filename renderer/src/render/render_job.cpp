#include "render/render_job.h"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <charconv>
#include <csignal>
#include <fstream>
#include <map>
#include <mutex>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "common/atomic_file.h"
#include "common/error.h"
#include "labels/label_table.h"
#include "output/coco_writer.h"
#include "output/frame_products.h"
#include "render/dataset_files.h"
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
// (a split frame range): the same bytes are no overwrite. A JSON file that
// differs is named with its first differing field (e.g. the seed).
void check_run_file(const fs::path& path, const std::string& bytes, bool overwrite) {
  if (overwrite || !fs::exists(path)) return;
  const std::string there = read_file(path);
  if (there == bytes) return;
  std::string field;
  if (path.extension() == ".json") {
    const nlohmann::json a = nlohmann::json::parse(there, nullptr, false), b = nlohmann::json::parse(bytes, nullptr, false);
    if (!a.is_discarded() && !b.is_discarded()) field = "field " + first_difference(a, b) + ": ";
  }
  throw OutputError(path.string() + ": " + field +
                    "exists with other content, another run's (pass --overwrite to replace the dataset)");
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

// The COCO files a run writes (none without labels).
std::vector<fs::path> coco_paths(const RenderSettings& settings) {
  if (!settings.outputs.labels) return {};
  const RunFileNames names = run_file_names(settings.frames);
  std::vector<fs::path> paths{settings.out_dir / names.coco_polar};
  if (settings.outputs.fan) paths.push_back(settings.out_dir / names.coco_fan);
  return paths;
}

// The run's COCO files (output/coco_writer), written as frames land, in
// increasing frame number: a frame's annotations (a few hundred bytes an
// instance) wait until every frame before it is in; frames kept by --resume
// are read back from their instance masks. Workers take frames in order, so
// few wait: memory stays flat in the frame count. Not thread-safe (land()
// under the run's landing lock).
class CocoStream {
 public:
  CocoStream(const RenderSettings& settings, const std::vector<const Pose*>& selected,
             const std::set<std::int64_t>& kept, const LabelTable& labels, const ClassCatalogue& classes)
      : dir_(settings.out_dir), kept_(kept), category_of_(labels.category_of_instance.begin(),
                                                          labels.category_of_instance.end()) {
    for (const Pose* p : selected) frames_.push_back(p->frame);
    std::sort(frames_.begin(), frames_.end());
    std::vector<CocoCategory> categories;
    for (const ObjectClass& c : classes.classes) categories.push_back({c.id, c.name});
    const std::vector<fs::path> paths = coco_paths(settings);
    for (std::size_t g = 0; g < paths.size(); ++g) {
      const nlohmann::json info = {{"description", std::string("sonar-render labels, ") + (g ? "fan" : "polar") +
                                                       " images (categories: the class catalogue; id 0 background)"},
                                   {"version", SONAR_VERSION}};
      writers_.push_back(
          std::make_unique<CocoWriter>(paths[g], info, categories, settings.overwrite || settings.resume));
    }
  }

  // A frame's annotations per geometry, from its instance masks (any thread).
  struct Frame {
    std::vector<std::uint32_t> width, height;
    std::vector<std::vector<CocoAnnotation>> annotations;
  };
  Frame annotate(std::int64_t frame, const std::vector<const LabelMask*>& masks) const {
    Frame f;
    for (const LabelMask* m : masks) {
      const auto w = static_cast<std::uint32_t>(m->width), h = static_cast<std::uint32_t>(m->height);
      f.width.push_back(w);
      f.height.push_back(h);
      f.annotations.push_back(annotations_from_instances(m->values, h, w, frame, category_of_));
    }
    return f;
  }

  void land(std::int64_t frame, Frame f) {
    ready_.emplace(frame, std::move(f));
    drain();
  }

  void finish() {
    drain();
    if (next_ != frames_.size()) throw std::logic_error("CocoStream: a frame never landed");
    for (const auto& w : writers_) w->finish();
  }

 private:
  void drain() {
    for (; next_ < frames_.size(); ++next_) {
      const std::int64_t frame = frames_[next_];
      auto it = ready_.find(frame);
      if (it == ready_.end() && kept_.count(frame)) {
        // Landed in an earlier run: its masks, read back.
        std::vector<LabelMask> masks;
        for (const FrameFile file : {FrameFile::Instances, FrameFile::FanInstances}) {
          if (masks.size() == writers_.size()) break;
          Gray16Image m = read_gray16_png(dir_ / frame_file_name(file, frame));
          masks.push_back({m.width, m.height, std::move(m.pixels)});
        }
        std::vector<const LabelMask*> views;
        for (const LabelMask& m : masks) views.push_back(&m);
        it = ready_.emplace(frame, annotate(frame, views)).first;
      }
      if (it == ready_.end()) return;
      const FrameFile images[] = {FrameFile::Polar, FrameFile::Fan};
      for (std::size_t g = 0; g < writers_.size(); ++g)
        writers_[g]->add_image(frame, frame_file_name(images[g], frame), it->second.width[g], it->second.height[g],
                               it->second.annotations[g]);
      ready_.erase(it);
    }
  }

  fs::path dir_;
  std::set<std::int64_t> kept_;
  std::vector<int> category_of_;
  std::vector<std::int64_t> frames_;  // sorted
  std::size_t next_ = 0;              // frames_[next_] is the next to add
  std::map<std::int64_t, Frame> ready_;
  std::vector<std::unique_ptr<CocoWriter>> writers_;
};

// Everything the manifest says but its frames and state.
nlohmann::json manifest_head(const Scene& scene, const SonarDescription& sonar, const RunInputs& inputs,
                             const RenderSettings& settings, const FrameRenderer& renderer,
                             const std::optional<LabelTable>& labels) {
  nlohmann::json manifest;
  manifest["program"] = "sonar-render";
  manifest["version"] = SONAR_VERSION;
  manifest["inputs"] = {{"scene", inputs.scene}, {"poses", inputs.poses}, {"sonar", inputs.sonar}};
  manifest["sonar"] = to_json(sonar);
  // The meshes kept (scene indices), so that the shards of a run merge into
  // the whole run's list.
  manifest["meshes"] = {{"in_scene", scene.meshes.size()},
                        {"within_reach", renderer.caster().meshes_cast()},
                        {"kept", renderer.caster().cast_mesh_indices()}};
  // Kernels for other instruction sets differ in the last bits of a hit.
  manifest["embree"] = {{"max_isa", embree_isa_name(settings.embree_isa)},
                        {"isa", embree_isa_name(embree_isa_used(settings.embree_isa))}};
  const RunFileNames run_names = run_file_names(settings.frames);
  manifest["ground_truth"] = run_names.poses;
  manifest["sonar_description"] = run_names.sonar;
  if (settings.frames) manifest["frame_range"] = range_text(settings.frames);
  manifest["outputs"] = {{"polar_png", true},
                         {"fan_png", settings.outputs.fan},
                         {"fan_height", settings.outputs.fan ? fan_rows(settings.outputs, sonar.range_bins) : 0},
                         {"layers_exr", writes_layers(settings.outputs)},
                         {"ground_truth_exr", settings.outputs.ground_truth},
                         {"png_compression", settings.outputs.png_compression == PngCompression::None ? "none" : "huffman"}};
  if (writes_layers(settings.outputs)) {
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
  if (labels) manifest["labels"] = labels_manifest(*labels, *settings.classes);
  return manifest;
}

// The run's manifest, rewritten (atomically) as frames land: at most every
// 0.2 s and never more than a tenth of the time, so that a long run does not
// spend its time rewriting a long list.
class ManifestWriter {
 public:
  ManifestWriter(fs::path path, nlohmann::json head, std::vector<nlohmann::json>& entries)
      : path_(std::move(path)), head_(std::move(head)), entries_(entries) {}

  void land(std::size_t index, nlohmann::json entry) {
    entries_[index] = std::move(entry);
    const auto now = std::chrono::steady_clock::now();
    if (now - last_ >= std::max(std::chrono::duration<double>(0.2), 10 * cost_)) write(false);
  }

  void write(bool complete) {
    const auto t0 = std::chrono::steady_clock::now();
    nlohmann::json m = head_;
    nlohmann::json frames = nlohmann::json::array();
    for (const nlohmann::json& e : entries_)
      if (!e.is_null()) frames.push_back(e);
    m["frames"] = std::move(frames);
    m["complete"] = complete;
    write_file_atomically(path_, manifest_text(m));
    last_ = std::chrono::steady_clock::now();
    cost_ = last_ - t0;
  }

 private:
  fs::path path_;
  nlohmann::json head_;
  std::vector<nlohmann::json>& entries_;  // per selected frame, null until landed
  std::chrono::steady_clock::time_point last_{};
  std::chrono::duration<double> cost_{0.0};
};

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

const std::vector<std::string>& coco_stems() {
  static const std::vector<std::string> stems{"coco_polar", "coco_fan"};
  return stems;
}

RunFileNames run_file_names(const std::optional<FrameRange>& frames) {
  const std::string range = frames ? "_frames_" + range_text(frames) : "";
  return {"poses_gt.csv", "sonar.json", "manifest" + range + ".json", coco_stems()[0] + range + ".json",
          coco_stems()[1] + range + ".json"};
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

  // The scene's classes, before the folder is made.
  std::optional<LabelTable> labels;
  if (settings.outputs.labels) {
    if (!settings.classes) throw std::logic_error("run_render_job: labels without a class catalogue");
    labels = make_label_table(scene, *settings.classes, inputs.scene);
  }

  // Everything this run will write, checked before any work is done.
  std::error_code ec;
  fs::create_directories(settings.out_dir, ec);
  if (ec || !fs::is_directory(settings.out_dir))
    throw OutputError(settings.out_dir.string() + ": cannot create output folder" +
                      (ec ? ": " + ec.message() : std::string()));
  const RunFileNames run_names = run_file_names(settings.frames);
  const fs::path manifest_path = settings.out_dir / run_names.manifest;
  if (!settings.overwrite && !settings.resume) {
    for (const Pose* p : selected)
      for (const std::string& n : frame_file_names_of(p->frame, settings.outputs))
        if (fs::exists(settings.out_dir / n))
          throw OutputError((settings.out_dir / n).string() +
                            ": exists (pass --resume to finish the run, --overwrite to replace the dataset)");
    std::vector<fs::path> run_outputs{manifest_path};
    for (const fs::path& p : coco_paths(settings)) run_outputs.push_back(p);
    for (const fs::path& p : run_outputs)
      if (fs::exists(p))
        throw OutputError(p.string() + ": exists (pass --resume to finish the run, --overwrite to replace the dataset)");
  }

  // The whole trajectory's ground truth (normalised quaternions), so runs
  // that split one trajectory agree on it.
  const std::string poses_csv = format_pose_csv(trajectory);
  const std::string sonar_json = to_json(sonar).dump(2) + "\n";
  check_run_file(settings.out_dir / run_names.poses, poses_csv, settings.overwrite);
  check_run_file(settings.out_dir / run_names.sonar, sonar_json, settings.overwrite);

  // What cannot be rendered is refused before the renderer allocates.
  check_fan_size(sonar, settings.outputs);
  // More threads than the machine's make TBB print a warning and give nothing.
  const int threads = std::min(settings.threads > 0 ? settings.threads : tbb::this_task_arena::max_concurrency(),
                               tbb::this_task_arena::max_concurrency());
  const int workers = static_cast<int>(std::min<std::size_t>(selected.size(), threads));
  check_run_memory(estimate_run_memory(scene, sonar, settings.outputs,
                                       layer_request(layer_needs(sonar, !scene.textures.empty(),
                                                                 settings.outputs.ground_truth, settings.outputs.labels)),
                                       workers),
                   settings.memory_available > 0 ? settings.memory_available : available_memory(), inputs.sonar);
  const FrameRenderer renderer(scene, sonar, settings.outputs, &selected, settings.embree_isa,
                               labels ? &*labels : nullptr);
  check_pose_precision(selected, renderer.caster().origin(), sonar, inputs.poses);

  const nlohmann::json head = manifest_head(scene, sonar, inputs, settings, renderer, labels);
  // The folder's other runs must have rendered alike (the same bytes for a
  // frame); --resume takes the frames its own manifest lists as landed.
  std::map<std::int64_t, nlohmann::json> landed;
  if (!settings.overwrite)
    for (const fs::path& other : manifests_in(settings.out_dir)) {
      const nlohmann::json m = read_manifest(other);
      const std::string d = first_difference(run_identity(m), run_identity(head));
      const bool own = other.filename() == run_names.manifest;
      if (!d.empty())
        throw OutputError(other.string() + ": field " + d + ": " +
                          (own ? "the run to resume differs (--overwrite replaces it)"
                               : "a run of another kind is in the folder (shards must be rendered alike; "
                                 "--overwrite replaces the dataset)"));
      if (own)
        for (const nlohmann::json& e : m["frames"])
          if (e.is_object() && e.contains("frame") && e["frame"].is_number_integer() && frame_landed(settings.out_dir, e))
            landed.emplace(e["frame"].get<std::int64_t>(), e);
    }

  // From here on the folder changes. The description and ground truth go
  // first, then a manifest of what has landed, kept current as frames do.
  remove_stale_temp_files(settings.out_dir);
  if (settings.overwrite) remove_dataset(settings.out_dir);
  write_file_atomically(settings.out_dir / run_names.poses, poses_csv);
  write_file_atomically(settings.out_dir / run_names.sonar, sonar_json);
  std::vector<nlohmann::json> entries(selected.size());
  std::vector<std::size_t> todo;
  for (std::size_t i = 0; i < selected.size(); ++i) {
    const auto it = landed.find(selected[i]->frame);
    if (it != landed.end() && it->second == frame_entry(settings.out_dir, selected[i]->frame, selected[i]->time_s,
                                                        frame_file_names_of(selected[i]->frame, settings.outputs)))
      entries[i] = it->second;
    else
      todo.push_back(i);
  }
  ManifestWriter manifest(manifest_path, head, entries);
  manifest.write(todo.empty());

  std::set<std::int64_t> kept;
  for (std::size_t i = 0; i < selected.size(); ++i)
    if (!entries[i].is_null()) kept.insert(selected[i]->frame);
  std::optional<CocoStream> coco;
  if (labels) coco.emplace(settings, selected, kept, *labels, *settings.classes);

  tbb::task_arena arena(threads);
  tbb::enumerable_thread_specific<FrameBuffers> buffers;
  std::mutex landing;
  std::size_t done = selected.size() - todo.size();
  const auto stopped = [&] { return settings.stop && settings.stop->load() != 0; };
  // Workers take the frames in order (so that the COCO files' frames wait little).
  std::atomic<std::size_t> next{0};
  try {
    arena.execute([&] {
      tbb::parallel_for(0, workers, [&](int) {
        // Between frames: the one under way lands.
        for (std::size_t k; !stopped() && (k = next.fetch_add(1)) < todo.size();) {
          const Pose& pose = *selected[todo[k]];
          FrameBuffers& b = buffers.local();
          renderer.render(pose, b);
          renderer.write(pose, b, settings.out_dir);
          nlohmann::json entry =
              frame_entry(settings.out_dir, pose.frame, pose.time_s, frame_file_names_of(pose.frame, settings.outputs));
          std::optional<CocoStream::Frame> annotated;
          if (coco) {
            std::vector<const LabelMask*> masks{&b.labels.instances};
            if (settings.outputs.fan) masks.push_back(&b.labels.fan_instances);
            annotated = coco->annotate(pose.frame, masks);
          }
          std::lock_guard<std::mutex> lock(landing);
          manifest.land(todo[k], std::move(entry));
          if (coco) coco->land(pose.frame, std::move(*annotated));
          ++done;
          if (progress) progress(done, selected.size());
        }
      }, tbb::simple_partitioner());
    });
  } catch (...) {
    manifest.write(false);  // what did land stays usable
    coco.reset();           // its temporaries go
    remove_own_temp_files(settings.out_dir);
    throw;
  }
  const bool complete = done == selected.size();
  // The COCO files before the manifest says the run is complete.
  if (complete && coco) try {
      coco->finish();
    } catch (...) {
      manifest.write(false);
      coco.reset();
      remove_own_temp_files(settings.out_dir);
      throw;
    }
  coco.reset();
  manifest.write(complete);
  if (!complete) {
    remove_own_temp_files(settings.out_dir);
    const int sig = settings.stop ? settings.stop->load() : 0;
    throw Interrupted(sig, "interrupted" + std::string(sig == SIGTERM ? " (SIGTERM)" : sig == SIGINT ? " (SIGINT)" : "") +
                               ": " + std::to_string(done) + " of " + std::to_string(selected.size()) +
                               " frames landed, listed in " + manifest_path.string() + " (--resume finishes the run)");
  }

  RenderReport report;
  report.frames = todo.size();
  report.resumed = selected.size() - todo.size();
  report.run_files = {settings.out_dir / run_names.poses, settings.out_dir / run_names.sonar, manifest_path};
  for (const fs::path& p : coco_paths(settings)) report.run_files.push_back(p);
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

}  // namespace sonar
