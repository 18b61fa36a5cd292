#include "scene/texture_filter.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <stdexcept>

#include <immintrin.h>

namespace sonar {

namespace {

// One axis of a box-filtered level: texel i of the n_out averages the span
// [i s, (i + 1) s) of the n_in input texels (s = n_in / n_out), with the
// overlap of each input texel as its weight, so every level keeps the mean
// of the one before it exactly, odd sizes included.
struct Tap {
  int index;
  float weight;
};

std::vector<std::vector<Tap>> box_taps(int n_in, int n_out) {
  std::vector<std::vector<Tap>> taps(static_cast<std::size_t>(n_out));
  const double s = static_cast<double>(n_in) / n_out;
  for (int i = 0; i < n_out; ++i) {
    const double lo = i * s, hi = (i + 1) * s;
    for (int j = static_cast<int>(std::floor(lo)); j < n_in && j < hi; ++j) {
      const double w = std::min(hi, j + 1.0) - std::max(lo, static_cast<double>(j));
      if (w > 0.0) taps[static_cast<std::size_t>(i)].push_back({j, static_cast<float>(w / s)});
    }
  }
  return taps;
}

Texture halve(const Texture& in, int in_stride, int channel) {
  Texture out;
  out.name = in.name;
  out.width = std::max(1, (in.width + 1) / 2);
  out.height = std::max(1, (in.height + 1) / 2);
  out.channels = 1;
  out.wrap_s = in.wrap_s;
  out.wrap_t = in.wrap_t;
  const auto tx = box_taps(in.width, out.width), ty = box_taps(in.height, out.height);
  // Rows first (in.height x out.width), then columns.
  std::vector<float> rows(static_cast<std::size_t>(in.height) * out.width, 0.0f);
  for (int y = 0; y < in.height; ++y) {
    const float* src = in.texels.data() + static_cast<std::size_t>(y) * in.width * in_stride + channel;
    for (int x = 0; x < out.width; ++x) {
      float sum = 0.0f;
      for (const Tap& t : tx[static_cast<std::size_t>(x)]) sum += t.weight * src[static_cast<std::size_t>(t.index) * in_stride];
      rows[static_cast<std::size_t>(y) * out.width + x] = sum;
    }
  }
  out.texels.assign(static_cast<std::size_t>(out.width) * out.height, 0.0f);
  for (int y = 0; y < out.height; ++y)
    for (const Tap& t : ty[static_cast<std::size_t>(y)])
      for (int x = 0; x < out.width; ++x)
        out.texels[static_cast<std::size_t>(y) * out.width + x] +=
            t.weight * rows[static_cast<std::size_t>(t.index) * out.width + x];
  return out;
}

// The tap density of a level (see kKinkError): k^2 = (D / sigma) (kKinkError
// / kTapError), D the RMS second difference of the texels along each axis
// that has more than two (across the wrap when the axis repeats), sigma
// their std, at least kMinTapsPerTexel; 1 for a constant texture (no kinks).
float tap_density(const float* texels, int width, int height, int stride, bool repeat_x, bool repeat_y) {
  const auto at = [&](long long x, long long y) {
    return static_cast<double>(texels[(static_cast<std::size_t>(y) * width + x) * stride]);
  };
  double sum = 0.0, sum2 = 0.0;
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const double v = at(x, y);
      sum += v;
      sum2 += v * v;
    }
  const double n = static_cast<double>(width) * height;
  const double variance = sum2 / n - (sum / n) * (sum / n);
  double d2 = 0.0, count = 0.0;
  const auto axis = [&](int len, int other, bool wrap, bool along_x) {
    if (len < 3) return;
    const int first = wrap ? 0 : 1, last = wrap ? len : len - 1;
    for (int o = 0; o < other; ++o)
      for (int i = first; i < last; ++i) {
        const int lo = i == 0 ? len - 1 : i - 1, hi = i + 1 == len ? 0 : i + 1;
        const double d = along_x ? at(lo, o) - 2.0 * at(i, o) + at(hi, o) : at(o, lo) - 2.0 * at(o, i) + at(o, hi);
        d2 += d * d;
        count += 1.0;
      }
  };
  axis(width, height, repeat_x, true);
  axis(height, width, repeat_y, false);
  if (!(variance > 1e-12) || !(count > 0.0) || !std::isfinite(d2)) return 1.0f;
  const double ratio = std::sqrt(d2 / count / variance);
  const double k = std::sqrt(ratio * FootprintFilter::kKinkError / FootprintFilter::kTapError);
  return static_cast<float>(std::clamp(k, static_cast<double>(FootprintFilter::kMinTapsPerTexel),
                                       static_cast<double>(FootprintFilter::kMaxTapsPerTexel)));
}

// floor without a library call (SSE2 has no rounding instruction);
// exact for every float, as beyond 2^23 all floats are integers.
float floor_of(float c) {
  if (!(std::fabs(c) < 8388608.0f)) return c;
  const float t = static_cast<float>(static_cast<int>(c));
  return t - static_cast<float>(t > c);
}

// floor of a double as an integer, for |x| < 2^62.
long long floor_int(double x) {
  const long long i = static_cast<long long>(x);
  return i - static_cast<long long>(static_cast<double>(i) > x);
}

// The exact integrals over one Repeat level, in its texel coordinates
// (x = u W - 1/2, y = v H - 1/2: texel (i, j)'s centre at (i, j)), of the
// bilinear interpolant f(x, y) = sum t_ij hat(x - i) hat(y - j).
struct RepeatLevel {
  const float* red;      // row j at red + j pitch
  const double* prefix;  // (W + 1) a row: P_j(n) = integral of f_j over [0, n]
  long long w, h, pitch;

