// The frozen speckle model against its closed forms: Rayleigh moments, the
// point-spread function's correlation lengths, frames of a sonar at rest and
// moving over a cast seabed.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <limits>
#include <vector>

#include "acquisition/ray_caster.h"
#include "imaging/image_formation.h"
#include "imaging/noise.h"
#include "imaging/speckle.h"
#include "support/analytic_scene.h"

namespace sonar {
namespace {

constexpr double kPi = 3.14159265358979323846;

SonarDescription speckle_sonar(int rows, int beams) {
  SonarDescription d;
  d.beams = beams;
  d.range_bins = rows;
  d.range_min_m = 0.0;
  d.range_max_m = rows * 0.01;  // 1 cm bins
  d.azimuth_aperture_deg = beams * 0.25;
  d.noise.model = NoiseModel::Speckle;
  return d;
}

// An image of constant intensity whose pixels' world points are two lattice
// steps apart along x and y (independent scatterers), at assorted positions
// inside their lattice cells.
void independent_anchors(const SpeckleModel& model, int rows, int cols, SpeckleBuffers& buf) {
  const double s = model.spacing_m();
  buf.anchor.resize(static_cast<std::size_t>(rows) * cols);
  buf.anchored.assign(buf.anchor.size(), 1);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c)
      buf.anchor[static_cast<std::size_t>(r) * cols + c] =
          Imath::V3d((2 * r + 0.13 * (c % 7)) * s, (2 * c + 0.29 * (r % 5)) * s, 0.61 * s * ((r + c) % 3));
}

IntensityImage constant(int rows, int cols, float v) {
  IntensityImage im;
  im.rows = rows;
  im.cols = cols;
  im.values.assign(static_cast<std::size_t>(rows) * cols, v);
  return im;
}

// Pearson correlation of x[i] and x[i + lag] over the pairs inside `margin`.
template <class F>
double lag_correlation(int rows, int cols, int dr, int dc, int margin, F value) {
  double sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0, n = 0;
  for (int r = margin; r + dr < rows - margin; ++r)
    for (int c = margin; c + dc < cols - margin; ++c) {
      const double a = value(r, c), b = value(r + dr, c + dc);
      sa += a, sb += b, saa += a * a, sbb += b * b, sab += a * b, n += 1;
    }
  const double cov = sab / n - sa / n * sb / n;
  return cov / std::sqrt((saa / n - sa / n * sa / n) * (sbb / n - sb / n * sb / n));
}

// Correlation coefficient of two Rayleigh amplitudes whose complex fields
// correlate with modulus mu: (pi/4) (2F1(-1/2, -1/2; 1; mu^2) - 1) / (1 - pi/4).
double amplitude_correlation(double mu) {
  double term = 1.0, sum = 1.0;
  const double x = mu * mu;
  for (int n = 0; n < 200; ++n) {
    term *= (n - 0.5) * (n - 0.5) / ((n + 1.0) * (n + 1.0)) * x;
    sum += term;
  }
  return (kPi / 4) * (sum - 1.0) / (1.0 - kPi / 4);
}

TEST(Speckle, ScattererFieldIsAUnitCircularGaussian) {
  // |g|^2 is Exp(1) at any point of a lattice cell: mean 1, variance 1; the
  // real and imaginary parts are uncorrelated, each of variance 1/2.
  double p = 0, p2 = 0, re2 = 0, reim = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const Imath::V3d x(0.37 * i + 0.011 * (i % 13), 0.53 * (i % 101), 0.29 * (i % 7));
    const std::complex<float> g = scatterer_field(7, x, 0.1);
    p += std::norm(g), p2 += std::norm(g) * std::norm(g), re2 += g.real() * g.real(), reim += g.real() * g.imag();
  }
  EXPECT_NEAR(p / n, 1.0, 0.01);
  EXPECT_NEAR(p2 / n - (p / n) * (p / n), 1.0, 0.03);
  EXPECT_NEAR(re2 / n, 0.5, 0.006);
  EXPECT_NEAR(reim / n, 0.0, 0.006);
  // Frozen: a function of (seed, position) alone.
  EXPECT_EQ(scatterer_field(7, Imath::V3d(1.23, -4.5, 0.6), 0.1), scatterer_field(7, Imath::V3d(1.23, -4.5, 0.6), 0.1));
  EXPECT_NE(scatterer_field(7, Imath::V3d(1.23, -4.5, 0.6), 0.1), scatterer_field(8, Imath::V3d(1.23, -4.5, 0.6), 0.1));
}

