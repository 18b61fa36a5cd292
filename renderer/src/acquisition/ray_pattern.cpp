#include "acquisition/ray_pattern.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace sonar {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDegToRad = kPi / 180.0;

// sinc(x) = sin(pi x) / (pi x) falls to 1/sqrt(2) (sinc^2 to one half, -3 dB)
// at x = 0.44295; scaling phi by 2 * 0.44295 / W puts the -3 dB points of
// S(phi) = sinc^2 at phi = +-W/2: W = the elevation beam width, or the
// aperture E (the edges of the fan) when none is given.
constexpr double kSincHalfPowerX = 0.442946470689452;

double beam_pattern(BeamPattern pattern, double phi, double elevation_aperture) {
  if (pattern == BeamPattern::Uniform) return 1.0;
  const double x = kPi * 2.0 * kSincHalfPowerX * phi / elevation_aperture;
  if (std::abs(x) < 1e-8) return 1.0;
  const double s = std::sin(x) / x;
  return s * s;
}

// Stateless counter-based generator (splitmix64): the jitter of a ray depends
// only on (seed, ray index), never on the order rays are visited.
double uniform01(std::uint64_t seed, std::uint64_t index) {
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ull * (index + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  z ^= z >> 31;
  return static_cast<double>(z >> 11) * (1.0 / 9007199254740992.0);  // [0, 1), 53 bits
}

// Elevation of the rays of one column and the interval each stands for.
struct ElevationSample {
  double phi, lower, upper;
};

// Paper and stratified: Nr equal strata, one ray in each. Footprint: rays on
// the Nr - 1 interval edges including both aperture edges, so that the
// intervals between adjacent rays tile the whole aperture (the first and last
// ray stand for half an interval each).
ElevationSample elevation_sample(const SonarDescription& d, int row, int column) {
  const double E = d.elevation_aperture_deg * kDegToRad;
  const int Nr = d.rays_per_beam;
  if (d.elevation_scheme == ElevationScheme::Footprint && Nr > 1) {
    const double h = E / (Nr - 1);
    const double phi = row == Nr - 1 ? -E / 2 : E / 2 - row * h;
    return {phi, row == Nr - 1 ? -E / 2 : std::max(-E / 2, phi - h / 2),
            row == 0 ? E / 2 : std::min(E / 2, phi + h / 2)};
  }
  const double h = E / Nr;
  const double upper = E / 2 - row * h;
  const double lower = row == Nr - 1 ? -E / 2 : E / 2 - (row + 1) * h;
  if (d.elevation_scheme == ElevationScheme::Stratified) {
    const std::uint64_t index = static_cast<std::uint64_t>(row) * static_cast<std::uint64_t>(d.beams) *
                                    static_cast<std::uint64_t>(d.azimuth_samples) +
                                static_cast<std::uint64_t>(column);
    return {upper - uniform01(d.seed, index) * (upper - lower), lower, upper};
  }
  return {E / 2 - (row + 0.5) * h, lower, upper};
}

}  // namespace

double beam_azimuth_rad(const SonarDescription& d, int beam) {
  if (!d.beam_bearings_deg.empty()) return -d.beam_bearings_deg[static_cast<std::size_t>(beam)] * kDegToRad;
  const double A = d.azimuth_aperture_deg * kDegToRad;
  return A / 2 - (beam + 0.5) * A / d.beams;
}

double beam_width_rad(const SonarDescription& d, int beam) {
  if (d.beam_bearings_deg.empty() || d.beams < 2) return d.azimuth_aperture_deg * kDegToRad / d.beams;
  const int lo = std::max(beam - 1, 0), hi = std::min(beam + 1, d.beams - 1);
  return (beam_azimuth_rad(d, lo) - beam_azimuth_rad(d, hi)) / (hi - lo);
}

RayPattern make_ray_pattern(const SonarDescription& d) {
  if (d.beams < 1 || d.rays_per_beam < 1 || d.azimuth_samples < 1 || !(d.elevation_aperture_deg > 0.0) ||
      !(d.azimuth_aperture_deg > 0.0))
    throw std::invalid_argument("make_ray_pattern: description not validated");

  RayPattern p;
  p.beams = d.beams;
  p.azimuth_samples = d.azimuth_samples;
  p.rows = d.rays_per_beam;
  const int cols = p.columns();
  const double E = d.elevation_aperture_deg * kDegToRad;
  const double beam_width = d.azimuth_aperture_deg * kDegToRad / d.beams;
  p.column_width_rad = static_cast<float>(beam_width / d.azimuth_samples);

  // Sub-column s of a beam sits at the s-th of azimuth_samples equal midpoints
  // across the beam's width, port to starboard.
  const auto column_azimuth = [&](int col) {
    const int beam = col / d.azimuth_samples;
    const double width = beam_width_rad(d, beam);
    return beam_azimuth_rad(d, beam) + width / 2 - (col % d.azimuth_samples + 0.5) * width / d.azimuth_samples;
  };
  p.azimuth_rad.resize(static_cast<std::size_t>(cols));
  for (int col = 0; col < cols; ++col) p.azimuth_rad[static_cast<std::size_t>(col)] = static_cast<float>(column_azimuth(col));

  const std::size_t n = p.size();
  p.directions.resize(n);
  p.elevation_rad.resize(n);
  p.weight.resize(n);
  p.elevation_lower_rad.resize(n);
  p.elevation_upper_rad.resize(n);
  const bool normalized = d.intensity_mode == IntensityMode::Normalized;
  for (int row = 0; row < p.rows; ++row) {
    for (int col = 0; col < cols; ++col) {
      const std::size_t i = static_cast<std::size_t>(row) * cols + col;
      const ElevationSample e = elevation_sample(d, row, col);
      const double theta = column_azimuth(col);
      const Imath::V3d dir(std::cos(e.phi) * std::cos(theta), std::cos(e.phi) * std::sin(theta),
                           std::sin(e.phi));
      p.directions[i] = Imath::V3f(dir.normalized());
      p.elevation_rad[i] = static_cast<float>(e.phi);
      p.elevation_lower_rad[i] = static_cast<float>(e.lower);
      p.elevation_upper_rad[i] = static_cast<float>(e.upper);
      const double S = beam_pattern(d.beam_pattern, e.phi,
                                    d.elevation_beam_width_deg > 0.0 ? d.elevation_beam_width_deg * kDegToRad : E);
      p.weight[i] = static_cast<float>(normalized ? S * (e.upper - e.lower) / E / d.azimuth_samples : S);
    }
  }

  // Hits beyond the window never reach the image by themselves, but footprint
  // splatting uses a hit beyond Rmax to spread the interval that straddles it.
  const double margin = d.elevation_scheme == ElevationScheme::Footprint ? 0.5 : 1e-6;
  p.range_limit_m = static_cast<float>(d.range_max_m + margin * (d.range_max_m - d.range_min_m));
  return p;
}

}  // namespace sonar
