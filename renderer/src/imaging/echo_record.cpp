#include "imaging/echo_record.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <Imath/ImathMatrix.h>

namespace sonar {

void EchoRecorder::begin(int rows, int cols) {
  rows_ = rows;
  cols_ = cols;
  const std::size_t n = static_cast<std::size_t>(rows) * cols;
  if (objects_only_) {
    moments_.clear();
    weights_.assign(n, 0.0);
  } else {
    weights_.clear();
    moments_.assign(n, Moments{});
  }
  head_.assign(n, -1);
  slots_.clear();
}

void EchoRecorder::dominant_groups(const std::vector<std::uint16_t>& group_of_mesh, double min_share,
                                   std::uint16_t* out) const {
  const auto group = [&](const Slot& s) { return s.mesh < group_of_mesh.size() ? group_of_mesh[s.mesh] : 0; };
  for (std::size_t i = 0; i < head_.size(); ++i) {
    out[i] = 0;
    if (head_[i] < 0) continue;  // no echo
    const Slot& first = slots_[static_cast<std::size_t>(head_[i])];
    if (first.next < 0) {  // one mesh: all of the echo, or with kept meshes only, the rest the background's
      const std::uint16_t g = group(first);
      if (g != 0 && first.weight >= min_share * weight(i)) out[i] = g;
      continue;
    }
    // A pixel holds few meshes: each group's weight is summed over the list.
    std::uint16_t best = 0;
    double best_weight = 0.0;
    for (std::int32_t k = head_[i]; k >= 0; k = slots_[static_cast<std::size_t>(k)].next) {
      const std::uint16_t g = group(slots_[static_cast<std::size_t>(k)]);
      if (g == 0 || g == best) continue;
      double weight = 0.0;
      for (std::int32_t j = head_[i]; j >= 0; j = slots_[static_cast<std::size_t>(j)].next)
        if (group(slots_[static_cast<std::size_t>(j)]) == g) weight += slots_[static_cast<std::size_t>(j)].weight;
      if (weight > best_weight || (weight == best_weight && g < best)) best = g, best_weight = weight;
    }
    if (best != 0 && best_weight >= min_share * weight(i)) out[i] = best;
  }
}

void EchoRecorder::finish(const RayPattern& pattern, const RayLayers& layers, const SonarDescription& d,
                          const Pose& pose, const std::vector<std::uint32_t>& object_ids, PixelTruth& out) const {
  if (objects_only_) throw std::logic_error("EchoRecorder::finish: an objects-only recorder has no ground truth");
  const std::size_t n = moments_.size();
  out.rows = rows_;
  out.cols = cols_;
  out.elevation.assign(n, 0.0f);
  out.elevation_spread.assign(n, 0.0f);
  out.point_world.assign(n, Imath::V3f(0.0f));
  out.point_sonar.assign(n, Imath::V3f(0.0f));
  out.object.assign(n, 0u);
  out.object_share.assign(n, 0.0f);
  out.shadow.assign(n, 0u);

  Imath::Quatd q = pose.orientation;
  if (q.length() > 0.0) q /= q.length();
  const Imath::M33d r = q.toMatrix33();  // row vectors: world = body * r
  for (std::size_t i = 0; i < n; ++i) {
    const Moments& m = moments_[i];
    if (!(m.weight > 0.0)) continue;
    const double mean = m.elevation / m.weight;
    out.elevation[i] = static_cast<float>(mean);
    out.elevation_spread[i] = static_cast<float>(std::sqrt(std::max(0.0, m.elevation_square / m.weight - mean * mean)));
    const Imath::V3d b = m.point / m.weight;
    out.point_sonar[i] = Imath::V3f(b);
    out.point_world[i] = Imath::V3f(pose.position + Imath::V3d(b.x * r[0][0] + b.y * r[1][0] + b.z * r[2][0],
                                                               b.x * r[0][1] + b.y * r[1][1] + b.z * r[2][1],
                                                               b.x * r[0][2] + b.y * r[1][2] + b.z * r[2][2]));
    // The heaviest mesh's object; on a tie the first recorded (the order of
    // deposits is fixed, so is the choice).
    const Slot* best = nullptr;
    for (std::int32_t k = head_[i]; k >= 0; k = slots_[static_cast<std::size_t>(k)].next) {
      const Slot& s = slots_[static_cast<std::size_t>(k)];
      if (!best || s.weight > best->weight) best = &s;
    }
    if (best) {
      out.object[i] = best->mesh < object_ids.size() ? object_ids[best->mesh] : 0u;
      out.object_share[i] = static_cast<float>(std::min(1.0, best->weight / m.weight));
    }
  }

  // Shadow: a bin without echo whose near edge lies at or behind the first
  // hit of some ray of its beam (something nearer stops the sound), unlike
  // water that no ray of the beam has hit anything before.
  const int cols = pattern.columns();
  const double bin = (d.range_max_m - d.range_min_m) / d.range_bins;
  std::vector<double> nearest(static_cast<std::size_t>(cols_), std::numeric_limits<double>::infinity());
  for (int row = 0; row < pattern.rows; ++row)
    for (int col = 0; col < cols; ++col) {
      const std::size_t i = static_cast<std::size_t>(row) * cols + col;
      if (layers.hit[i]) {
        double& near = nearest[static_cast<std::size_t>(col / pattern.azimuth_samples)];
        near = std::min(near, static_cast<double>(layers.range[i]));
      }
    }
  for (int row = 0; row < rows_; ++row) {
    const double near_edge = d.range_min_m + (rows_ - 1 - row) * bin;  // bin m = rows - row
    for (int beam = 0; beam < cols_; ++beam) {
      const std::size_t i = static_cast<std::size_t>(row) * cols_ + beam;
      if (!(moments_[i].weight > 0.0) && near_edge >= nearest[static_cast<std::size_t>(beam)]) out.shadow[i] = 1;
    }
  }
}

}  // namespace sonar
