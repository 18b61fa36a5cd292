#pragma once
// Texture lookups with the glTF sampler's wrap modes and bilinear filtering.
// The lookup is defined inline: it runs once per ray hit and must inline into
// the caster.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include <Imath/ImathVec.h>

#include "scene/scene.h"

namespace sonar {

// sRGB transfer function (IEC 61966-2-1), 8-bit code / 255 -> linear.
float srgb_to_linear(float encoded);

// Bilinear lookups into a Texture, which the sampler reads in place (it
// keeps no copy: the texture must outlive it). The two taps of a lookup on an
// axis are the texels either side of the coordinate, wrapped per the axis's
// wrap mode.
//
// Every wrap mode first brings the coordinate c into [0, 1]:
//   Repeat         c - floor(c)                tap -1 is texel n - 1, tap n is 0
//   ClampToEdge    clamp(c, 0, 1)              tap -1 is texel 0, tap n is n - 1
//   MirroredRepeat fold of c mod 2 onto [0,1]  taps as ClampToEdge
// (bilinear filtering of the mirrored sequence is itself mirror-symmetric,
// so folding the coordinate gives the same value as mirroring the texels).
// The reduction is exact in float for every finite c. The texel position
// c * n - 1/2 is then taken in float too: its rounding moves a tap's weight
// by at most n 2^-24 (1.5e-5 on a 256-texel axis), the same order as the
// rounding already in a float texture coordinate of a repeated texture (uv
// of 1 or more carry n 2^-23 and coarser), and all-float arithmetic is what
// lets red_many() vectorise.
//
// uv as in glTF: u to the right, v down from the top row (v = 0 is texel row
// 0); texel centres are at ((i + 0.5) / width, (j + 0.5) / height). red()
// reads channel 0, rgb() channels 0..2. An empty or malformed texture, or a
// non-finite uv, gives 0.
class TextureSampler {
 public:
  TextureSampler() = default;
  explicit TextureSampler(const Texture& texture);
  explicit TextureSampler(Texture&&) = delete;  // the sampler reads the texture in place

  int channels() const { return channels_; }

  float red(Imath::V2f uv) const {
    Lookup l;
    if (!locate(uv, l)) return 0.0f;
    const float* a = texels_ + l.row0;
    const float* b = texels_ + l.row1;
    const float top = a[l.col0] + l.ts * (a[l.col1] - a[l.col0]);
    const float bottom = b[l.col0] + l.ts * (b[l.col1] - b[l.col0]);
    return top + l.tt * (bottom - top);
  }

  // red() of uv[0..count) into out[0..count), the same values bit for bit:
  // the coordinate arithmetic of a block of lookups first, in one loop
  // without branches that the compiler vectorises, then the texel reads,
  // which then no longer wait on each other's arithmetic.
  void red_many(const Imath::V2f* uv, int count, float* out) const;

  Imath::V3f rgb(Imath::V2f uv) const {
    Lookup l;
    if (channels_ < 3 || !locate(uv, l)) return Imath::V3f(0.0f);
    const float* a = texels_ + l.row0;
    const float* b = texels_ + l.row1;
    float out[3];
    for (int k = 0; k < 3; ++k) {
      const float top = a[l.col0 + k] + l.ts * (a[l.col1 + k] - a[l.col0 + k]);
      const float bottom = b[l.col0 + k] + l.ts * (b[l.col1 + k] - b[l.col0 + k]);
      out[k] = top + l.tt * (bottom - top);
    }
    return Imath::V3f(out[0], out[1], out[2]);
  }

 private:
  // Offsets (in floats) of a lookup's two rows and two columns, and the
  // weights of its right and lower taps.
  struct Lookup {
    std::size_t row0, row1, col0, col1;
    float ts, tt;
  };

  // Coordinate in [0, 1] per the wrap mode (finite c). Everything below is
  // branch-free but for the wrap mode itself (the same at every hit of a
  // texture): a data-dependent branch here is mispredicted at every other hit.
  static float reduce(float c, WrapMode mode) {
    switch (mode) {
      case WrapMode::ClampToEdge:
        return std::min(std::max(c, 0.0f), 1.0f);
      case WrapMode::MirroredRepeat: {
        const float m = c - 2.0f * floor_float(0.5f * c);  // [0, 2), exact
        return std::min(m, 2.0f - m);                      // folded onto [0, 1]
      }
      case WrapMode::Repeat:
      default:
        return c - floor_float(c);  // [0, 1], exact (1 only by rounding of tiny negatives)
    }
  }

  // floor without a library call (SSE2 has no rounding instruction); exact
  // for every float, as beyond 2^23 all floats are integers.
  static float floor_float(float c) {
    const float big = 8388608.0f;  // 2^23
    const float a = std::min(std::max(c, -big), big);
    const float t = static_cast<float>(static_cast<int>(a));
    const float f = t - static_cast<float>(t > a);
    return std::fabs(c) < big ? f : c;
  }

  // Index of the left tap, in [-1, n - 1], and the weight of the right one.
  static int tap(float reduced, int n, float& weight) {
    const float x = reduced * static_cast<float>(n) - 0.5f;  // in [-0.5, n - 0.5]
    const int t = static_cast<int>(x);
    const int i = t - static_cast<int>(static_cast<float>(t) > x);
    weight = x - static_cast<float>(i);  // exact
    return i;
  }

  // The texels of taps i and i + 1 (i in [-1, n - 1]) on an axis of n.
  static int first_tap(int i, int n, WrapMode mode) {
    return i >= 0 ? i : (mode == WrapMode::Repeat ? n - 1 : 0);
  }
  static int second_tap(int i, int n, WrapMode mode) {
    return i + 1 < n ? i + 1 : (mode == WrapMode::Repeat ? 0 : n - 1);
  }

  template <WrapMode S, WrapMode T>
  void red_block(const Imath::V2f* uv, int count, float* out) const;

  bool locate(Imath::V2f uv, Lookup& l) const {
    if (!texels_ || !(uv.x - uv.x == 0.0f) || !(uv.y - uv.y == 0.0f)) return false;  // NaN or inf
    const int i = tap(reduce(uv.x, wrap_s_), width_, l.ts);
    const int j = tap(reduce(uv.y, wrap_t_), height_, l.tt);
    const std::size_t c = static_cast<std::size_t>(channels_), row = static_cast<std::size_t>(width_) * c;
    l.col0 = static_cast<std::size_t>(first_tap(i, width_, wrap_s_)) * c;
    l.col1 = static_cast<std::size_t>(second_tap(i, width_, wrap_s_)) * c;
    l.row0 = static_cast<std::size_t>(first_tap(j, height_, wrap_t_)) * row;
    l.row1 = static_cast<std::size_t>(second_tap(j, height_, wrap_t_)) * row;
    return true;
  }

  int width_ = 0, height_ = 0, channels_ = 0;
  WrapMode wrap_s_ = WrapMode::Repeat, wrap_t_ = WrapMode::Repeat;
  const float* texels_ = nullptr;  // the texture's, height x width x channels; null if it is malformed
  std::size_t size_ = 0;           // floats at texels_
};

}  // namespace sonar
