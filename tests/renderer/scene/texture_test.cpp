#include "scene/texture.h"

#include <cmath>
#include <algorithm>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

namespace sonar {
namespace {

Texture make_texture(int width, int height, int channels, std::vector<float> texels,
                     WrapMode s = WrapMode::ClampToEdge, WrapMode t = WrapMode::ClampToEdge) {
  Texture tex;
  tex.width = width;
  tex.height = height;
  tex.channels = channels;
  tex.texels = std::move(texels);
  tex.wrap_s = s;
  tex.wrap_t = t;
  return tex;
}

float sample_red(const Texture& t, Imath::V2f uv) { return TextureSampler(t).red(uv); }
Imath::V3f sample_rgb(const Texture& t, Imath::V2f uv) { return TextureSampler(t).rgb(uv); }

// 2 x 2, one channel: row 0 = {0, 1}, row 1 = {2, 3}.
Texture two_by_two(WrapMode s, WrapMode t) { return make_texture(2, 2, 1, {0, 1, 2, 3}, s, t); }

TEST(TextureSampling, TexelCentresGiveTexelValues) {
  // 3 x 2 with texel (i, j) = 10 j + i: orientation of rows and columns.
  const Texture tex = make_texture(3, 2, 1, {0, 1, 2, 10, 11, 12});
  for (int j = 0; j < 2; ++j)
    for (int i = 0; i < 3; ++i)
      EXPECT_NEAR(sample_red(tex, {(i + 0.5f) / 3, (j + 0.5f) / 2}), 10.0f * j + i, 1e-5f) << i << "," << j;
}

TEST(TextureSampling, BilinearBetweenCentres) {
  const Texture tex = two_by_two(WrapMode::ClampToEdge, WrapMode::ClampToEdge);
  EXPECT_FLOAT_EQ(sample_red(tex, {0.5f, 0.25f}), 0.5f);   // halfway along row 0
  EXPECT_FLOAT_EQ(sample_red(tex, {0.25f, 0.5f}), 1.0f);   // halfway down column 0
  EXPECT_FLOAT_EQ(sample_red(tex, {0.5f, 0.5f}), 1.5f);    // mean of all four
  // A quarter of the way from texel (0,0) to (1,0): u = 0.25 + 0.25 * 0.5.
  EXPECT_FLOAT_EQ(sample_red(tex, {0.375f, 0.25f}), 0.25f);
  // (0.375, 0.375): weights 3/4, 1/4 on both axes: 0*9/16 + 1*3/16 + 2*3/16 + 3*1/16.
  EXPECT_FLOAT_EQ(sample_red(tex, {0.375f, 0.375f}), 12.0f / 16.0f);
}

TEST(TextureSampling, WrapModesAtTheEdges) {
  const Texture repeat = two_by_two(WrapMode::Repeat, WrapMode::Repeat);
  const Texture clamp = two_by_two(WrapMode::ClampToEdge, WrapMode::ClampToEdge);
  const Texture mirror = two_by_two(WrapMode::MirroredRepeat, WrapMode::MirroredRepeat);
  // u = 0 lies halfway between texel -1 and texel 0 of row 0.
  EXPECT_FLOAT_EQ(sample_red(repeat, {0.0f, 0.25f}), 0.5f);  // texel -1 = texel 1
  EXPECT_FLOAT_EQ(sample_red(clamp, {0.0f, 0.25f}), 0.0f);
  EXPECT_FLOAT_EQ(sample_red(mirror, {0.0f, 0.25f}), 0.0f);  // texel -1 mirrors to 0
  // u = 1.25: the centre of texel 2 = repeat 0, mirror 1, clamp 1.
  EXPECT_FLOAT_EQ(sample_red(repeat, {1.25f, 0.25f}), 0.0f);
  EXPECT_FLOAT_EQ(sample_red(mirror, {1.25f, 0.25f}), 1.0f);
  EXPECT_FLOAT_EQ(sample_red(clamp, {1.25f, 0.25f}), 1.0f);
  // u = -0.25: the centre of texel -1 = repeat 1, mirror 0, clamp 0.
  EXPECT_FLOAT_EQ(sample_red(repeat, {-0.25f, 0.25f}), 1.0f);
  EXPECT_FLOAT_EQ(sample_red(mirror, {-0.25f, 0.25f}), 0.0f);
  EXPECT_FLOAT_EQ(sample_red(clamp, {-0.25f, 0.25f}), 0.0f);
  // Mirrored period 2: u = 1.75 (texel 3) mirrors to texel 0; u = 2.25 is texel 0 again.
  EXPECT_FLOAT_EQ(sample_red(mirror, {1.75f, 0.25f}), 0.0f);
  EXPECT_FLOAT_EQ(sample_red(mirror, {2.25f, 0.25f}), 0.0f);
  EXPECT_FLOAT_EQ(sample_red(mirror, {2.75f, 0.25f}), 1.0f);
  // Along v, the same rules pick rows: v = 1.25 -> row 0 (repeat), row 1 (clamp).
  EXPECT_FLOAT_EQ(sample_red(repeat, {0.25f, 1.25f}), 0.0f);
  EXPECT_FLOAT_EQ(sample_red(clamp, {0.25f, 1.25f}), 2.0f);
  EXPECT_FLOAT_EQ(sample_red(repeat, {0.25f, -7.75f}), 0.0f);  // 8 periods up, row 0
}

TEST(TextureSampling, MixedWrapPerAxis) {
  const Texture tex = two_by_two(WrapMode::Repeat, WrapMode::ClampToEdge);
  EXPECT_FLOAT_EQ(sample_red(tex, {1.25f, 5.0f}), 2.0f);  // column 0 (repeat), row 1 (clamp)
}

TEST(TextureSampling, HugeAndNonFiniteCoordinatesStayInBounds) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  for (WrapMode mode : {WrapMode::Repeat, WrapMode::ClampToEdge, WrapMode::MirroredRepeat}) {
    const Texture tex = two_by_two(mode, mode);
    for (float u : {1e30f, -1e30f, 3e9f, -2.5e9f, 16777217.0f, -1e-30f, 1.0f - 1e-8f}) {
      const float r = sample_red(tex, {u, 0.25f});
      EXPECT_TRUE(r >= 0.0f && r <= 1.0f) << "u = " << u << " gave " << r;  // row 0 holds 0 and 1
    }
    EXPECT_EQ(sample_red(tex, {nan, 0.5f}), 0.0f);
    EXPECT_EQ(sample_red(tex, {0.5f, nan}), 0.0f);
    EXPECT_EQ(sample_red(tex, {inf, 0.5f}), 0.0f);
    EXPECT_EQ(sample_red(tex, {0.5f, -inf}), 0.0f);
  }
  // Integers far beyond 2^24 are whole periods: u = 1e30 samples like u = 0.
  const Texture repeat = two_by_two(WrapMode::Repeat, WrapMode::Repeat);
  EXPECT_FLOAT_EQ(sample_red(repeat, {1e30f, 0.25f}), 0.5f);
}

TEST(TextureSampling, EmptyTextureGivesZero) {
  EXPECT_EQ(sample_red(Texture{}, {0.5f, 0.5f}), 0.0f);
  EXPECT_EQ(sample_rgb(Texture{}, {0.5f, 0.5f}), Imath::V3f(0.0f));
}

TEST(TextureSampling, RgbBlendsEachChannel) {
  const Texture tex = make_texture(2, 1, 3, {0.0f, 0.5f, 1.0f, 1.0f, 0.5f, 0.0f});
  const Imath::V3f left = sample_rgb(tex, {0.25f, 0.5f});
  EXPECT_EQ(left, Imath::V3f(0.0f, 0.5f, 1.0f));
  const Imath::V3f mid = sample_rgb(tex, {0.5f, 0.5f});
  EXPECT_FLOAT_EQ(mid.x, 0.5f);
  EXPECT_FLOAT_EQ(mid.y, 0.5f);
  EXPECT_FLOAT_EQ(mid.z, 0.5f);
  EXPECT_FLOAT_EQ(sample_red(tex, {0.625f, 0.5f}), 0.75f);  // 3/4 of the way to texel 1
  // A one-channel texture has no rgb.
  EXPECT_EQ(sample_rgb(two_by_two(WrapMode::Repeat, WrapMode::Repeat), {0.5f, 0.5f}), Imath::V3f(0.0f));
}

// The glTF definition, written out plainly: wrap each texel index by the
// axis's mode (texel centres at (i + 1/2) / n), then blend the four.
int wrapped(long long i, int n, WrapMode mode) {
  switch (mode) {
    case WrapMode::ClampToEdge:
      return static_cast<int>(i < 0 ? 0 : (i >= n ? n - 1 : i));
    case WrapMode::MirroredRepeat: {
      long long m = ((i % (2 * n)) + 2 * n) % (2 * n);
      return static_cast<int>(m < n ? m : 2 * n - 1 - m);
    }
    default:
      return static_cast<int>(((i % n) + n) % n);
  }
}

double reference(const Texture& t, double u, double v, int channel) {
  const double x = u * t.width - 0.5, y = v * t.height - 0.5;
  const double x0 = std::floor(x), y0 = std::floor(y);
  const double a = x - x0, b = y - y0;
  auto texel = [&](long long i, long long j) {
    const int c = wrapped(i, t.width, t.wrap_s), r = wrapped(j, t.height, t.wrap_t);
    return static_cast<double>(t.texels[(static_cast<std::size_t>(r) * t.width + c) * t.channels + channel]);
  };
  const long long i = static_cast<long long>(x0), j = static_cast<long long>(y0);
  return (1 - b) * ((1 - a) * texel(i, j) + a * texel(i + 1, j)) + b * ((1 - a) * texel(i, j + 1) + a * texel(i + 1, j + 1));
}

TEST(TextureSampling, MatchesTheDefinitionEverywhere) {
  // Non-square, odd sizes, all nine wrap-mode pairs, coordinates over several
  // periods on both sides of 0 and exactly on texel edges and centres.
  std::uint64_t state = 12345;
  auto next = [&] {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(state >> 11) / 9007199254740992.0;  // [0, 1)
  };
  const WrapMode modes[] = {WrapMode::Repeat, WrapMode::ClampToEdge, WrapMode::MirroredRepeat};
  for (int channels : {1, 3})
    for (WrapMode s : modes)
      for (WrapMode t : modes) {
        std::vector<float> texels(7 * 5 * channels);
        for (float& x : texels) x = static_cast<float>(next());
        const Texture tex = make_texture(7, 5, channels, texels, s, t);
        const TextureSampler sampler(tex);
        for (int k = 0; k < 2000; ++k) {
          float u = static_cast<float>(next() * 10.0 - 5.0), v = static_cast<float>(next() * 10.0 - 5.0);
          if (k % 4 == 1) u = std::round(u * 14.0f) / 14.0f;  // texel edges and centres
          if (k % 4 == 2) v = std::round(v * 10.0f) / 10.0f;
          if (channels == 1) {
            EXPECT_NEAR(sampler.red({u, v}), reference(tex, u, v, 0), 2e-6) << u << "," << v;
          } else {
            const Imath::V3f c = sampler.rgb({u, v});
            for (int ch = 0; ch < 3; ++ch) EXPECT_NEAR(c[ch], reference(tex, u, v, ch), 2e-6) << u << "," << v;
            EXPECT_EQ(sampler.red({u, v}), c.x);
          }
        }
      }
}

TEST(TextureSampling, WeightRoundingStaysWithinItsBound) {
  // 10007 texels across (not a power of two, so u * n rounds), alternating
  // 0 and 1: the value is the weight of one tap. The texel position is taken
  // in float: its rounding may move the weight by at most n 2^-24 (plus the
  // blend's own rounding), and no further.
  const int n = 10007;
  std::vector<float> stripes(n);
  for (int i = 0; i < n; ++i) stripes[static_cast<std::size_t>(i)] = static_cast<float>(i % 2);
  const Texture texture = make_texture(n, 1, 1, stripes);
  const TextureSampler sampler(texture);
  const double bound = n * std::ldexp(1.0, -24) + 1e-7;
  double worst = 0.0;
  for (int k = 1; k < 5000; ++k) {
    const float u = static_cast<float>(k) / 5000.0f * 0.999f;
    const double x = static_cast<double>(u) * n - 0.5;
    const double x0 = std::floor(x), a = x - x0;
    const double expected = static_cast<long long>(x0) % 2 == 0 ? a : 1.0 - a;
    const double err = std::fabs(sampler.red({u, 0.5f}) - expected);
    worst = std::max(worst, err);
    ASSERT_LE(err, bound) << u;
  }
  EXPECT_GT(worst, 0.0);  // the float rounding is there (the bound is not vacuous)
}

TEST(TextureSampling, ManyLookupsEqualOneAtATime) {
  // red_many gives red's values bit for bit, for every wrap pair, across
  // block boundaries (blocks of 64), with non-finite coordinates mixed in.
  std::uint64_t state = 777;
  auto next = [&] {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(state >> 11) / 9007199254740992.0;
  };
  const WrapMode modes[] = {WrapMode::Repeat, WrapMode::ClampToEdge, WrapMode::MirroredRepeat};
  for (WrapMode s : modes)
    for (WrapMode t : modes) {
      std::vector<float> texels(13 * 6);
      for (float& x : texels) x = static_cast<float>(next());
      const Texture texture = make_texture(13, 6, 1, texels, s, t);
      const TextureSampler sampler(texture);
      std::vector<Imath::V2f> uv(203);
      for (auto& c : uv) c = {static_cast<float>(next() * 40 - 20), static_cast<float>(next() * 40 - 20)};
      uv[5].x = std::numeric_limits<float>::quiet_NaN();
      uv[70].y = std::numeric_limits<float>::infinity();
      uv[130] = {1e30f, -1e30f};
      std::vector<float> many(uv.size());
      sampler.red_many(uv.data(), static_cast<int>(uv.size()), many.data());
      for (std::size_t k = 0; k < uv.size(); ++k) ASSERT_EQ(many[k], sampler.red(uv[k])) << k;
      EXPECT_EQ(many[5], 0.0f);
      EXPECT_EQ(many[70], 0.0f);
    }
  std::vector<float> out(3, 1.0f);
  const Imath::V2f uv[3] = {{0.5f, 0.5f}, {0.1f, 0.2f}, {0.3f, 0.4f}};
  TextureSampler().red_many(uv, 3, out.data());
  EXPECT_EQ(out, std::vector<float>(3, 0.0f));
}

TEST(SrgbToLinear, IecTransferFunction) {
  EXPECT_EQ(srgb_to_linear(0.0f), 0.0f);
  EXPECT_FLOAT_EQ(srgb_to_linear(1.0f), 1.0f);
  // Linear segment below the 0.04045 knee: c / 12.92.
  EXPECT_FLOAT_EQ(srgb_to_linear(0.04f), 0.04f / 12.92f);
  // Both branches meet at the knee (0.0031308).
  EXPECT_NEAR(srgb_to_linear(0.04045f), 0.0031308f, 1e-7f);
  EXPECT_NEAR(srgb_to_linear(0.04046f), 0.0031308f, 1e-6f);
  // Published values: mid grey 0.5 -> 0.214041, code 128 -> 0.215861.
  EXPECT_NEAR(srgb_to_linear(0.5f), 0.214041f, 1e-6f);
  EXPECT_NEAR(srgb_to_linear(128.0f / 255.0f), 0.215861f, 1e-6f);
  EXPECT_NEAR(srgb_to_linear(0.8f), std::pow((0.8 + 0.055) / 1.055, 2.4), 1e-6);
}

}  // namespace
}  // namespace sonar
