#include "render/run_checks.h"

#include <sys/resource.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>

#include "common/error.h"
#include "imaging/fan_image.h"

namespace sonar {
namespace {

std::string gib(std::uint64_t bytes) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f GiB", static_cast<double>(bytes) / (1024.0 * 1024.0 * 1024.0));
  return buf;
}

std::string metres(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g m", v);
  return buf;
}

// Bytes a ray takes in RayLayers for `request` (ray_layers.h).
std::uint64_t bytes_per_ray(const LayerRequest& r) {
  std::uint64_t b = sizeof(float) + sizeof(std::uint8_t);  // range, hit
  if (r.reflectivity) b += sizeof(float);
  if (r.incidence) b += sizeof(float);
  if (r.normal) b += sizeof(Imath::V3f);
  if (r.surface_id) b += sizeof(std::uint32_t);
  if (r.texture_footprint) b += sizeof(std::int32_t) + 3 * sizeof(Imath::V2f);
  return b;
}

// /proc-style "key value" files: the value after `key`, or max when absent.
std::uint64_t read_value(const char* path, const std::string& key, std::uint64_t unit) {
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (line.compare(0, key.size(), key) != 0) continue;
    std::istringstream s(line.substr(key.size()));
    std::uint64_t v = 0;
    if (s >> v) return v * unit;
  }
  return std::numeric_limits<std::uint64_t>::max();
}

}  // namespace

double max_pose_distance(const SonarDescription& d) {
  // Float steps at distance x are at most x * 2^-23; hits lie within
  // range_max_m of the pose.
  const double half_bin = 0.5 * (d.range_max_m - d.range_min_m) / d.range_bins;
  return std::max(0.0, half_bin / std::numeric_limits<float>::epsilon() - d.range_max_m);
}

void check_pose_precision(const std::vector<const Pose*>& poses, const Imath::V3d& origin,
                          const SonarDescription& d, const std::string& poses_file) {
  const double limit = max_pose_distance(d);
  for (const Pose* p : poses) {
    const Imath::V3d o = p->position - origin;
    const double distance = std::max({std::fabs(o.x), std::fabs(o.y), std::fabs(o.z)});
    if (distance <= limit) continue;
    char position[128];
    std::snprintf(position, sizeof position, "(%.6g, %.6g, %.6g)", p->position.x, p->position.y, p->position.z);
    throw InputError(poses_file, p->line > 0 ? "line " + std::to_string(p->line) : "frame " + std::to_string(p->frame),
                     std::string("position ") + position + " is " + metres(distance) +
                         " from the scene's centre along an axis; rays are cast in float, whose steps there are "
                         "coarser than half a range bin: for this sonar poses must lie within " + metres(limit) +
                         " of it");
  }
}

void check_fan_size(const SonarDescription& d, const FrameOutputs& outputs) {
  if (!outputs.fan) return;
  const int height = fan_rows(outputs, d.range_bins);
  const std::int64_t pixels = std::int64_t(fan_width(d, height)) * height;
  if (pixels > kMaxFanPixels)
    throw InputError("", "--fan-height " + std::to_string(height),
                     "a fan of " + std::to_string(fan_width(d, height)) + " x " + std::to_string(height) + " = " +
                         std::to_string(pixels) + " pixels, more than the limit of " + std::to_string(kMaxFanPixels));
}

