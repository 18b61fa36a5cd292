#include "imaging/speckle.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "imaging/azimuth_pattern.h"
#include "imaging/noise_math.h"
#include "imaging/propagation.h"

namespace sonar {

namespace {

constexpr double kPi = 3.14159265358979323846;

// Unit circular complex Gaussians (E|z|^2 = 1) drawn by a hash's top 12
// bits from a fixed table, a hash and a lookup being several times cheaper
// than a logarithm and two cosines per draw. The table: 1024 powers at the
// quantiles -ln((k + 1/2) / 1024) of Exp(1) with hashed phases, each also
// turned by 90, 180 and 270 degrees (so the real and imaginary parts have
// equal variance and no correlation exactly), scaled to mean power 1. Its
// values come from the branch-free IEEE functions of noise_math: the same
// bits on every machine.
struct GaussianTable {
  static constexpr int kBase = 1024, kSize = 4 * kBase;
  std::complex<float> z[kSize];
  GaussianTable() {
    double total = 0.0;
    for (int k = 0; k < kBase; ++k) total += -noise_math::log_positive((k + 0.5f) / kBase);
    const float scale = static_cast<float>(std::sqrt(kBase / total));
    for (int k = 0; k < kBase; ++k) {
      const float r = scale * std::sqrt(-noise_math::log_positive((k + 0.5f) / kBase));
      const float phase = (static_cast<float>(noise_math::mix(0x7AB1Eull + k) >> 40) + 0.5f) / 16777216.0f;
      const std::complex<float> base(r * noise_math::cos_two_pi(phase),
                                     r * noise_math::cos_two_pi(phase >= 0.25f ? phase - 0.25f : phase + 0.75f));
      for (int turn = 0; turn < 4; ++turn) {
        const std::complex<float> rot[4] = {{1, 0}, {0, 1}, {-1, 0}, {0, -1}};
        z[turn * kBase + k] = base * rot[turn];
      }
    }
  }
};

const GaussianTable kGaussians;

inline std::complex<float> unit_gaussian(std::uint64_t h) { return kGaussians.z[h >> 52]; }  // 12 bits

// Salts keeping the scatterers' and the receiver noise's draws apart from
// each other and from the paper's noise.
constexpr std::uint64_t kScattererSalt = 0x5CA77E12E25EEDull;
constexpr std::uint64_t kReceiverSalt = 0x12ECE17E12A015Eull;
constexpr std::uint64_t kUnanchoredSalt = 0x0A4C402EDF1E1Dull;
constexpr std::uint64_t kLookSalt = 0x100C5A17ull;
constexpr std::uint64_t kFrozenSalt = 0xF202E17A7E2ull;  // the receiver noise's frozen part

// Columns per block of the point-spread function's beam pass (its sums kept
// in registers: two vectors of 8, two planes, two rows).
constexpr int kBeamBlock = 16;

// Look k's seed: the description's for look 0 (the single look's draws), a
// hash of it and k for the others.
std::uint64_t look_seed(std::uint64_t seed, int look) {
  return look == 0 ? seed : noise_math::mix(seed ^ (kLookSalt * static_cast<std::uint64_t>(look)));
}

// Weights of K = ceil(L) looks: K - 1 of w and one of v = 1 - (K - 1) w,
// with (K - 1) w^2 + v^2 = 1 / L (the larger root: w >= v > 0), so that the
// mean power is kept and its variance divided by L.
std::vector<double> weights_of_looks(double looks) {
  const int K = static_cast<int>(std::ceil(looks - 1e-12));
  if (K <= 1) return {1.0};
  const double w = (1.0 + std::sqrt(std::max(0.0, 1.0 - K * (1.0 - 1.0 / looks) / (K - 1)))) / K;
  std::vector<double> out(static_cast<std::size_t>(K), w);
  out.back() = 1.0 - (K - 1) * w;
  return out;
}

// Gaussian taps h(k) = exp(-x_k^2 / (2 s^2)) scaled to unit energy (sum h^2 = 1).
std::vector<float> unit_energy(std::vector<double> taps) {
  double energy = 0.0;
  for (double t : taps) energy += t * t;
  std::vector<float> out(taps.size());
  for (std::size_t k = 0; k < taps.size(); ++k) out[k] = static_cast<float>(taps[k] / std::sqrt(energy));
  return out;
}

// The standard deviation s of a Gaussian amplitude kernel whose intensity
// exp(-x^2 / s^2) has the full width at half maximum w: w = 2 s sqrt(ln 2).
double amplitude_sigma(double fwhm) { return fwhm / (2.0 * std::sqrt(std::log(2.0))); }

// body -> world: the rotation q v q* of the unit quaternion q, as a matrix
// (rows: the world axes' components), built once per frame.
struct Rotation {
  double m[3][3];
  explicit Rotation(const Imath::Quatd& q) {
    const double w = q.r, x = q.v.x, y = q.v.y, z = q.v.z;
    const double rows[3][3] = {{w * w + x * x - y * y - z * z, 2 * (x * y - w * z), 2 * (x * z + w * y)},
                               {2 * (x * y + w * z), w * w - x * x + y * y - z * z, 2 * (y * z - w * x)},
                               {2 * (x * z - w * y), 2 * (y * z + w * x), w * w - x * x - y * y + z * z}};
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) m[i][j] = rows[i][j];
  }
  Imath::V3d operator()(const Imath::V3f& v) const {
    return Imath::V3d(m[0][0] * v.x + m[0][1] * v.y + m[0][2] * v.z, m[1][0] * v.x + m[1][1] * v.y + m[1][2] * v.z,
                      m[2][0] * v.x + m[2][1] * v.y + m[2][2] * v.z);
  }
};

}  // namespace

