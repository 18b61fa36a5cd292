#pragma once
// Per-ray results of one frame's casting (the paper's matrices R, C, L),
// laid out like RayPattern (row = elevation sample, col = azimuth sample).
#include <cstdint>
#include <vector>

#include <Imath/ImathVec.h>

namespace sonar {

// Which layers a run needs; those not asked for are neither computed nor stored.
struct LayerRequest {
  bool reflectivity = true;   // C
  bool incidence = true;      // L
  bool normal = false;        // geometric unit normal in the body frame, facing the sonar
  bool surface_id = false;    // which scene mesh was hit (to tell surfaces apart)
  // Where each hit is in its reflectivity texture and how the texture
  // coordinate moves with the ray's elevation and azimuth, for image
  // formation to filter the texture over each range bin's footprint. The
  // caster fills them only for hits on textured materials, and only when the
  // cast scene has such materials (see RayCaster::has_reflectivity_textures).
  bool texture_footprint = false;
  // With the Footprint texture filter: each ray's C is the texture's mean
  // over the ray's own footprint (its elevation extent by its column's
  // azimuth width), not the lookup at its hit. The paper and stratified
  // schemes sum these; the footprint scheme filters per range bin instead.
  bool filtered_reflectivity = false;
};

struct RayLayers {
  int rows = 0, cols = 0;
  // Always present. No hit: range = 0, hit = 0 (and C = L = 0).
  std::vector<float> range;             // Euclidean distance sonar -> hit, metres
  std::vector<std::uint8_t> hit;        // 1 where the ray hit something
  // Present when requested, else empty.
  std::vector<float> reflectivity;      // C in [0, 1] (red of the base colour)
  std::vector<float> incidence;         // L = |cos(angle between ray and shading normal)|
  std::vector<Imath::V3f> normal;       // body frame
  // The hit mesh's index in Scene::meshes (0 where nothing was hit): the same
  // whatever meshes a run leaves out of the ray caster.
  std::vector<std::uint32_t> surface_id;
  // texture_footprint: per ray the index of its material's ReflectivityMap
  // (-1: untextured or no hit), its texture coordinate and the derivatives
  // of that coordinate per radian of elevation and of azimuth, on the hit's
  // tangent plane.
  std::vector<std::int32_t> reflectivity_map;
  std::vector<Imath::V2f> texcoord, texcoord_dphi, texcoord_dtheta;

  std::size_t size() const { return static_cast<std::size_t>(rows) * cols; }
};

}  // namespace sonar