MemoryEstimate estimate_run_memory(const Scene& scene, const SonarDescription& d, const FrameOutputs& outputs,
                                   const LayerRequest& request, int threads) {
  const std::uint64_t rays = std::uint64_t(d.beams) * d.azimuth_samples * d.rays_per_beam;
  const std::uint64_t pixels = std::uint64_t(d.beams) * d.range_bins;
  const int fan_height = fan_rows(outputs, d.range_bins);
  const std::uint64_t fan_pixels = outputs.fan ? std::uint64_t(fan_width(d, fan_height)) * fan_height : 0;
  std::uint64_t triangles = 0;
  for (const Mesh& m : scene.meshes) triangles += m.indices.size() / 3;

  // Per thread: the ray layers; the image sums (double), intensity, final
  // values and pixels, the polar copy and its PNG; the fan and its PNG; the
  // EXR's float copy of the layers and images and its encoded file; the
  // echo recorder of the ground truth and the labels (48 bytes of moments, or
  // for the labels alone 8 of weight, a list head and about one 16-byte
  // object slot a pixel); the ground truth's
  // 41 bytes a pixel, plus the shadow as floats for the EXR; the labels' three
  // 16-bit masks, an echo flag and the shadows' 4-byte gap ranges a pixel, with their PNGs,
  // and with a fan the three fan masks and their PNGs.
  const bool layers = writes_layers(outputs);
  const std::uint64_t ray_term = rays * bytes_per_ray(request);
  const std::uint64_t image_term = pixels * (8 + 4 + 4 + 1 + 1 + 1);
  const std::uint64_t fan_term = fan_pixels * 2;
  const std::uint64_t recorder_term = outputs.ground_truth ? pixels * (48 + 4 + 16)
                                      : records_echoes(outputs) ? pixels * (8 + 4 + 16) : 0;
  const std::uint64_t exr_term = (layers ? rays * (sizeof(float) + bytes_per_ray(request)) + pixels * 8 : 0) +
                                 (outputs.ground_truth ? pixels * (41 + 4) : 0);
  const std::uint64_t labels_term = outputs.labels ? pixels * (3 * 2 + 1 + 4 + 2) + fan_pixels * (3 * 2 + 2) : 0;
  // Shared: the pattern (direction, elevation, weight, elevation interval a
  // ray), the fan's taps (24 bytes a pixel; the labels' nearest pixels 8
  // more), the caster's float vertices, indices and BVH (~112 bytes a triangle).
  const std::uint64_t pattern_term = rays * (sizeof(Imath::V3f) + 4 * sizeof(float));
  const std::uint64_t fan_taps = fan_pixels * (outputs.labels ? 24 + 8 : 24);
  const std::uint64_t caster_term = triangles * 112;
  // The azimuth pattern's kernel (power and amplitude taps, shared) and its
  // per-thread row and no-echo mask.
  const std::uint64_t azimuth_term = std::uint64_t(azimuth_kernel_taps_bound(d)) * 8;
  const std::uint64_t azimuth_thread_term = d.azimuth_pattern != AzimuthPattern::None ? pixels + 4 * d.beams : 0;
  // The speckle model's per-thread planes (anchored flag, cell term, the
  // field's planes before and after the point-spread function, the power:
  // 29 bytes a pixel; the echo pixels' list, drawn from at every look: pixel,
  // term, intensity and anchored mask, 28 more) and, shared, its receiver
  // noise's frozen part (drawn once per run: 8 bytes a pixel a look).
  const bool speckle = d.noise.model == NoiseModel::Speckle;
  const std::uint64_t speckle_thread_term = speckle ? pixels * (29 + 28) : 0;
  const std::uint64_t looks = static_cast<std::uint64_t>(std::ceil(d.noise.looks - 1e-12));
  const std::uint64_t speckle_term =
      speckle && d.noise.receiver_noise > 0.0 && d.noise.frame_correlation > 0.0 ? pixels * 8 * looks : 0;

  MemoryEstimate e;
  e.threads = std::max(1, threads);
  e.per_thread =
      ray_term + image_term + fan_term + recorder_term + exr_term + labels_term + azimuth_thread_term + speckle_thread_term;
  e.bytes = e.per_thread * e.threads + pattern_term + fan_taps + caster_term + azimuth_term + speckle_term;
  const std::uint64_t rays_total = ray_term * e.threads + pattern_term;
  const std::uint64_t image_total = (image_term + speckle_thread_term) * e.threads + speckle_term;
  const std::uint64_t fan_total = fan_term * e.threads + fan_taps;
  const std::uint64_t exr_total = (exr_term + (outputs.ground_truth ? recorder_term : 0)) * e.threads;
  const std::uint64_t labels_total = (labels_term + (outputs.ground_truth ? 0 : recorder_term)) * e.threads;
  const std::uint64_t largest = std::max({rays_total, image_total, fan_total, exr_total, labels_total});
  e.field = largest == rays_total ? "rays_per_beam" : largest == image_total ? "range_bins"
            : largest == fan_total ? "--fan-height" : largest == exr_total ? "--exr" : "--labels";
  return e;
}

std::uint64_t available_memory() {
  std::uint64_t available = read_value("/proc/meminfo", "MemAvailable:", 1024);
  const std::uint64_t limit = read_value("/sys/fs/cgroup/memory.max", "", 1);
  const std::uint64_t used = read_value("/sys/fs/cgroup/memory.current", "", 1);
  if (limit != std::numeric_limits<std::uint64_t>::max() && used <= limit) available = std::min(available, limit - used);
  // An address-space limit (ulimit -v) counts the mapped memory too.
  rlimit as{};
  if (::getrlimit(RLIMIT_AS, &as) == 0 && as.rlim_cur != RLIM_INFINITY) {
    const std::uint64_t mapped = read_value("/proc/self/status", "VmSize:", 1024);
    const std::uint64_t cap = static_cast<std::uint64_t>(as.rlim_cur);
    available = std::min(available, mapped <= cap ? cap - mapped : 0);
  }
  return available;
}

void check_run_memory(const MemoryEstimate& e, std::uint64_t available, const std::string& sonar_file) {
  if (e.bytes <= available) return;
  const bool cli = e.field.rfind("--", 0) == 0;
  throw InputError(cli ? "" : sonar_file, cli ? e.field : "field " + e.field,
                   "the run needs about " + gib(e.bytes) + " (" + std::to_string(e.threads) + " threads x " +
                       gib(e.per_thread) + " and what they share), more than the " + gib(available) +
                       " of memory available; lower " + e.field + " or --threads");
}

}  // namespace sonar
