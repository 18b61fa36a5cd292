#include "registration/registrar.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

#include "imaging/noise.h"

namespace sonar::registration {

namespace {

constexpr double kPi = 3.14159265358979323846;

// Adds the time since construction to a stage's total when it ends.
class StageTimer {
 public:
  explicit StageTimer(double* total) : total_(total), start_(std::chrono::steady_clock::now()) {}
  ~StageTimer() {
    if (total_) *total_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

 private:
  double* total_;
  std::chrono::steady_clock::time_point start_;
};

double* stage(RegistrationWorkspace& ws, double StageTimes::*member) {
  return ws.times ? &(ws.times->*member) : nullptr;
}

// `image` into the top-left corner of a zero rows x cols buffer, then its full complex spectrum.
void padded_spectrum(const cv::Mat& image, cv::Size size, cv::Mat& padded, cv::Mat& spectrum) {
  padded.create(size, CV_32F);
  padded.setTo(0);
  image.copyTo(padded(cv::Rect(0, 0, image.cols, image.rows)));
  cv::dft(padded, spectrum, cv::DFT_COMPLEX_OUTPUT);
}

// `image` into a zero buffer of `size` with its centre on sample (0, 0)
// (quadrants wrapped round), then its full complex spectrum: an image centred
// on the origin has a spectrum whose phase turns slowly, which interpolates
// well between the DFT's samples.
void centred_spectrum(const cv::Mat& image, cv::Size size, cv::Mat& padded, cv::Mat& spectrum) {
  padded.create(size, CV_32F);
  padded.setTo(0);
  const int h0 = image.rows / 2, w0 = image.cols / 2;
  const int h1 = image.rows - h0, w1 = image.cols - w0;
  // image rows [h0, rows) go to [0, h1), rows [0, h0) to [N - h0, N); columns likewise
  image(cv::Rect(w0, h0, w1, h1)).copyTo(padded(cv::Rect(0, 0, w1, h1)));
  if (w0 > 0) image(cv::Rect(0, h0, w0, h1)).copyTo(padded(cv::Rect(size.width - w0, 0, w0, h1)));
  if (h0 > 0) image(cv::Rect(w0, 0, w1, h0)).copyTo(padded(cv::Rect(0, size.height - h0, w1, h0)));
  if (w0 > 0 && h0 > 0)
    image(cv::Rect(0, 0, w0, h0)).copyTo(padded(cv::Rect(size.width - w0, size.height - h0, w0, h0)));
  cv::dft(padded, spectrum, cv::DFT_COMPLEX_OUTPUT);
}

// out = window * (image - m), with m the mean that leaves out orthogonal to
// the window: whatever level the image has under the window would otherwise
// stay as a copy of the window, the same in both frames of a pair.
void windowed_zero_mean(const cv::Mat& image, const cv::Mat& window, cv::Mat& out) {
  cv::multiply(image, window, out);
  const double energy = window.dot(window);
  if (energy > 0) cv::scaleAdd(window, -out.dot(window) / energy, out, out);
}

// Keys' cubic convolution weights (a = -0.75, as OpenCV's INTER_CUBIC) of the
// four samples around fraction t.
inline void cubic_weights(float t, float w[4]) {
  const float a = -0.75f;
  const float t1 = t + 1, t2 = 1 - t, t3 = 2 - t;
  w[0] = ((a * t1 - 5 * a) * t1 + 8 * a) * t1 - 4 * a;
  w[1] = ((a + 2) * t - (a + 3)) * t * t + 1;
  w[2] = ((a + 2) * t2 - (a + 3)) * t2 * t2 + 1;
  w[3] = ((a * t3 - 5 * a) * t3 + 8 * a) * t3 - 4 * a;
}

}  // namespace

PolarSampler::PolarSampler(cv::Size spectrum, const std::vector<cv::Point2f>& at, int rows, int cols)
    : rows_(rows), cols_(cols) {
  // The frequencies reached, plus the cubic's reach, laid out without wrap.
  float x_min = 0, x_max = 0, y_min = 0, y_max = 0;
  for (const cv::Point2f& p : at) {
    x_min = std::min(x_min, p.x), x_max = std::max(x_max, p.x);
    y_min = std::min(y_min, p.y), y_max = std::max(y_max, p.y);
  }
  x0_ = static_cast<int>(std::floor(x_min)) - 2;
  y0_ = static_cast<int>(std::floor(y_min)) - 2;
  width_ = static_cast<int>(std::floor(x_max)) + 3 - x0_;
  height_ = static_cast<int>(std::floor(y_max)) + 3 - y0_;
  CV_Assert(width_ <= spectrum.width && height_ <= spectrum.height);
  for (int x = 0; x < width_; ++x) source_col_.push_back(((x + x0_) % spectrum.width + spectrum.width) % spectrum.width);
  for (int y = 0; y < height_; ++y)
    source_row_.push_back(((y + y0_) % spectrum.height + spectrum.height) % spectrum.height);
  for (const cv::Point2f& p : at) {
    const int x = static_cast<int>(std::floor(p.x)), y = static_cast<int>(std::floor(p.y));
    Tap t;
    t.offset = (y - 1 - y0_) * width_ + (x - 1 - x0_);
    cubic_weights(p.x - x, t.wx);
    cubic_weights(p.y - y, t.wy);
    taps_.push_back(t);
  }
}

void PolarSampler::magnitude(const cv::Mat& spectrum, std::vector<cv::Vec2f>& unwrapped, cv::Mat& out) const {
  unwrapped.resize(static_cast<std::size_t>(width_) * height_);
  for (int y = 0; y < height_; ++y) {
    const cv::Vec2f* src = spectrum.ptr<cv::Vec2f>(source_row_[y]);
    cv::Vec2f* dst = unwrapped.data() + static_cast<std::size_t>(y) * width_;
    for (int x = 0; x < width_; ++x) dst[x] = src[source_col_[x]];
  }
  out.create(rows_, cols_, CV_32F);
  float* o = out.ptr<float>();
  for (std::size_t k = 0; k < taps_.size(); ++k) {
    const Tap& t = taps_[k];
    const cv::Vec2f* base = unwrapped.data() + t.offset;
    float re = 0, im = 0;
    for (int j = 0; j < 4; ++j, base += width_) {
      float rre = 0, rim = 0;
      for (int i = 0; i < 4; ++i) {
        rre += t.wx[i] * base[i][0];
        rim += t.wx[i] * base[i][1];
      }
      re += t.wy[j] * rre;
      im += t.wy[j] * rim;
    }
    o[k] = std::sqrt(re * re + im * im);
  }
}

PlanarMotion compose(const PlanarMotion& a, const PlanarMotion& b) {
  const double c = std::cos(a.yaw), s = std::sin(a.yaw);
  return {a.x + c * b.x - s * b.y, a.y + s * b.x + c * b.y, a.yaw + b.yaw};
}

PlanarMotion inverse(const PlanarMotion& m) {
  const double c = std::cos(m.yaw), s = std::sin(m.yaw);
  return {-(c * m.x + s * m.y), -(-s * m.x + c * m.y), -m.yaw};
}

double empty_pixel_level(const SonarDescription& sonar) {
  if (sonar.noise.model == NoiseModel::Speckle) return -1.0;
  // The renderer's own noise on empty pixels (frame 0; 2^14 draws put the
  // mean within 0.1 of a grey level).
  IntensityImage empty;
  empty.rows = 1;
  empty.cols = 1 << 14;
  empty.values.assign(static_cast<std::size_t>(empty.cols), 0.0f);
  FinalImage out;
  apply_noise(empty, sonar, 0, out);
  double sum = 0.0;
  for (const std::uint8_t v : out.pixels) sum += v;
  return sum / static_cast<double>(out.pixels.size());
}

StaticProfile static_range_profile(const std::vector<const std::uint8_t*>& frames, int rows, int cols,
                                   const RegistrationOptions& options, double empty_level) {
  StaticProfile p;
  if (frames.empty() || rows < 1 || cols < 1) return p;
  const std::size_t pixels = static_cast<std::size_t>(rows) * cols;
  cv::Mat level(rows, cols, CV_32F, cv::Scalar(0));  // mean over the frames
  std::vector<double> sum(static_cast<std::size_t>(rows), 0.0), sum2(sum.size(), 0.0);
  for (const std::uint8_t* f : frames)
    for (int r = 0; r < rows; ++r) {
      float* l = level.ptr<float>(r);
      for (int c = 0; c < cols; ++c) {
        const double v = f[static_cast<std::size_t>(r) * cols + c];
        sum[r] += v;
        sum2[r] += v * v;
        l[c] += static_cast<float>(v);
      }
    }
  level /= static_cast<double>(frames.size());
  const double n = static_cast<double>(frames.size()) * cols;
  std::vector<float> contrast(sum.size());
  p.mean.resize(sum.size());
  for (int r = 0; r < rows; ++r) {
    p.mean[r] = static_cast<float>(sum[r] / n);
    contrast[r] = static_cast<float>(std::sqrt(std::max(0.0, sum2[r] / n - (sum[r] / n) * (sum[r] / n))));
  }
  p.weight.assign(pixels, 1.0f);
  const auto percentile = [](std::vector<float> v, double q) {
    const auto at = v.begin() + static_cast<std::ptrdiff_t>(q * (v.size() - 1));
    std::nth_element(v.begin(), at, v.end());
    return *at;
  };
  const auto median = [&](const std::vector<float>& v) { return percentile(v, 0.5); };
  // A band: the rows' mean levels, the darkest (the water column) and the
  // bright (98th percentile: a few rows of objects do not count), further
  // apart than twice the typical spread within a row; the band's rows are
  // those past a quarter of the way from the darkest to the bright.
  const float low = *std::min_element(p.mean.begin(), p.mean.end()), high = percentile(p.mean, 0.98);
  if (!(high - low > 2 * median(contrast))) return p;
  if (empty_level >= 0.0 && !(low - empty_level < 0.25 * (high - empty_level))) return p;  // no water column
  const float threshold = low + 0.25f * (high - low);
  std::vector<char> in_band(static_cast<std::size_t>(rows));
  for (int r = 0; r < rows; ++r) in_band[r] = p.mean[r] >= threshold;
  cv::GaussianBlur(level, level, cv::Size(0, 0), 0.5, 2.0, cv::BORDER_REPLICATE);
  int first = -1, last = -1;  // the rows' band: the longest run of band rows
  for (int r = 0, start = -1; r <= rows; ++r) {
    if (r < rows && in_band[r]) {
      if (start < 0) start = r;
    } else if (start >= 0) {
      if (r - start > last - first) first = start, last = r;
      start = -1;
    }
  }
  const int reach = 30;  // bins a beam's end may lie from the rows'
  std::vector<float> starts(static_cast<std::size_t>(cols)), ends(static_cast<std::size_t>(cols));
  for (int c = 0; c < cols; ++c) {
    const auto banded = [&](int r) { return level.at<float>(r, c) >= threshold; };
    int a = first, b = last;  // [a, b): grown or shrunk to where this beam crosses the threshold
    while (a > std::max(0, first - reach) && banded(a - 1)) --a;
    while (a < std::min(last - 1, first + reach) && !banded(a)) ++a;
    while (b < std::min(rows, last + reach) && banded(b)) ++b;
    while (b > std::max(a + 1, last - reach) && !banded(b - 1)) --b;
    starts[c] = static_cast<float>(a);
    ends[c] = static_cast<float>(b);
  }
  // Texture or noise can end a beam's run early or late: the ends,
  // median-filtered across the beams, then the parabola across the beams
  // nearest them (least squares): the ends of a flat bottom's band are a
  // smooth curve.
  const auto smoothed = [&](const std::vector<float>& v) {
    std::vector<float> m(v.size());
    const int h = 4;
    for (int c = 0; c < cols; ++c) {
      std::vector<float> w;
      for (int k = std::max(0, c - h); k <= std::min(cols - 1, c + h); ++k) w.push_back(v[k]);
      m[c] = median(w);
    }
    if (cols < 3) return m;
    cv::Mat a(cols, 3, CV_64F), b(cols, 1, CV_64F), coef;
    for (int c = 0; c < cols; ++c) {
      const double u = (c - 0.5 * (cols - 1)) / cols;
      a.at<double>(c, 0) = 1, a.at<double>(c, 1) = u, a.at<double>(c, 2) = u * u;
      b.at<double>(c) = m[c];
    }
    cv::solve(a, b, coef, cv::DECOMP_SVD);
    std::vector<float> out(v.size());
    for (int c = 0; c < cols; ++c) {
      const double u = (c - 0.5 * (cols - 1)) / cols;
      out[c] = static_cast<float>(coef.at<double>(0) + coef.at<double>(1) * u + coef.at<double>(2) * u * u);
    }
    return out;
  };
  starts = smoothed(starts);
  ends = smoothed(ends);
  // A step at the eroded ends, blurred along range: Phi((r - end) / sigma),
  // with the ends where the curve puts them, between rows. Ends at the
  // image's edges are left open (the fan's window ends the image there).
  const double e = options.band_erosion_bins, sigma = std::max(0.25, options.band_blur_bins);
  const auto step = [&](double x) { return 0.5 * std::erfc(-x / (sigma * std::sqrt(2.0))); };
  for (int c = 0; c < cols; ++c)
    for (int r = 0; r < rows; ++r) {
      double w = 1;
      if (starts[c] > 0) w *= step(r - (starts[c] + e));
      if (ends[c] < rows) w *= step((ends[c] - 1 - e) - r);
      p.weight[static_cast<std::size_t>(r) * cols + c] = static_cast<float>(w);
    }
  return p;
}

Registrar::Registrar(const SonarDescription& sonar, const RegistrationOptions& options, StaticProfile profile)
    : sonar_(sonar),
      options_(options),
      profile_(std::move(profile)),
      fan_(sonar.range_bins, sonar.beams, sonar,
           options.cartesian_height > 0 ? options.cartesian_height : sonar.range_bins) {
  const std::size_t bins = static_cast<std::size_t>(sonar.range_bins);
  if ((!profile_.mean.empty() && profile_.mean.size() != bins) ||
      (!profile_.weight.empty() && profile_.weight.size() != bins * sonar.beams))
    throw std::invalid_argument("Registrar: the static profile must have one value per range bin");
  if (!options_.subtract_static_profile) profile_.mean.clear();
  if (!options_.taper_static_band) profile_.weight.clear();
  const int shrink = options_.rotation_shrink;
  if (shrink < 1 || options_.rotation_radius_max >= 0.5 / shrink || options_.rotation_radius_min < 0 ||
      options_.rotation_radius_min >= options_.rotation_radius_max)
    throw std::invalid_argument("Registrar: rotation radii must satisfy 0 <= min < max < 0.5 / rotation_shrink cycles/px");
  const int width = fan_.width(), height = fan_.height();

  // The window: the fan's pixels, eroded and smoothed, so that it reaches
  // zero inside the fan's edges.
  std::vector<float> ones(static_cast<std::size_t>(sonar.range_bins) * sonar.beams, 1.0f);
  cv::Mat inside(height, width, CV_32F);
  fan_.apply(ones.data(), inside.ptr<float>());
  cv::Mat mask = inside > 0.5f;
  const int e = static_cast<int>(std::lround(options_.mask_erosion_px));
  if (e > 0)
    cv::erode(mask, mask, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * e + 1, 2 * e + 1)), cv::Point(-1, -1),
              1, cv::BORDER_CONSTANT, cv::Scalar(0));
  mask.convertTo(window_, CV_32F, 1.0 / 255);
  if (options_.mask_blur_sigma_px > 0)
    cv::GaussianBlur(window_, window_, cv::Size(0, 0), options_.mask_blur_sigma_px, options_.mask_blur_sigma_px,
                     cv::BORDER_CONSTANT);
  if (!profile_.weight.empty()) {
    // The band's weight, drawn by the same mapping.
    cv::Mat band(height, width, CV_32F);
    fan_.apply(profile_.weight.data(), band.ptr<float>());
    window_ = window_.mul(band);
  }

