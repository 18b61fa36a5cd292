#include "scene/texture.h"

#include <cmath>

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

}  // namespace sonar
