#pragma once
// What a run is checked for before anything is rendered or written: that
// its poses are within float precision of the scene, that its fan images
// have a size the fan mapping can index, and that its peak memory fits.
#include <cstdint>
#include <string>
#include <vector>

#include <Imath/ImathVec.h>

#include "acquisition/ray_layers.h"
#include "render/frame_renderer.h"
#include "scene/scene.h"
#include "sonar/sonar_description.h"
#include "trajectory/pose.h"

namespace sonar {

// Rays are cast in float coordinates relative to `origin` (the caster's, the
// scene's centre): a pose's float steps, at its distance from it plus the
// range window, must be at most half a range bin. Throws InputError(poses_file,
// "line N", ...) for the first pose farther (the largest allowed distance is
// named in the message).
void check_pose_precision(const std::vector<const Pose*>& poses, const Imath::V3d& origin,
                          const SonarDescription& d, const std::string& poses_file);
// The largest distance from the scene's centre a pose may have for `d`.
double max_pose_distance(const SonarDescription& d);

// A fan image has at most this many pixels (its mapping indexes them in 32 bits).
constexpr std::int64_t kMaxFanPixels = std::int64_t(1) << 28;
// Throws InputError("", "--fan-height H", ...) when the fan of `outputs` is larger.
void check_fan_size(const SonarDescription& d, const FrameOutputs& outputs);

// A run's peak memory, estimated from its sizes: per worker thread the ray
// layers, images and encoded files of a frame; shared, the ray pattern, the
// fan mapping and the ray caster's copy of the cast geometry. `field` names
// the input whose term is the largest ("rays_per_beam", "range_bins",
// "--fan-height", "--exr", "--labels"). `request`: the layers the run casts
// (layer_request, with the ground truth's when it writes it).
struct MemoryEstimate {
  std::uint64_t bytes = 0;
  std::uint64_t per_thread = 0;
  int threads = 1;
  std::string field;
};
MemoryEstimate estimate_run_memory(const Scene& scene, const SonarDescription& d, const FrameOutputs& outputs,
                                   const LayerRequest& request, int threads);

// Memory this process can still take: MemAvailable, capped by the cgroup's
// limit (memory.max - memory.current) and the address-space limit (ulimit -v,
// less what is mapped) when there are such.
std::uint64_t available_memory();

// Throws InputError when `estimate` exceeds `available`; the message names
// estimate.field (as "field F" of `sonar_file` for a description field).
void check_run_memory(const MemoryEstimate& estimate, std::uint64_t available, const std::string& sonar_file);

}  // namespace sonar