  // Rotation: the windowed fan shrunk, in a zero buffer larger than it
  // (so that its spectrum is sampled finely enough to interpolate),
  // its spectrum resampled at (radius, angle) with angles over [0, 180) deg
  // (the magnitude spectrum of a real image is symmetric).
  // Only the window's support (the seabed's band, when there is one).
  rotation_roi_ = cv::boundingRect(window_ > 1e-4f);
  if (rotation_roi_.empty()) rotation_roi_ = cv::Rect(0, 0, width, height);
  small_ = cv::Size((rotation_roi_.width + shrink - 1) / shrink, (rotation_roi_.height + shrink - 1) / shrink);
  rotation_dft_ = cv::Size(cv::getOptimalDFTSize(static_cast<int>(std::ceil(options_.rotation_padding * small_.width))),
                           cv::getOptimalDFTSize(static_cast<int>(std::ceil(options_.rotation_padding * small_.height))));
  const int radii = options_.rotation_radii, angles = options_.rotation_angles;
  std::vector<cv::Point2f> at;
  for (int i = 0; i < radii; ++i) {
    // cycles per pixel of the shrunk image
    const double rho = shrink * (options_.rotation_radius_min +
                            (options_.rotation_radius_max - options_.rotation_radius_min) * i / std::max(1, radii - 1));
    for (int j = 0; j < angles; ++j) {
      const double alpha = kPi * j / angles;
      at.emplace_back(static_cast<float>(rho * std::cos(alpha) * rotation_dft_.width),
                      static_cast<float>(rho * std::sin(alpha) * rotation_dft_.height));
    }
  }
  polar_sampler_ = PolarSampler(rotation_dft_, at, radii, angles);
  rotation_weights_ = gaussian_peak_weights(1, angles, options_.rotation_peak_sigma, options_.rotation_peak_sigma, 0.0);
  rotation_weight_sum_ = cv::sum(rotation_weights_)[0] * radii;
}

