#pragma once
// Fourier-based registration of consecutive forward-looking sonar frames
// (Hurtos, Ribas, Cufi, Petillot, Salvi, J. Field Robotics 2015): the polar
// frames are drawn as Cartesian fans at a known metres per pixel (the
// renderer's FanMapping), weighted by a fan-shaped window with eroded,
// smoothed edges; the rotation comes from phase correlation of the
// polar-resampled magnitude spectra, the translation from phase correlation
// of the de-rotated images, both with sub-pixel peaks and a confidence.
//
// The plane of the motion: a fan pixel at range r and azimuth theta stands
// for every point of that range and azimuth whatever its elevation, drawn at
// (r cos theta, r sin theta) in the sonar's x-y plane (body x forward, y to
// port). The fan is the image of that plane, with each echo brought into it
// along its elevation arc, and the motion estimated is the rigid motion of
// that plane: translation along body x and y and rotation about body z, of
// frame j relative to frame i, in frame i's body axes.
//
// What does not move with the scene, and would pull every estimate towards
// zero (see README, "Registration"):
// - the fan's edges: the window goes smoothly to zero inside them (the fan
//   mask eroded, then blurred), so neither image has an edge;
// - the mean intensity of each range (the water column's noise floor, the
//   brighter band of the seabed): subtracted from every frame before the
//   Cartesian view (StaticProfile::mean), and what is left under the window
//   is made orthogonal to it;
// - the band's start and end, where the texture appears and disappears at
//   the same ranges in every frame: found from the contrast of each range
//   over the sequence, and tapered like the fan's edges (StaticProfile::weight);
// - the window itself: its overlap with its shifted self is largest at zero
//   shift, which pulls the correlation peak towards zero in proportion to the
//   shift; so do the fixed sampling grids. Frame j is brought back by the
//   estimate and the residual motion measured again (`refinements`), which
//   leaves a pull a fraction as large each round.
// The lowest frequencies, where the window's own spectrum lives, are left
// out of the translation's correlation.
#include <array>
#include <cstdint>
#include <map>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "imaging/fan_image.h"
#include "registration/phase_correlation.h"
#include "sonar/sonar_description.h"

namespace sonar::registration {

struct RegistrationOptions {
  int cartesian_height = 0;            // fan image height in pixels; 0 = range bins (m/px = Rmax / height)
  double mask_erosion_px = 6.0;        // the fan mask is eroded by this much ...
  double mask_blur_sigma_px = 3.0;     // ... then smoothed by a Gaussian of this std
  bool subtract_static_profile = true; // subtract the static profile's mean per range
  bool taper_static_band = true;       // weight the window by the static profile's band
  double band_erosion_bins = 6.0;      // the band is eroded by this many range bins ...
  double band_blur_bins = 3.0;         // ... then smoothed
  double translation_peak_sigma = 1.4; // px: width of the correlation peak the weights shape, along range
  // px, across the beams (columns): wider, as beams at the far range are
  // 2-3 px apart in the fan and their grid, the same in every frame, must not
  // count
  double translation_peak_sigma_lateral = 3.0;
  double translation_low_cut = 0.01;   // cycles/px: frequencies below are left out
  // Rotation: the windowed fan at half resolution, in a buffer twice its size
  // so that the complex spectrum is sampled finely enough to interpolate
  // (bicubic) at (radius, angle).
  int rotation_shrink = 2;             // the fan shrunk by this factor for the rotation's spectra ...
  double rotation_padding = 1.5;       // ... in a zero buffer this many times its size
  int rotation_angles = 512;           // samples of the spectrum's angle over 180 deg
  int rotation_radii = 96;            // samples of its radius
  double rotation_radius_min = 0.02;   // cycles per Cartesian pixel
  double rotation_radius_max = 0.16;
  double rotation_peak_sigma = 1.5;    // angle samples
  double max_rotation_deg = 10.0;      // largest turn and step between the frames of a pair that
  double max_translation_m = 0.3;      // the peaks are searched for
  int rounds = 2;                      // rounds of residual rotation, then translation (frame j brought back)
};

// Rigid motion in the sonar's x-y plane: frame j relative to frame i, in
// frame i's body axes (metres, radians; yaw from x towards y, i.e. to port).
struct PlanarMotion {
  double x = 0, y = 0, yaw = 0;
};
PlanarMotion compose(const PlanarMotion& a, const PlanarMotion& b);  // b after a, in a's frame
PlanarMotion inverse(const PlanarMotion& m);

struct PairEstimate {
  PlanarMotion motion;
  double rotation_confidence = 0;     // peak height of the angular correlation, 0..1
  double translation_confidence = 0;  // peak height of the translation correlation, 0..1
  double translation_psr = 0;         // its peak-to-sidelobe ratio
};

// What a frame contributes to every pair it is in, computed once.
struct PreparedFrame {
  cv::Mat cartesian;          // CV_32F fan (height x width): static profile removed, 0 outside the fan
  cv::Mat rotation_spectrum;  // CV_32FC2 radii x angles: DFT along the angle of the polar magnitude spectrum
};

// Seconds spent per stage, summed over calls (filled when a workspace has one).
struct StageTimes {
  double cartesian = 0, rotation_spectrum = 0;        // prepare()
  double rotation = 0, derotation = 0, translation = 0;  // register_pair()
};

// |spectrum| at fixed points (bicubic on the complex values, the DFT's
// periodic wrap), the points laid out as rows x cols.
class PolarSampler {
 public:
  PolarSampler() = default;
  PolarSampler(cv::Size spectrum, const std::vector<cv::Point2f>& at, int rows, int cols);
  void magnitude(const cv::Mat& spectrum, std::vector<cv::Vec2f>& unwrapped, cv::Mat& out) const;