  // Row j of a point, brought into [0, H), and the next row.
  void rows(double y, long long& j0, long long& j1, double& gamma) const {
    long long j = floor_int(y);
    gamma = y - static_cast<double>(j);
    if (j < 0 || j >= h) j -= h * floor_int(static_cast<double>(j) / static_cast<double>(h));
    j0 = j;
    j1 = j + 1 == h ? 0 : j + 1;
  }

  // F_j(x) = integral over [0, x] of row j's interpolant, any x: on
  // [n, n + 1] the interpolant runs linearly from t_n to t_n+1, so
  // F_j(n + g) = P_j(n) + t_n (g - g^2 / 2) + t_n+1 g^2 / 2, and a whole
  // period adds P_j(W).
  double row_integral(long long j, long long n, double g) const {
    double periods = 0.0;
    if (n < 0 || n >= w) {
      const long long q = floor_int(static_cast<double>(n) / static_cast<double>(w));
      n -= q * w;
      periods = static_cast<double>(q);
    }
    const double* p = prefix + j * (w + 1);
    const float* t = red + j * pitch;
    const double t0 = t[n], t1 = t[n + 1 == w ? 0 : n + 1];
    return p[n] + periods * p[w] + t0 * (g - 0.5 * g * g) + t1 * (0.5 * g * g);
  }

  // F(x, y) = integral over [0, x] of f(., y).
  double cdf(double x, double y) const {
    long long j0, j1;
    double gamma;
    rows(y, j0, j1, gamma);
    const long long n = floor_int(x);
    const double g = x - static_cast<double>(n);
    const double f0 = row_integral(j0, n, g), f1 = row_integral(j1, n, g);
    return f0 + gamma * (f1 - f0);
  }

  double value(double x, double y) const {
    long long j0, j1;
    double gamma;
    rows(y, j0, j1, gamma);
    long long n = floor_int(x);
    const double g = x - static_cast<double>(n);
    if (n < 0 || n >= w) n -= w * floor_int(static_cast<double>(n) / static_cast<double>(w));
    const long long n1 = n + 1 == w ? 0 : n + 1;
    const float *a = red + j0 * pitch, *b = red + j1 * pitch;
    const double top = a[n] + g * (a[n1] - a[n]), bottom = b[n] + g * (b[n1] - b[n]);
    return top + gamma * (bottom - top);
  }

  // The integral over tau in [0, 1] of fn(p0 + tau (p1 - p0)), fn a
  // polynomial of degree <= 3 between the segment's crossings of whole x and
  // whole y (texel centre lines): a 2-point Gauss-Legendre rule per piece.
  template <class Fn>
  double along(Imath::V2d p0, Imath::V2d p1, const Fn& fn) const {
    const Imath::V2d d = p1 - p0;
    // The parameter of the next crossing of each axis, and the step between
    // crossings (infinite along an axis the segment does not move in).
    const auto first = [](double x0, double dx, double& step) -> double {
      if (dx == 0.0) {
        step = INFINITY;
        return INFINITY;
      }
      step = 1.0 / std::fabs(dx);
      const double next = dx > 0.0 ? static_cast<double>(floor_int(x0)) + 1.0 : -static_cast<double>(floor_int(-x0)) - 1.0;
      return (next - x0) / dx;
    };
    double sx, sy;
    // An axis of one texel has no kinks: its crossings are left out.
    double tx = first(p0.x, w > 1 ? d.x : 0.0, sx), ty = first(p0.y, h > 1 ? d.y : 0.0, sy);
    constexpr double kNode = 0.57735026918962576451;  // 1 / sqrt(3)
    double t = 0.0, sum = 0.0;
    while (t < 1.0) {
      const double next = std::min(1.0, std::min(tx, ty));
      if (next > t) {
        const double mid = 0.5 * (t + next), half = 0.5 * (next - t);
        sum += half * (fn(p0 + d * (mid - half * kNode)) + fn(p0 + d * (mid + half * kNode)));
      }
      t = next;
      if (tx <= t) tx += sx;
      if (ty <= t) ty += sy;
    }
    return sum;
  }

  // The integral of f over the parallelogram c + s a + t b, |s|, |t| <= 1/2
  // (its area |a x b| > 0), by Green's theorem: the boundary integral of
  // F dy, counter-clockwise; taken round v0 v1 v2 v3 it is the integral
  // times the sign of a x b, which the division by a x b removes.
  double parallelogram_mean(Imath::V2d c, Imath::V2d a, Imath::V2d b) const {
    const Imath::V2d v[4] = {c - (a + b) * 0.5, c + (a - b) * 0.5, c + (a + b) * 0.5, c - (a - b) * 0.5};
    double sum = 0.0;
    for (int k = 0; k < 4; ++k) {
      const Imath::V2d p0 = v[k], p1 = v[(k + 1) % 4];
      if (p1.y == p0.y) continue;  // dy = 0
      sum += (p1.y - p0.y) * along(p0, p1, [this](Imath::V2d p) { return cdf(p.x, p.y); });
    }
    return sum / (a.x * b.y - a.y * b.x);
  }