namespace {

// The cell holding `world` as a hash term, with the lattice's inverse
// spacing: its node's coordinates as a wrapping linear combination (odd
// multipliers). The cell's field is unit_gaussian(mix(key + term)), key =
// mix(seed ^ salt): the term is the same for every look.
inline std::uint64_t cell_term(const Imath::V3d& world, double per_spacing) {
  constexpr std::uint64_t kX = 0x9E3779B97F4A7C15ull, kY = 0xC2B2AE3D27D4EB4Full, kZ = 0x165667B19E3779F9ull;
  const auto node = [per_spacing](double v) {  // floor(v / spacing), without a branch
    const double s = v * per_spacing;
    const std::int64_t t = static_cast<std::int64_t>(s);  // towards 0: one above the floor for s < 0 not whole
    return static_cast<std::uint64_t>(t - static_cast<std::int64_t>(s < static_cast<double>(t)));
  };
  return node(world.x) * kX + node(world.y) * kY + node(world.z) * kZ;
}

inline std::complex<float> field_of_cell(std::uint64_t key, std::uint64_t term) {
  return unit_gaussian(noise_math::mix(key + term));
}

// The receiver noise of n pixels: amplitude times a unit Gaussian (key,
// pixel), plus the frozen part when given, into its planes. The table
// lookups are gathers: cloned for AVX-512 and AVX2 (the same bits in every
// clone, see CMakeLists.txt).
__attribute__((target_clones("arch=x86-64-v4", "avx2", "default"))) void receiver_noise(
    std::uint64_t key, std::size_t n, float amplitude, const float* __restrict frozen_re,
    const float* __restrict frozen_im, float* __restrict re, float* __restrict im) {
  const float* table = reinterpret_cast<const float*>(kGaussians.z);  // (re, im) pairs
  if (frozen_re)
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint32_t k = static_cast<std::uint32_t>(noise_math::mix(key + i) >> 52);
      re[i] = amplitude * table[2 * k] + frozen_re[i];
      im[i] = amplitude * table[2 * k + 1] + frozen_im[i];
    }
  else
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint32_t k = static_cast<std::uint32_t>(noise_math::mix(key + i) >> 52);
      re[i] = amplitude * table[2 * k];
      im[i] = amplitude * table[2 * k + 1];
    }
}

// The pixels of positive intensity (the echoes), gathered once a frame for
// every look: each one's pixel, intensity, whether it is anchored and its
// draw's term (its cell's term, or for an echo no ray's geometry places,
// the pixel). Branch-free: every pixel is written at the next place, which
// only an echo keeps.
void gather_echoes(std::size_t n, const float* __restrict values, const std::uint8_t* __restrict anchored,
                   const std::uint64_t* __restrict cell, SpeckleBuffers& buf) {
  buf.echo_at.resize(n);
  buf.echo_term.resize(n);
  buf.echo_value.resize(n);
  buf.echo_anchored.resize(n);
  std::size_t* __restrict at = buf.echo_at.data();
  std::uint64_t* __restrict term = buf.echo_term.data();
  float* __restrict value = buf.echo_value.data();
  std::uint64_t* __restrict is_anchored = buf.echo_anchored.data();
  std::size_t count = 0;
  buf.echo_saturated.clear();
  for (std::size_t i = 0; i < n; ++i) {
    const float v = values[i];
    if (v == std::numeric_limits<float>::infinity()) buf.echo_saturated.push_back(count);
    const std::uint8_t a = anchored[i];
    at[count] = i;
    term[count] = a ? cell[i] : static_cast<std::uint64_t>(i);
    value[count] = v;
    is_anchored[count] = a ? ~std::uint64_t{0} : 0;
    count += v > 0.0f;
  }
  buf.echo_count = count;
}

