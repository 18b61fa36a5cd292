#include "imaging/noise.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "imaging/noise_math.h"

namespace sonar {

namespace {

using noise_math::mix;

// Pixels are drawn in blocks: first the Rayleigh(1) radius and the Box-Muller
// cosine of every pixel of the block (branch-free, vectorised), then the
// pixels themselves. Blocks keep the scratch arrays in L1.
constexpr std::size_t kBlock = 256;

// Salt of the water column's frozen part (noise.frame_correlation).
constexpr std::uint64_t kFrozenSalt = 0xF202E1C0102ull;

// Two uniforms in (0, 1) per pixel, 24 bits each (never 0, so logarithms stay
// finite; the Gaussian tail reaches 5.9 sigma), turned into the radius
// sqrt(-2 ln a) (Rayleigh(1) by inversion) and cos(2 pi b). Cloned for
// AVX-512 (its 64-bit multiply vectorises the mix; twice the draws per second
// of AVX2) and AVX2; every clone gives the same bits (see CMakeLists.txt).
__attribute__((target_clones("arch=x86-64-v4", "avx2", "default"))) void draw_block(std::uint64_t key, std::size_t first, std::size_t count, float* radius, float* cosine) {
  constexpr float kScale = 1.0f / 16777216.0f;  // 2^-24
  for (std::size_t k = 0; k < count; ++k) {
    const std::uint64_t h = mix(key + 0x9E3779B97F4A7C15ull * (first + k + 1));
    const float a = (static_cast<float>(static_cast<std::int32_t>(h >> 40)) + 0.5f) * kScale;
    const float b = (static_cast<float>(static_cast<std::int32_t>((h >> 8) & 0xFFFFFFu)) + 0.5f) * kScale;
    radius[k] = std::sqrt(-2.0f * noise_math::log_positive(a));
    cosine[k] = noise_math::cos_two_pi(b);
  }
}

// The constants of a frame's noise, per pixel.
struct PixelNoise {
  float top, to_byte;
  bool add;
  float mean, std_dev, offset, sigma, mode, per_mode;
  float frozen_std = 0.0f, fresh_std = 0.0f;  // noise.frame_correlation
};

// Water column or shadow: Gaussian (Box-Muller; with a frozen part, the fresh
// and the frozen draws mixed); an echo: the Rayleigh model. kMasked: a pixel
// whose own column had no echo keeps the Gaussian, plus what leaked into it.
// The block's arrays never overlap (restrict: the loop vectorises without
// run-time overlap checks); the scalars are copied into locals, which the
// byte stores cannot alias.
template <bool kNoisy, bool kFrozen, bool kMasked>
void noise_pixels(const PixelNoise& q, std::size_t count, const float* __restrict in,
                  const float* __restrict radius, const float* __restrict cosine, const float* __restrict frozen,
                  const std::uint8_t* __restrict empty, float* __restrict values, std::uint8_t* __restrict pixels) {
  const float top = q.top, to_byte = q.to_byte, mean = q.mean, std_dev = q.std_dev, offset = q.offset;
  const float sigma = q.sigma, mode = q.mode, per_mode = q.per_mode, frozen_std = q.frozen_std, fresh_std = q.fresh_std;
  const bool add = q.add;
  for (std::size_t k = 0; k < count; ++k) {
    float v = in[k];
    // +inf saturates; NaN cannot be told apart from empty.
    if (!(v - v == 0.0f)) v = v > 0.0f ? top : 0.0f;
    if (kNoisy) {
      const float r = radius[k];
      const float gauss = kFrozen ? mean + fresh_std * (r * cosine[k]) + frozen_std * frozen[k]
                                  : mean + std_dev * (r * cosine[k]);
      const float echo = add ? v + offset + sigma * r : (mode > 0.0f ? v * ((offset + sigma * r) * per_mode) : v);
      if (kMasked)
        v = empty[k] ? gauss + v : echo;
      else
        v = v == 0.0f ? gauss : echo;
    }
    v = std::min(std::max(v, 0.0f), top);
    values[k] = v;
    pixels[k] = static_cast<std::uint8_t>(v * to_byte + 0.5f);  // v >= 0: round half up
  }
}

}  // namespace

void apply_noise(const IntensityImage& intensity, const SonarDescription& d, std::int64_t frame,
                 FinalImage& out, const std::vector<std::uint8_t>* no_echo) {
  if (d.noise.model == NoiseModel::Speckle)
    throw std::invalid_argument("apply_noise: the speckle model needs the frame's rays (SpeckleModel)");
  out.rows = intensity.rows;
  out.cols = intensity.cols;
  const std::size_t n = intensity.values.size();
  out.values.resize(n);
  out.pixels.resize(n);

  const NoiseParams& p = d.noise;
  PixelNoise q;
  q.top = static_cast<float>(d.max_intensity);
  q.to_byte = static_cast<float>(255.0 / d.max_intensity);
  q.add = p.combine == NoiseCombine::Add;
  q.mean = static_cast<float>(p.gaussian_mean);
  q.std_dev = static_cast<float>(p.gaussian_std);
  q.offset = static_cast<float>(p.rayleigh_offset);
  q.sigma = static_cast<float>(std::max(0.0, p.rayleigh_mode - p.rayleigh_offset));
  q.mode = q.offset + q.sigma;
  q.per_mode = q.mode > 0.0f ? 1.0f / q.mode : 0.0f;
  const bool noisy = p.model == NoiseModel::Paper;  // else none: clamp and encode
  const std::uint64_t key = mix(mix(d.seed) ^ static_cast<std::uint64_t>(frame));

  // The water column's frozen part (seed, pixel) and fresh part (seed,
  // frame, pixel): sqrt(c) z_frozen + sqrt(1 - c) z_fresh is Gaussian(0, 1)
  // and correlates by c between frames. c = 0: the fresh draw alone.
  const float c = static_cast<float>(p.frame_correlation);
  const bool frozen = noisy && c > 0.0f;
  q.frozen_std = q.std_dev * std::sqrt(c);
  q.fresh_std = q.std_dev * std::sqrt(1.0f - c);
  const std::uint64_t frozen_key = mix(mix(d.seed ^ kFrozenSalt));

  alignas(64) float radius[kBlock], cosine[kBlock], frozen_radius[kBlock], frozen_cosine[kBlock];
  for (std::size_t first = 0; first < n; first += kBlock) {
    const std::size_t count = std::min(kBlock, n - first);
    if (noisy) draw_block(key, first, count, radius, cosine);
    if (frozen) {
      draw_block(frozen_key, first, count, frozen_radius, frozen_cosine);
      for (std::size_t k = 0; k < count; ++k) frozen_cosine[k] *= frozen_radius[k];
    }
    const float* in = intensity.values.data() + first;
    const std::uint8_t* empty = no_echo ? no_echo->data() + first : nullptr;
    float* values = out.values.data() + first;
    std::uint8_t* pixels = out.pixels.data() + first;
    // One loop per case, each as plain as the paper's own noise's.
    if (!noisy)
      noise_pixels<false, false, false>(q, count, in, radius, cosine, frozen_cosine, empty, values, pixels);
    else if (frozen && empty)
      noise_pixels<true, true, true>(q, count, in, radius, cosine, frozen_cosine, empty, values, pixels);
    else if (frozen)
      noise_pixels<true, true, false>(q, count, in, radius, cosine, frozen_cosine, empty, values, pixels);
    else if (empty)
      noise_pixels<true, false, true>(q, count, in, radius, cosine, frozen_cosine, empty, values, pixels);
    else
      noise_pixels<true, false, false>(q, count, in, radius, cosine, frozen_cosine, empty, values, pixels);
  }
  if (d.gamma != 1.0) encode_pixels(d, out);
}

namespace {

// The sonars' amplitude encoding (gamma 0.5): a branch-free loop the
// compiler vectorises, cloned for AVX-512 and AVX2 (the double square root
// is correctly rounded in every clone: the same bytes).
__attribute__((target_clones("arch=x86-64-v4", "avx2", "default"))) void encode_amplitudes(
    std::size_t n, const float* __restrict values, double per_max, std::uint8_t* __restrict pixels) {
  for (std::size_t k = 0; k < n; ++k) {
    const double v = std::min(std::max(static_cast<double>(values[k]) * per_max, 0.0), 1.0);
    pixels[k] = static_cast<std::uint8_t>(255.0 * std::sqrt(v) + 0.5);
  }
}

}  // namespace

void encode_pixels(const SonarDescription& d, FinalImage& out) {
  out.pixels.resize(out.values.size());
  const double per_max = 1.0 / d.max_intensity;
  if (d.gamma == 0.5) return encode_amplitudes(out.values.size(), out.values.data(), per_max, out.pixels.data());
  for (std::size_t k = 0; k < out.values.size(); ++k) {
    const double v = std::min(std::max(static_cast<double>(out.values[k]) * per_max, 0.0), 1.0);
    const double encoded = d.gamma == 1.0 ? v : d.gamma == 0.5 ? std::sqrt(v) : std::pow(v, d.gamma);
    out.pixels[k] = static_cast<std::uint8_t>(255.0 * encoded + 0.5);
  }
}

}  // namespace sonar