  // The mean of f along the segment c +- e / 2.
  double segment_mean(Imath::V2d c, Imath::V2d e) const {
    return along(c - e * 0.5, c + e * 0.5, [this](Imath::V2d p) { return value(p.x, p.y); });
  }
};

}  // namespace

FootprintFilter::FootprintFilter(const Texture& texture) {
  const TextureSampler base(texture);
  if (base.channels() == 0) return;  // malformed: lookups give 0
  width_ = texture.width;
  height_ = texture.height;
  repeat_ = texture.wrap_s == WrapMode::Repeat && texture.wrap_t == WrapMode::Repeat;
  // The coarse levels are built first and their views after, as the views
  // read the textures in place (the vector must not move them).
  std::vector<Texture> coarse;
  const Texture* last = &texture;
  int stride = texture.channels;
  while (last->width > 1 || last->height > 1) {
    coarse.push_back(halve(*last, stride, 0));
    last = &coarse.back();
    stride = 1;
  }
  coarse_ = std::move(coarse);
  const auto add = [&](const Texture& t) {
    Level l;
    l.texels = t.texels.data();
    l.width = t.width;
    l.height = t.height;
    l.per_u = t.width > 1 ? static_cast<float>(t.width) : 0.0f;  // 0: the axis does not count
    l.per_v = t.height > 1 ? static_cast<float>(t.height) : 0.0f;
    l.sampler = TextureSampler(t);
    l.taps_per_texel = tap_density(t.texels.data(), t.width, t.height, t.channels, t.wrap_s == WrapMode::Repeat,
                                   t.wrap_t == WrapMode::Repeat);
    levels_.push_back(l);
  };
  add(texture);
  for (const Texture& t : coarse_) add(t);
  if (!repeat_) return;
  // The red channel alone, and each row's integral of the interpolant:
  // P_j(n + 1) = P_j(n) + (t_n + t_n+1) / 2, t_W being t_0 (Repeat).
  // Level 0's red channel, when it has at least kPadMin texels a side (the
  // tap grid's fast path), with kPad texels of the wrapped texture around it.
  // (The tap grid addresses it with 32-bit offsets.)
  const std::size_t pitch = static_cast<std::size_t>(width_) + 2 * kPad;
  if (width_ >= kPadMin && height_ >= kPadMin && pitch * (static_cast<std::size_t>(height_) + 2 * kPad) <= INT_MAX) {
    padded_.resize(pitch * (static_cast<std::size_t>(height_) + 2 * kPad));
    const auto wrap = [](long long i, long long n) { return static_cast<std::size_t>(((i % n) + n) % n); };
    for (long long y = -kPad; y < height_ + kPad; ++y)
      for (long long x = -kPad; x < width_ + kPad; ++x)
        padded_[static_cast<std::size_t>(y + kPad) * pitch + static_cast<std::size_t>(x + kPad)] =
            texture.texels[(wrap(y, height_) * static_cast<std::size_t>(width_) + wrap(x, width_)) *
                           static_cast<std::size_t>(texture.channels)];
    levels_[0].red = padded_.data() + kPad * pitch + kPad;
    levels_[0].pitch = static_cast<int>(pitch);
    levels_[0].padded = true;
  } else if (texture.channels != 1) {
    red0_.resize(static_cast<std::size_t>(width_) * height_);
    for (std::size_t i = 0; i < red0_.size(); ++i) red0_[i] = texture.texels[i * static_cast<std::size_t>(texture.channels)];
  }
  prefix_.resize(levels_.size());
  for (std::size_t k = 0; k < levels_.size(); ++k) {
    Level& l = levels_[k];
    if (!l.padded) {
      l.red = k == 0 && !red0_.empty() ? red0_.data() : l.texels;
      l.pitch = l.width;
    }
    const std::size_t w = static_cast<std::size_t>(l.width);
    std::vector<double>& p = prefix_[k];
    p.resize((w + 1) * static_cast<std::size_t>(l.height));
    for (std::size_t j = 0; j < static_cast<std::size_t>(l.height); ++j) {
      const float* t = l.red + j * static_cast<std::size_t>(l.pitch);
      double* row = p.data() + j * (w + 1);
      row[0] = 0.0;
      for (std::size_t n = 0; n < w; ++n) row[n + 1] = row[n] + 0.5 * (static_cast<double>(t[n]) + t[n + 1 == w ? 0 : n + 1]);
    }
    l.prefix = p.data();
  }
}

const Texture& FootprintFilter::level(int k) const {
  if (k < 1 || k > static_cast<int>(coarse_.size())) throw std::out_of_range("FootprintFilter::level");
  return coarse_[static_cast<std::size_t>(k - 1)];
}