// Each echo pixel of intensity v adds its echo sqrt(v) g to the receiver
// noise in re, im (kNoisy; else it is the value): g the field of its
// scatterer cell (anchored: key `scatterers`, its cell term) or, an echo no
// ray's geometry places (a splat no pair of rays spans), speckle frozen in
// the sonar's frame instead of the world's (key `unanchored`, the pixel);
// +inf saturates (sqrt of intensity.max). The echoes are drawn in blocks by
// a branch-free loop that vectorises, then added to their pixels; cloned
// for AVX-512 and AVX2 (the same bits in every clone). The loop is a
// template inlined into the cloned function (clang does not clone templates).
__attribute__((always_inline)) inline void draw_echoes(std::size_t m, const float* __restrict values,
                                                       const std::uint64_t* __restrict anchored,
                                                       const std::uint64_t* __restrict term, std::uint64_t scatterers,
                                                       std::uint64_t unanchored, float* __restrict out_re,
                                                       float* __restrict out_im) {
  const float* table = reinterpret_cast<const float*>(kGaussians.z);  // (re, im) pairs
  const std::uint64_t step = scatterers - unanchored;  // wrapping
  for (std::size_t j = 0; j < m; ++j) {
    const float v = values[j];
    const std::uint64_t h = noise_math::mix(unanchored + (anchored[j] & step) + term[j]);
    const std::uint32_t k = static_cast<std::uint32_t>(h >> 52);
    const float a = std::sqrt(v);
    out_re[j] = a * table[2 * k];
    out_im[j] = a * table[2 * k + 1];
  }
}

template <bool kNoisy>
__attribute__((always_inline)) inline void add_echoes(std::size_t count, const std::size_t* __restrict at,
                                                      const float* __restrict echo_re, const float* __restrict echo_im,
                                                      float* __restrict re, float* __restrict im) {
  for (std::size_t j = 0; j < count; ++j) {
    const std::size_t i = at[j];
    re[i] = kNoisy ? echo_re[j] + re[i] : echo_re[j];
    im[i] = kNoisy ? echo_im[j] + im[i] : echo_im[j];
  }
}

__attribute__((target_clones("arch=x86-64-v4", "avx2", "default"))) void add_echo(
    bool noisy, std::size_t count, const std::size_t* __restrict at, const float* __restrict values,
    const std::uint64_t* __restrict anchored, const std::uint64_t* __restrict term, std::uint64_t scatterers,
    std::uint64_t unanchored, float saturated, const std::size_t* saturating, std::size_t saturating_count,
    float* __restrict echo_re, float* __restrict echo_im, float* __restrict re, float* __restrict im) {
  draw_echoes(count, values, anchored, term, scatterers, unanchored, echo_re, echo_im);
  for (std::size_t s = 0; s < saturating_count; ++s) echo_re[saturating[s]] = saturated, echo_im[saturating[s]] = 0.0f;
  if (noisy)
    add_echoes<true>(count, at, echo_re, echo_im, re, im);
  else
    add_echoes<false>(count, at, echo_re, echo_im, re, im);
}

// Eight floats, loaded and stored at any float alignment (memcpy: a cast to
// a vector type of reduced alignment is not honoured by every compiler;
// clang emitted aligned moves for it). The helpers take vectors by
// reference, so that no call passes one by value: the default clone's ABI
// (SSE2) has no 32-byte vector registers, which GCC warns of (-Wpsabi) and
// clang refuses. They and the passes below are always inlined, so that they
// are compiled for the instruction set of the clone that calls them (clang
// compiles a function that is not inlined once, for the default target, and
// does not clone templates).
typedef float v8 __attribute__((vector_size(32)));
__attribute__((always_inline)) inline void load8(v8& v, const float* p) { __builtin_memcpy(&v, p, sizeof v); }
__attribute__((always_inline)) inline void store8(float* p, const v8& v) { __builtin_memcpy(p, &v, sizeof v); }