void Registrar::prepare(const std::uint8_t* polar, PreparedFrame& frame, RegistrationWorkspace& ws) const {
  {
    StageTimer t(stage(ws, &StageTimes::cartesian));
    const int rows = sonar_.range_bins, cols = sonar_.beams;
    ws.polar.resize(static_cast<std::size_t>(rows) * cols);
    for (int r = 0; r < rows; ++r) {
      const float level = profile_.mean.empty() ? 0.0f : profile_.mean[r];
      for (int c = 0; c < cols; ++c) {
        const std::size_t k = static_cast<std::size_t>(r) * cols + c;
        ws.polar[k] = polar[k] - level;
      }
    }
    frame.cartesian.create(fan_.height(), fan_.width(), CV_32F);
    fan_.apply(ws.polar.data(), frame.cartesian.ptr<float>());
  }
  StageTimer t(stage(ws, &StageTimes::rotation_spectrum));
  rotation_spectrum(frame.cartesian, window_, frame.rotation_spectrum, ws);
}

void Registrar::rotation_spectrum(const cv::Mat& cartesian, const cv::Mat& window, cv::Mat& out,
                                  RegistrationWorkspace& ws) const {
  windowed_zero_mean(cartesian(rotation_roi_), window(rotation_roi_), ws.a);
  cv::resize(ws.a, ws.small, small_, 0, 0, cv::INTER_AREA);
  centred_spectrum(ws.small, rotation_dft_, ws.padded, ws.spectrum);
  // The complex spectrum at the (radius, angle) samples (negative
  // frequencies wrap round the edges), then its magnitude.
  polar_sampler_.magnitude(ws.spectrum, ws.unwrapped, ws.polar_spectrum);
  cv::dft(ws.polar_spectrum, out, cv::DFT_ROWS | cv::DFT_COMPLEX_OUTPUT);
}