namespace {

// The tap grid on a padded level, in texel positions (texel centres at whole
// numbers): tap k = i nb + j (i < na, j < nb) at ((x0 + i xa) + j xb, (y0 +
// i ya) + j yb), each tap's four texels within the padding of `t` (rows
// `pitch` floats apart). The sum of the taps' bilinear values is kept in
// eight partial sums, tap k's value added to sum k mod 8, which are then
// combined in one order (combine_sums): a single sum in grid order is one
// chain of dependent additions, eight run side by side, eight taps at a time
// with AVX2. With or without AVX2 the positions, values and sums are made by
// the same operations: the same bits on every CPU, whatever the thread.
struct PaddedGrid {
  const float* t;
  std::ptrdiff_t pitch;
  float x0, y0, xa, ya, xb, yb;
  int na, nb;
};

inline float combine_sums(const float s[8]) {
  return ((s[0] + s[4]) + (s[2] + s[6])) + ((s[1] + s[5]) + (s[3] + s[7]));
}

// The bilinear value at texel position (x, y), x, y in (-kPad, n + kPad - 1):
// truncation of x + 32 is floor(x) + 32.
inline float padded_tap(const float* t, std::ptrdiff_t pitch, float x, float y) {
  const int ix = static_cast<int>(x + 32.0f) - 32, iy = static_cast<int>(y + 32.0f) - 32;
  const float fx = x - static_cast<float>(ix), fy = y - static_cast<float>(iy);
  const float* a = t + static_cast<std::ptrdiff_t>(iy) * pitch + ix;
  const float* b = a + pitch;
  const float top = a[0] + fx * (a[1] - a[0]);
  const float bottom = b[0] + fx * (b[1] - b[0]);
  return top + fy * (bottom - top);
}

__attribute__((target("default"))) float padded_grid_sum(const PaddedGrid& g) {
  float sums[8] = {0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0.0f};
  const int n = g.na * g.nb;
  for (int k = 0; k < n; ++k) {
    const int i = k / g.nb, j = k - i * g.nb;
    const float fi = static_cast<float>(i), fj = static_cast<float>(j);
    sums[k & 7] += padded_tap(g.t, g.pitch, (g.x0 + fi * g.xa) + fj * g.xb, (g.y0 + fi * g.ya) + fj * g.yb);
  }
  return combine_sums(sums);
}

// Texels (p[at[k]], p[at[k] + 1]) for k = k0.. k0 + 7 as two vectors,
// the first of each pair and the second, by 64-bit loads (Zen's gathers
// are slower than these loads and shuffles).
struct TexelPairs {
  __m256 first, second;
};
template <class Offset>
__attribute__((target("avx2"))) inline TexelPairs texel_pairs(const float* p, const Offset* at) {
  const auto two = [](const float* p0, const float* p1) __attribute__((target("avx2"))) {
    return _mm_loadh_pi(_mm_loadl_pi(_mm_setzero_ps(), reinterpret_cast<const __m64*>(p0)),
                        reinterpret_cast<const __m64*>(p1));
  };
  // Lanes [0 1 | 4 5] and [2 3 | 6 7]: shuffles within 128-bit halves put
  // the eight in order.
  const __m256 lo = _mm256_set_m128(two(p + at[4], p + at[5]), two(p + at[0], p + at[1]));
  const __m256 hi = _mm256_set_m128(two(p + at[6], p + at[7]), two(p + at[2], p + at[3]));
  return {_mm256_shuffle_ps(lo, hi, _MM_SHUFFLE(2, 0, 2, 0)), _mm256_shuffle_ps(lo, hi, _MM_SHUFFLE(3, 1, 3, 1))};
}

// With AVX2: taps k0.. k0 + 7 in the eight lanes, their grid indices (i, j)
// from k by a float product (exact: (k + 1/2) / nb is at least 1 / (2 nb)
// from a whole number, far above the rounding of a product below 2^9),
// their bilinear values by the operations of padded_tap (no fused
// multiply-adds), each added to its lane's sum; lanes past the grid's last
// tap take that tap's position (inside the padding) and keep their sums.
__attribute__((target("avx2"))) float padded_grid_sum(const PaddedGrid& g) {
  const int n = g.na * g.nb;
  const __m256 k32 = _mm256_set1_ps(32.0f), half = _mm256_set1_ps(0.5f);
  const __m256 inv_nb = _mm256_set1_ps(1.0f / static_cast<float>(g.nb));
  const __m256 x0 = _mm256_set1_ps(g.x0), y0 = _mm256_set1_ps(g.y0), xa = _mm256_set1_ps(g.xa),
               ya = _mm256_set1_ps(g.ya), xb = _mm256_set1_ps(g.xb), yb = _mm256_set1_ps(g.yb);
  const __m256i k32i = _mm256_set1_epi32(32), row = _mm256_set1_epi32(static_cast<int>(g.pitch));
  const __m256i nb = _mm256_set1_epi32(g.nb), count = _mm256_set1_epi32(n), last = _mm256_set1_epi32(n - 1);
  const __m256i lanes = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  alignas(32) int at[8];
  __m256 sums = _mm256_setzero_ps();
  for (int k0 = 0; k0 < n; k0 += 8) {
    const __m256i k = _mm256_add_epi32(_mm256_set1_epi32(k0), lanes);
    const __m256i kp = _mm256_min_epi32(k, last);
    const __m256i i = _mm256_cvttps_epi32(_mm256_mul_ps(_mm256_add_ps(_mm256_cvtepi32_ps(kp), half), inv_nb));
    const __m256i j = _mm256_sub_epi32(kp, _mm256_mullo_epi32(i, nb));
    const __m256 fi = _mm256_cvtepi32_ps(i), fj = _mm256_cvtepi32_ps(j);
    const __m256 x = _mm256_add_ps(_mm256_add_ps(x0, _mm256_mul_ps(fi, xa)), _mm256_mul_ps(fj, xb));
    const __m256 y = _mm256_add_ps(_mm256_add_ps(y0, _mm256_mul_ps(fi, ya)), _mm256_mul_ps(fj, yb));
    const __m256i ix = _mm256_sub_epi32(_mm256_cvttps_epi32(_mm256_add_ps(x, k32)), k32i);
    const __m256i iy = _mm256_sub_epi32(_mm256_cvttps_epi32(_mm256_add_ps(y, k32)), k32i);
    const __m256 fx = _mm256_sub_ps(x, _mm256_cvtepi32_ps(ix)), fy = _mm256_sub_ps(y, _mm256_cvtepi32_ps(iy));
    _mm256_store_si256(reinterpret_cast<__m256i*>(at), _mm256_add_epi32(_mm256_mullo_epi32(iy, row), ix));
    const TexelPairs a = texel_pairs(g.t, at), b = texel_pairs(g.t + g.pitch, at);
    const __m256 top = _mm256_add_ps(a.first, _mm256_mul_ps(fx, _mm256_sub_ps(a.second, a.first)));
    const __m256 bottom = _mm256_add_ps(b.first, _mm256_mul_ps(fx, _mm256_sub_ps(b.second, b.first)));
    const __m256 value = _mm256_add_ps(top, _mm256_mul_ps(fy, _mm256_sub_ps(bottom, top)));
    const __m256 inside = _mm256_castsi256_ps(_mm256_cmpgt_epi32(count, k));
    sums = _mm256_blendv_ps(sums, _mm256_add_ps(sums, value), inside);
  }
  alignas(32) float s[8];
  _mm256_store_ps(s, sums);
  return combine_sums(s);
}

// What the batch path reads of level 0 when it is padded (Repeat, at least
// kPadMin texels a side): the red channel with its border, its texels per
// unit of u and v, and its taps per texel.
struct PaddedLevel {
  const float* red;  // texel (0, 0), `pad` rows and columns into the padded array
  int pitch, pad;
  float per_u, per_v, taps_per_texel;
};

// The means of footprints f[0..n), n <= 8, one a lane, that
// FootprintFilter::average() takes as a tap grid on the padded level 0 (the
// footprint finite, its shorter edge at most 2 texels, its longer at most
// kMaxSamples): their means into out, and a bit set per lane written; the
// caller takes the others one by one. Without AVX2: none.
__attribute__((target("default"))) unsigned padded_means(const PaddedLevel&, const FootprintFilter::Footprint*, int,
                                                         float*) {
  return 0u;
}

// With AVX2 every step of average() and padded_grid_sum is done for eight
// footprints side by side, by the same operations on each lane as there
// (the same rounding: the same bits): the set-up (edge lengths, tap
// counts, steps, the grid's first position), then the taps k = 0, 1, ...
// of all lanes at once, tap k of a lane added to its partial sum k mod 8,
// lanes whose grid has fewer taps keeping their sums, then the partial sums
// combined in combine_sums' order and divided by the tap count.
__attribute__((target("avx2"))) unsigned padded_means(const PaddedLevel& l, const FootprintFilter::Footprint* f, int n,
                                                      float* out) {
  constexpr int kMaxTaps = static_cast<int>(FootprintFilter::kMaxSamples * FootprintFilter::kMaxTapsPerTexel);
  alignas(32) float in[6][8];
  for (int k = 0; k < 8; ++k) {
    const FootprintFilter::Footprint& p = f[k < n ? k : n - 1];
    in[0][k] = p.centre.x, in[1][k] = p.centre.y, in[2][k] = p.a.x, in[3][k] = p.a.y, in[4][k] = p.b.x,
    in[5][k] = p.b.y;
  }
  const __m256 cx = _mm256_load_ps(in[0]), cy = _mm256_load_ps(in[1]), ax = _mm256_load_ps(in[2]),
               ay = _mm256_load_ps(in[3]), bx = _mm256_load_ps(in[4]), by = _mm256_load_ps(in[5]);
  const __m256 sign = _mm256_castsi256_ps(_mm256_set1_epi32(0x7fffffff));
  const auto abs = [&](__m256 v) __attribute__((target("avx2"))) { return _mm256_and_ps(v, sign); };
  // average(): finite input (NaN fails the comparisons).
  const __m256 big = _mm256_set1_ps(1e30f);
  __m256 ok = _mm256_and_ps(
      _mm256_cmp_ps(_mm256_add_ps(_mm256_add_ps(_mm256_add_ps(abs(ax), abs(ay)), abs(bx)), abs(by)), big, _CMP_LT_OQ),
      _mm256_cmp_ps(_mm256_add_ps(abs(cx), abs(cy)), big, _CMP_LT_OQ));
  // The edges in texels (texels()), small on level 0.
  const __m256 per_u = _mm256_set1_ps(l.per_u), per_v = _mm256_set1_ps(l.per_v);
  const auto length = [&](__m256 ex, __m256 ey) __attribute__((target("avx2"))) {
    const __m256 x = _mm256_mul_ps(ex, per_u), y = _mm256_mul_ps(ey, per_v);
    return _mm256_sqrt_ps(_mm256_add_ps(_mm256_mul_ps(x, x), _mm256_mul_ps(y, y)));
  };
  const __m256 ta = length(ax, ay), tb = length(bx, by);
  ok = _mm256_and_ps(ok, _mm256_cmp_ps(_mm256_min_ps(ta, tb), _mm256_set1_ps(2.0f), _CMP_LE_OQ));
  ok = _mm256_and_ps(ok, _mm256_cmp_ps(_mm256_max_ps(ta, tb),
                                       _mm256_set1_ps(static_cast<float>(FootprintFilter::kMaxSamples)), _CMP_LE_OQ));
  const unsigned mask = static_cast<unsigned>(_mm256_movemask_ps(ok)) & ((1u << n) - 1u);
  if (!mask) return 0u;
  // The taps along each edge.
  const __m256 per = _mm256_set1_ps(l.taps_per_texel), half = _mm256_set1_ps(0.5f);
  const __m256i one = _mm256_set1_epi32(1);
  const auto taps = [&](__m256 t) __attribute__((target("avx2"))) {
    const __m256i c =
        _mm256_cvttps_epi32(_mm256_add_ps(_mm256_min_ps(_mm256_mul_ps(t, per), _mm256_set1_ps(256.0f)), half));
    return _mm256_max_epi32(_mm256_min_epi32(c, _mm256_set1_epi32(kMaxTaps)), one);
  };
  // Lanes not taken get a grid of one tap at texel (0, 0).
  const __m256i oki = _mm256_castps_si256(ok);
  const __m256i na = _mm256_blendv_epi8(one, taps(ta), oki), nb = _mm256_blendv_epi8(one, taps(tb), oki);
  const __m256 fna = _mm256_cvtepi32_ps(na), fnb = _mm256_cvtepi32_ps(nb);
  const __m256 sax = _mm256_div_ps(ax, fna), say = _mm256_div_ps(ay, fna), sbx = _mm256_div_ps(bx, fnb),
               sby = _mm256_div_ps(by, fnb);
  // first = centre - (a - step_a) / 2 - (b - step_b) / 2, then texel
  // positions (first - floor(first)) n - 1/2 (floor_of).
  const auto first = [&](__m256 c, __m256 e, __m256 se, __m256 g, __m256 sg) __attribute__((target("avx2"))) {
    return _mm256_sub_ps(_mm256_sub_ps(c, _mm256_mul_ps(_mm256_sub_ps(e, se), half)),
                         _mm256_mul_ps(_mm256_sub_ps(g, sg), half));
  };
  const __m256 large = _mm256_set1_ps(8388608.0f), unit = _mm256_set1_ps(1.0f);
  const auto floor = [&](__m256 c) __attribute__((target("avx2"))) {
    const __m256 t = _mm256_cvtepi32_ps(_mm256_cvttps_epi32(c));
    const __m256 fl = _mm256_sub_ps(t, _mm256_and_ps(_mm256_cmp_ps(t, c, _CMP_GT_OQ), unit));
    return _mm256_blendv_ps(c, fl, _mm256_cmp_ps(abs(c), large, _CMP_LT_OQ));
  };
  const __m256 fw = _mm256_set1_ps(l.per_u), fh = _mm256_set1_ps(l.per_v);
  const __m256 zero = _mm256_setzero_ps();
  const __m256 px = first(cx, ax, sax, bx, sbx), py = first(cy, ay, say, by, sby);
  const __m256 x0 = _mm256_blendv_ps(zero, _mm256_sub_ps(_mm256_mul_ps(_mm256_sub_ps(px, floor(px)), fw), half), ok);
  const __m256 y0 = _mm256_blendv_ps(zero, _mm256_sub_ps(_mm256_mul_ps(_mm256_sub_ps(py, floor(py)), fh), half), ok);
  const __m256 xa = _mm256_blendv_ps(zero, _mm256_mul_ps(sax, fw), ok),
               ya = _mm256_blendv_ps(zero, _mm256_mul_ps(say, fh), ok);
  const __m256 xb = _mm256_blendv_ps(zero, _mm256_mul_ps(sbx, fw), ok),
               yb = _mm256_blendv_ps(zero, _mm256_mul_ps(sby, fh), ok);
  // The taps (padded_grid_sum, a lane per footprint), tap k of every lane
  // at once: its grid indices (i, j) kept as floats, counted on in grid
  // order up to the lane's last tap, where they stay (the lane then keeps
  // its sums); its texel, as padded_tap finds it, by the truncation t of
  // x + 32 (x > -pad), at offset (t_y - 32 + pad) pitch + t_x - 32 + pad
  // from the padded array's first float (never negative).
  const __m256i count = _mm256_mullo_epi32(na, nb);
  alignas(32) int counts[8];
  _mm256_store_si256(reinterpret_cast<__m256i*>(counts), count);
  int taps_max = 1;
  for (int k = 0; k < 8; ++k)
    if (mask & (1u << k)) taps_max = std::max(taps_max, counts[k]);
  const __m256i row = _mm256_set1_epi32(l.pitch), shift = _mm256_set1_epi32((32 - l.pad) * (l.pitch + 1));
  const __m256 k32 = _mm256_set1_ps(32.0f);
  const float* base = l.red - l.pad * (static_cast<std::ptrdiff_t>(l.pitch) + 1);
  alignas(32) unsigned at[8];
  alignas(32) __m256 sums[8] = {zero, zero, zero, zero, zero, zero, zero, zero};
  __m256 fi = zero, fj = zero;
  for (int k = 0; k < taps_max; ++k) {
    const __m256 x = _mm256_add_ps(_mm256_add_ps(x0, _mm256_mul_ps(fi, xa)), _mm256_mul_ps(fj, xb));
    const __m256 y = _mm256_add_ps(_mm256_add_ps(y0, _mm256_mul_ps(fi, ya)), _mm256_mul_ps(fj, yb));
    const __m256i tx = _mm256_cvttps_epi32(_mm256_add_ps(x, k32)), ty = _mm256_cvttps_epi32(_mm256_add_ps(y, k32));
    const __m256 fx = _mm256_sub_ps(x, _mm256_sub_ps(_mm256_cvtepi32_ps(tx), k32));
    const __m256 fy = _mm256_sub_ps(y, _mm256_sub_ps(_mm256_cvtepi32_ps(ty), k32));
    const __m256i offset = _mm256_sub_epi32(_mm256_add_epi32(_mm256_mullo_epi32(ty, row), tx), shift);
    _mm256_store_si256(reinterpret_cast<__m256i*>(at), offset);
    const TexelPairs a = texel_pairs(base, at), b = texel_pairs(base + l.pitch, at);
    const __m256 top = _mm256_add_ps(a.first, _mm256_mul_ps(fx, _mm256_sub_ps(a.second, a.first)));
    const __m256 bottom = _mm256_add_ps(b.first, _mm256_mul_ps(fx, _mm256_sub_ps(b.second, b.first)));
    const __m256 value = _mm256_add_ps(top, _mm256_mul_ps(fy, _mm256_sub_ps(bottom, top)));
    __m256& sum = sums[k & 7];
    sum = _mm256_blendv_ps(sum, _mm256_add_ps(sum, value),
                           _mm256_castsi256_ps(_mm256_cmpgt_epi32(count, _mm256_set1_epi32(k))));
    // On to tap k + 1 where there is one.
    const __m256 next = _mm256_and_ps(_mm256_castsi256_ps(_mm256_cmpgt_epi32(count, _mm256_set1_epi32(k + 1))), unit);
    const __m256 j1 = _mm256_add_ps(fj, next);
    const __m256 wrap = _mm256_cmp_ps(j1, fnb, _CMP_EQ_OQ);
    fj = _mm256_andnot_ps(wrap, j1);
    fi = _mm256_add_ps(fi, _mm256_and_ps(wrap, unit));
  }
  const __m256 total = _mm256_add_ps(_mm256_add_ps(_mm256_add_ps(sums[0], sums[4]), _mm256_add_ps(sums[2], sums[6])),
                                     _mm256_add_ps(_mm256_add_ps(sums[1], sums[5]), _mm256_add_ps(sums[3], sums[7])));
  alignas(32) float mean[8];
  _mm256_store_ps(mean, _mm256_div_ps(total, _mm256_cvtepi32_ps(count)));
  for (int k = 0; k < n; ++k)
    if (mask & (1u << k)) out[k] = mean[k];
  return mask;
}

}  // namespace

