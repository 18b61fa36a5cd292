#pragma once
// Embree ray casting of a Scene: first hit only (objects cast acoustic
// shadows). Owns the Embree device and scene; the Scene it was built from
// must outlive it (materials and textures are read from it at each hit).
#include <memory>
#include <string>
#include <vector>

#include "acquisition/ray_layers.h"
#include "acquisition/ray_pattern.h"
#include "scene/scene.h"
#include "scene/texture_filter.h"
#include "sonar/sonar_description.h"
#include "trajectory/pose.h"

namespace sonar {

// Embree picks its kernels for the CPU (SSE2, SSE4.2, AVX, AVX2, AVX-512),
// and kernels for different instruction sets differ in the last bits of a
// hit's distance and normal. Capping them makes machines with different
// CPUs cast alike: a cluster whose nodes differ can split a trajectory and
// still get the bytes of one run. (Embree's approximate reciprocals may also
// differ between CPU vendors at the same cap.)
enum class EmbreeIsa { Auto, Sse2, Sse42, Avx, Avx2, Avx512 };

// "auto", "sse2", "sse4.2", "avx", "avx2", "avx512" (embree_isa_names, in
// that order); parse_embree_isa returns false for any other name.
const char* embree_isa_name(EmbreeIsa isa);
std::vector<std::string> embree_isa_names();
bool parse_embree_isa(const std::string& name, EmbreeIsa& out);
// The set Embree uses on this CPU when capped at `cap` (Auto: no cap):
// the highest one of the CPU's at or below the cap.
EmbreeIsa embree_isa_used(EmbreeIsa cap);

class RayCaster {
 public:
  // `cast_meshes`, if given, has one entry per scene mesh: meshes marked 0
  // are left out of the acceleration structure (nothing a run casts can
  // reach them, see meshes_within_reach). Geometry is recentred on the whole
  // scene either way, so leaving meshes out never changes a hit.
  // `isa` caps the instruction set of Embree's kernels (see EmbreeIsa).
  // `filter` Footprint builds the mip-maps of the textures the cast meshes'
  // materials read (once): image formation then filters them per range bin
  // (reflectivity_maps()), and a request's filtered_reflectivity makes each
  // ray's C the texture's mean over the ray's own footprint. Point: every
  // lookup is the bilinear value at the hit.
  explicit RayCaster(const Scene& scene, const std::vector<char>* cast_meshes = nullptr,
                     EmbreeIsa isa = EmbreeIsa::Auto, TextureFilter filter = TextureFilter::Point);
  ~RayCaster();
  RayCaster(const RayCaster&) = delete;
  RayCaster& operator=(const RayCaster&) = delete;

  // Casts every ray of `pattern` from `pose` and fills `out` (resized as
  // needed). Thread-safe: several frames may be cast at once.
  void cast(const Pose& pose, const RayPattern& pattern, const LayerRequest& request,
            RayLayers& out) const;

  // Bare Embree casting of the same rays, in the same packets, with nothing
  // else (benchmark baseline): returns the number of hits.
  std::size_t cast_bare(const Pose& pose, const RayPattern& pattern) const;
  // The same rays one at a time (rtcIntersect1), for comparison.
  std::size_t cast_bare_single(const Pose& pose, const RayPattern& pattern) const;

  // How many of the scene's meshes are in the acceleration structure.
  std::size_t meshes_cast() const;
  // Their indices in the scene, ascending.
  const std::vector<std::size_t>& cast_mesh_indices() const;
  // The centre of the scene's bounding box: geometry and rays are cast in
  // float coordinates relative to it.
  const Imath::V3d& origin() const;

  // Whether some cast mesh has a textured reflectivity (else the
  // texture_footprint layers would stay empty: a run need not ask for them).
  bool has_reflectivity_textures() const;
  // The reflectivity of each scene material, indexed as the
  // reflectivity_map layer: its factor and, with the Footprint filter, the
  // mip-mapped texture (null for untextured materials).
  const std::vector<ReflectivityMap>& reflectivity_maps() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// One entry per mesh of `scene`: 1 where some point of the mesh's bounding box
// lies within `reach` metres of one of the poses' positions (the rays of a
// frame go no farther than its pattern's range limit).
std::vector<char> meshes_within_reach(const Scene& scene, const std::vector<const Pose*>& poses, double reach);

}  // namespace sonar