 private:
  struct Tap {
    int offset;  // top-left of the 4 x 4 samples in the unwrapped block
    float wx[4], wy[4];
  };
  int rows_ = 0, cols_ = 0;
  int x0_ = 0, y0_ = 0, width_ = 0, height_ = 0;  // the block of the spectrum the taps reach
  std::vector<int> source_col_, source_row_;
  std::vector<Tap> taps_;
};

// Buffers of one thread.
struct RegistrationWorkspace {
  std::vector<float> polar;
  cv::Mat small, padded, spectrum, polar_spectrum;
  std::vector<cv::Vec2f> unwrapped;
  cv::Mat warped, warped_window, common_window, a, b, fa, fb, cross, angular;
  PreparedFrame ri, rj;  // rotation spectra of the brought-back pair
  bool reference_ready = false;  // fa holds frame i's spectrum under common_window
  cv::Rect window_roi;           // common_window's support
  std::map<std::array<int, 3>, std::pair<cv::Mat, double>> weights;  // (scale, DFT width, height) -> weights, sum
  CorrelationWorkspace correlation;
  StageTimes* times = nullptr;
};

// What of a sequence's frames does not move with the scene:
struct StaticProfile {
  std::vector<float> mean;    // per range bin: the mean over the beams and the frames
  // Per polar pixel (range_bins x beams): where the seabed's band is, 1
  // inside, eroded and smoothed along range. The band: the rows whose mean
  // level stands more than a quarter of the way from the darkest row's (the
  // water column's) to the bright rows' (98th percentile); along each beam
  // the band runs as far as the frames' mean level stays past that (a
  // tilted sonar sees a flat bottom's band curve). A seabed band fades with
  // range (a third as bright at its far end as at its near one, on the
  // paper's Fig. 5 scene), so a threshold midway between the rows' 10th and
  // 90th percentiles, or a band that must cover few rows, would end it
  // inside the seabed. 1 everywhere (no band to taper) when the darkest and
  // the bright rows are less than twice the rows' typical contrast
  // (standard deviation over beams and frames) apart, or when, with the
  // level of an empty pixel known (`empty_level`, the 8-bit mean of a pixel
  // without echo under the sonar's noise: empty_pixel_level), the darkest
  // row is no water column (not within a quarter of the way from the empty
  // level to the bright rows): the seabed then fills the image.
  std::vector<float> weight;
};
StaticProfile static_range_profile(const std::vector<const std::uint8_t*>& frames, int rows, int cols,
                                   const RegistrationOptions& options = {}, double empty_level = -1.0);

// The mean 8-bit value of a pixel without echo under the sonar's noise
// (the paper's: its Gaussian, clamped and encoded as the renderer does), or
// -1 when the noise model does not say (the speckle model's receiver noise
// depends on the frame).
double empty_pixel_level(const SonarDescription& sonar);

class Registrar {
 public:
  // `profile`: static_range_profile of the sequence, or empty for none.
  Registrar(const SonarDescription& sonar, const RegistrationOptions& options = {}, StaticProfile profile = {});

  const FanMapping& fan() const { return fan_; }
  const cv::Mat& window() const { return window_; }  // CV_32F, fan-sized
  const RegistrationOptions& options() const { return options_; }

  // polar: range_bins x beams, README layout.
  void prepare(const std::uint8_t* polar, PreparedFrame& frame, RegistrationWorkspace& ws) const;
  // The motion of j relative to i.
  PairEstimate register_pair(const PreparedFrame& i, const PreparedFrame& j, RegistrationWorkspace& ws) const;

 private:
  // 2x3 map from the pixels of frame j brought back by `motion` into frame
  // i's axes to frame j's pixels.
  cv::Mat motion_map(const PlanarMotion& motion) const;
  // Frame j brought back by `motion` (ws.warped), and with `new_window` the
  // window both frames then share (ws.common_window).
  void bring_back(const PreparedFrame& j, const PlanarMotion& motion, bool new_window,
                  RegistrationWorkspace& ws) const;
  // Frame i and the brought-back frame j correlated at 1/scale resolution:
  // the translation left is added to e.
  // With `residual`, the shift is known to be within a pixel or so.
  void translation_peak(const PreparedFrame& i, PairEstimate& e, int scale, bool residual,
                        RegistrationWorkspace& ws) const;
  // Frame j brought back by e.motion: the rotation left is added to e.
  // With `new_window`, the shared window and frame i's spectrum are made anew.
  void residual_rotation(const PreparedFrame& i, const PreparedFrame& j, PairEstimate& e, bool new_window,
                         RegistrationWorkspace& ws) const;
  void rotation_spectrum(const cv::Mat& cartesian, const cv::Mat& window, cv::Mat& out, RegistrationWorkspace& ws) const;
  CorrelationPeak angular_peak(const cv::Mat& a, const cv::Mat& b, RegistrationWorkspace& ws) const;

  SonarDescription sonar_;
  RegistrationOptions options_;
  StaticProfile profile_;
  FanMapping fan_;
  cv::Mat window_;
  cv::Rect rotation_roi_;  // the window's support
  cv::Size small_, rotation_dft_;
  PolarSampler polar_sampler_;
  cv::Mat rotation_weights_;
  double rotation_weight_sum_ = 0;
};

}  // namespace sonar::registration
