// The beams' azimuth pattern (imaging/azimuth_pattern.h) against its closed
// forms: sinc^2 and Hann-tapered array patterns, a point target's echo across
// the beams for equal and unequal bearings, the -3 dB width following the
// field, a uniform scene's brightness kept, nothing changed when off; and the
// water column's frame-to-frame correlation (noise.frame_correlation) for
// the paper's noise and the speckle model's receiver noise.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "common/error.h"
#include "imaging/azimuth_pattern.h"
#include "imaging/noise.h"
#include "imaging/speckle.h"
#include "render/frame_renderer.h"
#include "support/analytic_scene.h"

namespace sonar {
namespace {

using Imath::V3d;
constexpr double kPi = 3.14159265358979323846;
constexpr double kRad = kPi / 180.0;

// The uniform line array's amplitude sinc(u) and the Hann-tapered array's
// sinc(u) / (1 - u^2), with u scaled so that the power is 1/2 at +-W/2:
// sinc^2(0.442946) = 1/2, the Hann's (sinc(u) / (1 - u^2))^2 = 1/2 at u = 0.720291.
double sinc(double u) { return u == 0.0 ? 1.0 : std::sin(kPi * u) / (kPi * u); }
double expected_power(AzimuthPattern shape, double offset, double width) {
  if (shape == AzimuthPattern::Sinc2) {
    const double u = 0.442946470689452 * offset / (width / 2);
    return sinc(u) * sinc(u);
  }
  const double u = 0.720291290060134 * offset / (width / 2);
  const double a = std::abs(std::abs(u) - 1.0) < 1e-12 ? 0.5 : sinc(u) / (1.0 - u * u);
  return a * a;
}

TEST(AzimuthPattern, ClosedFormsOfTheArrayPatterns) {
  const double w = 1.0 * kRad;
  for (AzimuthPattern shape : {AzimuthPattern::Sinc2, AzimuthPattern::Hann}) {
    EXPECT_DOUBLE_EQ(azimuth_power_pattern(shape, 0.0, w), 1.0);
    EXPECT_NEAR(azimuth_power_pattern(shape, w / 2, w), 0.5, 1e-12);  // -3 dB at half the width
    EXPECT_NEAR(azimuth_power_pattern(shape, -w / 2, w), 0.5, 1e-12);
    for (double x : {0.1, 0.37, 0.8, 1.3, 2.2, 3.7, 6.1})
      EXPECT_NEAR(azimuth_power_pattern(shape, x * w, w), expected_power(shape, x * w, w), 1e-12) << x;
  }
  // Uniform array: first null at u = 1, first side lobe -13.26 dB at u = 1.4303.
  const double per_u = (w / 2) / 0.442946470689452;
  EXPECT_NEAR(azimuth_power_pattern(AzimuthPattern::Sinc2, 1.0 * per_u, w), 0.0, 1e-15);
  EXPECT_NEAR(10 * std::log10(azimuth_power_pattern(AzimuthPattern::Sinc2, 1.430297 * per_u, w)), -13.2614, 1e-3);
  // Hann: first null at u = 2, first side lobe -31.47 dB at u = 2.3619.
  const double per_u_hann = (w / 2) / 0.720291290060134;
  EXPECT_NEAR(azimuth_power_pattern(AzimuthPattern::Hann, 2.0 * per_u_hann, w), 0.0, 1e-15);
  EXPECT_NEAR(10 * std::log10(azimuth_power_pattern(AzimuthPattern::Hann, 2.361935 * per_u_hann, w)), -31.467, 1e-2);
}

// A small box (1 cm) 3 m out in the horizontal plane at beam `target`'s
// bearing: only that beam's ray column hits it.
struct PointTarget {
  SonarDescription d;
  int target = 0;

