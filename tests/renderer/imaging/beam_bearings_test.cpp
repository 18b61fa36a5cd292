// Unequally spaced beams (a description's beam_bearings_deg): rays, images
// and the fan follow the listed bearings.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "acquisition/ray_caster.h"
#include "imaging/fan_image.h"
#include "imaging/image_formation.h"
#include "support/analytic_scene.h"

namespace sonar {
namespace {

constexpr double kRad = 3.14159265358979323846 / 180.0;

// 16 beams over 30 deg, closer at the centre than at the edges (like the
// Oculus table): bearing = 15 (x + x^3) / 2 at 16 equal steps of x in (-1, 1).
SonarDescription unequal_beams() {
  nlohmann::json bearings = nlohmann::json::array();
  for (int b = 0; b < 16; ++b) {
    const double x = -1.0 + (2.0 * b + 1.0) / 16;
    bearings.push_back(7.5 * (x + x * x * x));
  }
  return parse_sonar_description({{"azimuth_aperture_deg", 30.0}, {"beams", 16}, {"beam_bearings_deg", bearings},
                                  {"elevation_aperture_deg", 10.0}, {"rays_per_beam", 32}, {"range_bins", 100},
                                  {"range_min_m", 1.0}, {"range_max_m", 5.0}, {"noise", {{"model", "none"}}}},
                                 "unequal beams");
}

TEST(BeamBearings, BeamCentresAreTheListedBearings) {
  const SonarDescription d = unequal_beams();
  validate(d, "test");
  const RayPattern p = make_ray_pattern(d);
  for (int b = 0; b < d.beams; ++b) {
    EXPECT_NEAR(beam_azimuth_rad(d, b), -d.beam_bearings_deg[b] * kRad, 1e-12);
    EXPECT_NEAR(p.azimuth_rad[b], -d.beam_bearings_deg[b] * kRad, 1e-6);
    // Column b's rays point at the beam's azimuth.
    EXPECT_NEAR(std::atan2(p.directions[b].y, p.directions[b].x), -d.beam_bearings_deg[b] * kRad, 1e-6);
  }
  // Two azimuth samples sit half a local spacing apart about the centre.
  SonarDescription d2 = d;
  d2.azimuth_samples = 2;
  const RayPattern p2 = make_ray_pattern(d2);
  const double width = (beam_azimuth_rad(d, 7) - beam_azimuth_rad(d, 9)) / 2;
  EXPECT_NEAR(p2.azimuth_rad[16] - p2.azimuth_rad[17], width / 2, 1e-6);
  EXPECT_NEAR((p2.azimuth_rad[16] + p2.azimuth_rad[17]) / 2, beam_azimuth_rad(d, 8), 1e-6);
}

TEST(BeamBearings, APointTargetLandsInTheColumnOfItsBearing) {
  const SonarDescription d = unequal_beams();
  for (int target : {2, 5, 12}) {
    // A 2 cm cube 3 m out, at beam `target`'s bearing, in the horizontal plane.
    const double theta = beam_azimuth_rad(d, target);
    const Imath::V3d c(3.0 * std::cos(theta), 3.0 * std::sin(theta), 0.0);
    Scene scene;
    scene.meshes.push_back(test::box(c - Imath::V3d(0.01, 0.01, 0.01), c + Imath::V3d(0.01, 0.01, 0.01)));
    const RayPattern pattern = make_ray_pattern(d);
    RayCaster caster(scene);
    RayLayers layers;
    caster.cast(test::pose_at(Imath::V3d(0, 0, 0), 0.0), pattern, layers_needed(d), layers);
    IntensityImage im;
    form_image(pattern, layers, d, im);
    std::vector<double> column(static_cast<std::size_t>(d.beams), 0.0);
    for (int r = 0; r < im.rows; ++r)
      for (int b = 0; b < im.cols; ++b) column[static_cast<std::size_t>(b)] += im.at(r, b);
    const int brightest = static_cast<int>(std::max_element(column.begin(), column.end()) - column.begin());
    EXPECT_EQ(brightest, target);
    // Equally spaced beams would have put it elsewhere.
    const double uniform_col = (15.0 * kRad - theta) / (30.0 * kRad / 16) - 0.5;
    EXPECT_GE(std::abs(uniform_col - target), 1.0);
    EXPECT_EQ(std::count_if(column.begin(), column.end(), [](double v) { return v > 0; }), 1);
  }
}

TEST(BeamBearings, FanColumnsFollowTheBearings) {
  const SonarDescription d = unequal_beams();
  const PolarGrid grid(d.range_bins, d.beams, d);
  for (int b = 0; b < d.beams; ++b) {
    EXPECT_NEAR(grid.col_of(beam_azimuth_rad(d, b)), b, 1e-9);
    EXPECT_NEAR(grid.azimuth_of_col(b), beam_azimuth_rad(d, b), 1e-12);
  }
  // Halfway between two centres in angle: halfway between the columns.
  EXPECT_NEAR(grid.col_of((beam_azimuth_rad(d, 3) + beam_azimuth_rad(d, 4)) / 2), 3.5, 1e-9);
}

}  // namespace
}  // namespace sonar
