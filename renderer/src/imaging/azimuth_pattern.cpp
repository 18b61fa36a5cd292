#include "imaging/azimuth_pattern.h"

#include <algorithm>
#include <cmath>

#include "acquisition/ray_pattern.h"

namespace sonar {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDegree = kPi / 180.0;

double sinc(double u) { return u == 0.0 ? 1.0 : std::sin(kPi * u) / (kPi * u); }

// A(u) of the shape, A(0) = 1.
double amplitude_of(AzimuthPattern shape, double u) {
  switch (shape) {
    case AzimuthPattern::Sinc2: return sinc(u);
    case AzimuthPattern::Hann: return sinc(u) + 0.5 * (sinc(u - 1.0) + sinc(u + 1.0));
    case AzimuthPattern::None: break;
  }
  return u == 0.0 ? 1.0 : 0.0;
}

// The u of half power, A(u)^2 = 1/2, on the main lobe (bisection: A^2
// falls monotonically from 1 at 0 to 0 at the first null, u = 1 or 2).
double half_power_u(AzimuthPattern shape) {
  double lo = 0.0, hi = shape == AzimuthPattern::Hann ? 2.0 : 1.0;
  for (int k = 0; k < 200; ++k) {
    const double mid = 0.5 * (lo + hi);
    const double a = amplitude_of(shape, mid);
    (a * a > 0.5 ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

}  // namespace

double azimuth_amplitude_pattern(AzimuthPattern shape, double offset_rad, double width_rad) {
  if (shape == AzimuthPattern::None) return offset_rad == 0.0 ? 1.0 : 0.0;
  static const double kHalfSinc2 = half_power_u(AzimuthPattern::Sinc2);
  static const double kHalfHann = half_power_u(AzimuthPattern::Hann);
  const double half = shape == AzimuthPattern::Hann ? kHalfHann : kHalfSinc2;
  return amplitude_of(shape, half * offset_rad / (0.5 * width_rad));
}

double azimuth_power_pattern(AzimuthPattern shape, double offset_rad, double width_rad) {
  const double a = azimuth_amplitude_pattern(shape, offset_rad, width_rad);
  return a * a;
}

double azimuth_beam_width_rad(const SonarDescription& d) {
  return d.azimuth_beam_width_deg > 0.0 ? d.azimuth_beam_width_deg * kDegree
                                        : d.azimuth_aperture_deg * kDegree / d.beams;
}

AzimuthKernel::AzimuthKernel(const SonarDescription& d) {
  if (d.azimuth_pattern == AzimuthPattern::None) return;
  const int nb = d.beams;
  beams_ = nb;
  const double width = azimuth_beam_width_rad(d);
  const double floor = std::pow(10.0, -d.azimuth_sidelobe_floor_db / 10.0);
  std::vector<double> theta(static_cast<std::size_t>(nb)), cell(static_cast<std::size_t>(nb));
  for (int b = 0; b < nb; ++b) {
    theta[static_cast<std::size_t>(b)] = beam_azimuth_rad(d, b);
    cell[static_cast<std::size_t>(b)] = beam_width_rad(d, b);
  }
  const auto power = [&](int b, int j) {
    const double B = azimuth_power_pattern(d.azimuth_pattern, theta[static_cast<std::size_t>(j)] -
                                                                  theta[static_cast<std::size_t>(b)], width);
    return B >= floor ? B : 0.0;
  };
  // The radius: the farthest column any beam keeps. Past the main lobe
  // (|u| >= 2) both shapes' |A| stay under 1 / (pi |u|) (the Hann's is
  // sinc(u) / (1 - u^2)), so no column beyond u_max = 1 / (pi sqrt(floor))
  // is kept; the bearings increase, so each beam's scan stops there.
  const double half = half_power_u(d.azimuth_pattern);
  const double u_max = std::max(2.0, 1.0 / (kPi * std::sqrt(floor)));
  const double reach = u_max * 0.5 * width / half;  // radians
  radius_ = 0;
  for (int b = 0; b < nb; ++b) {
    const double t = theta[static_cast<std::size_t>(b)];
    for (int j = b + 1; j < nb && std::abs(theta[static_cast<std::size_t>(j)] - t) <= reach; ++j)
      if (j - b > radius_ && power(b, j) > 0.0) radius_ = j - b;
    for (int j = b - 1; j >= 0 && std::abs(theta[static_cast<std::size_t>(j)] - t) <= reach; --j)
      if (b - j > radius_ && power(b, j) > 0.0) radius_ = b - j;
  }
  const std::size_t size = static_cast<std::size_t>(2 * radius_ + 1) * nb;
  taps_.assign(size, 0.0f);
  amplitude_taps_.assign(size, 0.0f);
  for (int b = 0; b < nb; ++b) {
    double total = 0.0;
    for (int o = -radius_; o <= radius_; ++o)
      if (b + o >= 0 && b + o < nb) total += power(b, b + o) * cell[static_cast<std::size_t>(b + o)];
    for (int o = -radius_; o <= radius_; ++o) {
      if (b + o < 0 || b + o >= nb) continue;
      const double k = power(b, b + o) * cell[static_cast<std::size_t>(b + o)] / total;
      const double a = azimuth_amplitude_pattern(d.azimuth_pattern, theta[static_cast<std::size_t>(b + o)] -
                                                                         theta[static_cast<std::size_t>(b)], width);
      taps_[index(b, o)] = static_cast<float>(k);
      amplitude_taps_[index(b, o)] = static_cast<float>(a < 0.0 ? -std::sqrt(k) : std::sqrt(k));
    }
  }
}

namespace {

// out[c] = sum_o taps[o][c] in[c + o]: whole rows, the inner loop over the
// beams contiguous (cloned for AVX-512 and AVX2; no fused multiply-adds, so
// every clone gives the same bits, see CMakeLists.txt).
__attribute__((target_clones("arch=x86-64-v4", "avx2", "default"))) void across_beams(
    int cols, const float* taps, int radius, const float* in, float* out) {
  for (int c = 0; c < cols; ++c) out[c] = 0.0f;
  for (int o = -radius; o <= radius; ++o) {
    const float* h = taps + static_cast<std::size_t>(o + radius) * cols;
    const int lo = std::max(0, -o), hi = std::min(cols, cols - o);
    for (int c = lo; c < hi; ++c) out[c] += h[c] * in[c + o];
  }
}

}  // namespace

void AzimuthKernel::apply(IntensityImage& image, std::vector<float>& scratch, std::vector<std::uint8_t>* no_echo) const {
  if (empty()) return;
  const int cols = image.cols;
  scratch.resize(static_cast<std::size_t>(cols));
  if (no_echo) {
    no_echo->resize(image.values.size());
    for (std::size_t i = 0; i < image.values.size(); ++i) (*no_echo)[i] = image.values[i] == 0.0f;
  }
  for (int r = 0; r < image.rows; ++r) {
    float* row = image.values.data() + static_cast<std::size_t>(r) * cols;
    bool any = false;  // a row without echo (water) stays as it is
    for (int c = 0; c < cols && !any; ++c) any = row[c] != 0.0f;
    if (!any) continue;
    std::copy(row, row + cols, scratch.begin());
    across_beams(cols, taps_.data(), radius_, scratch.data(), row);
  }
}

}  // namespace sonar