// The mean of na x nb bilinear lookups at first + i step_a + j step_b (uv).
// The generic path is TextureSampler::red per lookup. On a padded level
// (Repeat, level 0 of at least kPadMin texels a side) the grid is walked in
// texel positions instead: the first position brought into [0, n) once, the
// grid spanning at most kMaxSamples + 2 texels from it, every tap's four
// texels lie inside the kPad texels of wrapped border: the same values as
// the sampler's, without a wrap per tap.
template <bool kRepeat>
float FootprintFilter::grid_mean(const Level& l, Imath::V2f first, Imath::V2f step_a, Imath::V2f step_b, int na,
                                 int nb) const {
  static_assert(kPad >= kMaxSamples + 2 + 2 && kPad < 32, "the tap grid stays inside the padding");
  static_assert(static_cast<int>(kMaxSamples * kMaxTapsPerTexel) * static_cast<int>(2 * kMaxTapsPerTexel + 0.5f) <= 512,
                "the tap index's float product is exact");
  if (!kRepeat || !l.padded) {
    float sum = 0.0f;
    for (int i = 0; i < na; ++i)
      for (int j = 0; j < nb; ++j)
        sum += l.sampler.red(first + step_a * static_cast<float>(i) + step_b * static_cast<float>(j));
    return sum / static_cast<float>(na * nb);
  }
  const float fw = static_cast<float>(l.width), fh = static_cast<float>(l.height);
  // Texel positions (texel centres at whole numbers): c n - 1/2.
  const float x0 = (first.x - floor_of(first.x)) * fw - 0.5f, y0 = (first.y - floor_of(first.y)) * fh - 0.5f;
  const PaddedGrid g{l.red, l.pitch, x0, y0, step_a.x * fw, step_a.y * fh, step_b.x * fw, step_b.y * fh, na, nb};
  return padded_grid_sum(g) / static_cast<float>(na * nb);
}

