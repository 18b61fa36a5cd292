// The ray fan's layout is pinned analytically: beam centres and elevation
// midpoints from the conventions, unit directions, and quadrature weights.
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "acquisition/ray_pattern.h"

namespace sonar {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

SonarDescription small_sonar() {
  SonarDescription d;
  d.azimuth_aperture_deg = 30.0;
  d.elevation_aperture_deg = 12.0;
  d.beams = 6;
  d.rays_per_beam = 4;
  d.range_bins = 10;
  return d;
}

double column_weight_sum(const RayPattern& p, int col) {
  double s = 0.0;
  for (int row = 0; row < p.rows; ++row) s += p.weight[static_cast<std::size_t>(row) * p.columns() + col];
  return s;
}

TEST(RayPattern, BeamCentresRunPortToStarboard) {
  const SonarDescription d = small_sonar();
  // theta_b = A/2 - (b + 0.5) A / Nb: 12.5, 7.5, ..., -12.5 degrees.
  EXPECT_NEAR(beam_azimuth_rad(d, 0), 12.5 * kDeg, 1e-12);
  EXPECT_NEAR(beam_azimuth_rad(d, 5), -12.5 * kDeg, 1e-12);
  const RayPattern p = make_ray_pattern(d);
  EXPECT_GT(p.azimuth_rad.front(), 0.0f);  // column 0 is port (+y)
  EXPECT_GT(p.directions[0].y, 0.0f);
  EXPECT_LT(p.directions[static_cast<std::size_t>(p.columns() - 1)].y, 0.0f);
}

TEST(RayPattern, PaperElevationsAreMidpointsTopRowFirst) {
  const SonarDescription d = small_sonar();
  const RayPattern p = make_ray_pattern(d);
  ASSERT_EQ(p.rows, 4);
  ASSERT_EQ(p.columns(), 6);
  ASSERT_EQ(p.size(), 24u);
  // phi_k = E/2 - (k + 0.5) E / Nr: 4.5, 1.5, -1.5, -4.5 degrees.
  const double expected[] = {4.5, 1.5, -1.5, -4.5};
  for (int row = 0; row < 4; ++row) {
    const std::size_t i = static_cast<std::size_t>(row) * 6 + 2;
    EXPECT_NEAR(p.elevation_rad[i], expected[row] * kDeg, 1e-7);
    EXPECT_NEAR(p.elevation_upper_rad[i], (6.0 - 3.0 * row) * kDeg, 1e-7);
    EXPECT_NEAR(p.elevation_lower_rad[i], (3.0 - 3.0 * row) * kDeg, 1e-7);
    EXPECT_FLOAT_EQ(p.weight[i], 1.0f);  // paper mode, uniform pattern: S = 1
  }
  EXPECT_GT(p.directions[0].z, 0.0f);  // row 0 is the top
}

TEST(RayPattern, DirectionsAreUnitAndMatchTheAngles) {
  SonarDescription d = small_sonar();
  d.azimuth_samples = 3;
  const RayPattern p = make_ray_pattern(d);
  for (int row = 0; row < p.rows; ++row)
    for (int col = 0; col < p.columns(); ++col) {
      const std::size_t i = static_cast<std::size_t>(row) * p.columns() + col;
      const Imath::V3f v = p.directions[i];
      EXPECT_NEAR(v.length(), 1.0, 1e-6);
      const double phi = p.elevation_rad[i], theta = p.azimuth_rad[static_cast<std::size_t>(col)];
      EXPECT_NEAR(v.x, std::cos(phi) * std::cos(theta), 1e-6);
      EXPECT_NEAR(v.y, std::cos(phi) * std::sin(theta), 1e-6);
      EXPECT_NEAR(v.z, std::sin(phi), 1e-6);
    }
}

TEST(RayPattern, AzimuthSubColumnsAreMidpointsInsideTheBeam) {
  SonarDescription d = small_sonar();
  d.azimuth_samples = 4;
  const RayPattern p = make_ray_pattern(d);
  ASSERT_EQ(p.columns(), 24);
  // Beam 0 spans [10, 15] degrees; its sub-columns at 14.375, 13.125, 11.875, 10.625.
  for (int s = 0; s < 4; ++s) EXPECT_NEAR(p.azimuth_rad[static_cast<std::size_t>(s)], (15.0 - 1.25 * (s + 0.5)) * kDeg, 1e-7);
  EXPECT_NEAR(p.azimuth_rad.back(), (-15.0 + 0.625) * kDeg, 1e-7);
}

TEST(RayPattern, NormalizedWeightsSumToOnePerBeamForEveryScheme) {
  for (ElevationScheme scheme : {ElevationScheme::Paper, ElevationScheme::Stratified, ElevationScheme::Footprint}) {
    SonarDescription d = small_sonar();
    d.intensity_mode = IntensityMode::Normalized;
    d.elevation_scheme = scheme;
    d.azimuth_samples = 2;
    d.rays_per_beam = 7;
    const RayPattern p = make_ray_pattern(d);
    for (int b = 0; b < d.beams; ++b)
      EXPECT_NEAR(column_weight_sum(p, 2 * b) + column_weight_sum(p, 2 * b + 1), 1.0, 1e-6)
          << "scheme " << static_cast<int>(scheme);
  }
}

TEST(RayPattern, StratifiedJitterStaysInItsStratumAndIsSeeded) {
  SonarDescription d = small_sonar();
  d.elevation_scheme = ElevationScheme::Stratified;
  d.rays_per_beam = 50;
  const RayPattern a = make_ray_pattern(d), b = make_ray_pattern(d);
  d.seed = 2;
  const RayPattern c = make_ray_pattern(d);
  std::set<float> offsets;
  int differ = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_GE(a.elevation_rad[i], a.elevation_lower_rad[i]);
    EXPECT_LE(a.elevation_rad[i], a.elevation_upper_rad[i]);
    EXPECT_EQ(a.elevation_rad[i], b.elevation_rad[i]);
    differ += a.elevation_rad[i] != c.elevation_rad[i];
    offsets.insert((a.elevation_upper_rad[i] - a.elevation_rad[i]) / (a.elevation_upper_rad[i] - a.elevation_lower_rad[i]));
  }
  EXPECT_GT(differ, static_cast<int>(a.size()) * 9 / 10);  // another seed, other jitter
  EXPECT_GT(offsets.size(), a.size() / 2);                 // not one offset shared by all rays
}

