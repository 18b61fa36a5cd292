#include "imaging/fan_image.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <stdexcept>

namespace sonar {

namespace {

constexpr double kPi = 3.14159265358979323846;

// Bilinear neighbours along one axis; coordinates beyond the outermost
// centres (the half cell at each edge of the fan) take the edge value.
struct Lerp {
  int i0, i1;
  double t;
};

Lerp lerp_axis(double u, int n) {
  u = std::clamp(u, 0.0, static_cast<double>(n - 1));
  const int i0 = std::min(static_cast<int>(u), n - 1);
  const int i1 = std::min(i0 + 1, n - 1);
  return {i0, i1, u - i0};
}

}  // namespace

PolarGrid::PolarGrid(int rows_, int cols_, const SonarDescription& d)
    : range_min(d.range_min_m),
      range_max(d.range_max_m),
      bin_size((d.range_max_m - d.range_min_m) / rows_),
      half_aperture(d.azimuth_aperture_deg * kPi / 180.0 / 2),
      beam_width(d.azimuth_aperture_deg * kPi / 180.0 / cols_),
      rows(rows_),
      cols(cols_) {
  if (!d.beam_bearings_deg.empty() && static_cast<int>(d.beam_bearings_deg.size()) == cols_ && cols_ > 1)
    for (double bearing : d.beam_bearings_deg) azimuths.push_back(-bearing * kPi / 180.0);
}

double PolarGrid::tabled_col_of(double theta) const {
  // azimuths decrease with the column: the first centre at or below theta.
  const auto it = std::lower_bound(azimuths.begin(), azimuths.end(), theta, std::greater<double>());
  const std::size_t hi = std::clamp<std::size_t>(static_cast<std::size_t>(it - azimuths.begin()), 1, azimuths.size() - 1);
  const double a0 = azimuths[hi - 1], a1 = azimuths[hi];
  return static_cast<double>(hi - 1) + (a0 - theta) / (a0 - a1);
}

double PolarGrid::tabled_azimuth_of_col(double col) const {
  const int n = static_cast<int>(azimuths.size());
  const int i0 = std::clamp(static_cast<int>(std::floor(col)), 0, n - 2);
  return azimuths[i0] + (col - i0) * (azimuths[i0 + 1] - azimuths[i0]);
}

int fan_width(const SonarDescription& d, int height) {
  const double aperture = d.azimuth_aperture_deg * kPi / 180.0;
  const double half_extent = height * std::sin(std::min(aperture, kPi) / 2);
  return 2 * std::max(0, static_cast<int>(std::ceil(half_extent - 0.5))) + 1;
}

FanMapping::FanMapping(int rows, int cols, const SonarDescription& d, int height)
    : rows_(rows), cols_(cols), height_(height) {
  if (rows < 1 || cols < 1) throw std::invalid_argument("FanMapping: polar image must be at least 1 x 1");
  if (height < 1) throw std::invalid_argument("FanMapping: height must be at least 1");

  const PolarGrid grid(rows, cols, d);

  // The apex is at the middle of the bottom edge and Rmax reaches the top
  // edge, so one pixel is Rmax / height metres. The image is as wide as the
  // fan's widest point (its outer corners, or the full circle's diameter past
  // 180 deg, whose rear half lies below the apex and is not shown), with an
  // odd width so that the boresight runs along the centre column.
  pixels_per_metre_ = height / d.range_max_m;
  width_ = fan_width(d, height);
  half_width_ = width_ / 2;
  taps_.reserve(static_cast<std::size_t>(width_) * height_);

  for (int y = 0; y < height_; ++y) {
    for (int x = 0; x < width_; ++x) {
      double forward, port;  // body +x, +y (port: left of centre)
      pixel_to_body(x, y, forward, port);
      const double r = std::hypot(forward, port);
      const double theta = std::atan2(port, forward);
      if (!grid.inside(r, theta)) continue;
      const Lerp v = lerp_axis(grid.row_of(r), rows);
      const Lerp u = lerp_axis(grid.col_of(theta), cols);
      taps_.push_back({static_cast<std::uint32_t>(y * width_ + x),
                       static_cast<std::uint32_t>(v.i0 * cols + u.i0),
                       static_cast<std::uint32_t>(v.i1 * cols + u.i0),
                       static_cast<std::uint32_t>(u.i1 - u.i0), static_cast<float>(v.t),
                       static_cast<float>(u.t)});
    }
  }
  taps_.shrink_to_fit();
}

GrayImage FanMapping::apply(const std::vector<std::uint8_t>& polar) const {
  if (polar.size() != static_cast<std::size_t>(rows_) * cols_)
    throw std::invalid_argument("FanMapping: polar image size does not match rows x cols");
  GrayImage fan{width_, height_, std::vector<std::uint8_t>(static_cast<std::size_t>(width_) * height_, 0)};
  const std::uint8_t* p = polar.data();
  for (const Tap& t : taps_) {
    const float upper = p[t.upper] + t.column_t * (p[t.upper + t.next_column] - p[t.upper]);
    const float lower = p[t.lower] + t.column_t * (p[t.lower + t.next_column] - p[t.lower]);
    const float value = upper + t.row_t * (lower - upper);
    // Weights are in [0, 1], so value stays within the neighbours' range.
    fan.pixels[t.pixel] = static_cast<std::uint8_t>(value + 0.5f);
  }
  return fan;
}

void FanMapping::apply(const float* p, float* fan) const {
  std::fill(fan, fan + static_cast<std::size_t>(width_) * height_, 0.0f);
  for (const Tap& t : taps_) {
    const float upper = p[t.upper] + t.column_t * (p[t.upper + t.next_column] - p[t.upper]);
    const float lower = p[t.lower] + t.column_t * (p[t.lower + t.next_column] - p[t.lower]);
    fan[t.pixel] = upper + t.row_t * (lower - upper);
  }
}

std::vector<FanMapping::NearestPixel> FanMapping::nearest_pixels() const {
  std::vector<NearestPixel> out;
  out.reserve(taps_.size());
  for (const Tap& t : taps_)
    out.push_back({t.pixel, (t.row_t < 0.5f ? t.upper : t.lower) + (t.column_t < 0.5f ? 0u : t.next_column)});
  return out;
}

GrayImage make_fan_image(const std::vector<std::uint8_t>& polar, int rows, int cols,
                         const SonarDescription& d, int height) {
  return FanMapping(rows, cols, d, height).apply(polar);
}

}  // namespace sonar
