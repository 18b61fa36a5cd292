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

// A Texture prepared for sampling: its texels with a one-texel border on
// every side, filled per the wrap mode of that axis, so that the two taps of
// a lookup on either axis are always neighbours in memory and need neither
// a wrap nor a bounds test.
//
// Every wrap mode first brings the coordinate c into [0, 1]:
//   Repeat         c - floor(c)               border texel -1 = n - 1, n = 0
//   ClampToEdge    clamp(c, 0, 1)             border texel -1 = 0, n = n - 1
//   MirroredRepeat fold of c mod 2 onto [0,1] border as ClampToEdge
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

  int channels() const { return channels_; }

  float red(Imath::V2f uv) const {
    Lookup l;
    if (!locate(uv, l)) return 0.0f;
    const float* p = &texels_[l.offset];
    const float top = p[0] + l.ts * (p[channels_] - p[0]);
    const float bottom = p[row_stride_] + l.ts * (p[row_stride_ + channels_] - p[row_stride_]);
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
    const float* p = &texels_[l.offset];
    float out[3];
    for (int k = 0; k < 3; ++k) {
      const float top = p[k] + l.ts * (p[channels_ + k] - p[k]);
      const float bottom = p[row_stride_ + k] + l.ts * (p[row_stride_ + channels_ + k] - p[row_stride_ + k]);
      out[k] = top + l.tt * (bottom - top);
    }
    return Imath::V3f(out[0], out[1], out[2]);
  }

 private:
  struct Lookup {
    std::size_t offset;  // of the upper-left tap in texels_
    float ts, tt;        // weights of the right and lower taps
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

  template <WrapMode S, WrapMode T>
  void red_block(const Imath::V2f* uv, int count, float* out) const;

  bool locate(Imath::V2f uv, Lookup& l) const {
    if (texels_.empty() || !(uv.x - uv.x == 0.0f) || !(uv.y - uv.y == 0.0f)) return false;  // NaN or inf
    const int i = tap(reduce(uv.x, wrap_s_), width_, l.ts);
    const int j = tap(reduce(uv.y, wrap_t_), height_, l.tt);
    l.offset = (static_cast<std::size_t>(j + 1) * (width_ + 2) + static_cast<std::size_t>(i + 1)) * channels_;
    return true;
  }

  int width_ = 0, height_ = 0, channels_ = 0;
  std::size_t row_stride_ = 0;  // (width + 2) * channels
  WrapMode wrap_s_ = WrapMode::Repeat, wrap_t_ = WrapMode::Repeat;
  std::vector<float> texels_;   // (height + 2) x (width + 2) x channels; empty if the texture is
};

}  // namespace sonar
