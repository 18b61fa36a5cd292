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
void apply_noise(const IntensityImage& intensity, const SonarDescription& d, std::int64_t frame,
                 FinalImage& out);

// The 8-bit image of out.values (in [0, max_intensity]) with the
// description's gamma: byte = round(255 (value / max)^gamma).
void encode_pixels(const SonarDescription& d, FinalImage& out);

}  // namespace sonar
