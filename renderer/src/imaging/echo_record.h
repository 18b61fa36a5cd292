#pragma once
// Where image formation puts each contribution to a pixel. Both elevation
// schemes deposit every part of a pixel's echo through one EchoRecorder call
// with the contribution's weight and where it came from; the recorder keeps
// what a run asked for per pixel (today the per-pixel ground truth) and
// nothing when a run asks for nothing (image formation then holds no
// recorder at all).
#include <cstddef>
#include <cstdint>
#include <vector>

#include <Imath/ImathQuat.h>
#include <Imath/ImathVec.h>

#include "acquisition/ray_layers.h"
#include "acquisition/ray_pattern.h"
#include "sonar/sonar_description.h"
#include "trajectory/pose.h"

namespace sonar {

// One contribution to one pixel: its weight (the amount added to the
// pixel's sum, before gain), the elevation it comes from and that
// elevation's variance within the contribution (0 for one ray), the point it
// comes from in the sonar (body) frame, and the scene mesh it comes from
// (index in Scene::meshes).
struct Echo {
  double weight = 0.0;
  double elevation = 0.0, elevation_variance = 0.0;  // rad, rad^2
  Imath::V3d point{0.0, 0.0, 0.0};                   // body frame, metres
  std::uint32_t mesh = 0;
};

// The ground truth of a polar image, pixel by pixel (M x Nb, row-major like
// IntensityImage: row 0 the farthest bin, column 0 the port-most beam).
// Pixels without echo hold 0 everywhere (and their shadow flag).
struct PixelTruth {
  int rows = 0, cols = 0;
  std::vector<float> elevation;         // echo-weighted mean elevation, rad
  std::vector<float> elevation_spread;  // echo-weighted standard deviation of the elevation, rad
  std::vector<Imath::V3f> point_world;  // echo-weighted mean point, world frame, metres
  std::vector<Imath::V3f> point_sonar;  // the same in the sonar (body) frame: x forward, y port, z up
  std::vector<std::uint32_t> object;    // the object contributing most: 1 + its glTF node index (0: none)
  std::vector<float> object_share;      // that object's part of the pixel's echo, in (0, 1]
  std::vector<std::uint8_t> shadow;     // 1: no echo, and behind the first hit of some ray of the beam
  std::size_t size() const { return static_cast<std::size_t>(rows) * cols; }
};

class EchoRecorder {
 public:
  // What the next frames record: everything (the ground truth), or only
  // each pixel's echo weight and its weight per mesh (the labels' shares:
  // objects_only); given `group_of_mesh` (kept by the caller), the weight per
  // mesh of the meshes in a group only (group_of_mesh[mesh] != 0: a labelled
  // instance's), the others' counting in the pixel's weight alone.
  void set_objects_only(bool objects_only, const std::vector<std::uint16_t>* group_of_mesh = nullptr) {
    objects_only_ = objects_only;
    kept_ = objects_only ? group_of_mesh : nullptr;
  }
  bool objects_only() const { return objects_only_; }
  // Clears every pixel of a rows x cols image.
  void begin(int rows, int cols);
  // Objects-only recorders: a contribution's weight and mesh.
  void add_object(std::size_t pixel, std::uint32_t mesh, double weight) {
    if (!(weight > 0.0)) return;
    weights_[pixel] += weight;
    if (kept_ && (mesh >= kept_->size() || (*kept_)[mesh] == 0)) return;  // the background's: its weight alone
    add_to_object(pixel, mesh, weight);
  }
  void add(std::size_t pixel, const Echo& e) {
    if (!(e.weight > 0.0)) return;
    Moments& m = moments_[pixel];
    m.weight += e.weight;
    m.elevation += e.weight * e.elevation;
    m.elevation_square += e.weight * (e.elevation * e.elevation + e.elevation_variance);
    m.point += e.point * e.weight;
    add_to_object(pixel, e.mesh, e.weight);
  }

  // The recorded frame's ground truth (not for objects-only recorders): `object_ids` maps each scene mesh to
  // the id of its object (surface_id_of); `pattern` and `layers` (the rays
  // the frame cast) give the shadow.
  void finish(const RayPattern& pattern, const RayLayers& layers, const SonarDescription& d, const Pose& pose,
              const std::vector<std::uint32_t>& object_ids, PixelTruth& out) const;

  // Whether a pixel of the recorded frame holds an echo (some contribution of positive weight).
  bool has_echo(std::size_t pixel) const { return weight(pixel) > 0.0; }
  // Per pixel, the group of meshes (group_of_mesh[mesh]: e.g. a labelled
  // instance; 0 and meshes past its end: none) that gives at least
  // `min_share` of the pixel's echo, the heaviest on a tie of weights the
  // smaller; 0 where none does or the pixel has no echo. `out` has rows x cols values.
  // When set_objects_only was given groups, these must be the same.
  void dominant_groups(const std::vector<std::uint16_t>& group_of_mesh, double min_share, std::uint16_t* out) const;

 private:
  struct Moments {
    double weight = 0.0, elevation = 0.0, elevation_square = 0.0;
    Imath::V3d point{0.0, 0.0, 0.0};
  };
  // Per pixel, the weight of each mesh in it: a list through `slots_`,
  // headed in `head_` (-1: empty). A pixel holds few meshes.
  struct Slot {
    std::uint32_t mesh;
    std::int32_t next;
    double weight;
  };
  void add_to_object(std::size_t pixel, std::uint32_t mesh, double weight) {
    std::int32_t* link = &head_[pixel];
    while (*link >= 0) {
      Slot& s = slots_[static_cast<std::size_t>(*link)];
      if (s.mesh == mesh) {
        s.weight += weight;
        return;
      }
      link = &s.next;
    }
    *link = static_cast<std::int32_t>(slots_.size());
    slots_.push_back({mesh, -1, weight});
  }

  double weight(std::size_t pixel) const { return objects_only_ ? weights_[pixel] : moments_[pixel].weight; }

  bool objects_only_ = false;
  const std::vector<std::uint16_t>* kept_ = nullptr;  // objects-only: the meshes with a list of weights
  int rows_ = 0, cols_ = 0;
  std::vector<Moments> moments_;  // not for objects-only recorders
  std::vector<double> weights_;   // objects-only recorders: each pixel's echo weight
  std::vector<std::int32_t> head_;
  std::vector<Slot> slots_;
};

}  // namespace sonar