CorrelationPeak Registrar::angular_peak(const cv::Mat& a, const cv::Mat& b, RegistrationWorkspace& ws) const {
  row_summed_cross_power(a, b, rotation_weights_, ws.angular);
  return find_peak(ws.angular, rotation_weight_sum_, ws.correlation,
                   options_.max_rotation_deg / 180.0 * options_.rotation_angles);
}

cv::Mat Registrar::motion_map(const PlanarMotion& m) const {
  // Pixel u shows body point p = B(u) of frame i's axes, which frame j saw
  // at R(yaw)^T (p - t): three pixels and their images fix the map.
  const double c = std::cos(m.yaw), s = std::sin(m.yaw);
  cv::Point2f dst[3], src[3];
  const double corners[3][2] = {{0, 0}, {static_cast<double>(fan_.width()), 0}, {0, static_cast<double>(fan_.height())}};
  for (int k = 0; k < 3; ++k) {
    double f, q, x, y;
    fan_.pixel_to_body(corners[k][0], corners[k][1], f, q);
    f -= m.x;
    q -= m.y;
    fan_.body_to_pixel(c * f + s * q, -s * f + c * q, x, y);
    dst[k] = cv::Point2f(static_cast<float>(corners[k][0]), static_cast<float>(corners[k][1]));
    src[k] = cv::Point2f(static_cast<float>(x), static_cast<float>(y));
  }
  return cv::getAffineTransform(dst, src);
}

