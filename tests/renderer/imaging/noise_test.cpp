// Noise statistics against the distributions' closed forms (paper II.C).
#include "imaging/noise.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>

#include "imaging/noise_math.h"

namespace sonar {
namespace {

constexpr double kPi = 3.14159265358979323846;

IntensityImage constant_image(float value, int rows = 512, int cols = 96) {
  IntensityImage im;
  im.rows = rows;
  im.cols = cols;
  im.values.assign(static_cast<std::size_t>(rows) * cols, value);
  return im;
}

SonarDescription unclamped() {
  SonarDescription d;
  d.max_intensity = 1e6;  // keep the tails: the statistics below are of the unclamped draws
  return d;
}

double mean(const std::vector<float>& v) { return std::accumulate(v.begin(), v.end(), 0.0) / v.size(); }
double stddev(const std::vector<float>& v) {
  const double m = mean(v);
  double s = 0;
  for (float x : v) s += (x - m) * (x - m);
  return std::sqrt(s / (v.size() - 1));
}

TEST(Noise, EmptyPixelsAreGaussian) {
  const SonarDescription d = unclamped();
  FinalImage out;
  apply_noise(constant_image(0.0f), d, 7, out);
  const std::size_t n = out.values.size();
  // Standard errors for n = 49152: mean 8/sqrt(n) = 0.036, std 8/sqrt(2n) = 0.026.
  EXPECT_NEAR(mean(out.values), 35.0, 0.15);
  EXPECT_NEAR(stddev(out.values), 8.0, 0.12);
  // Shape: a normal has 68.27 % within one sigma (a uniform of the same std has 57.7 %).
  const double within = std::count_if(out.values.begin(), out.values.end(),
                                      [](float x) { return std::fabs(x - 35.0) < 8.0; }) / double(n);
  EXPECT_NEAR(within, 0.6827, 0.01);
}

TEST(Noise, ObjectPixelsAreRayleighWithItsPeakAt70) {
  const SonarDescription d = unclamped();
  const float intensity = 10.0f;
  FinalImage out;
  apply_noise(constant_image(intensity), d, 3, out);
  std::vector<float> r(out.values.size());
  for (std::size_t i = 0; i < r.size(); ++i) r[i] = out.values[i] - intensity - 50.0f;  // the Rayleigh part
  EXPECT_GE(*std::min_element(r.begin(), r.end()), 0.0f);
  // Rayleigh(sigma = 70 - 50 = 20): mean sigma*sqrt(pi/2), and the maximum
  // likelihood sigma sqrt(mean(x^2)/2) is the mode.
  const double sigma = 20.0;
  EXPECT_NEAR(mean(r), sigma * std::sqrt(kPi / 2), 0.3);
  double m2 = 0;
  for (float x : r) m2 += double(x) * x;
  const double mode = std::sqrt(m2 / r.size() / 2);
  EXPECT_NEAR(50.0 + mode, 70.0, 0.2);
  // CDF at the mode: 1 - exp(-1/2).
  const double below = std::count_if(r.begin(), r.end(), [&](float x) { return x < sigma; }) / double(r.size());
  EXPECT_NEAR(below, 1 - std::exp(-0.5), 0.01);
}

TEST(Noise, MultiplyCombineScalesTheIntensity) {
  SonarDescription d = unclamped();
  d.noise.combine = NoiseCombine::Multiply;
  FinalImage out;
  apply_noise(constant_image(100.0f), d, 1, out);
  // pixel = I (50 + R) / 70: mean I (50 + 20 sqrt(pi/2)) / 70.
  EXPECT_NEAR(mean(out.values), 100.0 * (50 + 20 * std::sqrt(kPi / 2)) / 70, 0.5);
  EXPECT_GE(*std::min_element(out.values.begin(), out.values.end()), 100.0f * 50 / 70 - 1e-3f);
}

TEST(Noise, NoneClampsAndQuantises) {
  SonarDescription d;
  d.noise.model = NoiseModel::None;
  IntensityImage im = constant_image(0.0f, 1, 6);
  im.values = {0.0f, 127.4f, 254.6f, 1e30f, std::numeric_limits<float>::infinity(),
               std::numeric_limits<float>::quiet_NaN()};
  FinalImage out;
  apply_noise(im, d, 0, out);
  const std::vector<std::uint8_t> expected = {0, 127, 255, 255, 255, 0};
  EXPECT_EQ(out.pixels, expected);
  EXPECT_FLOAT_EQ(out.values[3], 255.0f);
  for (float v : out.values) EXPECT_TRUE(std::isfinite(v));
}

TEST(Noise, MaxIntensityScalesToEightBits) {
  SonarDescription d;
  d.noise.model = NoiseModel::None;
  d.max_intensity = 1000.0;
  IntensityImage im = constant_image(500.0f, 1, 1);
  FinalImage out;
  apply_noise(im, d, 0, out);
  EXPECT_EQ(out.pixels[0], 128);  // round(500 * 255 / 1000) = round(127.5)
}

TEST(Noise, NeighbouringPixelsAreUncorrelated) {
  const SonarDescription d = unclamped();
  FinalImage out;
  apply_noise(constant_image(0.0f), d, 11, out);
  const double m = mean(out.values), s = stddev(out.values);
  for (std::size_t lag : {std::size_t{1}, std::size_t{96}}) {  // along a row, and down a column
    double c = 0;
    for (std::size_t i = 0; i + lag < out.values.size(); ++i) c += (out.values[i] - m) * (out.values[i + lag] - m);
    c /= (out.values.size() - lag) * s * s;
    EXPECT_NEAR(c, 0.0, 0.02) << "lag " << lag;  // 4.4 standard errors (1/sqrt(n) = 0.0045)
  }
}

TEST(Noise, SeededByFrameAndSeed) {
  SonarDescription d;
  FinalImage a, b, c, e;
  const IntensityImage im = constant_image(0.0f, 64, 64);
  apply_noise(im, d, 5, a);
  apply_noise(im, d, 5, b);
  apply_noise(im, d, 6, c);
  d.seed = 2;
  apply_noise(im, d, 5, e);
  EXPECT_EQ(a.pixels, b.pixels);
  EXPECT_NE(a.pixels, c.pixels);
  EXPECT_NE(a.pixels, e.pixels);
}

// The generator as documented (SplitMix64's finaliser, counter-based), one
// pixel at a time in plain scalar code. apply_noise draws in vectorised
// blocks, through an AVX-512 or AVX2 clone where the CPU has one: this pins
// its bytes to the definition, whatever clone the machine running the test
// selects (a fused multiply-add creeping into one would change them).
std::uint64_t splitmix(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

TEST(Noise, EveryPixelIsTheDocumentedDrawBitForBit) {
  IntensityImage im = constant_image(0.0f, 37, 29);  // not a multiple of any block or vector width
  for (std::size_t i = 0; i < im.values.size(); ++i)
    if (i % 3 != 0) im.values[i] = static_cast<float>((i * 7919) % 400) * 0.75f;  // 0 .. 299, some above 255
  for (const NoiseCombine combine : {NoiseCombine::Add, NoiseCombine::Multiply}) {
    SonarDescription d;
    d.seed = 12345;
    d.noise.combine = combine;
    const std::int64_t frame = 77;
    FinalImage out;
    apply_noise(im, d, frame, out);
    const std::uint64_t key = splitmix(splitmix(d.seed) ^ static_cast<std::uint64_t>(frame));
    const float top = static_cast<float>(d.max_intensity);
    const float sigma = static_cast<float>(d.noise.rayleigh_mode - d.noise.rayleigh_offset);
    const float offset = static_cast<float>(d.noise.rayleigh_offset);
    const float per_mode = 1.0f / (offset + sigma);
    std::size_t differing = 0;
    for (std::size_t i = 0; i < im.values.size(); ++i) {
      volatile std::uint64_t h = splitmix(key + 0x9E3779B97F4A7C15ull * (i + 1));  // keeps this loop scalar
      const float a = (static_cast<float>(static_cast<std::int32_t>(h >> 40)) + 0.5f) / 16777216.0f;
      const float b = (static_cast<float>(static_cast<std::int32_t>((h >> 8) & 0xFFFFFFu)) + 0.5f) / 16777216.0f;
      const float r = std::sqrt(-2.0f * noise_math::log_positive(a));
      const float v = im.values[i];
      float x = v == 0.0f ? static_cast<float>(d.noise.gaussian_mean) +
                                static_cast<float>(d.noise.gaussian_std) * (r * noise_math::cos_two_pi(b))
              : combine == NoiseCombine::Add ? v + offset + sigma * r
                                             : v * ((offset + sigma * r) * per_mode);
      x = std::min(std::max(x, 0.0f), top);
      const auto byte = static_cast<std::uint8_t>(x * static_cast<float>(255.0 / d.max_intensity) + 0.5f);
      differing += out.values[i] != x || out.pixels[i] != byte;
    }
    EXPECT_EQ(differing, 0u) << "of " << im.values.size() << " pixels";
  }
}

}  // namespace
}  // namespace sonar
