#pragma once
// Frozen speckle (noise.model = "speckle"): a physically based alternative to
// the paper's noise (II.C), which redraws every pixel independently at every
// frame.
//
// A resolution cell's echo is the coherent sum of many scatterers on the
// surface it covers: its complex amplitude is circular Gaussian, its
// amplitude Rayleigh (std/mean = sqrt(4/pi - 1) = 0.523), and it stays the
// same while the sonar and the surface keep still. Here:
//  1. each echo pixel (range bin, beam) is tied to the world point of the
//     surface its bin cuts in the beam's centre column: between two adjacent
//     rays that hit, the point on the chord of their hits at the bin's centre
//     range (a ray's own hit for a bin no pair spans);
//  2. the scatterers' complex reflection there is frozen: the world is cut
//     into cubic cells of `noise.scatterer_spacing_m`, each holding one unit
//     circular complex Gaussian (from a fixed table of 4096, picked by a hash
//     of seed and cell); points in different cells are independent, and as
//     the sonar moves the pixels' points cross into new cells one by one, so
//     the image decorrelates in proportion to the motion;
//  3. the sonar sees it through its point-spread function: the field times
//     the square root of the pixel's intensity is convolved with Gaussian
//     kernels along range and across beams whose intensity has the full
//     widths at half maximum `noise.range_resolution_m` and
//     `noise.beam_width_deg` (offsets from the beams' own azimuths, so
//     unequally spaced beams are handled), each scaled to unit energy (the
//     mean power stays the pixel's intensity). For white input of constant
//     intensity, the complex correlation at lag d is exp(-d^2 / (4 s^2)) with
//     s = FWHM / (2 sqrt(ln 2)), the power's the square of it;
//  4. receiver noise, a circular Gaussian of mean power `noise.receiver_noise`
//     drawn anew each frame (from seed, frame and pixel), is added to the
//     complex amplitude before the point-spread function (the beamformer and
//     the range filter shape it as they shape the echo); the value is the
//     power |U|^2, clamped at intensity.max and encoded with intensity.gamma
//     (0.5: the bytes are amplitudes, as sonars write them);
//  5. looks (`noise.looks` = L >= 1): K = ceil(L) independent scatterer
//     fields and receiver noises (look k's draws salted by k; look 0 is the
//     single look's), each through the point-spread function, whose powers
//     are averaged with weights w_k (sum 1, sum w_k^2 = 1 / L; equal for a
//     whole L): the power's std/mean is 1 / sqrt(L) (Gamma(L) for a whole L;
//     the amplitude's std/mean 0.523 at L = 1, 0.422 at 1.5, 0.363 at 2);
//  6. the sonar's time-varying gain (description's `tvg`,
//     imaging/propagation.h) multiplies the power after the receiver noise,
//     as a sonar's receiver does (so the noise floor rises with range).
// A sonar at rest gives the same speckle at every frame (they differ by the
// receiver noise alone); moving by a fraction of a cell slides the pixels'
// world points across the lattice and the speckle decorrelates, as real
// speckle does. Every draw is a hash: the bytes are the same whatever the
// thread count or frame range.
#include <complex>
#include <cstdint>
#include <vector>

#include <Imath/ImathVec.h>

#include "acquisition/ray_layers.h"
#include "acquisition/ray_pattern.h"
#include "imaging/image_formation.h"
#include "imaging/noise.h"
#include "sonar/sonar_description.h"
#include "trajectory/pose.h"