void Registrar::bring_back(const PreparedFrame& j, const PlanarMotion& motion, bool new_window,
                           RegistrationWorkspace& ws) const {
  StageTimer t(stage(ws, &StageTimes::derotation));
  const cv::Mat map = motion_map(motion);
  const int flags = cv::WARP_INVERSE_MAP | cv::INTER_LINEAR;
  if (new_window) {
    // The window moves by a fraction of a pixel between the last rounds: the
    // one worked out here serves them all.
    cv::warpAffine(window_, ws.warped_window, map, window_.size(), flags, cv::BORDER_CONSTANT, cv::Scalar(0));
    cv::multiply(window_, ws.warped_window, ws.common_window);
    ws.window_roi = cv::boundingRect(ws.common_window > 1e-4f);
    if (ws.window_roi.empty()) ws.window_roi = cv::Rect(0, 0, window_.cols, window_.rows);
    ws.reference_ready = false;
    ws.warped.create(j.cartesian.size(), CV_32F);
    ws.warped.setTo(0);
  }
  // Only the shared window's support is drawn: the map shifted to its corner.
  const cv::Rect roi = ws.window_roi;
  cv::Mat shifted = map.clone();
  shifted.at<double>(0, 2) += map.at<double>(0, 0) * roi.x + map.at<double>(0, 1) * roi.y;
  shifted.at<double>(1, 2) += map.at<double>(1, 0) * roi.x + map.at<double>(1, 1) * roi.y;
  cv::Mat part = ws.warped(roi);
  cv::warpAffine(j.cartesian, part, shifted, roi.size(), flags, cv::BORDER_CONSTANT, cv::Scalar(0));
}

