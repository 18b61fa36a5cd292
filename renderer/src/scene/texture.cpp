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

namespace {

// Source index of border position p (-1 or n) on an axis of n texels.
int border_source(int p, int n, WrapMode mode) {
  if (p >= 0 && p < n) return p;
  if (mode == WrapMode::Repeat) return p < 0 ? n - 1 : 0;
  return p < 0 ? 0 : n - 1;  // ClampToEdge; MirroredRepeat folds its coordinate first
}

}  // namespace

TextureSampler::TextureSampler(const Texture& t)
    : width_(t.width), height_(t.height), channels_(t.channels), wrap_s_(t.wrap_s), wrap_t_(t.wrap_t) {
  if (t.width < 1 || t.height < 1 || t.channels < 1 ||
      t.texels.size() < static_cast<std::size_t>(t.width) * t.height * t.channels) {
    width_ = height_ = channels_ = 0;
    return;
  }
  const std::size_t c = static_cast<std::size_t>(channels_);
  row_stride_ = static_cast<std::size_t>(width_ + 2) * c;
  texels_.resize(row_stride_ * static_cast<std::size_t>(height_ + 2));
  for (int j = -1; j <= height_; ++j) {
    const std::size_t src_row = static_cast<std::size_t>(border_source(j, height_, wrap_t_)) * width_;
    float* dst = &texels_[static_cast<std::size_t>(j + 1) * row_stride_];
    for (int i = -1; i <= width_; ++i) {
      const float* src = &t.texels[(src_row + static_cast<std::size_t>(border_source(i, width_, wrap_s_))) * c];
      for (std::size_t k = 0; k < c; ++k) *dst++ = src[k];
    }
  }
}

template <WrapMode S, WrapMode T>
void TextureSampler::red_block(const Imath::V2f* uv, int count, float* out) const {
  constexpr int kBlock = 64;
  float us[kBlock], vs[kBlock], ts[kBlock], tt[kBlock], keep[kBlock];
  std::int32_t offset[kBlock];
  const std::int32_t stride = width_ + 2, c = channels_;
  const float* texels = texels_.data();
  const std::size_t down = row_stride_;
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
      const std::int32_t i = tap(reduce(u, S), width_, ts[k]);
      const std::int32_t j = tap(reduce(v, T), height_, tt[k]);
      offset[k] = ((j + 1) * stride + (i + 1)) * c;
    }
    for (int k = 0; k < n; ++k) {
      const float* q = texels + offset[k];
      const float top = q[0] + ts[k] * (q[c] - q[0]);
      const float bottom = q[down] + ts[k] * (q[down + c] - q[down]);
      out[first + k] = keep[k] * (top + tt[k] * (bottom - top));
    }
  }
}

void TextureSampler::red_many(const Imath::V2f* uv, int count, float* out) const {
  // Offsets are 32-bit in the vectorised loop: textures of more than 2^31
  // floats take the one-at-a-time path.
  if (texels_.empty() || texels_.size() > 0x7FFFFFFFu) {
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