  IntensityImage render(const SonarDescription& s) const {
    const double theta = beam_azimuth_rad(s, target);
    const V3d c(3.0 * std::cos(theta), 3.0 * std::sin(theta), 0.0);
    Scene scene;
    scene.meshes.push_back(test::box(c - V3d(0.005, 0.005, 0.005), c + V3d(0.005, 0.005, 0.005)));
    FrameRenderer renderer(scene, s, FrameOutputs{});
    FrameBuffers b;
    renderer.render(test::pose_at(V3d(0, 0, 0), 0.0), b);
    return b.intensity;
  }
};

SonarDescription target_sonar() {
  SonarDescription d;
  d.beams = 64;
  d.azimuth_aperture_deg = 19.2;  // 0.3 deg beams
  d.elevation_aperture_deg = 4.0;
  d.rays_per_beam = 32;
  d.range_bins = 200;
  d.range_min_m = 2.0;
  d.range_max_m = 4.0;
  d.intensity_mode = IntensityMode::Normalized;
  d.elevation_scheme = ElevationScheme::Footprint;
  d.noise.model = NoiseModel::None;
  d.max_intensity = 1e30;
  return d;
}

// Beam b's echo of a point target in column t alone, from the closed form:
// B(theta_t - theta_b) w_t / N_b times the target column's echo, N_b =
// sum_j B(theta_j - theta_b) w_j over the columns whose B is at least the floor.
void expect_pattern_across_beams(const PointTarget& p, const SonarDescription& on) {
  const IntensityImage off = p.render(p.d), lit = p.render(on);
  const int t = p.target, nb = p.d.beams;
  const double width = on.azimuth_beam_width_deg > 0 ? on.azimuth_beam_width_deg * kRad
                                                     : on.azimuth_aperture_deg * kRad / nb;
  const double floor = std::pow(10.0, -on.azimuth_sidelobe_floor_db / 10);
  const auto B = [&](int b, int j) {
    const double v = expected_power(on.azimuth_pattern, beam_azimuth_rad(on, j) - beam_azimuth_rad(on, b), width);
    return v >= floor ? v : 0.0;
  };
  int target_rows = 0;
  for (int r = 0; r < off.rows; ++r) {
    for (int b = 0; b < nb; ++b)
      if (b != t) ASSERT_EQ(off.at(r, b), 0.0f) << "the target lies in column " << t << " alone";
    if (off.at(r, t) == 0.0f) continue;
    ++target_rows;
    for (int b = 0; b < nb; ++b) {
      double norm = 0.0;
      for (int j = 0; j < nb; ++j) norm += B(b, j) * beam_width_rad(on, j);
      const double expected = B(b, t) * beam_width_rad(on, t) / norm * off.at(r, t);
      EXPECT_NEAR(lit.at(r, b), expected, 1e-5 * off.at(r, t) + 1e-6 * expected) << "row " << r << " beam " << b;
    }
  }
  EXPECT_GT(target_rows, 0);
}

TEST(AzimuthPattern, PointTargetSpreadsAsThePatternAcrossEqualBeams) {
  PointTarget p{target_sonar(), 30};
  for (AzimuthPattern shape : {AzimuthPattern::Sinc2, AzimuthPattern::Hann}) {
    for (double width : {0.6, 1.2}) {  // the -3 dB points 1 and 2 beams out
      SonarDescription on = p.d;
      on.azimuth_pattern = shape;
      on.azimuth_beam_width_deg = width;
      validate(on, "test");
      expect_pattern_across_beams(p, on);
      // Half power at +-W/2, whatever the width: beams 30 +- W / 0.6.
      const IntensityImage lit = p.render(on);
      const int half = static_cast<int>(std::lround(width / 0.6));
      for (int r = 0; r < lit.rows; ++r) {
        if (lit.at(r, 30) == 0.0f) continue;
        EXPECT_NEAR(lit.at(r, 30 - half) / lit.at(r, 30), 0.5, 2e-3) << width;  // the edges' N_b differ by < 0.2 %
        EXPECT_NEAR(lit.at(r, 30 + half) / lit.at(r, 30), 0.5, 2e-3) << width;
      }
    }
  }
}

TEST(AzimuthPattern, PointTargetSpreadsAsThePatternAcrossUnequalBeams) {
  // Bearings about a target at 0 deg: beams at the half-power points of a
  // 1 deg beam (+-0.5 deg), at the uniform array's first side lobe
  // (1.4303 / 0.4429 * 0.5 = 1.6146 deg: -13.26 dB) and at its first null
  // (1.1288 deg), with unequal spacings elsewhere.
  const double lobe = 1.430297 / 0.442946470689452 * 0.5, null = 1.0 / 0.442946470689452 * 0.5;
  SonarDescription d = target_sonar();
  d.beam_bearings_deg = {-7.0, -5.2, -3.0, -2.3, -lobe, -null, -0.5, 0.0, 0.5, 0.8, null, lobe, 2.1, 3.3, 6.0, 8.9};
  d.beams = static_cast<int>(d.beam_bearings_deg.size());
  validate(d, "test");
  PointTarget p{d, 7};
  SonarDescription on = d;
  on.azimuth_pattern = AzimuthPattern::Sinc2;
  on.azimuth_beam_width_deg = 1.0;
  on.azimuth_sidelobe_floor_db = 30.0;
  expect_pattern_across_beams(p, on);

  // The levels: K[b][t] = B(theta_t - theta_b) w_t / N_b, so K[b][t] N_b / w_t
  // is B itself: -3 dB at +-W/2 and -13.26 dB at the first side lobe; and
  // the image's beams are K[b][t] times the target's echo.
  const AzimuthKernel k(on);
  const IntensityImage off = p.render(d), lit = p.render(on);
  for (int r = 0; r < lit.rows; ++r) {
    if (off.at(r, 7) == 0.0f) continue;
    for (int b = 0; b < d.beams; ++b) EXPECT_NEAR(lit.at(r, b), k.weight(b, 7 - b) * off.at(r, 7), 1e-6 * off.at(r, 7));
    EXPECT_EQ(lit.at(r, 5), 0.0f);  // the first nulls: under any floor
    EXPECT_EQ(lit.at(r, 10), 0.0f);
  }
  // K[b][t] / w_t = B / N_b; with N_b from the closed form, B itself.
  const double width = 1.0 * kRad, floor = 1e-3;
  for (auto [b, B] : {std::pair<int, double>{6, 0.5}, {8, 0.5}, {4, 0.0471904}, {11, 0.0471904}}) {
    double norm = 0.0;
    for (int j = 0; j < d.beams; ++j) {
      const double v = expected_power(AzimuthPattern::Sinc2, beam_azimuth_rad(d, j) - beam_azimuth_rad(d, b), width);
      if (v >= floor) norm += v * beam_width_rad(d, j);
    }
    EXPECT_NEAR(k.weight(b, 7 - b) / beam_width_rad(d, 7) * norm, B, 1e-6) << "beam " << b;
  }
}

TEST(AzimuthPattern, UniformSceneKeepsItsBrightness) {
  SonarDescription d = target_sonar();
  d.azimuth_pattern = AzimuthPattern::Sinc2;
  d.azimuth_beam_width_deg = 0.9;
  const AzimuthKernel k(d);
  IntensityImage im;
  im.rows = 3;
  im.cols = d.beams;
  im.values.assign(static_cast<std::size_t>(im.rows) * im.cols, 7.0f);
  std::vector<float> scratch;
  k.apply(im, scratch);
  for (float v : im.values) EXPECT_NEAR(v, 7.0f, 7e-6f);
}

TEST(AzimuthPattern, OffChangesNothing) {
  PointTarget p{target_sonar(), 21};
  SonarDescription other = p.d;
  other.azimuth_beam_width_deg = 2.0;  // fields of an unused pattern
  other.azimuth_sidelobe_floor_db = 10.0;
  EXPECT_TRUE(AzimuthKernel(other).empty());
  EXPECT_EQ(p.render(p.d).values, p.render(other).values);
  // An image that a pattern would change stays bit for bit as it is.
  IntensityImage im = p.render(p.d);
  const std::vector<float> before = im.values;
  std::vector<float> scratch;
  AzimuthKernel(p.d).apply(im, scratch);
  EXPECT_EQ(im.values, before);
  EXPECT_TRUE(scratch.empty());
}

TEST(AzimuthPattern, PaperNoiseKeepsTheWaterColumnWhereOnlySideLobesReach) {
  // A pixel whose own column had no echo keeps the water column's Gaussian,
  // plus what leaked into it; a pixel with an echo takes the Rayleigh model.
  SonarDescription d;
  d.beams = 4;
  d.range_bins = 2;
  IntensityImage zero, leaked;
  zero.rows = leaked.rows = 2;
  zero.cols = leaked.cols = 4;
  zero.values.assign(8, 0.0f);
  leaked.values = {0.0f, 3.5f, 0.25f, 120.0f, 0.0f, 0.0f, 7.0f, 0.0f};
  const std::vector<std::uint8_t> no_echo = {1, 1, 1, 0, 1, 1, 0, 1};
  FinalImage water, out, plain;
  apply_noise(zero, d, 4, water);
  apply_noise(leaked, d, 4, out, &no_echo);
  apply_noise(leaked, d, 4, plain);  // without the mask: any echo is Rayleigh
  for (std::size_t i = 0; i < 8; ++i) {
    if (no_echo[i])
      EXPECT_EQ(out.values[i], std::min(std::max(water.values[i] + leaked.values[i], 0.0f), 255.0f)) << i;
    else
      EXPECT_EQ(out.values[i], plain.values[i]) << i;
  }
}

TEST(AzimuthPattern, SpeckleTakesThePatternsAmplitude) {
  SonarDescription d = target_sonar();
  d.noise.model = NoiseModel::Speckle;
  d.azimuth_pattern = AzimuthPattern::Sinc2;
  d.azimuth_beam_width_deg = 0.9;
  const SpeckleModel model(d);
  const AzimuthKernel k(d);
  for (int b : {0, 20, 63}) {
    const std::vector<float>& h = model.beam_kernel(b);
    ASSERT_EQ(static_cast<int>(h.size()), 2 * k.radius() + 1);
    double energy = 0.0;
    for (int o = -k.radius(); o <= k.radius(); ++o) {
      const float a = h[static_cast<std::size_t>(o + k.radius())];
      EXPECT_NEAR(a * a, k.weight(b, o), 1e-7);  // mean power: the intensity kernel
      energy += a * a;
      // Signed: the side lobes alternate in sign (sinc's second lobe is negative).
      const double offset = beam_azimuth_rad(d, b + o) - beam_azimuth_rad(d, b);
      if (b + o >= 0 && b + o < d.beams && k.weight(b, o) > 0)
        EXPECT_EQ(a < 0, azimuth_amplitude_pattern(AzimuthPattern::Sinc2, offset, 0.9 * kRad) < 0);
    }
    EXPECT_NEAR(energy, 1.0, 1e-5);
  }
  // A second width for the speckle is refused.
  d.noise.beam_width_deg = 0.6;
  EXPECT_THROW(validate(d, "test"), InputError);
}

// Pearson correlation of two frames' values.
double frame_correlation(const std::vector<float>& a, const std::vector<float>& b) {
  double sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0;
  const double n = static_cast<double>(a.size());
  for (std::size_t i = 0; i < a.size(); ++i)
    sa += a[i], sb += b[i], saa += double(a[i]) * a[i], sbb += double(b[i]) * b[i], sab += double(a[i]) * b[i];
  return (sab / n - sa / n * sb / n) / std::sqrt((saa / n - sa / n * sa / n) * (sbb / n - sb / n * sb / n));
}

std::vector<float> empty_frame(const SonarDescription& d, std::int64_t frame) {
  Scene scene;
  FrameRenderer renderer(scene, d, FrameOutputs{});
  FrameBuffers b;
  renderer.render(test::pose_at(V3d(0, 0, 0), 0.0, 0.0, frame), b);
  return b.final_image.values;
}

TEST(WaterColumn, PaperNoiseCorrelatesBetweenFramesAsSet) {
  // 512 x 96 independent Gaussians per frame: the sample correlation's std is
  // (1 - c^2) / sqrt(n) < 0.005; the marginal stays Gaussian(35, 8).
  SonarDescription d;
  d.rays_per_beam = 8;
  for (double c : {0.0, 0.3, 0.5, 0.9}) {
    d.noise.frame_correlation = c;
    const std::vector<float> f1 = empty_frame(d, 1), f2 = empty_frame(d, 2), f7 = empty_frame(d, 7);
    EXPECT_NEAR(frame_correlation(f1, f2), c, 0.02) << c;
    EXPECT_NEAR(frame_correlation(f1, f7), c, 0.02) << c;  // any two frames: frozen part + fresh part
    double mean = 0, sq = 0;
    for (float v : f2) mean += v, sq += double(v) * v;
    mean /= f2.size();
    EXPECT_NEAR(mean, 35.0, 0.15);
    EXPECT_NEAR(std::sqrt(sq / f2.size() - mean * mean), 8.0, 0.1);
  }
  d.noise.frame_correlation = 1.0;
  EXPECT_EQ(empty_frame(d, 1), empty_frame(d, 2));  // all frozen
}

TEST(WaterColumn, ReceiverNoisePowerCorrelatesBetweenFramesAsSet) {
  // An empty scene under the speckle model: the receiver noise alone,
  // circular Gaussian of power N through the point-spread function (unit
  // energy: power N, Exp distributed). Frozen and fresh parts with complex
  // correlation sqrt(c): the powers correlate by |sqrt(c)|^2 = c.
  SonarDescription d;
  d.rays_per_beam = 8;
  d.noise.model = NoiseModel::Speckle;
  d.noise.receiver_noise = 2.0;
  d.max_intensity = 1e6;  // no clamp
  for (double c : {0.0, 0.5, 0.8}) {
    d.noise.frame_correlation = c;
    const std::vector<float> f1 = empty_frame(d, 1), f2 = empty_frame(d, 2);
    // The point-spread function correlates neighbours (about 2 x 3 pixels
    // per independent sample): the estimate's std is under 0.01.
    EXPECT_NEAR(frame_correlation(f1, f2), c, 0.04) << c;
    double mean = 0;
    for (float v : f2) mean += v;
    EXPECT_NEAR(mean / f2.size(), 2.0, 0.05);
  }
}

}  // namespace
}  // namespace sonar
