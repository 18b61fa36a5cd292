// sonar-render: glTF scene + pose CSV + sonar description -> sonar images,
// ray layers and ground truth. The file readers live here, at the edge; the
// render core sees only the plain Scene, Trajectory and SonarDescription.
#include <CLI/CLI.hpp>

#include <atomic>
#include <charconv>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <new>
#include <filesystem>
#include <iostream>
#include <string>

#include "common/error.h"
#include "common/log.h"
#include "acquisition/ray_caster.h"
#include "common/process.h"
#include "gltf/gltf_scene_loader.h"
#include "labels/class_catalogue.h"
#include "progress_bar.h"
#include "render/dataset_files.h"
#include "render/render_job.h"
#include "render/run_checks.h"
#include "sonar/sonar_description.h"
#include "trajectory/pose_csv.h"

namespace fs = std::filesystem;

namespace {

constexpr int kMaxFanHeight = 65536;

// Out of memory while reading an input is an error naming it.
template <class F>
auto reading(const std::string& file, F&& read) {
  try {
    return read();
  } catch (const std::bad_alloc&) {
    throw sonar::InputError(file, "", "out of memory while reading it");
  }
}

// --seed: the whole text an unsigned 64-bit integer (CLI11 saturated
// values out of range silently).
std::uint64_t parse_seed(const std::string& text) {
  std::uint64_t v = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || ec != std::errc() || end != text.data() + text.size())
    throw sonar::InputError("", "--seed " + text, "must be an integer from 0 to 18446744073709551615");
  return v;
}

// --input DIR holds what the Blender add-on exports.
std::string scene_in(const fs::path& dir) {
  for (const char* name : {"scene.gltf", "scene.glb"})
    if (fs::exists(dir / name)) return (dir / name).string();
  return (dir / "scene.gltf").string();
}

// SIGINT/SIGTERM ask the run to stop between frames; a second one ends the
// process at once (the handler resets itself).
std::atomic<int> g_stop{0};
extern "C" void on_stop_signal(int sig) { g_stop.store(sig); }

