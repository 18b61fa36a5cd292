#pragma once
// Noise (paper II.C) and the final 8-bit image.
#include <cstdint>
#include <vector>

#include "imaging/image_formation.h"
#include "sonar/sonar_description.h"

namespace sonar {

// Final image: clamp(noise(intensity)) to [0, max_intensity], then to 0..255
// (scaled by 255 / max_intensity, or 255 (value / max)^gamma with
// intensity.gamma below 1). Pixels with intensity == 0 get
// Gaussian(mean, std); others get the Rayleigh model (see NoiseCombine).
// Each pixel's random draw is a counter-based hash of (d.seed, frame, pixel
// index), so a frame's bytes do not depend on threads or on which frames are
// rendered.
struct FinalImage {
  int rows = 0, cols = 0;
  std::vector<float> values;        // after noise and clamping, in [0, max_intensity]
  std::vector<std::uint8_t> pixels; // the 8-bit image
};

// The paper's noise or none; the speckle model needs the frame's rays and
// pose (SpeckleModel, imaging/speckle.h): asked for here it is an
// std::invalid_argument.
// `no_echo`: per pixel, 1 where the pixel's own column had no echo before
// the azimuth pattern spread its neighbours' into it (AzimuthKernel::apply);
// such a pixel keeps the water column's Gaussian, plus what leaked in, rather
// than taking the echo's Rayleigh model for any trace of a side lobe.
// Without it, a pixel of intensity 0 is the water column.
void apply_noise(const IntensityImage& intensity, const SonarDescription& d, std::int64_t frame,
                 FinalImage& out, const std::vector<std::uint8_t>* no_echo = nullptr);

// The 8-bit image of out.values (in [0, max_intensity]) with the
// description's gamma: byte = round(255 (value / max)^gamma).
void encode_pixels(const SonarDescription& d, FinalImage& out);

}  // namespace sonar
