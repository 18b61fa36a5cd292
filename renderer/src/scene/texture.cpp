#include "scene/texture.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <type_traits>

namespace sonar {

float srgb_to_linear(float encoded) {
  if (encoded <= 0.04045f) return encoded / 12.92f;
  return std::pow((encoded + 0.055f) / 1.055f, 2.4f);
}

TextureSampler::TextureSampler(const Texture& t)
    : width_(t.width), height_(t.height), channels_(t.channels), wrap_s_(t.wrap_s), wrap_t_(t.wrap_t) {
  if (t.width < 1 || t.height < 1 || t.channels < 1 ||
      t.texels.size() < static_cast<std::size_t>(t.width) * t.height * t.channels) {
    width_ = height_ = channels_ = 0;
    return;
  }
  texels_ = t.texels.data();
  size_ = t.texels.size();
}

// The vectorised loop computes texel indices; the reads scale them by the
// channel count (1 for the base-colour textures that come here).
template <WrapMode S, WrapMode T>
void TextureSampler::red_block(const Imath::V2f* uv, int count, float* out) const {
  constexpr int kBlock = 64;
  float us[kBlock], vs[kBlock], ts[kBlock], tt[kBlock], keep[kBlock];
  std::int32_t row0[kBlock], row1[kBlock], col0[kBlock], col1[kBlock];
  const std::int32_t w = width_, h = height_;
  const std::size_t c = static_cast<std::size_t>(channels_);
  const float* texels = texels_;
  for (int first = 0; first < count; first += kBlock) {
    const int n = std::min(kBlock, count - first);
    for (int k = 0; k < n; ++k) {
      us[k] = uv[first + k].x;
      vs[k] = uv[first + k].y;
    }
    for (int k = 0; k < n; ++k) {
      float u = us[k], v = vs[k];
      const bool finite = (u - u == 0.0f) & (v - v == 0.0f);
      // A non-finite coordinate is looked up at 0, then zeroed.
      u = finite ? u : 0.0f;
      v = finite ? v : 0.0f;
      keep[k] = finite ? 1.0f : 0.0f;
      const std::int32_t i = tap(reduce(u, S), w, ts[k]);
      const std::int32_t j = tap(reduce(v, T), h, tt[k]);
      col0[k] = first_tap(i, w, S);
      col1[k] = second_tap(i, w, S);
      row0[k] = first_tap(j, h, T) * w;
      row1[k] = second_tap(j, h, T) * w;
    }
    for (int k = 0; k < n; ++k) {
      const float* a = texels + static_cast<std::size_t>(row0[k]) * c;
      const float* b = texels + static_cast<std::size_t>(row1[k]) * c;
      const std::size_t l = static_cast<std::size_t>(col0[k]) * c, r = static_cast<std::size_t>(col1[k]) * c;
      const float top = a[l] + ts[k] * (a[r] - a[l]);
      const float bottom = b[l] + ts[k] * (b[r] - b[l]);
      out[first + k] = keep[k] * (top + tt[k] * (bottom - top));
    }
  }
}

void TextureSampler::red_many(const Imath::V2f* uv, int count, float* out) const {
  // Offsets are 32-bit in the vectorised loop: textures of more than 2^31
  // floats take the one-at-a-time path.
  if (!texels_ || size_ > 0x7FFFFFFFu) {
    for (int k = 0; k < count; ++k) out[k] = red(uv[k]);
    return;
  }
  using W = WrapMode;
  const auto along_t = [&](auto s) {
    constexpr W kS = decltype(s)::value;
    switch (wrap_t_) {
      case W::ClampToEdge:
        return red_block<kS, W::ClampToEdge>(uv, count, out);
      case W::MirroredRepeat:
        return red_block<kS, W::MirroredRepeat>(uv, count, out);
      case W::Repeat:
      default:
        return red_block<kS, W::Repeat>(uv, count, out);
    }
  };
  switch (wrap_s_) {
    case W::ClampToEdge:
      return along_t(std::integral_constant<W, W::ClampToEdge>{});
    case W::MirroredRepeat:
      return along_t(std::integral_constant<W, W::MirroredRepeat>{});
    case W::Repeat:
    default:
      return along_t(std::integral_constant<W, W::Repeat>{});
  }
}

}  // namespace sonar
