#pragma once
// The beams' azimuth pattern (the description's `azimuth_pattern`): a real
// beamformer's beam b answers an echo at bearing theta with B(theta -
// theta_b), a main lobe of the sonar's horizontal beam width and side lobes,
// so that a bright target leaks into the neighbouring beams. Without it each
// beam sees its own column alone.
//
// B is the beam's two-way power pattern. A forward-looking sonar's projector
// insonifies the whole fan with one wide beam, flat across the few beam
// widths that matter here, and the receiver forms the narrow beams: B is
// the receive array's power pattern |A|^2 times a constant.
//   sinc2: a uniform line array, A(u) = sinc(u) = sin(pi u) / (pi u), half
//          power at u = 0.4429 (-3 dB width 0.886 lambda / aperture), first
//          side lobe -13.26 dB at u = 1.4303;
//   hann:  a Hann-tapered array, A(u) = sinc(u) + (sinc(u - 1) + sinc(u + 1)) / 2,
//          half power at u = 0.7203 (1.63 times the uniform array's width for
//          one aperture), first side lobe -31.5 dB at u = 2.36;
// with u = u_half * (theta - theta_b) / (W / 2) for the -3 dB width W
// (`azimuth_beam_width_deg`, 0 = the mean beam spacing): B = 1/2 at
// +-W / 2 whatever the shape. Offsets are angles (the pattern of a beam
// steered off the boresight is not widened: lens sonars' are not).
//
// The image a beam receives: the columns' echoes summed with weights
//   K[b][j] = B(theta_j - theta_b) * w_j / N_b,   N_b = sum_j B(theta_j - theta_b) * w_j,
// over the columns j whose B is at least the floor (10^(-floor_db / 10);
// `azimuth_sidelobe_floor_db`): the quadrature of the pattern's integral over
// the columns, each column (of width w_j, beam_width_rad: unequal beams are
// handled) contributing its echo once. A column's echo is already its
// beam's mean over the column's width (the footprint scheme's texture filter,
// azimuth_samples), the quadrature's cell: the pattern replaces the column's
// flat weight, it does not widen it again. The division by N_b keeps a
// uniform scene's brightness. The weights act on intensities (powers), before
// noise; the speckle model instead applies the amplitude taps
// sign(A) sqrt(K) to its complex field (the mean power is then the same
// sum), so that the beams' speckle correlates as the pattern says.
#include <cstdint>
#include <vector>

#include "imaging/image_formation.h"
#include "sonar/sonar_description.h"

namespace sonar {

// The power pattern B and the amplitude pattern A (signed; B = A^2) at an
// offset (radians) from the beam's axis, for the -3 dB full width (radians).
double azimuth_power_pattern(AzimuthPattern shape, double offset_rad, double width_rad);
double azimuth_amplitude_pattern(AzimuthPattern shape, double offset_rad, double width_rad);
// The -3 dB full width a description's pattern takes (radians).
double azimuth_beam_width_rad(const SonarDescription& d);

// The cross-beam kernel, computed once per run. Empty (no taps, nothing to
// do) when the description has no azimuth pattern.
class AzimuthKernel {
 public:
  explicit AzimuthKernel(const SonarDescription& d);
  bool empty() const { return radius_ < 0; }
  int radius() const { return radius_; }  // taps at offsets -radius..radius (in beams)
  // K[b][b + o] (0 beyond the fan or under the floor); amplitude: sign(A) sqrt(K).
  float weight(int beam, int offset) const { return taps_[index(beam, offset)]; }
  float amplitude(int beam, int offset) const { return amplitude_taps_[index(beam, offset)]; }
  // Tap o of every beam, contiguous: (2 radius + 1) rows of Nb.
  const std::vector<float>& power_taps() const { return taps_; }
  const std::vector<float>& amplitude_taps() const { return amplitude_taps_; }
  // image <- K image, row by row (`scratch`: one row). No-op when empty.
  // With `no_echo`, also marks the pixels whose intensity was 0 before (1;
  // else 0), for the paper's noise (apply_noise).
  void apply(IntensityImage& image, std::vector<float>& scratch, std::vector<std::uint8_t>* no_echo = nullptr) const;

 private:
  std::size_t index(int beam, int offset) const {
    return static_cast<std::size_t>(offset + radius_) * beams_ + beam;
  }
  int beams_ = 0;
  int radius_ = -1;
  std::vector<float> taps_, amplitude_taps_;
};

}  // namespace sonar