TEST(Speckle, RayleighAmplitudeMomentsOnAConstantEcho) {
  const int rows = 300, cols = 200;
  const SonarDescription d = speckle_sonar(rows, cols);
  const SpeckleModel model(d);
  SpeckleBuffers buf;
  independent_anchors(model, rows, cols, buf);
  const float intensity = 100.0f;
  model.echo_field(constant(rows, cols, intensity), 0, buf);
  double a = 0, a2 = 0, n = 0;
  for (int r = 5; r < rows - 5; ++r)
    for (int c = 5; c < cols - 5; ++c) {
      const double amp = std::abs(buf.field[static_cast<std::size_t>(r) * cols + c]);
      a += amp, a2 += amp * amp, n += 1;
    }
  const double mean = a / n, power = a2 / n;
  EXPECT_NEAR(power / intensity, 1.0, 0.02);                        // E|U|^2 = I
  EXPECT_NEAR(mean / std::sqrt(intensity), std::sqrt(kPi) / 2, 0.01);  // Rayleigh mean
  EXPECT_NEAR(std::sqrt(power - mean * mean) / mean, std::sqrt(4 / kPi - 1), 0.01);  // 0.523
}

TEST(Speckle, ASaturatingEchoSpreadsAsTheKernelsOuterProduct) {
  // One pixel of intensity +inf among zeros, no receiver noise: its field
  // is sqrt(intensity.max), real, and the point-spread function spreads it
  // to pixel (r, c) as range tap (r0 - r) times beam c's tap (c0 - c); the
  // other pixels stay 0. Wide kernels (5 bins, 4 beams) and an odd number
  // of rows and beams reach the passes' blocks and tails.
  const int rows = 41, cols = 37, r0 = 20, c0 = 17;
  SonarDescription d = speckle_sonar(rows, cols);
  d.noise.range_resolution_m = 0.05;
  d.noise.beam_width_deg = 1.0;
  d.max_intensity = 255.0;
  const SpeckleModel model(d);
  SpeckleBuffers buf;
  independent_anchors(model, rows, cols, buf);
  IntensityImage image = constant(rows, cols, 0.0f);
  image.values[static_cast<std::size_t>(r0) * cols + c0] = std::numeric_limits<float>::infinity();
  model.echo_field(image, 0, buf);
  const int kr = static_cast<int>(model.range_kernel().size() / 2);
  const int kb = static_cast<int>(model.beam_kernel(0).size() / 2);
  ASSERT_GE(kr, 3);
  ASSERT_GE(kb, 3);
  const double top = std::sqrt(255.0);
  int spread = 0;
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      const std::complex<float> u = buf.field[static_cast<std::size_t>(r) * cols + c];
      const bool reached = std::abs(r0 - r) <= kr && std::abs(c0 - c) <= kb;
      const double expected =
          reached ? top * model.range_kernel()[static_cast<std::size_t>(r0 - r + kr)] *
                        model.beam_kernel(c)[static_cast<std::size_t>(c0 - c + kb)]
                  : 0.0;
      EXPECT_NEAR(u.real(), expected, 1e-6 * top) << r << ", " << c;
      EXPECT_EQ(u.imag(), 0.0f) << r << ", " << c;
      spread += u.real() != 0.0f;
    }
  EXPECT_EQ(spread, (2 * kr + 1) * (2 * kb + 1));
}