float FootprintFilter::texels(const Level& l, Imath::V2f e) {
  const float x = e.x * l.per_u, y = e.y * l.per_v;
  return std::sqrt(x * x + y * y);
}

float FootprintFilter::exact_mean(Imath::V2f centre, Imath::V2f a, Imath::V2f b) const {
  // The finest level on which the parallelogram spans at most kMaxExact
  // texels along each axis (|a_u| + |b_u| in u): at most kMaxExact crossings
  // of texel centre lines per axis and edge.
  const auto spans = [&](const Level& l) {
    return std::max((std::fabs(a.x) + std::fabs(b.x)) * l.per_u, (std::fabs(a.y) + std::fabs(b.y)) * l.per_v);
  };
  constexpr float kMax = static_cast<float>(kMaxExact);
  std::size_t k = 0;
  while (k + 1 < levels_.size() && spans(levels_[k]) > kMax) ++k;
  const Level& l = levels_[k];
  // Past every level: the coarsest, one texel, is the texture's mean.
  if (spans(l) > kMax) return l.red[0];
  const RepeatLevel r{l.red, l.prefix, l.width, l.height, l.pitch};
  const double w = l.width, h = l.height;
  // The centre in texel coordinates, brought into the first period first
  // (exact in float; the integral does not change by whole periods).
  const Imath::V2d c((centre.x - floor_of(centre.x)) * w - 0.5, (centre.y - floor_of(centre.y)) * h - 0.5);
  const Imath::V2d ea(a.x * w, a.y * h), eb(b.x * w, b.y * h);
  const double area = std::fabs(ea.x * eb.y - ea.y * eb.x);
  const double la = ea.length(), lb = eb.length();
  // Below 1e-9 of the edges' product the footprint is a segment (the
  // boundary integral would cancel to nothing but rounding).
  if (area > 1e-9 * la * lb && area > 0.0) return static_cast<float>(r.parallelogram_mean(c, ea, eb));
  return static_cast<float>(r.segment_mean(c, la >= lb ? ea : eb));
}

