// Two-way propagation loss and time-varying gain against their closed forms
// (imaging/propagation.h): a wall at known ranges, a seabed pixel by pixel,
// TVG undoing the loss, and the Francois-Garrison absorption.
#include <gtest/gtest.h>

#include <cmath>

#include "imaging/propagation.h"
#include "render/frame_renderer.h"
#include "support/analytic_scene.h"

namespace sonar {
namespace {

using Imath::V3d;
constexpr double kPi = 3.14159265358979323846;

// A wall facing the sonar at distance x: a narrow fan (1 deg elevation, 4 deg
// azimuth) puts each beam's whole echo into the bin of range x (the rays'
// ranges x / (cos phi cos theta) stay within 1.3 mm of x, the bins are 1 cm).
SonarDescription wall_sonar() {
  SonarDescription d;
  d.beams = 8;
  d.azimuth_aperture_deg = 4.0;
  d.elevation_aperture_deg = 1.0;
  d.rays_per_beam = 16;
  d.range_bins = 400;
  d.range_min_m = 0.0;
  d.range_max_m = 4.0;
  d.noise.model = NoiseModel::None;
  d.max_intensity = 1e30;  // no clamp in the comparisons
  return d;
}

// The total intensity of a frame of the wall at distance x (a bin centre).
double wall_echo(const SonarDescription& d, double x) {
  Scene scene;
  scene.meshes.push_back(test::quad(V3d(x, 0, 0), V3d(0, 0, 1), V3d(0, 1, 0), 10.0));
  FrameRenderer renderer(scene, d, FrameOutputs{});
  FrameBuffers b;
  renderer.render(test::pose_at(V3d(0, 0, 0), 0.0), b);
  double sum = 0.0;
  int lit_rows = 0;
  for (int r = 0; r < b.intensity.rows; ++r) {
    double row = 0.0;
    for (int c = 0; c < b.intensity.cols; ++c) row += b.intensity.at(r, c);
    sum += row;
    lit_rows += row > 0.0;
  }
  EXPECT_EQ(lit_rows, 1) << "the wall at " << x << " m fills one bin";
  return sum;
}

TEST(Propagation, WallEchoFallsAsTwoWaySpreadingAndAbsorption) {
  const double near = 1.005, far = 3.005;  // bin centres
  SonarDescription d = wall_sonar();
  const double plain_near = wall_echo(d, near), plain_far = wall_echo(d, far);
  ASSERT_GT(plain_near, 0.0);
  EXPECT_NEAR(plain_far / plain_near, 1.0, 1e-6);  // the paper's model: no loss with range

  // Spherical spreading (n = 2: 40 log r two way) and 0.5 dB/m absorption:
  // I(r) / I(1 m) = r^-4 10^(-2 * 0.5 r / 10).
  d.propagation.spreading_exponent = 2.0;
  d.propagation.absorption_db_per_m = 0.5;
  const auto loss = [](double r) { return std::pow(r, -4.0) * std::pow(10.0, -2.0 * 0.5 * r / 10.0); };
  const double lossy_near = wall_echo(d, near), lossy_far = wall_echo(d, far);
  EXPECT_NEAR(lossy_near / plain_near, loss(near), 1e-6 * loss(near));
  EXPECT_NEAR(lossy_far / lossy_near, loss(far) / loss(near), 1e-6 * loss(far) / loss(near));
  // In decibels: 40 log10(3.005 / 1.005) + 2 * 0.5 * 2 = 21.05 dB.
  EXPECT_NEAR(10.0 * std::log10(lossy_near / lossy_far), 40.0 * std::log10(far / near) + 2.0, 1e-5);

  // Cylindrical spreading alone (n = 1): 20 log r two way.
  d.propagation.spreading_exponent = 1.0;
  d.propagation.absorption_db_per_m = 0.0;
  EXPECT_NEAR(wall_echo(d, far) / wall_echo(d, near), std::pow(far / near, -2.0), 1e-6);

  // A TVG of 40 log r + 2 alpha r undoes spherical spreading and absorption:
  // the wall reads the same at both ranges, as without loss.
  d.propagation.spreading_exponent = 2.0;
  d.propagation.absorption_db_per_m = 0.5;
  d.tvg.spreading_db_per_decade = 40.0;
  d.tvg.absorption_db_per_m = 0.5;
  EXPECT_NEAR(wall_echo(d, near) / plain_near, 1.0, 1e-5);
  EXPECT_NEAR(wall_echo(d, far) / plain_far, 1.0, 1e-5);
  // A TVG of 20 log r on spherical spreading leaves 20 log r of it.
  d.tvg.spreading_db_per_decade = 20.0;
  d.tvg.absorption_db_per_m = 0.0;
  EXPECT_NEAR(wall_echo(d, far) / wall_echo(d, near),
              std::pow(far / near, -2.0) * std::pow(10.0, -2.0 * 0.5 * (far - near) / 10.0), 1e-6);
}

// A seabed seen from 1 m up, pitched down: every pixel's ratio to the image
// without loss is the loss at its bin's centre range; a matching TVG gives the
// image without loss back.
TEST(Propagation, SeabedPixelsTakeTheLossOfTheirBinsCentreRange) {
  SonarDescription d;
  d.beams = 32;
  d.azimuth_aperture_deg = 20.0;
  d.elevation_aperture_deg = 14.0;
  d.rays_per_beam = 64;
  d.range_bins = 200;
  d.range_min_m = 1.5;
  d.range_max_m = 3.5;
  d.intensity_mode = IntensityMode::Normalized;
  d.elevation_scheme = ElevationScheme::Footprint;
  d.noise.model = NoiseModel::None;
  d.max_intensity = 1e30;
  Scene scene;
  scene.meshes.push_back(test::quad(V3d(0, 0, 0), V3d(1, 0, 0), V3d(0, 1, 0), 40.0));
  const Pose pose = test::pose_at(V3d(0, 0, 1.0), 25.0 * kPi / 180);
  const auto image = [&](const SonarDescription& s) {
    FrameRenderer renderer(scene, s, FrameOutputs{});
    FrameBuffers b;
    renderer.render(pose, b);
    return b.intensity;
  };
  const IntensityImage plain = image(d);
  d.propagation.spreading_exponent = 2.0;
  d.propagation.frequency_khz = 300.0;  // Francois-Garrison at 10 deg C, 35 ppt, 10 m, pH 8: 0.0731 dB/m
  const double alpha = absorption_db_per_m(d.propagation);
  const IntensityImage lossy = image(d);
  int lit = 0;
  for (int r = 0; r < plain.rows; ++r) {
    const double range = d.range_min_m + (d.range_bins - r - 0.5) * 0.01;  // row r is bin M - r
    const double loss = std::pow(range, -4.0) * std::pow(10.0, -2.0 * alpha * range / 10.0);
    for (int c = 0; c < plain.cols; ++c) {
      if (!(plain.at(r, c) > 0.0f)) continue;
      ++lit;
      ASSERT_NEAR(lossy.at(r, c) / plain.at(r, c), loss, 1e-6 * loss) << "row " << r << ", beam " << c;
    }
  }
  EXPECT_GT(lit, plain.rows * plain.cols / 2);
  d.tvg.spreading_db_per_decade = 40.0;
  d.tvg.absorption_db_per_m = alpha;
  const IntensityImage flat = image(d);
  for (std::size_t i = 0; i < plain.values.size(); ++i)
    ASSERT_NEAR(flat.values[i], plain.values[i], 2e-6 * plain.values[i]) << "pixel " << i;
}

TEST(Propagation, NoneAskedLeavesTheImageAlone) {
  const SonarDescription d;
  EXPECT_TRUE(row_losses(d).empty());
  EXPECT_TRUE(row_tvg_gains(d).empty());
  EXPECT_TRUE(row_gains(d).empty());
  EXPECT_EQ(absorption_db_per_m(d.propagation), 0.0);
}

// Francois & Garrison (1982b), eq. 2-4 with its coefficients, evaluated by
// hand for 300 kHz, 10 deg C, 35 ppt, 10 m, pH 8: c = 1485.92 m/s; boric
// acid f1 = 1.117 kHz, 0.1157 dB/km; magnesium sulphate f2 = 75.93 kHz,
// 44.985 dB/km; pure water 27.961 dB/km; total 73.06 dB/km. Ainslie &
// McColm's (1998) simplified fit to the same measurements gives 76.06 dB/km
// (within the few per cent they quote between the two).
TEST(Propagation, FrancoisGarrisonReferenceCase) {
  const double alpha = francois_garrison_db_per_km(300.0, 10.0, 35.0, 10.0, 8.0);
  EXPECT_NEAR(alpha, 73.06, 0.01);
  EXPECT_NEAR(alpha / 76.06, 1.0, 0.05);
  // Below the relaxations, boric acid dominates: 1 kHz, 4 deg C, 35 ppt, 1000 m.
  const double low = francois_garrison_db_per_km(1.0, 4.0, 35.0, 1000.0, 8.0);
  EXPECT_GT(low, 0.04);
  EXPECT_LT(low, 0.08);
  // Above them, pure water's f^2: doubling the frequency quadruples its term
  // (the relaxations' together 47.7 and 47.9 dB/km there, near their plateau).
  const double f1 = francois_garrison_db_per_km(1000.0, 10.0, 35.0, 10.0, 8.0);
  const double f2 = francois_garrison_db_per_km(2000.0, 10.0, 35.0, 10.0, 8.0);
  EXPECT_NEAR((f2 - 47.91) / (f1 - 47.71), 4.0, 0.01);
  PropagationParams p;
  p.frequency_khz = 300.0;
  EXPECT_NEAR(absorption_db_per_m(p), 0.07306, 1e-5);
  p.frequency_khz = 0.0;
  p.absorption_db_per_m = 0.25;
  EXPECT_EQ(absorption_db_per_m(p), 0.25);
}

}  // namespace
}  // namespace sonar