TEST(Speckle, LooksDivideThePowersStdOverMeanBySqrtOfTheirNumber) {
  // L independent looks of Rayleigh speckle, their powers averaged: the
  // power is Gamma(L) (mean I, std / mean 1 / sqrt(L)); a fractional L keeps
  // the mean and that std / mean. Sample size: 290 x 190 pixels whose
  // powers correlate with their neighbours at 0.25 (the default point-spread
  // function: one bin, one beam), about 40 000 independent values; the
  // sample std / mean of a Gamma(L) power then has a relative standard error
  // of sqrt((2 + 6 / L) / 4 / 40 000) <= 0.7 %, so 3 % is more than 4 of them.
  const int rows = 300, cols = 200;
  SonarDescription d = speckle_sonar(rows, cols);
  const float intensity = 50.0f;
  for (double looks : {1.0, 1.5, 2.0, 4.0, 10.0}) {
    d.noise.looks = looks;
    const SpeckleModel model(d);
    double w = 0.0, w2 = 0.0;
    for (double x : model.look_weights()) w += x, w2 += x * x;
    EXPECT_EQ(model.look_weights().size(), static_cast<std::size_t>(std::ceil(looks)));
    EXPECT_NEAR(w, 1.0, 1e-12);
    EXPECT_NEAR(w2, 1.0 / looks, 1e-12);
    SpeckleBuffers buf;
    independent_anchors(model, rows, cols, buf);
    model.echo_power(constant(rows, cols, intensity), 0, buf);
    double p = 0, p2 = 0, a = 0, n = 0;
    for (int r = 5; r < rows - 5; ++r)
      for (int c = 5; c < cols - 5; ++c) {
        const double x = buf.power[static_cast<std::size_t>(r) * cols + c];
        p += x, p2 += x * x, a += std::sqrt(x), n += 1;
      }
    const double mean = p / n, std_over_mean = std::sqrt(p2 / n - mean * mean) / mean;
    EXPECT_NEAR(mean / intensity, 1.0, 0.02) << looks << " looks";
    EXPECT_NEAR(std_over_mean * std::sqrt(looks), 1.0, 0.03) << looks << " looks";
    if (looks == 2.0) {
      // The amplitude of a Gamma(2) power: E sqrt(x) = Gamma(2.5) / sqrt(2) sqrt(I),
      // std / mean = sqrt(2 / (Gamma(2.5)^2) - 1) = 0.363.
      const double amplitude_mean = a / n / std::sqrt(mean);
      EXPECT_NEAR(amplitude_mean, 0.75 * std::sqrt(kPi) / std::sqrt(2.0), 0.01);
    }
  }
  // One look is the single field's power, bit for bit.
  d.noise.looks = 1.0;
  const SpeckleModel model(d);
  SpeckleBuffers buf;
  independent_anchors(model, rows, cols, buf);
  model.echo_field(constant(rows, cols, intensity), 3, buf);
  const std::vector<std::complex<float>> field = buf.field;
  model.echo_power(constant(rows, cols, intensity), 3, buf);
  for (std::size_t i = 0; i < field.size(); ++i) ASSERT_EQ(buf.power[i], std::norm(field[i])) << i;
}

