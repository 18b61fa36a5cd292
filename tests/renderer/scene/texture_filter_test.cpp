// Area-filtered texture lookups (scene/texture_filter.h) against closed forms:
// the box-filtered levels keep the texture's mean, a footprint's mean of a
// linear ramp is the ramp at its centre, and of a cosine it is the cosine
// times the sinc of the footprint's width.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <numeric>
#include <vector>

#include "scene/texture_filter.h"

namespace sonar {
namespace {

using Imath::V2f;
constexpr double kPi = 3.14159265358979323846;

Texture make(int w, int h, WrapMode wrap, double (*f)(double, double)) {
  Texture t;
  t.name = "test";
  t.width = w;
  t.height = h;
  t.channels = 1;
  t.wrap_s = t.wrap_t = wrap;
  t.texels.resize(static_cast<std::size_t>(w) * h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) t.texels[static_cast<std::size_t>(y) * w + x] = static_cast<float>(f((x + 0.5) / w, (y + 0.5) / h));
  return t;
}

double mean_of(const Texture& t) {
  return std::accumulate(t.texels.begin(), t.texels.end(), 0.0) / static_cast<double>(t.texels.size());
}

// White noise on w x h texels in [0, 1), from a fixed linear congruential sequence.
Texture white_noise(int w, int h, std::uint64_t state) {
  Texture t = make(w, h, WrapMode::Repeat, [](double, double) { return 0.0; });
  for (float& x : t.texels) {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    x = static_cast<float>((state >> 40) & 0xFFFFFF) / 16777216.0f;
  }
  return t;
}

TEST(FootprintFilter, LevelsKeepTheMeanDownToOneTexel) {
  // Odd and even sizes: every level's texels average the area they cover.
  const Texture t = make(37, 10, WrapMode::Repeat, [](double u, double v) { return 0.3 + 0.5 * u * u + 0.2 * v; });
  const FootprintFilter f(t);
  ASSERT_EQ(f.levels(), 7);  // 37x10, 19x5, 10x3, 5x2, 3x1, 2x1, 1x1
  for (int k = 1; k < f.levels(); ++k) EXPECT_NEAR(mean_of(f.level(k)), mean_of(t), 1e-6) << "level " << k;
  EXPECT_EQ(f.level(f.levels() - 1).width, 1);
  EXPECT_EQ(f.level(f.levels() - 1).height, 1);
}

TEST(FootprintFilter, ZeroFootprintIsTheBilinearLookup) {
  const Texture t = make(16, 16, WrapMode::Repeat, [](double u, double v) { return std::sin(7 * u) * std::cos(3 * v); });
  const FootprintFilter f(t);
  const TextureSampler s(t);
  for (const V2f uv : {V2f(0.1f, 0.2f), V2f(0.77f, 0.5f), V2f(-3.3f, 8.1f)})
    EXPECT_FLOAT_EQ(f.average(uv, V2f(0.0f), V2f(0.0f)), s.red(uv));
}

TEST(FootprintFilter, MeanOfARampIsItsValueAtTheCentre) {
  // Bilinear interpolation reproduces a linear function exactly away from the
  // clamped border, and so do its box-filtered levels; the midpoints of any
  // parallelogram average to its centre.
  const Texture t = make(256, 128, WrapMode::ClampToEdge, [](double u, double v) { return 0.1 + 0.6 * u + 0.25 * v; });
  const FootprintFilter f(t);
  for (const auto& [a, b] : {std::pair{V2f(0.01f, 0.0f), V2f(0.0f, 0.01f)}, std::pair{V2f(0.2f, 0.05f), V2f(-0.01f, 0.03f)},
                             std::pair{V2f(0.0f, 0.3f), V2f(0.002f, 0.0f)}}) {
    const V2f c(0.5f, 0.45f);
    EXPECT_NEAR(f.average(c, a, b), 0.1 + 0.6 * c.x + 0.25 * c.y, 2e-3) << a << " " << b;
  }
}

TEST(FootprintFilter, MeanOfACosineFollowsTheSincOfTheWidth) {
  // A cosine along u of 64 texels per period; a footprint of width w along u
  // averages it to cos(2 pi u0 / lambda) * sinc(w / lambda). The estimate
  // samples a level whose texels are at most w / 8 wide, so its box and
  // bilinear tent blur by under an eighth of the footprint: for w up to
  // 3 lambda that moves the result by under 2.5 % of the cosine's amplitude
  // (and a width of whole periods averages to 0 on any level).
  const int n = 512;  // 8 periods
  const Texture t = make(n, 4, WrapMode::Repeat, [](double u, double) { return 0.5 + 0.25 * std::cos(2 * kPi * 8 * u); });
  const FootprintFilter f(t);
  const double lambda = 1.0 / 8;
  for (double w_over_lambda : {0.1, 0.25, 0.5, 1.0, 2.0, 3.0}) {
    for (double u0 : {0.0, 0.03, 0.41}) {
      const double w = w_over_lambda * lambda;
      const double x = kPi * w_over_lambda;
      const double sinc = std::sin(x) / x;
      const double exact = 0.5 + 0.25 * std::cos(2 * kPi * u0 / lambda) * sinc;
      const float got = f.average(V2f(static_cast<float>(u0), 0.5f), V2f(static_cast<float>(w), 0.0f), V2f(0.0f));
      EXPECT_NEAR(got, exact, 0.25 * 0.025) << "w/lambda " << w_over_lambda << " u0 " << u0;
    }
  }
  // Across (b) as along (a): the filter is symmetric in its two edges.
  EXPECT_NEAR(f.average(V2f(0.03f, 0.5f), V2f(0.0f), V2f(static_cast<float>(lambda), 0.0f)), 0.5, 0.25 * 0.025);
}

// The bilinear interpolant of a Repeat texture at uv, written out here (in
// double) apart from the sampler and the filter.
double interpolant(const Texture& t, double u, double v) {
  const double x = u * t.width - 0.5, y = v * t.height - 0.5;
  const double fx = std::floor(x), fy = std::floor(y);
  const auto at = [&](double i, double j) {
    const long long w = t.width, h = t.height;
    const long long ii = ((static_cast<long long>(i) % w) + w) % w, jj = ((static_cast<long long>(j) % h) + h) % h;
    return static_cast<double>(t.texels[static_cast<std::size_t>(jj * w + ii)]);
  };
  const double gx = x - fx, gy = y - fy;
  const double top = at(fx, fy) + gx * (at(fx + 1, fy) - at(fx, fy));
  const double bottom = at(fx, fy + 1) + gx * (at(fx + 1, fy + 1) - at(fx, fy + 1));
  return top + gy * (bottom - top);
}

// The mean of the interpolant over the parallelogram c + s a + t b by the
// midpoint rule on n x n cells of (s, t). The interpolant is continuous and
// bilinear between texel centre lines, so the rule's error is O(1/n^2): at
// n = 1200 under 1e-6 of the texture's range for footprints of up to 16
// texels a side (second differences of at most 2 per texel^2).
double brute_force_mean(const Texture& t, V2f c, V2f a, V2f b, int n = 1200) {
  double sum = 0.0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const double s = (i + 0.5) / n - 0.5, r = (j + 0.5) / n - 0.5;
      sum += interpolant(t, c.x + s * a.x + r * b.x, c.y + s * a.y + r * b.y);
    }
  return sum / (static_cast<double>(n) * n);
}

TEST(FootprintFilter, LargeFootprintsAreTheExactMeanOfTheInterpolant) {
  // White noise on 64 x 48 texels (Repeat), footprints of 2.2 to 11 texels
  // a side (the shorter edge over 2 and at most 16 texels across on each
  // axis: the exact path on level 0), rotated by 0 to 70 degrees, some
  // across the texture's wrap; against the midpoint rule above. Bit-level agreement is not expected (float inputs, double
  // sums): within 2e-6 of the texels' range of 1.
  const Texture t = white_noise(64, 48, 12345);
  const FootprintFilter f(t);
  const double tx = 1.0 / 64, ty = 1.0 / 48;  // one texel in u, v
  for (double angle_deg : {0.0, 13.0, 45.0, 70.0})
    for (auto [la, lb] : {std::pair{2.5, 3.0}, std::pair{4.0, 11.0}, std::pair{9.0, 2.2}})
      for (V2f c : {V2f(0.41f, 0.37f), V2f(0.01f, 0.99f), V2f(-3.2f, 7.05f)}) {
        const double th = angle_deg * kPi / 180;
        const V2f a(static_cast<float>(la * std::cos(th) * tx), static_cast<float>(la * std::sin(th) * ty));
        const V2f b(static_cast<float>(-lb * std::sin(th + 0.2) * tx), static_cast<float>(lb * std::cos(th + 0.2) * ty));
        EXPECT_NEAR(f.average(c, a, b), brute_force_mean(t, c, a, b), 2e-6)
            << angle_deg << " deg, " << la << " x " << lb << " texels at " << c;
      }
}

TEST(FootprintFilter, TapDensityFollowsTheTexelsSecondDifferences) {
  // k^2 = (D / sigma) kKinkError / kTapError, clamped to [kMinTapsPerTexel,
  // kMaxTapsPerTexel] (1 for a constant texture).
  const double scale = FootprintFilter::kKinkError / FootprintFilter::kTapError;
  // A cosine of period 4 texels along u, one texel high: each second
  // difference is (2 cos(2 pi / 4) - 2) = -2 times the texel, D / sigma = 2.
  const Texture wave = make(64, 1, WrapMode::Repeat, [](double u, double) { return 0.5 + 0.25 * std::cos(2 * kPi * 16 * u); });
  EXPECT_NEAR(FootprintFilter(wave).taps_per_texel(0), std::sqrt(2.0 * scale), 1e-4);
  // Period 64 texels: D / sigma = 4 sin^2(pi / 64) = 0.0096, under one tap a
  // texel: the floor.
  const Texture slow = make(64, 1, WrapMode::Repeat, [](double u, double) { return 0.5 + 0.25 * std::cos(2 * kPi * u); });
  EXPECT_EQ(FootprintFilter(slow).taps_per_texel(0), FootprintFilter::kMinTapsPerTexel);
  // Independent texels: each second difference has variance (1 + 4 + 1)
  // sigma^2, D / sigma = sqrt(6) (within 1 % on 256^2 texels).
  const Texture white = white_noise(256, 256, 7);
  const FootprintFilter noise(white);
  EXPECT_NEAR(noise.taps_per_texel(0), std::sqrt(std::sqrt(6.0) * scale), 0.01 * std::sqrt(std::sqrt(6.0) * scale));
  // A constant texture has no kinks.
  const Texture constant = make(16, 16, WrapMode::Repeat, [](double, double) { return 0.3; });
  EXPECT_EQ(FootprintFilter(constant).taps_per_texel(0), 1.0f);
}

TEST(FootprintFilter, SmallFootprintsOnWhiteNoiseStayWithinTheTapErrorBound) {
  // Footprints of a range bin by a beam on the seabed textures at the
  // sonar's scale (0.5-2 x 1-2 texels, the tap grid), at random rotations and
  // centres on white noise: the RMS error of the texture's part (the mean's
  // deviation from the texture's mean) against the midpoint rule on 64 x 64
  // points is about kTapError (the model's 2 %; at one tap a texel it was
  // 22 %). Bound: 3 %.
  const Texture t = white_noise(128, 128, 99);
  const FootprintFilter f(t);
  const double mean = mean_of(t), texel = 1.0 / 128;
  std::uint64_t state = 3;
  const auto uniform = [&] {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(state >> 11) / 9007199254740992.0;
  };
  double err2 = 0.0, var = 0.0;
  for (int i = 0; i < 400; ++i) {
    const double th = 2 * kPi * uniform(), la = 0.5 + 1.5 * uniform(), lb = 1.0 + uniform();
    const V2f c(static_cast<float>(uniform()), static_cast<float>(uniform()));
    const V2f a(static_cast<float>(la * std::cos(th) * texel), static_cast<float>(la * std::sin(th) * texel));
    const V2f b(static_cast<float>(-lb * std::sin(th) * texel), static_cast<float>(lb * std::cos(th) * texel));
    const double exact = brute_force_mean(t, c, a, b, 64);
    const double err = f.average(c, a, b) - exact;
    err2 += err * err;
    var += (exact - mean) * (exact - mean);
  }
  EXPECT_LT(std::sqrt(err2 / var), 0.03);
}

TEST(FootprintFilter, TapGridOfEveryShapeIsTheMeanOfItsBilinearLookups) {
  // The tap grid on a repeating texture walks texel positions (eight taps
  // at a time where the CPU has AVX2): every shape it takes, 1-32 taps along
  // a by 1-8 across, one to many runs of eight with any remainder, at
  // centres near the texture's corner (the wrap), is the mean of
  // TextureSampler::red at the same grid points, to float rounding of the
  // positions (a wrong tap would be off by the texels' spread, ~0.3).
  const Texture t = white_noise(64, 64, 7);
  const FootprintFilter f(t);
  const TextureSampler sampler(t);
  const float per = f.taps_per_texel(0), texel = 1.0f / 64;
  int shapes = 0;
  for (int na = 1; na <= 32; ++na)
    for (int nb = 1; nb <= 8; ++nb) {
      // Edges of (n - 0.25) / per texels round to n taps; the longer at most
      // 8 texels, the shorter at most 2 (the grid's bounds).
      const float la = (na - 0.25f) / per, lb = (nb - 0.25f) / per;
      if (std::max(la, lb) > 8.0f || std::min(la, lb) > 2.0f) continue;
      const V2f a(0.8f * la * texel, 0.6f * la * texel), b(-0.6f * lb * texel, 0.8f * lb * texel);
      const V2f c(0.003f * static_cast<float>(na), 0.999f - 0.002f * static_cast<float>(nb));
      const V2f sa = a / static_cast<float>(na), sb = b / static_cast<float>(nb);
      const V2f first = c - (a - sa) * 0.5f - (b - sb) * 0.5f;
      double expected = 0.0;
      for (int i = 0; i < na; ++i)
        for (int j = 0; j < nb; ++j) expected += sampler.red(first + sa * static_cast<float>(i) + sb * static_cast<float>(j));
      expected /= na * nb;
      EXPECT_NEAR(f.average(c, a, b), expected, 2e-5) << na << " x " << nb;
      ++shapes;
    }
  EXPECT_GT(shapes, 100);
}

TEST(FootprintFilter, SegmentsAreTheExactMeanAlongThem) {
  // A footprint of zero area (one edge zero), longer than 8 texels: the
  // exact mean along the segment, against the midpoint rule on 1e5 points.
  Texture t = make(32, 32, WrapMode::Repeat, [](double u, double v) {
    return 0.5 + 0.3 * std::sin(2 * kPi * 3 * u) * std::cos(2 * kPi * 2 * v);
  });
  t.texels[100] = 1.0f;  // a kink the segment crosses
  const FootprintFilter f(t);
  const V2f c(0.1f, 0.1f), e(0.4f, 0.3f);  // 12.8 x 9.6 texels
  double sum = 0.0;
  const int n = 100000;
  for (int i = 0; i < n; ++i) {
    const double s = (i + 0.5) / n - 0.5;
    sum += interpolant(t, c.x + s * e.x, c.y + s * e.y);
  }
  EXPECT_NEAR(f.average(c, e, V2f(0.0f)), sum / n, 2e-6);
  EXPECT_NEAR(f.average(c, V2f(0.0f), e), sum / n, 2e-6);
}

TEST(FootprintFilter, AnAxisOfOneTexelDoesNotCoarsenTheLevel) {
  // A cosine of 16 texels a period on a texture one texel high (what a wave
  // along one axis needs): a footprint 12 texels along u and 40 texel
  // heights along v must be the exact mean over its 12 texels in u, not the
  // texture's mean (which a level chosen by the v axis's texels would give).
  const Texture t = make(256, 1, WrapMode::Repeat, [](double u, double) { return 0.5 + 0.5 * std::cos(2 * kPi * 16 * u); });
  const FootprintFilter f(t);
  const V2f c(0.0f, 0.5f), a(12.0f / 256, 0.0f), b(0.0f, 40.0f);
  EXPECT_NEAR(f.average(c, a, b), brute_force_mean(t, c, a, b, 600), 2e-6);
  EXPECT_GT(f.average(c, a, b), 0.6f);  // 0.5 + 0.5 sinc(12 / 16) = 0.65 (the mean: 0.5)
}

// The exact mean of a one-row Repeat texture's interpolant over a
// parallelogram whose edges span A and B texels along u (A, B > 0) centred at
// texel coordinate x (texel centres at whole numbers, x - (A + B) / 2 >= 0):
// the u coordinate of the parallelogram is the sum of two uniform variables,
// so the mean is the second difference of F2, the interpolant's second
// antiderivative, over A x B. On [n, n + 1] the interpolant runs linearly
// from t_n to t_n+1, so F2 is a cubic there, written out in closed form.
struct OneRow {
  std::vector<double> t;
  double f2(double x) const {
    const long long w = static_cast<long long>(t.size());
    double p = 0.0, q = 0.0;  // F and F2 at n
    long long n = 0;
    for (; n + 1 <= x; ++n) {
      const double t0 = t[static_cast<std::size_t>(n % w)], t1 = t[static_cast<std::size_t>((n + 1) % w)];
      q += p + t0 / 3 + t1 / 6;
      p += 0.5 * (t0 + t1);
    }
    const double g = x - static_cast<double>(n);
    const double t0 = t[static_cast<std::size_t>(n % w)], t1 = t[static_cast<std::size_t>((n + 1) % w)];
    return q + p * g + t0 * (g * g / 2 - g * g * g / 6) + t1 * g * g * g / 6;
  }
  double mean(double x, double A, double B) const {
    return (f2(x + (A + B) / 2) - f2(x + (A - B) / 2) - f2(x - (A - B) / 2) + f2(x - (A + B) / 2)) / (A * B);
  }
};

// The RMS error, relative to the texture's mean, of footprints on the
// cosine 0.5 + 0.5 cos of 16 texels a period (the study's textured seabeds,
// docs/study), one texel high, whose edges span A in [a_lo, a_hi] and B in
// [b_lo, b_hi] texels along u, at random signs, centres and v extents.
double cosine_rms_error(double a_lo, double a_hi, double b_lo, double b_hi) {
  const int w = 1024;
  const Texture t = make(w, 1, WrapMode::Repeat, [](double u, double) { return 0.5 + 0.5 * std::cos(2 * kPi * 64 * u); });
  const FootprintFilter f(t);
  OneRow row;
  row.t.assign(t.texels.begin(), t.texels.end());
  std::uint64_t state = 11;
  const auto uniform = [&] {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(state >> 11) / 9007199254740992.0;
  };
  double err2 = 0.0;
  const int n = 300;
  for (int i = 0; i < n; ++i) {
    const double A = a_lo + (a_hi - a_lo) * uniform(), B = b_lo + (b_hi - b_lo) * uniform();
    const double sa = uniform() < 0.5 ? -1.0 : 1.0, sb = uniform() < 0.5 ? -1.0 : 1.0;
    const float cu = static_cast<float>(0.3 + 0.4 * uniform());
    const V2f c(cu, static_cast<float>(uniform()));
    const V2f a(static_cast<float>(sa * A / w), static_cast<float>(uniform())), b(static_cast<float>(sb * B / w), 0.0f);
    // The edges as the filter gets them (float), in texels.
    const double Af = std::fabs(static_cast<double>(a.x)) * w, Bf = std::fabs(static_cast<double>(b.x)) * w;
    const double err = f.average(c, a, b) - row.mean(static_cast<double>(c.x) * w - 0.5, Af, Bf);
    err2 += err * err;
  }
  return std::sqrt(err2 / n) / 0.5;
}

TEST(FootprintFilter, LongFootprintsOnAFineCosineKeepTheStudysBound) {
  // Footprints of 40-130 texels along the wave and 0.5-20 across it, the
  // DIDSON 300's range bins over a 5 mm cosine of 16 texels a period
  // (docs/study): the exact path reads a box-filtered level on which they
  // span at most kMaxExact texels, whose blur is the error: 0.40 % at
  // kMaxExact = 32, where the study's images are within 0.3 %; at 16 it was
  // 1.4 % (the images 1.3 %). Bound: 0.8 %.
  const double e = cosine_rms_error(40.0, 130.0, 0.5, 20.0);
  EXPECT_LT(e, 0.008) << e;
}

TEST(FootprintFilter, SmallFootprintsOnASmoothCosineKeepTheStudysBound) {
  // Footprints of the tap grid (0.2-2 x 1-8 texels) on the same cosine, the
  // DIDSON 300's bins over 5-10 cm cosines: the midpoint rule's error at the
  // interpolant's kinks, 0.81 % at one tap a texel (the study's images
  // 0.44-0.53 %), 0.21 % at kMinTapsPerTexel (the images within 0.15 %).
  // Bound: 0.4 %.
  const double e = cosine_rms_error(0.2, 2.0, 1.0, 8.0);
  EXPECT_LT(e, 0.004) << e;
}

TEST(FootprintFilter, BatchAverageIsTheOneByOneMeanBitForBitAndWithinTheTapBound) {
  // The batch average takes small footprints on a padded level eight at a
  // time (a footprint a lane with AVX2) and the rest one by one: every
  // footprint's mean must be average()'s, to the bit, whatever its path
  // (the tap grid, the exact path, a segment or point, a coarser level of a
  // texture that does not repeat, bad input) and its place in the batch
  // (batches of 1 to 37: whole and partial runs of eight, lanes of
  // different tap counts side by side). And on the repeating texture, where
  // the lanes take them, the batch's means of the footprints at the
  // sonar's scale against the brute-force mean of the interpolant: the RMS
  // error of the texture's part within the tap grid's 3 % (as one by one,
  // SmallFootprintsOnWhiteNoiseStayWithinTheTapErrorBound).
  const Texture noise = white_noise(64, 48, 11);
  Texture clamped = white_noise(40, 40, 5);
  clamped.wrap_s = WrapMode::ClampToEdge;
  const Texture tiny = white_noise(8, 8, 3);  // too small to be padded
  std::uint64_t state = 17;
  const auto uniform = [&] {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<float>(static_cast<double>(state >> 11) / 9007199254740992.0);
  };
  for (const Texture* t : std::vector<const Texture*>{&noise, &clamped, &tiny}) {
    const FootprintFilter f(*t);
    const float texel = 1.0f / static_cast<float>(t->width);
    std::vector<FootprintFilter::Footprint> all;
    for (int i = 0; i < 600; ++i) {
      const float th = 6.2831853f * uniform();
      // Mostly the sonar's scale (0.3-2.5 texels by 0.5-3.5), some large
      // (exact path), some degenerate, a few bad.
      const int kind = i % 10;
      float la = 0.3f + 2.2f * uniform(), lb = 0.5f + 3.0f * uniform();
      if (kind == 7) la *= 20.0f, lb *= 20.0f;
      if (kind == 8) la = 0.0f;
      const V2f a(la * std::cos(th) * texel, la * std::sin(th) * texel);
      const V2f b(-lb * std::sin(th) * texel, lb * std::cos(th) * texel);
      V2f c(4.0f * uniform() - 2.0f, 4.0f * uniform() - 2.0f);
      if (kind == 6) {
        // Along the texture's axes from a texel centre: taps a third of a
        // texel apart, some on texel lines to float rounding (where the
        // truncation that finds a tap's texel decides which side it is on).
        const float x = std::floor(uniform() * static_cast<float>(t->width)) + 0.5f;
        const float y = std::floor(uniform() * static_cast<float>(t->height)) + 0.5f;
        c = V2f(x * texel, y / static_cast<float>(t->height));
        all.push_back({c, V2f(texel, 0.0f), V2f(0.0f, 2.0f / static_cast<float>(t->height))});
        continue;
      }
      if (kind == 9) c = i % 20 == 9 ? V2f(NAN, 0.5f) : V2f(3e7f, -1e8f);
      all.push_back({c, a, b});
    }
    const double mean = mean_of(*t);
    double err2 = 0.0, var = 0.0;
    for (std::size_t start = 0, n = 1; start + n <= all.size(); start += n, n = n % 37 + 1) {
      std::vector<float> out(n, -1.0f);
      f.average(all.data() + start, n, out.data());
      for (std::size_t k = 0; k < n; ++k) {
        const FootprintFilter::Footprint& p = all[start + k];
        const float one = f.average(p.centre, p.a, p.b);
        EXPECT_EQ(std::memcmp(&out[k], &one, sizeof one), 0)
            << t->width << "x" << t->height << " footprint " << start + k << ": " << out[k] << " against " << one;
        if (t == &noise && (start + k) % 10 < 6) {
          const double exact = brute_force_mean(*t, p.centre, p.a, p.b, 64);
          err2 += (out[k] - exact) * (out[k] - exact);
          var += (exact - mean) * (exact - mean);
        }
      }
    }
    if (t == &noise) EXPECT_LT(std::sqrt(err2 / var), 0.03);
  }
}

TEST(FootprintFilter, BadInputGivesZeroNotGarbage) {
  const Texture t = make(8, 8, WrapMode::Repeat, [](double, double) { return 0.7; });
  const FootprintFilter f(t);
  EXPECT_EQ(f.average(V2f(NAN, 0.0f), V2f(0.1f, 0.0f), V2f(0.0f)), 0.0f);
  EXPECT_EQ(f.average(V2f(0.5f, 0.5f), V2f(INFINITY, 0.0f), V2f(0.0f)), 0.0f);
  EXPECT_NEAR(f.average(V2f(0.5f, 0.5f), V2f(1e6f, 0.0f), V2f(0.0f, 1e6f)), 0.7, 1e-6);  // coarsest level
  Texture empty;
  EXPECT_TRUE(FootprintFilter(empty).empty());
  EXPECT_EQ(FootprintFilter(empty).average(V2f(0.5f), V2f(0.1f), V2f(0.1f)), 0.0f);
}

}  // namespace
}  // namespace sonar
