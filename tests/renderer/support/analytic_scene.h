#pragma once
// Scenes and ray fans built in code, for tests whose expected values come
// from closed forms (planes, boxes) rather than from the program's output.
#include <cmath>
#include <vector>

#include <Imath/ImathQuat.h>

#include "acquisition/ray_pattern.h"
#include "scene/scene.h"
#include "trajectory/pose.h"

namespace sonar::test {

// A square of side `size` centred at `centre`, spanned by unit vectors u, v
// (normal u x v), as two triangles with texcoords (0,0)..(1,1) along u and -v.
inline Mesh quad(const Imath::V3d& centre, const Imath::V3d& u, const Imath::V3d& v, double size, int material = -1) {
  Mesh m;
  m.name = "quad";
  const double h = size / 2;
  m.positions = {centre - u * h - v * h, centre + u * h - v * h, centre + u * h + v * h, centre - u * h + v * h};
  m.indices = {0, 1, 2, 0, 2, 3};
  m.texcoords = {{{0.0f, 1.0f}, {1.0f, 1.0f}, {1.0f, 0.0f}, {0.0f, 0.0f}}};
  m.material = material;
  return m;
}

// Axis-aligned box [lo, hi] as 12 triangles.
inline Mesh box(const Imath::V3d& lo, const Imath::V3d& hi, int material = -1) {
  Mesh m;
  m.name = "box";
  for (int i = 0; i < 8; ++i) m.positions.emplace_back(i & 1 ? hi.x : lo.x, i & 2 ? hi.y : lo.y, i & 4 ? hi.z : lo.z);
  const std::uint32_t faces[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& f : faces) m.indices.insert(m.indices.end(), {f[0], f[1], f[2], f[0], f[2], f[3]});
  m.material = material;
  return m;
}

// A sphere of radius r centred at c, as a UV sphere of `rings` x 2*rings
// quads (outward): its facets stay within r (1 - cos(pi / (2 rings))) of the sphere.
inline Mesh sphere(const Imath::V3d& c, double r, int rings = 48) {
  Mesh m;
  m.name = "sphere";
  const int segments = 2 * rings;
  const double pi = 3.14159265358979323846;
  for (int i = 0; i <= rings; ++i)
    for (int j = 0; j < segments; ++j) {
      const double polar = pi * i / rings, azimuth = 2 * pi * j / segments;
      m.positions.push_back(c + Imath::V3d(std::sin(polar) * std::cos(azimuth), std::sin(polar) * std::sin(azimuth),
                                           std::cos(polar)) * r);
    }
  for (int i = 0; i < rings; ++i)
    for (int j = 0; j < segments; ++j) {
      const auto at = [&](int a, int b) { return static_cast<std::uint32_t>(a * segments + (b % segments)); };
      m.indices.insert(m.indices.end(), {at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j), at(i + 1, j + 1), at(i, j + 1)});
    }
  return m;
}

// Pose at `position` looking along +x, pitched down by `tilt_rad`, then yawed.
inline Pose pose_at(const Imath::V3d& position, double tilt_rad, double yaw_rad = 0.0, std::int64_t frame = 0) {
  Pose p;
  p.frame = frame;
  p.position = position;
  const Imath::Quatd yaw(std::cos(yaw_rad / 2), 0, 0, std::sin(yaw_rad / 2));
  const Imath::Quatd pitch(std::cos(tilt_rad / 2), 0, std::sin(tilt_rad / 2), 0);  // +angle about y tilts x down
  p.orientation = yaw * pitch;  // apply pitch first, then yaw (Hamilton product)
  return p;
}

// body -> world direction for a pose (q v q*), written out independently of Imath's matrices.
inline Imath::V3d to_world(const Pose& p, const Imath::V3d& d) {
  const Imath::Quatd& q = p.orientation;
  const Imath::V3d u = q.v;
  const double s = q.r;
  return u * (2.0 * (u ^ d)) + d * (s * s - (u ^ u)) + (u % d) * (2.0 * s);
}

// A fan of rays in the body frame: azimuths x elevations, a grid.
inline RayPattern grid_pattern(int beams, int rows, double az_aperture, double el_aperture) {
  RayPattern p;
  p.beams = beams;
  p.rows = rows;
  for (int b = 0; b < beams; ++b) p.azimuth_rad.push_back(static_cast<float>(az_aperture / 2 - (b + 0.5) * az_aperture / beams));
  for (int r = 0; r < rows; ++r)
    for (int b = 0; b < beams; ++b) {
      const double el = el_aperture / 2 - (r + 0.5) * el_aperture / rows;
      const double az = p.azimuth_rad[b];
      p.directions.emplace_back(static_cast<float>(std::cos(el) * std::cos(az)), static_cast<float>(std::cos(el) * std::sin(az)),
                                static_cast<float>(std::sin(el)));
      p.elevation_rad.push_back(static_cast<float>(el));
      p.weight.push_back(1.0f);
    }
  return p;
}

}  // namespace sonar::test
