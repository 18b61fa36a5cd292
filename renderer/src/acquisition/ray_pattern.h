#pragma once
// The fan of rays a sonar casts, in the sonar body frame (x forward, y port,
// z up), computed once per run from the sonar description.
//
// Layout: ray i = row * columns() + col. Row = elevation sample (row 0 is the
// highest elevation), col = azimuth sample: col = beam * azimuth_samples + s.
// Beam 0 is the port-most (theta = +aperture/2), so columns run port -> starboard
// exactly as the output image does.
#include <cstdint>
#include <vector>

#include <Imath/ImathVec.h>

#include "sonar/sonar_description.h"

namespace sonar {

struct RayPattern {
  int beams = 0;
  int azimuth_samples = 1;
  int rows = 0;                          // elevation samples per column (Nr)
  int columns() const { return beams * azimuth_samples; }
  std::size_t size() const { return static_cast<std::size_t>(rows) * columns(); }

  std::vector<Imath::V3f> directions;    // per ray, unit, body frame
  std::vector<float> elevation_rad;      // per ray: phi (from the x-y plane towards +z)
  std::vector<float> azimuth_rad;        // per column: theta (from +x towards +y)
  // Per ray: the weight of the ray in the image sum. Paper mode: S(phi).
  // Normalized mode: S(phi) * (elevation extent the ray stands for / elevation
  // aperture) / azimuth_samples, so a beam column's weights sum to 1 for S = 1.
  std::vector<float> weight;
  // Per ray: the elevation interval [lower, upper] (radians) the ray stands
  // for; footprint splatting integrates across these.
  std::vector<float> elevation_lower_rad, elevation_upper_rad;
  // The azimuth width one column stands for: the beam spacing A / Nb over
  // azimuth_samples (the mean spacing when beams are unequal). Textures are
  // averaged over it (the beam's width).
  float column_width_rad = 0.0f;

  // Rays are cast no farther than this (metres; 0 = unlimited): hits beyond
  // the range window never reach the image. make_ray_pattern sets it just
  // above range_max_m, or half a window beyond it for footprint splatting
  // (which spreads the interval straddling Rmax from a hit past it).
  float range_limit_m = 0.0f;
};

// Deterministic for a given description (stratified jitter is seeded by d.seed).
RayPattern make_ray_pattern(const SonarDescription& d);

// Beam centre azimuth: theta_b = +A/2 - (b + 0.5) * A / Nb, or -bearing_b
// when the description lists the beams' bearings.
double beam_azimuth_rad(const SonarDescription& d, int beam);
// The azimuth width a beam stands for: A / Nb, or with listed bearings the
// spacing of its centre from its neighbours' (one-sided at the edges).
double beam_width_rad(const SonarDescription& d, int beam);

}  // namespace sonar