void Registrar::translation_peak(const PreparedFrame& i, PairEstimate& e, int scale, bool residual,
                                 RegistrationWorkspace& ws) const {
  StageTimer t(stage(ws, &StageTimes::translation));
  // Only the window's support is transformed (the seabed's band, when there
  // is one), at sizes the DFT likes; weights are kept per size.
  const cv::Rect roi = ws.window_roi;
  const cv::Size dft(cv::getOptimalDFTSize((roi.width + scale - 1) / scale),
                     cv::getOptimalDFTSize((roi.height + scale - 1) / scale));
  auto cached = ws.weights.find({scale, dft.width, dft.height});
  if (cached == ws.weights.end()) {
    cv::Mat w = gaussian_peak_weights(dft.height, dft.width, options_.translation_peak_sigma_lateral / scale,
                                      options_.translation_peak_sigma / scale, scale * options_.translation_low_cut);
    const double sum = cv::sum(w)[0];
    cached = ws.weights.emplace(std::array<int, 3>{scale, dft.width, dft.height}, std::make_pair(w, sum)).first;
  }
  const cv::Mat& weights = cached->second.first;
  const double weight_sum = cached->second.second;
  // Frame i under the shared window: the same for every round at full scale.
  if (scale != 1 || !ws.reference_ready) {
    windowed_zero_mean(i.cartesian(roi), ws.common_window(roi), ws.a);
    if (scale != 1) cv::resize(ws.a, ws.a, cv::Size(), 1.0 / scale, 1.0 / scale, cv::INTER_AREA);
    padded_spectrum(ws.a, dft, ws.padded, ws.fa);
    ws.reference_ready = scale == 1;
  }
  windowed_zero_mean(ws.warped(roi), ws.common_window(roi), ws.b);
  if (scale != 1) cv::resize(ws.b, ws.b, cv::Size(), 1.0 / scale, 1.0 / scale, cv::INTER_AREA);
  padded_spectrum(ws.b, dft, ws.padded, ws.fb);
  normalised_cross_power(ws.fa, ws.fb, weights, ws.cross);
  const CorrelationPeak p = residual ? find_peak_near_zero(ws.cross, weight_sum, ws.correlation)
                                     : find_peak(ws.cross, weight_sum, ws.correlation,
                                                 options_.max_translation_m / (fan_.metres_per_pixel() * scale));
  // Frame j brought back at pixel u is frame i at u + (p.x, p.y): a body
  // displacement d with pixel(q + d) = pixel(q) + (p.x, p.y) is left, and
  // j(q) = i(R q + t + d).
  const double mpp = fan_.metres_per_pixel() * scale;
  e.motion.x += -p.y * mpp;
  e.motion.y += -p.x * mpp;
  e.translation_confidence = p.height;
  e.translation_psr = p.psr;
}