namespace sonar {

// Per-thread working memory of the speckle model, reused from frame to frame
// (empty unless the model is used).
struct SpeckleBuffers {
  std::vector<Imath::V3d> anchor;        // per pixel: the world point its scatterers sit at (echo_field, echo_power)
  std::vector<std::uint8_t> anchored;    // per pixel: 1 when it has a world point
  std::vector<std::uint64_t> cell;       // per anchored pixel: its scatterer cell's hash term
  // The echo pixels (positive intensity), the first echo_count entries: pixel, intensity, anchored, draw's term.
  std::vector<std::size_t> echo_at;
  std::vector<float> echo_value;
  std::vector<std::uint64_t> echo_anchored;  // all ones: anchored
  std::vector<std::uint64_t> echo_term;
  std::size_t echo_count = 0;
  std::vector<std::size_t> echo_saturated;  // the echoes of intensity +inf (saturating)
  std::vector<std::complex<float>> field;  // one look's complex amplitude
  std::vector<float> re, im, blurred_re, blurred_im;  // its planes, before and after the point-spread function
  std::vector<float> row;    // two rows between the range and the beam pass (both planes, zero-padded)
  std::vector<float> power;  // the looks' weighted mean power
};

// The frozen scatterer field at a world point: a unit circular complex
// Gaussian (E|g|^2 = 1), a function of (seed, position) alone.
std::complex<float> scatterer_field(std::uint64_t seed, const Imath::V3d& world, double spacing_m);

class SpeckleModel {
 public:
  explicit SpeckleModel(const SonarDescription& d);

  // The final image of a frame from its intensity, its rays (the pattern
  // they were cast with, and the pose they were cast from).
  void apply(const IntensityImage& intensity, const RayPattern& pattern, const RayLayers& rays, const Pose& pose,
             FinalImage& out, SpeckleBuffers& buffers) const;

  // The complex amplitude (echo and receiver noise, through the
  // point-spread function) of look `look` of a frame whose pixels' world
  // points are given (anchored[i] = 0: no echo point), into buffers.field.
  void echo_field(const IntensityImage& intensity, std::int64_t frame, SpeckleBuffers& buffers, int look = 0) const;
  // The looks' weighted mean of |U|^2, times the TVG, into buffers.power.
  void echo_power(const IntensityImage& intensity, std::int64_t frame, SpeckleBuffers& buffers) const;

  // The looks' weights (sum 1, sum of squares 1 / noise.looks).
  const std::vector<double>& look_weights() const { return look_weights_; }

  double spacing_m() const { return spacing_; }
  const std::vector<float>& range_kernel() const { return range_kernel_; }
  const std::vector<float>& beam_kernel(int beam) const { return beam_kernels_[static_cast<std::size_t>(beam)]; }

 private:
  void find_anchors(const IntensityImage& intensity, const RayPattern& pattern, const RayLayers& rays,
                    const Pose& pose, SpeckleBuffers& buffers) const;
  // The anchored pixels' cell terms (buffers.cell, the same for every
  // look) from their world points (buffers.anchor). find_anchors finds the
  // cell terms themselves.
  void find_cells(const IntensityImage& intensity, SpeckleBuffers& buffers) const;
  // echo_power once the cell terms are found.
  void power_of_looks(const IntensityImage& intensity, std::int64_t frame, SpeckleBuffers& buffers) const;
  // Look `look`'s frozen receiver noise (seed, pixel) of n pixels, its planes.
  void frozen_noise(int look, std::size_t n, std::vector<float>& re, std::vector<float>& im) const;
  // One look's complex amplitude through the point-spread function, into buffers.re and buffers.im.
  void blurred_look(const IntensityImage& intensity, std::int64_t frame, SpeckleBuffers& buffers, int look) const;

  SonarDescription d_;
  double spacing_;                              // scatterer lattice, metres
  std::vector<float> range_kernel_;             // taps -K..K along range, unit energy
  std::vector<std::vector<float>> beam_kernels_;  // per beam: taps -K..K across beams, unit energy
  // Tap k's weight at every beam: (2K + 1) rows of `tap_stride_` >= Nb (0
  // beyond the fan and past Nb).
  std::vector<float> beam_taps_;
  int beam_radius_ = 0;
  int tap_stride_ = 0;
  // Per block of the beam pass's columns b: its offsets with a tap that is
  // not 0, block_offsets_[block_first_[b] .. block_first_[b + 1]).
  std::vector<int> block_first_, block_offsets_;
  std::vector<float> range_taps_padded_;  // 0, the range taps, 0
  // Per look: the receiver noise's frozen part (noise.frame_correlation > 0)
  // of every pixel, real and imaginary planes, drawn once per run (the same
  // at every frame); empty when there is none.
  std::vector<std::vector<float>> frozen_re_, frozen_im_;
  std::vector<double> look_weights_;
  std::vector<float> tvg_;  // per row, empty: no TVG
};

}  // namespace sonar