// Range pass of columns [c, c + 8 NV) of the NR rows from r (1 or 2) into
// mid_re[q], mid_im[q] (row r + q): out_q = sum over the image's rows j of
// h[j - r - q] in[j], in increasing j, as the plain loop over the taps adds
// them. `taps` points at the centre of 2 kr + 3 taps whose two ends are 0:
// rows r - kr (for q = 1) and r + 1 + kr (for q = 0) add exact zeros, which
// leave a sum unchanged. Each input row is loaded once for both rows.
template <int NV, int NR>
__attribute__((always_inline)) inline void range_block(int c, int r, int j_lo, int j_hi, int cols, const float* taps, const float* re, const float* im,
                        float* const* mid_re, float* const* mid_im) {
  v8 ar[NR][NV], ai[NR][NV];
  for (int q = 0; q < NR; ++q)
    for (int v = 0; v < NV; ++v) ar[q][v] = v8{}, ai[q][v] = v8{};
  for (int j = j_lo; j <= j_hi; ++j) {
    const std::size_t at = static_cast<std::size_t>(j) * cols + c;
    for (int v = 0; v < NV; ++v) {
      v8 xr, xi;
      load8(xr, re + at + 8 * v), load8(xi, im + at + 8 * v);
      for (int q = 0; q < NR; ++q) {
        const float h = taps[j - r - q];
        ar[q][v] += h * xr;
        ai[q][v] += h * xi;
      }
    }
  }
  for (int q = 0; q < NR; ++q)
    for (int v = 0; v < NV; ++v) store8(mid_re[q] + c + 8 * v, ar[q][v]), store8(mid_im[q] + c + 8 * v, ai[q][v]);
}

template <int NR>
__attribute__((always_inline)) inline void range_rows(int r, int rows, int cols, const float* taps, int kr, const float* re, const float* im,
                       float* const* mid_re, float* const* mid_im) {
  const int j_lo = std::max(0, r - kr), j_hi = std::min(rows - 1, r + NR - 1 + kr);
  int c = 0;
  for (; c + 16 <= cols; c += 16) range_block<2, NR>(c, r, j_lo, j_hi, cols, taps, re, im, mid_re, mid_im);
  for (; c + 8 <= cols; c += 8) range_block<1, NR>(c, r, j_lo, j_hi, cols, taps, re, im, mid_re, mid_im);
  for (; c < cols; ++c)
    for (int q = 0; q < NR; ++q) {
      float sr = 0.0f, si = 0.0f;
      for (int j = j_lo; j <= j_hi; ++j) {
        const float h = taps[j - r - q];
        const std::size_t at = static_cast<std::size_t>(j) * cols + c;
        sr += h * re[at];
        si += h * im[at];
      }
      mid_re[q][c] = sr, mid_im[q][c] = si;
    }
}

// Beam pass of the block of kBeamBlock columns from c0 of NR rows (1 or 2):
// out_q[c] = sum over the block's offsets o (increasing) of tap o of beam c
// times mid_q[c + o]. The offsets are those at which some column of the
// block has a tap that is not 0: the others would add exact zeros. Each tap
// vector is loaded once for both planes and both rows.
template <int NR>
__attribute__((always_inline)) inline void beam_block(int c0, int cols, const int* offsets, int count, const float* beam_taps, int kb, int tap_stride,
                       float* const* mid_re, float* const* mid_im, float* const* out_re, float* const* out_im) {
  v8 ar[NR][2], ai[NR][2];
  for (int q = 0; q < NR; ++q) ar[q][0] = ar[q][1] = ai[q][0] = ai[q][1] = v8{};
  for (int i = 0; i < count; ++i) {
    const int o = offsets[i];
    const float* h = beam_taps + static_cast<std::size_t>(o + kb) * tap_stride + c0;
    v8 t0, t1;
    load8(t0, h), load8(t1, h + 8);
    for (int q = 0; q < NR; ++q) {
      v8 r0, r1, i0, i1;
      load8(r0, mid_re[q] + c0 + o), load8(r1, mid_re[q] + c0 + o + 8);
      load8(i0, mid_im[q] + c0 + o), load8(i1, mid_im[q] + c0 + o + 8);
      ar[q][0] += t0 * r0;
      ar[q][1] += t1 * r1;
      ai[q][0] += t0 * i0;
      ai[q][1] += t1 * i1;
    }
  }
  for (int q = 0; q < NR; ++q) {
    if (c0 + 16 <= cols) {
      store8(out_re[q] + c0, ar[q][0]), store8(out_re[q] + c0 + 8, ar[q][1]);
      store8(out_im[q] + c0, ai[q][0]), store8(out_im[q] + c0 + 8, ai[q][1]);
    } else {
      alignas(32) float tail_re[16], tail_im[16];
      store8(tail_re, ar[q][0]), store8(tail_re + 8, ar[q][1]);
      store8(tail_im, ai[q][0]), store8(tail_im + 8, ai[q][1]);
      for (int j = 0; j < cols - c0; ++j) out_re[q][c0 + j] = tail_re[j], out_im[q][c0 + j] = tail_im[j];
    }
  }
}

