// Fuzz target: a sonar description JSON, read as sonar-render reads
// --sonar FILE (sonar/sonar_description.h: parse + validation), the run
// checks that follow it (fan size, memory estimate against a budget), then
// the frame renderer built from it and one frame rendered and written, of a
// small textured scene, so that every field reaches the code it drives
// (descriptions of much work a frame are checked but not rendered: the
// fuzzer would spend its time casting rays).
// The description's own promise is checked too: written as a run's
// sonar.json (to_json) it reads back equal.
#include <Imath/ImathQuat.h>
#include <nlohmann/json.hpp>

#include "fuzz_target.h"
#include "render/frame_renderer.h"
#include "render/run_checks.h"
#include "sonar/sonar_description.h"

namespace sonar::fuzz {

namespace {

// The memory a fuzzed run may take: descriptions asking for more are
// refused by check_run_memory, as a run on a small machine would be.
constexpr std::uint64_t kMemoryBudget = 64ull << 20;
// Rendered only up to this many rays a frame (counting each edge
// subdivision as a ray) and pixels an image.
constexpr std::int64_t kMaxRenderedRays = 1 << 16;
constexpr std::int64_t kMaxRenderedPixels = 1 << 16;

Mesh quad(const Imath::V3d& lo, const Imath::V3d& hi, int material) {
  Mesh m;
  m.name = "seabed";
  m.positions = {{lo.x, lo.y, lo.z}, {hi.x, lo.y, lo.z}, {hi.x, hi.y, lo.z}, {lo.x, hi.y, lo.z}};
  m.indices = {0, 1, 2, 0, 2, 3};
  m.texcoords = {{{0.0f, 1.0f}, {4.0f, 1.0f}, {4.0f, -3.0f}, {0.0f, -3.0f}}};
  m.material = material;
  m.node = 0;
  return m;
}

// A textured seabed 2 m below the sonar with a box on it.
const Scene& test_scene() {
  static const Scene scene = [] {
    Scene s;
    Texture t;
    t.name = "checker";
    t.width = t.height = 8;
    t.channels = 1;
    for (int y = 0; y < 8; ++y)
      for (int x = 0; x < 8; ++x) t.texels.push_back(((x ^ y) & 1) ? 0.9f : 0.2f);
    s.textures.push_back(t);
    Material sand;
    sand.name = "sand";
    sand.base_color_texture = 0;
    s.materials.push_back(sand);
    s.meshes.push_back(quad({-50, -50, -2}, {50, 50, -2}, 0));
    Mesh box;
    box.name = "box";
    box.node = 1;
    for (int i = 0; i < 8; ++i) box.positions.emplace_back(i & 1 ? 4.0 : 3.0, i & 2 ? 0.5 : -0.5, i & 4 ? -1.0 : -2.0);
    const std::uint32_t faces[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
    for (const auto& f : faces) box.indices.insert(box.indices.end(), {f[0], f[1], f[2], f[0], f[2], f[3]});
    s.meshes.push_back(box);
    return s;
  }();
  return scene;
}

}  // namespace

std::string fuzz_input(std::string_view data) {
  clear_work_dir();
  const std::string path = write_work_file("sonar.json", data);
  return outcome_of([&] {
    const SonarDescription d = resolve_sonar(path);
    const nlohmann::json written = to_json(d);
    fuzz_check(parse_sonar_description(nlohmann::json::parse(written.dump(2)), "written") == d,
               "the written description does not read back equal: " + written.dump());

    const Scene& scene = test_scene();
    FrameOutputs outputs;
    outputs.fan = true;
    check_fan_size(d, outputs);
    check_run_memory(estimate_run_memory(scene, d, outputs, layers_needed(d, true), 1), kMemoryBudget, path);
    const std::int64_t rays = std::int64_t(d.beams) * d.azimuth_samples * d.rays_per_beam * d.edge_subdivisions;
    if (rays > kMaxRenderedRays || std::int64_t(d.beams) * d.range_bins > kMaxRenderedPixels) return;
    Pose pose;
    pose.position = Imath::V3d(0.0);  // Imath vectors start uninitialised
    pose.orientation.setAxisAngle(Imath::V3d(0, 1, 0), 0.4);  // pitched down
    pose.frame = 3;
    pose.line = 2;
    const std::vector<const Pose*> poses{&pose};
    const FrameRenderer renderer(scene, d, outputs, &poses);
    check_pose_precision(poses, renderer.caster().origin(), d, "fuzz pose");
    FrameBuffers buffers;
    renderer.render(pose, buffers);
    renderer.write(pose, buffers, work_dir());
  });
}

}  // namespace sonar::fuzz