TEST(Speckle, CorrelationLengthsFollowTheResolutionAndBeamWidth) {
  // Gaussian point-spread function of intensity FWHM W: the complex field
  // correlates at lag d as 2^-(d/W)^2, the power as its square, the
  // amplitude as amplitude_correlation of it.
  const int rows = 400, cols = 240;
  SonarDescription d = speckle_sonar(rows, cols);
  const double bin = 0.01, beam = 0.25;  // metres, degrees
  d.noise.range_resolution_m = 2.0 * bin;
  d.noise.beam_width_deg = 3.0 * beam;
  const SpeckleModel model(d);
  SpeckleBuffers buf;
  independent_anchors(model, rows, cols, buf);
  model.echo_field(constant(rows, cols, 1.0f), 0, buf);
  const auto power = [&](int r, int c) { return std::norm(buf.field[static_cast<std::size_t>(r) * cols + c]); };
  const auto amplitude = [&](int r, int c) { return std::abs(buf.field[static_cast<std::size_t>(r) * cols + c]); };
  const double mu_range = std::pow(2.0, -0.25), mu_beam = std::pow(2.0, -1.0 / 9.0);
  EXPECT_NEAR(lag_correlation(rows, cols, 1, 0, 10, power), mu_range * mu_range, 0.02);
  EXPECT_NEAR(lag_correlation(rows, cols, 0, 1, 10, power), mu_beam * mu_beam, 0.02);
  EXPECT_NEAR(lag_correlation(rows, cols, 1, 0, 10, amplitude), amplitude_correlation(mu_range), 0.02);
  EXPECT_NEAR(lag_correlation(rows, cols, 0, 1, 10, amplitude), amplitude_correlation(mu_beam), 0.02);
  EXPECT_NEAR(lag_correlation(rows, cols, 2, 0, 10, power), std::pow(mu_range, 8), 0.02);
  // Far apart: independent.
  EXPECT_NEAR(lag_correlation(rows, cols, 8, 0, 10, power), 0.0, 0.02);
}

TEST(Speckle, UnequalBeamsCorrelateByTheirAngles) {
  // The beam kernel takes the beams' own azimuths: with the default width
  // (the mean spacing) its taps fall as exp(-x^2 / (2 s^2)) in angle.
  SonarDescription d = speckle_sonar(10, 9);
  d.noise.beam_width_deg = 1.0;
  const SpeckleModel model(d);
  const std::vector<float>& h = model.beam_kernel(4);
  const double s = 1.0 * kPi / 180 / (2 * std::sqrt(std::log(2.0)));
  const double x = 0.25 * kPi / 180;
  const int mid = static_cast<int>(h.size() / 2);
  EXPECT_NEAR(h[mid + 1] / h[mid], std::exp(-x * x / (2 * s * s)), 1e-5);
  double energy = 0;
  for (float t : h) energy += t * t;
  EXPECT_NEAR(energy, 1.0, 1e-5);
}

// Casting a flat seabed from a pose: the speckle of the frame, its power
// over the mean intensity (the brightness's trend along range taken out).
struct SeabedRun {
  SonarDescription d;
  Scene scene;
  RayPattern pattern;
  RayCaster* caster = nullptr;

  std::vector<float> frame(const Pose& pose, std::vector<float>* intensity = nullptr) const {
    RayLayers layers;
    caster->cast(pose, pattern, layers_needed(d), layers);
    IntensityImage im;
    form_image(pattern, layers, d, im);
    if (intensity) *intensity = im.values;
    FinalImage out;
    SpeckleBuffers buf;
    SpeckleModel(d).apply(im, pattern, layers, pose, out, buf);
    for (std::size_t i = 0; i < out.values.size(); ++i) out.values[i] = im.values[i] > 0 ? out.values[i] / im.values[i] : 0.0f;
    return out.values;
  }
};

double correlation(const std::vector<float>& a, const std::vector<float>& b) {
  double sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0, n = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (a[i] == 0.0f || b[i] == 0.0f) continue;
    sa += a[i], sb += b[i], saa += a[i] * a[i], sbb += b[i] * b[i], sab += a[i] * b[i], n += 1;
  }
  return (sab / n - sa * sb / (n * n)) / std::sqrt((saa / n - sa * sa / (n * n)) * (sbb / n - sb * sb / (n * n)));
}