// NR rows from r through the point-spread function: along range into the
// row buffers, then across beams into out_re, out_im.
template <int NR>
__attribute__((always_inline)) inline void spread_rows(int r, int rows, int cols, const float* range_taps, int kr,
                                                       const float* beam_taps, int kb, int tap_stride,
                                                       const int* block_first, const int* block_offsets,
                                                       const float* re, const float* im, float* const* mid_re,
                                                       float* const* mid_im, float* out_re, float* out_im) {
  range_rows<NR>(r, rows, cols, range_taps, kr, re, im, mid_re, mid_im);
  float *dst_re[2], *dst_im[2];
  for (int q = 0; q < NR; ++q) {
    dst_re[q] = out_re + static_cast<std::size_t>(r + q) * cols;
    dst_im[q] = out_im + static_cast<std::size_t>(r + q) * cols;
  }
  for (int c0 = 0, b = 0; c0 < cols; c0 += kBeamBlock, ++b)
    beam_block<NR>(c0, cols, block_offsets + block_first[b], block_first[b + 1] - block_first[b], beam_taps, kb,
                   tap_stride, mid_re, mid_im, dst_re, dst_im);
}

// The point-spread function on one look's real and imaginary planes, two
// rows at a time: along range (rows) from re, im into `row_planes` (two
// rows of the two planes, each between kb zeros on both sides, of stride
// tap_stride + 2 kb: re of row r, im of row r, re of row r + 1, im of row
// r + 1), then across beams (columns, tap o of beam c at beam_taps[(o + kb)
// tap_stride + c]) into out_re, out_im. Each output is the sum of its taps
// in increasing offset from 0, as a plain loop over the taps within the
// image adds them, less terms that are exact zeros (taps that are 0, the
// padding, the columns past the image), which leave a sum unchanged: the
// field is finite, so these terms are +-0, and a sum from +0 is never -0.
// Cloned for AVX-512 and AVX2 (the same bits in every clone: no fused
// multiply-adds, see CMakeLists.txt).
__attribute__((target_clones("arch=x86-64-v4", "avx2", "default"))) void point_spread(
    int rows, int cols, const float* range_taps, int kr, const float* beam_taps, int kb, int tap_stride,
    const int* block_first, const int* block_offsets, const float* re, const float* im, float* row_planes,
    float* out_re, float* out_im) {
  const std::size_t stride = static_cast<std::size_t>(tap_stride) + 2 * kb;
  float* const mid_re[2] = {row_planes + kb, row_planes + 2 * stride + kb};
  float* const mid_im[2] = {row_planes + stride + kb, row_planes + 3 * stride + kb};
  int r = 0;
  for (; r + 2 <= rows; r += 2)
    spread_rows<2>(r, rows, cols, range_taps, kr, beam_taps, kb, tap_stride, block_first, block_offsets, re, im, mid_re,
                   mid_im, out_re, out_im);
  if (r < rows)
    spread_rows<1>(r, rows, cols, range_taps, kr, beam_taps, kb, tap_stride, block_first, block_offsets, re, im, mid_re,
                   mid_im, out_re, out_im);
}

}  // namespace

std::complex<float> scatterer_field(std::uint64_t seed, const Imath::V3d& world, double spacing_m) {
  return field_of_cell(noise_math::mix(seed ^ kScattererSalt), cell_term(world, 1.0 / spacing_m));
}

