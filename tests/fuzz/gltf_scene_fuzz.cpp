// Fuzz target: a glTF/GLB scene, read and turned into render objects as
// sonar-render does (gltf/gltf_scene_loader.h with a memory limit, then the
// run's memory check, the frame renderer with its Embree scene and mip-maps,
// one frame cast).
//
// The input is the scene file, optionally followed by the files it names
// (external buffers and images), each introduced by a line "==> NAME <==":
//   {"asset":{"version":"2.0"},"buffers":[{"uri":"a.bin",...}],...}
//   ==> a.bin <==
//   <bytes>
// NAME is a plain file name ([A-Za-z0-9._-], not starting with '.'); a part
// with another name is left out. The scene is written as scene.gltf (the
// loader tells GLB by its content).
#include <algorithm>
#include <cmath>
#include <limits>

#include <Imath/ImathQuat.h>

#include "fuzz_target.h"
#include "gltf/gltf_scene_loader.h"
#include "render/frame_renderer.h"
#include "render/run_checks.h"

namespace sonar::fuzz {

namespace {

constexpr std::string_view kMarker = "\n==> ";
constexpr std::string_view kMarkerEnd = " <==\n";
// The memory a fuzzed run may take (the fuzzers run with -rss_limit_mb=2048).
constexpr std::uint64_t kMemoryBudget = 256ull << 20;

bool plain_name(std::string_view name) {
  if (name.empty() || name.size() > 64 || name[0] == '.') return false;
  return std::all_of(name.begin(), name.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' || c == '_' ||
           c == '-';
  });
}

// Writes the scene and the files after it; returns the scene's path.
std::string write_parts(std::string_view data) {
  std::string scene_path;
  std::string name = "scene.gltf";
  for (;;) {
    const std::size_t marker = data.find(kMarker);
    std::string_view part = data.substr(0, marker);
    if (plain_name(name) && (scene_path.empty() || name != "scene.gltf")) {
      const std::string p = write_work_file(name, part);
      if (scene_path.empty()) scene_path = p;
    }
    if (marker == std::string_view::npos) break;
    data.remove_prefix(marker + kMarker.size());
    const std::size_t end = data.find(kMarkerEnd);
    if (end == std::string_view::npos) break;
    name = std::string(data.substr(0, end));
    data.remove_prefix(end + kMarkerEnd.size());
  }
  return scene_path;
}

// A small sonar whose fan reaches every mesh from the scene's centre, with
// the stages a textured scene goes through: footprint scheme with edge
// refinement, footprint texture filter.
SonarDescription sonar_reaching(const Scene& scene, Imath::V3d& centre) {
  Imath::V3d lo(std::numeric_limits<double>::max()), hi(-std::numeric_limits<double>::max());
  for (const Mesh& m : scene.meshes)
    for (const Imath::V3d& p : m.positions)
      for (int a = 0; a < 3; ++a) {
        lo[a] = std::min(lo[a], p[a]);
        hi[a] = std::max(hi[a], p[a]);
      }
  centre = scene.meshes.empty() ? Imath::V3d(0.0) : (lo + hi) * 0.5;
  const double reach = scene.meshes.empty() ? 1.0 : (hi - lo).length();
  SonarDescription d;
  d.name = "fuzz";
  d.beams = 8;
  d.rays_per_beam = 16;
  d.range_bins = 32;
  d.range_max_m = std::isfinite(reach) ? std::clamp(reach, 1.0, 1e6) : 1e6;
  d.elevation_scheme = ElevationScheme::Footprint;
  d.edge_subdivisions = 2;
  d.texture_filter = TextureFilter::Footprint;
  validate(d, "fuzz sonar");
  return d;
}

}  // namespace

std::string fuzz_input(std::string_view data) {
  clear_work_dir();
  const std::string path = write_parts(data);
  return outcome_of([&] {
    const SceneLoadResult loaded = load_gltf_scene(path, false, kMemoryBudget);
    for (const std::string& w : loaded.warnings)
      fuzz_check(!w.empty() && w.find('\n') == std::string::npos, "warning not one line: " + w);
    const Scene& scene = loaded.scene;
    for (const Mesh& m : scene.meshes) {
      fuzz_check(m.indices.size() % 3 == 0, m.name + ": index count not a multiple of 3");
      for (std::uint32_t i : m.indices) fuzz_check(i < m.positions.size(), m.name + ": index out of range");
      fuzz_check(m.material < static_cast<int>(scene.materials.size()), m.name + ": material out of range");
    }
    Imath::V3d centre;
    const SonarDescription sonar = sonar_reaching(scene, centre);
    Pose pose;
    pose.position = centre;
    pose.orientation.setAxisAngle(Imath::V3d(0, 1, 0), 0.5);  // pitched down
    pose.line = 2;
    const std::vector<const Pose*> poses{&pose};
    const FrameOutputs outputs;
    check_run_memory(estimate_run_memory(scene, sonar, outputs, layers_needed(sonar, !scene.textures.empty()), 1),
                     kMemoryBudget, "fuzz sonar");
    const FrameRenderer renderer(scene, sonar, outputs, &poses);
    check_pose_precision(poses, renderer.caster().origin(), sonar, "fuzz pose");
    FrameBuffers buffers;
    renderer.render(pose, buffers);
  });
}

}  // namespace sonar::fuzz
