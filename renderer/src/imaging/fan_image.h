#pragma once
// Cartesian fan view of a polar sonar image (as sonar viewers show it).
#include <cmath>
#include <cstdint>
#include <vector>

#include "sonar/sonar_description.h"

namespace sonar {

struct GrayImage {
  int width = 0, height = 0;
  std::vector<std::uint8_t> pixels;  // row-major, row 0 at the top
};

// The polar image's grid (README conventions): continuous (row, column)
// coordinates of a point at range r and azimuth theta, where integer values
// are bin and beam centres (bin m, 1-based, is centred at Rmin + (m - 0.5) dR
// and sits on row M - m; beam b is centred at theta_b = A/2 - (b + 0.5) A/Nb),
// and the inverse: the range and azimuth of a (row, column) coordinate.
struct PolarGrid {
  PolarGrid(int rows, int cols, const SonarDescription& d);
  double range_min, range_max, bin_size;
  double half_aperture, beam_width;
  int rows, cols;
  // The beams' azimuths when the description lists bearings (unequal
  // beams), port to starboard; empty for equally spaced beams. Between
  // centres, columns and azimuths are interpolated linearly; beyond the
  // outermost ones, by the spacing of the two outermost.
  std::vector<double> azimuths;

  double row_of(double r) const { return rows - ((r - range_min) / bin_size + 0.5); }
  double col_of(double theta) const {
    return azimuths.empty() ? (half_aperture - theta) / beam_width - 0.5 : tabled_col_of(theta);
  }
  double range_of_row(double row) const { return range_min + (rows - row - 0.5) * bin_size; }
  double azimuth_of_col(double col) const {
    return azimuths.empty() ? half_aperture - (col + 0.5) * beam_width : tabled_azimuth_of_col(col);
  }
  bool inside(double r, double theta) const {
    return r > range_min && r <= range_max && std::abs(theta) <= half_aperture;
  }

 private:
  double tabled_col_of(double theta) const;
  double tabled_azimuth_of_col(double col) const;
};

// The width of a fan image `height` pixels high: as wide as the fan's widest
// point (odd, so that the boresight runs along the centre column).
int fan_width(const SonarDescription& d, int height);

// polar: rows = M (row 0 farthest), cols = Nb (col 0 port-most). The fan has
// the sonar at the bottom centre, range upwards, port on the left; pixels
// outside the fan are 0. Bilinear in (range, azimuth). `height` is the image
// height in pixels; the width follows from the aperture.
GrayImage make_fan_image(const std::vector<std::uint8_t>& polar, int rows, int cols,
                         const SonarDescription& d, int height);

// The same view with its geometry worked out once: every fan pixel's polar
// neighbours and bilinear weights. A run that draws many frames of one sonar
// keeps one mapping and applies it per frame (make_fan_image builds one per
// call). apply() is const and may be called from several threads.
class FanMapping {
 public:
  FanMapping(int rows, int cols, const SonarDescription& d, int height);
  int width() const { return width_; }
  int height() const { return height_; }
  GrayImage apply(const std::vector<std::uint8_t>& polar) const;  // polar: rows x cols
  // The same bilinear view of a float polar image (rows x cols), not rounded,
  // into `fan` (height x width, row-major); pixels outside the fan get 0.
  void apply(const float* polar, float* fan) const;
  // For views of label masks, which are never blended: each fan pixel
  // inside the fan with its nearest polar pixel (the nearer of the two
  // bilinear neighbours along each axis, the farther one on a tie).
  struct NearestPixel {
    std::uint32_t fan, polar;
  };
  std::vector<NearestPixel> nearest_pixels() const;

  // Where fan pixels lie in the sonar's x-y plane: pixel centres are at
  // integer (x, y), x to the right, y down; (forward, port) are body x and y
  // in metres. The apex (the sonar) is at x = (width - 1) / 2, y = height - 1/2.
  double metres_per_pixel() const { return 1.0 / pixels_per_metre_; }
  void pixel_to_body(double x, double y, double& forward, double& port) const {
    forward = (height_ - (y + 0.5)) / pixels_per_metre_;
    port = (half_width_ - x) / pixels_per_metre_;
  }
  void body_to_pixel(double forward, double port, double& x, double& y) const {
    x = half_width_ - port * pixels_per_metre_;
    y = height_ - 0.5 - forward * pixels_per_metre_;
  }

 private:
  struct Tap {
    std::uint32_t pixel;         // index in the fan image
    std::uint32_t upper, lower;  // polar indices of the two neighbouring rows, first column
    std::uint32_t next_column;   // offset to the second column: 1, or 0 at the last one
    float row_t, column_t;       // bilinear fractions towards lower / next column
  };
  int rows_, cols_, width_, height_;
  int half_width_;
  double pixels_per_metre_;
  std::vector<Tap> taps_;  // pixels inside the fan only; the rest stay 0
};

}  // namespace sonar