SpeckleModel::SpeckleModel(const SonarDescription& d) : d_(d) {
  const NoiseParams& n = d.noise;
  const double bin = (d.range_max_m - d.range_min_m) / d.range_bins;
  spacing_ = n.scatterer_spacing_m > 0.0 ? n.scatterer_spacing_m : bin;

  const double sr = amplitude_sigma(n.range_resolution_m > 0.0 ? n.range_resolution_m : bin);
  const int kr = static_cast<int>(std::ceil(3.0 * sr / bin));
  std::vector<double> taps;
  for (int k = -kr; k <= kr; ++k) taps.push_back(std::exp(-(k * bin) * (k * bin) / (2 * sr * sr)));
  range_kernel_ = unit_energy(taps);

  const int nb = d.beams;
  std::vector<double> theta(static_cast<std::size_t>(nb));
  double finest = kPi;
  for (int b = 0; b < nb; ++b) {
    theta[static_cast<std::size_t>(b)] = beam_azimuth_rad(d, b);
    if (b > 0) finest = std::min(finest, std::abs(theta[b] - theta[b - 1]));
  }
  const double sb = amplitude_sigma(n.beam_width_deg > 0.0 ? n.beam_width_deg * kPi / 180.0
                                                           : d.azimuth_aperture_deg * kPi / 180.0 / nb);
  const AzimuthKernel pattern(d);  // an azimuth pattern: its amplitude taps are the beam kernel
  beam_radius_ = !pattern.empty() ? pattern.radius()
                 : nb > 1         ? std::min(nb - 1, static_cast<int>(std::ceil(3.0 * sb / finest)))
                                  : 0;
  beam_kernels_.resize(static_cast<std::size_t>(nb));
  for (int b = 0; b < nb; ++b) {
    if (!pattern.empty()) {
      for (int k = -beam_radius_; k <= beam_radius_; ++k)
        beam_kernels_[static_cast<std::size_t>(b)].push_back(pattern.amplitude(b, k));
      continue;
    }
    taps.assign(static_cast<std::size_t>(2 * beam_radius_ + 1), 0.0);
    for (int k = -beam_radius_; k <= beam_radius_; ++k) {
      if (b + k < 0 || b + k >= nb) continue;  // beyond the fan: the taps left share the energy
      const double x = theta[static_cast<std::size_t>(b + k)] - theta[static_cast<std::size_t>(b)];
      taps[static_cast<std::size_t>(k + beam_radius_)] = std::exp(-x * x / (2 * sb * sb));
    }
    beam_kernels_[static_cast<std::size_t>(b)] = unit_energy(taps);
  }
  // The same taps laid out per offset across the beams, for the beam pass's
  // contiguous inner loop, in rows padded with zeros to whole blocks.
  tap_stride_ = (nb + kBeamBlock - 1) / kBeamBlock * kBeamBlock;
  beam_taps_.assign(static_cast<std::size_t>(2 * beam_radius_ + 1) * tap_stride_, 0.0f);
  for (int b = 0; b < nb; ++b)
    for (int k = 0; k <= 2 * beam_radius_; ++k)
      beam_taps_[static_cast<std::size_t>(k) * tap_stride_ + b] =
          beam_kernels_[static_cast<std::size_t>(b)][static_cast<std::size_t>(k)];
  // Per block of the beam pass, the offsets at which one of its beams has a
  // tap that is not 0 (beyond the fan and under an azimuth pattern's floor
  // they are 0): the others would add exact zeros.
  block_first_.assign(1, 0);
  for (int c0 = 0; c0 < nb; c0 += kBeamBlock) {
    for (int o = -beam_radius_; o <= beam_radius_; ++o) {
      bool any = false;
      for (int b = c0; b < std::min(nb, c0 + kBeamBlock); ++b)
        any = any || beam_taps_[static_cast<std::size_t>(o + beam_radius_) * tap_stride_ + b] != 0.0f;
      if (any) block_offsets_.push_back(o);
    }
    block_first_.push_back(static_cast<int>(block_offsets_.size()));
  }
  // The range taps between two zeros (the range pass's two-row blocks).
  range_taps_padded_.assign(1, 0.0f);
  range_taps_padded_.insert(range_taps_padded_.end(), range_kernel_.begin(), range_kernel_.end());
  range_taps_padded_.push_back(0.0f);
  look_weights_ = weights_of_looks(n.looks);
  tvg_ = row_tvg_gains(d);
  // The receiver noise's frozen part is the same at every frame: drawn once.
  if (n.receiver_noise > 0.0 && n.frame_correlation > 0.0) {
    const std::size_t pixels = static_cast<std::size_t>(d.beams) * d.range_bins;
    frozen_re_.resize(look_weights_.size());
    frozen_im_.resize(look_weights_.size());
    for (std::size_t k = 0; k < look_weights_.size(); ++k)
      frozen_noise(static_cast<int>(k), pixels, frozen_re_[k], frozen_im_[k]);
  }
}

void SpeckleModel::frozen_noise(int look, std::size_t n, std::vector<float>& re, std::vector<float>& im) const {
  const std::uint64_t seed = look_seed(d_.seed, look);
  const float noise_amplitude = static_cast<float>(std::sqrt(d_.noise.receiver_noise));
  const float frozen_amplitude = noise_amplitude * static_cast<float>(std::sqrt(std::sqrt(d_.noise.frame_correlation)));
  const std::uint64_t frozen_key = noise_math::mix(noise_math::mix(seed ^ kReceiverSalt) ^ kFrozenSalt);
  re.resize(n);
  im.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::complex<float> z = frozen_amplitude * unit_gaussian(noise_math::mix(frozen_key + i));
    re[i] = z.real();
    im[i] = z.imag();
  }
}

void SpeckleModel::find_cells(const IntensityImage& intensity, SpeckleBuffers& buf) const {
  const std::size_t n = intensity.values.size();
  buf.cell.resize(n);
  const double per_spacing = 1.0 / spacing_;
  for (std::size_t i = 0; i < n; ++i)
    if (buf.anchored[i]) buf.cell[i] = cell_term(buf.anchor[i], per_spacing);
}

