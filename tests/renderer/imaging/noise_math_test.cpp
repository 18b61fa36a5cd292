// The noise draws' logarithm and cosine against the C library, over every
// input the generator can produce: (k + 1/2) 2^-24 for k = 0 .. 2^24 - 1.
#include "imaging/noise_math.h"

#include <gtest/gtest.h>

#include <cmath>

namespace sonar {
namespace {

constexpr double kTwoPi = 6.283185307179586476925286766559;

TEST(NoiseMath, LogarithmOfEveryDrawnUniform) {
  double worst = 0.0;
  for (std::uint32_t k = 0; k < (1u << 24); ++k) {
    const float u = (static_cast<float>(k) + 0.5f) * (1.0f / 16777216.0f);
    const double exact = std::log(static_cast<double>(u));
    const double err = std::fabs(noise_math::log_positive(u) - exact) / std::fabs(exact);
    if (err > worst) worst = err;
  }
  // A few float ulp (2^-24 = 6e-8 relative).
  EXPECT_LT(worst, 3e-7);
}

TEST(NoiseMath, LogarithmAcrossTheFloatRange) {
  // Beyond the draws: every power of two, and values either side of sqrt(2),
  // where the mantissa reduction switches.
  for (int e = -126; e <= 127; ++e) {
    for (float m : {1.0f, 1.41421350f, 1.41421366f, 1.9999999f, 1.2345678f}) {
      const float x = std::ldexp(m, e);
      const double exact = std::log(static_cast<double>(x));
      EXPECT_NEAR(noise_math::log_positive(x), exact, 3e-7 * std::fabs(exact) + 1e-7) << x;
    }
  }
}

TEST(NoiseMath, CosineOfEveryDrawnUniform) {
  double worst = 0.0;
  for (std::uint32_t k = 0; k < (1u << 24); ++k) {
    const float t = (static_cast<float>(k) + 0.5f) * (1.0f / 16777216.0f);
    const double err = std::fabs(noise_math::cos_two_pi(t) - std::cos(kTwoPi * t));
    if (err > worst) worst = err;
  }
  EXPECT_LT(worst, 3e-7);  // absolute: the Gaussian draw is r cos, r < 6
}

TEST(NoiseMath, CosineAtTheQuarterTurns) {
  EXPECT_FLOAT_EQ(noise_math::cos_two_pi(0.0f), 1.0f);
  EXPECT_NEAR(noise_math::cos_two_pi(0.25f), 0.0f, 1e-7f);
  EXPECT_FLOAT_EQ(noise_math::cos_two_pi(0.5f), -1.0f);
  EXPECT_NEAR(noise_math::cos_two_pi(0.75f), 0.0f, 1e-7f);
  EXPECT_FLOAT_EQ(noise_math::cos_two_pi(1.0f), 1.0f);
  // Signs in each quadrant.
  EXPECT_GT(noise_math::cos_two_pi(0.2f), 0.0f);
  EXPECT_LT(noise_math::cos_two_pi(0.3f), 0.0f);
  EXPECT_LT(noise_math::cos_two_pi(0.7f), 0.0f);
  EXPECT_GT(noise_math::cos_two_pi(0.8f), 0.0f);
}

}  // namespace
}  // namespace sonar