float FootprintFilter::average(Imath::V2f centre, Imath::V2f a, Imath::V2f b) const {
  if (levels_.empty()) return 0.0f;
  // NaN and infinities give 0.
  if (!(std::fabs(a.x) + std::fabs(a.y) + std::fabs(b.x) + std::fabs(b.y) < 1e30f) ||
      !(std::fabs(centre.x) + std::fabs(centre.y) < 1e30f))
    return 0.0f;
  // The finest level on which the shorter edge spans at most 2 texels and
  // the longer at most kMaxSamples; level 0 (small footprints), else the
  // exact mean when the texture repeats.
  const auto small = [](float ta, float tb) {
    return std::min(ta, tb) <= 2.0f && std::max(ta, tb) <= static_cast<float>(kMaxSamples);
  };
  std::size_t k = 0;
  float ta = texels(levels_[0], a), tb = texels(levels_[0], b);
  if (!small(ta, tb) && repeat_) return exact_mean(centre, a, b);
  while (k + 1 < levels_.size() && !small(ta, tb)) {
    ++k;
    ta = texels(levels_[k], a);
    tb = texels(levels_[k], b);
  }
  const Level& l = levels_[k];
  // The level's taps per texel along each edge, to the nearest whole
  // number: at least one a texel, so the taps' bilinear tents (one texel
  // wide each side) cover the edge.
  constexpr int kMaxTaps = static_cast<int>(kMaxSamples * kMaxTapsPerTexel);
  const float per = l.taps_per_texel;
  const int na = std::clamp(static_cast<int>(std::min(ta * per, 256.0f) + 0.5f), 1, kMaxTaps);
  const int nb = std::clamp(static_cast<int>(std::min(tb * per, 256.0f) + 0.5f), 1, kMaxTaps);
  const Imath::V2f step_a = a / static_cast<float>(na), step_b = b / static_cast<float>(nb);
  const Imath::V2f first = centre - (a - step_a) * 0.5f - (b - step_b) * 0.5f;
  return repeat_ ? grid_mean<true>(l, first, step_a, step_b, na, nb)
                 : grid_mean<false>(l, first, step_a, step_b, na, nb);
}

void FootprintFilter::average(const Footprint* footprints, std::size_t n, float* out) const {
  const Level* l0 = levels_.empty() ? nullptr : &levels_[0];
  if (!repeat_ || !l0 || !l0->padded) {
    for (std::size_t i = 0; i < n; ++i) out[i] = average(footprints[i].centre, footprints[i].a, footprints[i].b);
    return;
  }
  static_assert(kPad < 32, "truncation of x + 32 is floor(x) + 32 inside the padding");
  const PaddedLevel padded{l0->red, l0->pitch, kPad, l0->per_u, l0->per_v, l0->taps_per_texel};
  for (std::size_t first = 0; first < n; first += 8) {
    const int lanes = static_cast<int>(std::min<std::size_t>(8, n - first));
    const unsigned done = padded_means(padded, footprints + first, lanes, out + first);
    for (int k = 0; k < lanes; ++k)
      if (!(done & (1u << k))) {
        const Footprint& f = footprints[first + static_cast<std::size_t>(k)];
        out[first + static_cast<std::size_t>(k)] = average(f.centre, f.a, f.b);
      }
  }
}

}  // namespace sonar