void SpeckleModel::find_anchors(const IntensityImage& intensity, const RayPattern& pattern, const RayLayers& rays,
                                const Pose& pose, SpeckleBuffers& buf) const {
  const int M = d_.range_bins, nb = d_.beams, cols = pattern.columns();
  const double r_min = d_.range_min_m, bin = (d_.range_max_m - d_.range_min_m) / M;
  buf.cell.resize(intensity.values.size());
  buf.anchored.assign(intensity.values.size(), 0);
  const double per_spacing = 1.0 / spacing_;
  const RangeBinner binner(d_);
  const Rotation to_world(pose.orientation);
  // Bin m of beam b's pixel when it still needs a cell, else npos: it has
  // one already, or no echo (only echo pixels draw from their cell; the
  // others are left unanchored, at no cost). The callers work out a
  // pixel's world point only when it needs one.
  constexpr std::size_t npos = static_cast<std::size_t>(-1);
  const float* values = intensity.values.data();
  const auto needs_cell = [&](int m, int b) {
    const std::size_t i = static_cast<std::size_t>(bin_row(m, M)) * nb + b;
    return !buf.anchored[i] && values[i] > 0.0f ? i : npos;
  };
  const auto set = [&](std::size_t i, const Imath::V3d& x) {
    buf.cell[i] = cell_term(x, per_spacing);
    buf.anchored[i] = 1;
  };
  for (int b = 0; b < nb; ++b) {
    const int c = b * pattern.azimuth_samples + pattern.azimuth_samples / 2;  // the beam's centre column
    // Pairs of adjacent rays on one surface (ranges within a quarter of
    // each other): the bins whose centre range they span, on their chord.
    bool previous = false;
    double rp = 0.0;
    Imath::V3d xp(0.0, 0.0, 0.0);
    for (int k = 0; k < pattern.rows; ++k) {
      const std::size_t i = static_cast<std::size_t>(k) * cols + c;
      if (!rays.hit[i]) {
        previous = false;
        continue;
      }
      const double r = rays.range[i];
      const Imath::V3d x = pose.position + to_world(pattern.directions[i]) * r;
      if (previous && std::abs(r - rp) <= 0.25 * std::min(r, rp) && r != rp) {
        const double lo = std::min(r, rp), hi = std::max(r, rp);
        const int first = std::max(1, static_cast<int>(std::floor((lo - r_min) / bin + 0.5)) + 1);
        const int last = std::min(M, static_cast<int>(std::floor((hi - r_min) / bin + 0.5)));
        for (int m = first; m <= last; ++m)
          if (const std::size_t at = needs_cell(m, b); at != npos)
            set(at, xp + (x - xp) * ((r_min + (m - 0.5) * bin - rp) / (r - rp)));
      }
      previous = true;
      rp = r;
      xp = x;
    }
    // A bin no pair spans, with a ray of its own: the point of the ray at the bin's centre range.
    for (int k = 0; k < pattern.rows; ++k) {
      const std::size_t i = static_cast<std::size_t>(k) * cols + c;
      const int m = rays.hit[i] ? binner(rays.range[i]) : 0;
      if (m == 0) continue;
      if (const std::size_t at = needs_cell(m, b); at != npos)
        set(at, pose.position + to_world(pattern.directions[i]) * (r_min + (m - 0.5) * bin));
    }
  }
}