void catch_stop_signals() {
  struct sigaction sa = {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESETHAND;
  for (int sig : {SIGINT, SIGTERM}) sigaction(sig, &sa, nullptr);
}

int run(int argc, char** argv) {
  CLI::App app{"sonar-render " SONAR_VERSION ": forward-looking sonar images from a glTF scene and a trajectory",
               "sonar-render"};
  std::string scene, poses, sonar_spec, input_dir, out_dir, frames;
  int threads = 0;
  bool no_noise = false, exr = false, ground_truth = false, fan = false, overwrite = false, quiet = false, list = false;
  bool allow_outside_uris = false, resume = false, merge = false, labels = false;
  std::string classes_file;
  int fan_height = 0;
  std::string seed_text;
  app.add_option("--scene", scene, "glTF scene (.gltf or .glb), Z-up world after glTF's Y-up conversion");
  app.add_option("--poses", poses, "pose CSV: frame,time_s,x,y,z,qw,qx,qy,qz (body -> world)");
  app.add_flag("--allow-outside-uris", allow_outside_uris,
               "let the scene's buffer and image URIs name files outside its folder (refused by default)");
  app.add_option("--sonar", sonar_spec, "preset id (see --list-presets) or sonar description JSON file");
  app.add_option("--input", input_dir,
                 "folder exported by the Blender add-on: scene.gltf|glb, poses.csv, sonar.json (each can be overridden)");
  app.add_option("--out", out_dir, "output folder");
  app.add_option("--frames", frames, "frame numbers A:B (half-open; A: or :B)");
  app.add_option("--threads", threads, "worker threads (0 = all cores)")->check(CLI::Range(0, 65536));
  app.add_flag("--no-noise", no_noise, "no noise: the final image is the clamped intensity");
  auto* seed_opt = app.add_option("--seed", seed_text, "random seed, 0 to 2^64 - 1 (overrides the sonar description's)");
  app.add_flag("--exr", exr, "write a multi-layer EXR per frame (ray layers and float images)");
  app.add_flag("--ground-truth", ground_truth,
               "also write the per-pixel ground truth into the EXR's image part (elevation and its spread, 3-D "
               "point, object id and share, shadow); implies --exr");
  app.add_flag("--fan", fan, "write a Cartesian fan PNG per frame");
  app.add_flag("--labels", labels,
               "also write per frame the labelled objects' instance, class and shadow masks (16-bit PNGs, polar and "
               "with --fan fan) and their boxes, from the glTF nodes' extras.sonar_class");
  app.add_option("--classes", classes_file,
                 "class catalogue for --labels (default: the installed share/sonarsim/classes.json)")
      ->needs("--labels");
  app.add_option("--fan-height", fan_height, "fan image height in pixels, 1 to 65536 (default: range bins)")
      ->check(CLI::Range(1, kMaxFanHeight));
  std::string png_compression = "huffman";
  app.add_option("--png-compression", png_compression,
                 "huffman (default: files ~26 % smaller) or none (stored: PNGs 3-4x faster to write)")
      ->check(CLI::IsMember({"huffman", "none"}));
  std::string embree_isa = "auto";
  app.add_option("--embree-isa", embree_isa,
                 "cap Embree's instruction set: machines with different CPUs then cast alike, e.g. the nodes of "
                 "a cluster splitting one trajectory")
      ->check(CLI::IsMember(sonar::embree_isa_names()));
  auto* overwrite_opt =
      app.add_flag("--overwrite", overwrite, "replace the dataset in the output folder (all of it, whatever --frames)");
  app.add_flag("--resume", resume,
               "finish an interrupted run (with --frames: that shard): render the frames its manifest does not "
               "list as landed; refused when the description, seed or options differ")
      ->excludes(overwrite_opt);
  app.add_flag("--merge-shards", merge,
               "merge the --out folder's manifest_frames_*.json into manifest.json, as a whole run writes it, "
               "after checking that they agree and cover every pose with frames on disk");
  app.add_flag("-q,--quiet", quiet, "no progress bar, no summary");
  app.add_flag("--list-presets", list, "list the built-in sonar presets and exit");
  app.set_version_flag("--version", std::string(SONAR_VERSION));

  try {
    app.parse(argc, argv);
  } catch (const CLI::Success& e) {  // --help, --version
    return app.exit(e);
  } catch (const CLI::ParseError& e) {  // one line, exit 1, like every other error
    throw sonar::InputError("", "", std::string(e.what()) + " (see --help)");
  }

  if (list) {
    for (const std::string& id : sonar::list_presets()) {
      const sonar::SonarDescription d = sonar::resolve_sonar(id);
      const char* scheme = d.elevation_scheme == sonar::ElevationScheme::Footprint    ? "footprint"
                           : d.elevation_scheme == sonar::ElevationScheme::Stratified ? "stratified"
                                                                                      : "paper";
      std::printf("%-22s %s: %g x %g deg, %d beams, %d bins, %g-%g m, %d rays per beam (%s)\n", id.c_str(),
                  d.name.c_str(), d.azimuth_aperture_deg, d.elevation_aperture_deg, d.beams, d.range_bins,
                  d.range_min_m, d.range_max_m, d.rays_per_beam, scheme);
    }
    return 0;
  }
  // A cap the CPU lacks would silently give another set's bits.
  sonar::EmbreeIsa isa = sonar::EmbreeIsa::Auto;
  sonar::parse_embree_isa(embree_isa, isa);
  if (isa != sonar::EmbreeIsa::Auto && sonar::embree_isa_used(isa) != isa)
    throw sonar::InputError("", "--embree-isa " + embree_isa,
                            std::string("this CPU does not have it (the best it has is ") +
                                sonar::embree_isa_name(sonar::embree_isa_used(sonar::EmbreeIsa::Auto)) + ")");
  if (merge) {
    if (out_dir.empty()) throw sonar::InputError("", "", "--merge-shards needs --out");
    const std::size_t n = sonar::merge_shard_manifests(out_dir, overwrite);
    if (!quiet) std::printf("%zu frames -> %s\n", n, (fs::absolute(out_dir) / "manifest.json").c_str());
    return 0;
  }
  if (!input_dir.empty()) {
    if (!fs::is_directory(input_dir)) throw sonar::InputError(input_dir, "", "--input is not a folder");
    if (scene.empty()) scene = scene_in(input_dir);
    if (poses.empty()) poses = (fs::path(input_dir) / "poses.csv").string();
    if (sonar_spec.empty()) sonar_spec = (fs::path(input_dir) / "sonar.json").string();
  }
  for (const auto& [value, flag] : {std::pair<const std::string&, const char*>{scene, "--scene"},
                                    {poses, "--poses"},
                                    {sonar_spec, "--sonar"},
                                    {out_dir, "--out"}})
    if (value.empty())
      throw sonar::InputError("", "", std::string(flag) + " is required (or --input for the first three)");

  sonar::SonarDescription sonar = reading(sonar_spec, [&] { return sonar::resolve_sonar(sonar_spec); });
  if (*seed_opt) sonar.seed = parse_seed(seed_text);
  if (no_noise) sonar.noise.model = sonar::NoiseModel::None;
  const sonar::Trajectory trajectory = reading(poses, [&] { return sonar::load_pose_csv(poses); });
  sonar::ClassCatalogue classes;
  if (labels) {
    const std::string path = classes_file.empty() ? sonar::default_class_catalogue_path() : classes_file;
    classes = reading(path, [&] { return sonar::load_class_catalogue(path); });
  }
  sonar::SceneLoadResult loaded =
      reading(scene, [&] { return sonar::load_gltf_scene(scene, allow_outside_uris, sonar::available_memory()); });
  if (!quiet)
    for (const std::string& w : loaded.warnings) sonar::warn(w);

  sonar::RenderSettings settings;
  settings.out_dir = out_dir;
  settings.outputs.layers = exr;
  settings.outputs.ground_truth = ground_truth;
  settings.outputs.labels = labels;
  settings.outputs.fan = fan;
  settings.outputs.fan_height = fan_height;
  settings.outputs.png_compression =
      png_compression == "none" ? sonar::PngCompression::None : sonar::PngCompression::Huffman;
  settings.threads = threads;
  settings.overwrite = overwrite;
  settings.resume = resume;
  settings.stop = &g_stop;
  settings.embree_isa = isa;
  settings.classes = &classes;
  if (!frames.empty()) settings.frames = sonar::parse_frame_range(frames, "--frames");

  sonar::ProgressBar bar(stderr, !quiet);
  sonar::RenderReport report;
  catch_stop_signals();
  try {
    report = sonar::run_render_job(loaded.scene, trajectory, sonar, {scene, poses, sonar_spec}, settings,
                                   [&bar](std::size_t done, std::size_t total) { bar.update(done, total); });
  } catch (const sonar::Interrupted& e) {
    bar.finish();
    std::fprintf(stderr, "sonar-render: %s\n", e.what());
    return 128 + e.signal();
  } catch (const std::bad_alloc&) {
    throw sonar::OutputError(out_dir + ": out of memory while rendering (lower rays_per_beam, range_bins, "
                             "--fan-height or --threads)");
  }
  bar.finish();
  if (!quiet)
    std::printf("%zu frames in %.2f s (%.1f frames/s)%s -> %s\n", report.frames, report.seconds,
                report.seconds > 0 ? report.frames / report.seconds : 0.0,
                report.resumed ? (", " + std::to_string(report.resumed) + " already there").c_str() : "",
                fs::absolute(out_dir).c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) { return sonar::run_program("sonar-render", argc, argv, run); }