TEST(Speckle, FrozenAtRestDecorrelatingWithMotion) {
  SeabedRun run;
  run.d.beams = 64;
  run.d.azimuth_aperture_deg = 20.0;
  run.d.elevation_aperture_deg = 14.0;
  run.d.rays_per_beam = 64;
  run.d.range_bins = 200;
  run.d.range_min_m = 1.5;
  run.d.range_max_m = 3.5;  // 1 cm bins
  run.d.intensity_mode = IntensityMode::Normalized;
  run.d.gain = 1.0;
  run.d.elevation_scheme = ElevationScheme::Footprint;
  run.d.noise.model = NoiseModel::Speckle;
  run.scene.meshes.push_back(test::quad(Imath::V3d(0, 0, 0), Imath::V3d(1, 0, 0), Imath::V3d(0, 1, 0), 40.0));
  run.pattern = make_ray_pattern(run.d);
  RayCaster caster(run.scene);
  run.caster = &caster;
  const double tilt = 25.0 * kPi / 180;
  const auto at = [&](double forward, std::int64_t frame) {
    return test::pose_at(Imath::V3d(forward, 0, 1.0), tilt, 0.0, frame);
  };

  // At rest, without receiver noise: the same values frame after frame.
  EXPECT_EQ(run.frame(at(0, 1)), run.frame(at(0, 2)));
  // With receiver noise of power N, redrawn each frame: a pixel's speckle
  // x = |u + n|^2 / I with nu = N / I has E x = 1 + nu, E x^2 = 2 (1 + nu)^2
  // and E x1 x2 = 2 + 2 nu + nu^2 between frames at rest; pooled over the
  // pixels, the Pearson correlation follows from the intensities alone.
  std::vector<float> intensity;
  run.frame(at(0, 1), &intensity);
  double mean = 0, count = 0;
  for (float v : intensity)
    if (v > 0) mean += v, count += 1;
  const double noise = 0.05 * mean / count;
  // Over the pixels of at least half the mean intensity (nu <= 0.1), where
  // the pooled estimate is steady.
  const auto bright = [&](std::vector<float> v) {
    for (std::size_t i = 0; i < v.size(); ++i)
      if (!(intensity[i] >= 0.5 * mean / count)) v[i] = 0.0f;
    return v;
  };
  double e1 = 0, e2 = 0, e12 = 0, used = 0;
  for (float v : intensity)
    if (v >= 0.5 * mean / count) {
      const double nu = noise / v;
      e1 += 1 + nu, e2 += 2 * (1 + nu) * (1 + nu), e12 += 2 + 2 * nu + nu * nu, used += 1;
    }
  e1 /= used, e2 /= used, e12 /= used;
  run.d.noise.receiver_noise = noise;
  const double at_rest = correlation(bright(run.frame(at(0, 1))), bright(run.frame(at(0, 2))));
  EXPECT_NEAR(at_rest, (e12 - e1 * e1) / (e2 - e1 * e1), 0.03);
  EXPECT_LT(at_rest, 0.99);
  run.d.noise.receiver_noise = 0.0;

  // Moving forward by a fraction of a range bin (1 cm): the correlation
  // falls steadily; ten bins away the speckle is another draw.
  const std::vector<float> still = run.frame(at(0, 1));
  double previous = 1.0;
  for (double step : {0.001, 0.0025, 0.005, 0.01, 0.02}) {
    const double rho = correlation(still, run.frame(at(step, 2)));
    EXPECT_LT(rho, previous) << "moved " << step << " m";
    previous = rho;
  }
  EXPECT_GT(correlation(still, run.frame(at(0.001, 2))), 0.8);
  EXPECT_LT(correlation(still, run.frame(at(0.01, 2))), 0.8);
  EXPECT_LT(std::abs(correlation(still, run.frame(at(0.1, 2)))), 0.2);
}

TEST(Speckle, GammaEncodesTheBytes) {
  SonarDescription d;
  d.max_intensity = 100.0;
  d.gamma = 0.5;
  FinalImage out;
  out.values = {0.0f, 25.0f, 100.0f, 1.0f};
  encode_pixels(d, out);
  EXPECT_EQ(out.pixels, (std::vector<std::uint8_t>{0, 128, 255, 26}));  // 255 sqrt(v / 100), rounded
}

TEST(Speckle, PaperNoiseRefusesTheSpeckleModel) {
  SonarDescription d;
  d.noise.model = NoiseModel::Speckle;
  FinalImage out;
  EXPECT_THROW(apply_noise(constant(2, 2, 1.0f), d, 0, out), std::invalid_argument);
}

}  // namespace
}  // namespace sonar