void SpeckleModel::blurred_look(const IntensityImage& intensity, std::int64_t frame, SpeckleBuffers& buf,
                                int look) const {
  const int rows = intensity.rows, cols = intensity.cols;
  const std::size_t n = intensity.values.size();
  for (auto* v : {&buf.re, &buf.im, &buf.blurred_re, &buf.blurred_im}) v->resize(n);
  const std::uint64_t seed = look_seed(d_.seed, look);
  const std::uint64_t unanchored = noise_math::mix(seed ^ kUnanchoredSalt);
  const float noise_amplitude = static_cast<float>(std::sqrt(d_.noise.receiver_noise));
  const std::uint64_t key = noise_math::mix(noise_math::mix(seed ^ kReceiverSalt) ^ static_cast<std::uint64_t>(frame));
  // Receiver noise: a frozen part (seed, pixel) and a fresh one (seed,
  // frame, pixel), with complex correlation sqrt(c) between frames: the
  // power's is c. It is written first; an echo pixel then adds its echo.
  const double c = d_.noise.frame_correlation;
  const bool noisy = noise_amplitude > 0.0f;
  if (noisy && c == 0.0) {
    receiver_noise(key, n, noise_amplitude, nullptr, nullptr, buf.re.data(), buf.im.data());
  } else if (noisy) {
    const float fresh_amplitude = noise_amplitude * static_cast<float>(std::sqrt(1.0 - std::sqrt(c)));
    const std::size_t k = static_cast<std::size_t>(look);
    const bool drawn = k < frozen_re_.size() && frozen_re_[k].size() == n;  // else an image of another size
    if (!drawn) frozen_noise(look, n, buf.blurred_re, buf.blurred_im);  // (free until the point-spread function)
    receiver_noise(key, n, fresh_amplitude, drawn ? frozen_re_[k].data() : buf.blurred_re.data(),
                   drawn ? frozen_im_[k].data() : buf.blurred_im.data(), buf.re.data(), buf.im.data());
  } else {
    std::fill(buf.re.begin(), buf.re.end(), 0.0f);
    std::fill(buf.im.begin(), buf.im.end(), 0.0f);
  }
  // Each echo pixel adds its echo (receiver noise enters before the
  // beamformer and the range filter: the point-spread function shapes it as
  // it shapes the echo).
  const std::uint64_t scatterers = noise_math::mix(seed ^ kScattererSalt);
  const float saturated = std::sqrt(static_cast<float>(d_.max_intensity));
  // (The blurred planes, free until the point-spread function, hold the echoes.)
  add_echo(noisy, buf.echo_count, buf.echo_at.data(), buf.echo_value.data(), buf.echo_anchored.data(),
           buf.echo_term.data(), scatterers, unanchored, saturated, buf.echo_saturated.data(),
           buf.echo_saturated.size(), buf.blurred_re.data(), buf.blurred_im.data(), buf.re.data(), buf.im.data());
  // Along range (rows), then across beams (columns), each plane apart, into
  // the blurred planes, which then take the place of re and im.
  const int kb = beam_radius_;
  const int kr = static_cast<int>(range_kernel_.size() / 2);
  buf.row.assign(4 * (static_cast<std::size_t>(tap_stride_) + 2 * kb), 0.0f);
  point_spread(rows, cols, range_taps_padded_.data() + kr + 1, kr, beam_taps_.data(), kb, tap_stride_,
               block_first_.data(), block_offsets_.data(), buf.re.data(), buf.im.data(), buf.row.data(),
               buf.blurred_re.data(), buf.blurred_im.data());
  buf.re.swap(buf.blurred_re);
  buf.im.swap(buf.blurred_im);
}

void SpeckleModel::echo_field(const IntensityImage& intensity, std::int64_t frame, SpeckleBuffers& buf,
                              int look) const {
  find_cells(intensity, buf);
  gather_echoes(intensity.values.size(), intensity.values.data(), buf.anchored.data(), buf.cell.data(), buf);
  blurred_look(intensity, frame, buf, look);
  buf.field.resize(buf.re.size());
  for (std::size_t i = 0; i < buf.re.size(); ++i) buf.field[i] = std::complex<float>(buf.re[i], buf.im[i]);
}

void SpeckleModel::echo_power(const IntensityImage& intensity, std::int64_t frame, SpeckleBuffers& buf) const {
  find_cells(intensity, buf);
  power_of_looks(intensity, frame, buf);
}

void SpeckleModel::power_of_looks(const IntensityImage& intensity, std::int64_t frame, SpeckleBuffers& buf) const {
  const std::size_t n = intensity.values.size();
  buf.power.assign(n, 0.0f);
  gather_echoes(n, intensity.values.data(), buf.anchored.data(), buf.cell.data(), buf);
  for (std::size_t k = 0; k < look_weights_.size(); ++k) {
    blurred_look(intensity, frame, buf, static_cast<int>(k));
    const float w = static_cast<float>(look_weights_[k]);
    float* p = buf.power.data();
    const float *re = buf.re.data(), *im = buf.im.data();
    if (look_weights_.size() == 1)
      for (std::size_t i = 0; i < n; ++i) p[i] = re[i] * re[i] + im[i] * im[i];
    else
      for (std::size_t i = 0; i < n; ++i) p[i] += w * (re[i] * re[i] + im[i] * im[i]);
  }
  if (!tvg_.empty()) {
    const int cols = intensity.cols;
    for (int r = 0; r < intensity.rows; ++r) {
      float* row = buf.power.data() + static_cast<std::size_t>(r) * cols;
      const float g = tvg_[static_cast<std::size_t>(r)];
      for (int c = 0; c < cols; ++c) row[c] *= g;
    }
  }
}

void SpeckleModel::apply(const IntensityImage& intensity, const RayPattern& pattern, const RayLayers& rays,
                         const Pose& pose, FinalImage& out, SpeckleBuffers& buf) const {
  find_anchors(intensity, pattern, rays, pose, buf);
  power_of_looks(intensity, pose.frame, buf);
  out.rows = intensity.rows;
  out.cols = intensity.cols;
  const std::size_t n = intensity.values.size();
  out.values.resize(n);
  const float top = static_cast<float>(d_.max_intensity);
  for (std::size_t i = 0; i < n; ++i) out.values[i] = std::min(buf.power[i], top);
  encode_pixels(d_, out);
}

}  // namespace sonar