void Registrar::residual_rotation(const PreparedFrame& i, const PreparedFrame& j, PairEstimate& e, bool new_window,
                                  RegistrationWorkspace& ws) const {
  bring_back(j, e.motion, new_window, ws);
  StageTimer t(stage(ws, &StageTimes::rotation));
  if (new_window) rotation_spectrum(i.cartesian, ws.common_window, ws.ri.rotation_spectrum, ws);
  rotation_spectrum(ws.warped, ws.common_window, ws.rj.rotation_spectrum, ws);
  const CorrelationPeak p = angular_peak(ws.ri.rotation_spectrum, ws.rj.rotation_spectrum, ws);
  e.motion.yaw += -p.x * kPi / options_.rotation_angles;
  e.rotation_confidence = p.height;
}

PairEstimate Registrar::register_pair(const PreparedFrame& i, const PreparedFrame& j, RegistrationWorkspace& ws) const {
  PairEstimate e;
  {
    // Frame j's spectrum is frame i's turned by +yaw in pixel-frequency angle
    // (the fan's pixel axes are the body's mirrored), so the angular
    // correlation peaks at -yaw.
    StageTimer t(stage(ws, &StageTimes::rotation));
    const CorrelationPeak p = angular_peak(i.rotation_spectrum, j.rotation_spectrum, ws);
    e.motion.yaw = -p.x * kPi / options_.rotation_angles;
    e.rotation_confidence = p.height;
  }
  // The translation, first at half resolution.
  bring_back(j, e.motion, true, ws);
  translation_peak(i, e, 2, false, ws);
  // What does not move with the scene pulls both estimates towards zero, in
  // proportion to the motion left between the two images: the window (the
  // correlation of two windowed images is the scene's times the windows'
  // overlap, largest at zero shift), the spectra's sampling grid, and the
  // parts of the images that only one frame sees. Frame j brought back by
  // the estimate leaves a residual motion, and so a pull, a fraction as
  // large: each round measures that residual and adds it.
  // The window both frames share is worked out in the first round (the
  // motion is then known to a pixel or so): later rounds keep it, and with
  // it frame i's spectra.
  for (int k = 0; k < options_.rounds; ++k) {
    residual_rotation(i, j, e, k == 0, ws);
    bring_back(j, e.motion, false, ws);
    // The last round's peak is found on the whole surface, for its
    // peak-to-sidelobe ratio; before, the residual is known to be small.
    translation_peak(i, e, 1, k + 1 < options_.rounds, ws);
  }
  return e;
}

}  // namespace sonar::registration