TEST(RayPattern, FootprintRaysSitOnIntervalEdgesCoveringTheAperture) {
  SonarDescription d = small_sonar();
  d.elevation_scheme = ElevationScheme::Footprint;
  d.intensity_mode = IntensityMode::Normalized;
  const RayPattern p = make_ray_pattern(d);  // 4 rays: 6, 2, -2, -6 degrees
  const double expected[] = {6.0, 2.0, -2.0, -6.0};
  for (int row = 0; row < 4; ++row) {
    const std::size_t i = static_cast<std::size_t>(row) * 6;
    EXPECT_NEAR(p.elevation_rad[i], expected[row] * kDeg, 1e-7);
    // Trapezoid weights: the end rays stand for half an interval.
    EXPECT_NEAR(p.weight[i], (row == 0 || row == 3) ? 1.0 / 6 : 1.0 / 3, 1e-6);
  }
  EXPECT_NEAR(p.elevation_upper_rad[0], 6.0 * kDeg, 1e-7);
  EXPECT_NEAR(p.elevation_lower_rad[18], -6.0 * kDeg, 1e-7);
}

TEST(RayPattern, SincPatternIsHalfPowerAtTheApertureEdges) {
  SonarDescription d = small_sonar();
  d.elevation_scheme = ElevationScheme::Footprint;
  d.beam_pattern = BeamPattern::Sinc;
  d.rays_per_beam = 3;  // rays at +E/2, 0, -E/2
  const RayPattern p = make_ray_pattern(d);
  EXPECT_NEAR(p.weight[0], 0.5, 1e-6);
  EXPECT_NEAR(p.weight[6], 1.0, 1e-6);
  EXPECT_NEAR(p.weight[12], 0.5, 1e-6);
}

TEST(RayPattern, SincPatternFollowsTheElevationBeamWidth) {
  // A beam half as wide as the aperture: half power at +-E/4, and at the
  // aperture's edges sinc^2(2 x 0.44295) = 0.0161.
  SonarDescription d = small_sonar();
  d.elevation_scheme = ElevationScheme::Footprint;
  d.beam_pattern = BeamPattern::Sinc;
  d.elevation_beam_width_deg = d.elevation_aperture_deg / 2;
  d.rays_per_beam = 5;  // rays at +E/2, +E/4, 0, -E/4, -E/2
  const RayPattern p = make_ray_pattern(d);
  const int cols = p.columns();
  const double x = 3.14159265358979323846 * 2 * 0.442946470689452;
  EXPECT_NEAR(p.weight[0] / p.weight[2 * cols], std::pow(std::sin(x) / x, 2), 1e-6);
  EXPECT_NEAR(p.weight[1 * cols] / p.weight[2 * cols], 0.5, 1e-6);  // paper mode: the weight is S
  EXPECT_NEAR(p.weight[3 * cols], p.weight[1 * cols], 1e-9);
}

TEST(RayPattern, ExtremeFans) {
  SonarDescription one;
  one.beams = 1;
  one.rays_per_beam = 1;
  one.intensity_mode = IntensityMode::Normalized;
  for (ElevationScheme scheme : {ElevationScheme::Paper, ElevationScheme::Footprint}) {
    one.elevation_scheme = scheme;
    const RayPattern p = make_ray_pattern(one);
    ASSERT_EQ(p.size(), 1u);
    EXPECT_NEAR(p.directions[0].x, 1.0, 1e-7);  // the boresight
    EXPECT_NEAR(p.weight[0], 1.0, 1e-7);
  }
  SonarDescription wide;
  wide.azimuth_aperture_deg = 179.9;
  wide.elevation_aperture_deg = 179.9;
  wide.beams = 4096;
  wide.rays_per_beam = 3;
  const RayPattern w = make_ray_pattern(wide);
  ASSERT_EQ(w.size(), 3u * 4096u);
  for (const Imath::V3f& v : w.directions) {
    ASSERT_TRUE(std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z));
    EXPECT_NEAR(v.length(), 1.0, 1e-6);
  }
  EXPECT_NEAR(w.azimuth_rad.front(), (89.95 - 179.9 / 8192) * kDeg, 1e-6);
  SonarDescription thin;
  thin.elevation_aperture_deg = 0.01;
  thin.intensity_mode = IntensityMode::Normalized;
  const RayPattern t = make_ray_pattern(thin);
  EXPECT_NEAR(column_weight_sum(t, 0), 1.0, 1e-4);
  EXPECT_LE(std::abs(t.elevation_rad[0]), 0.005 * kDeg + 1e-9);
}

}  // namespace
}  // namespace sonar
