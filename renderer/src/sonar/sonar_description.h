#pragma once
// The sonar description: geometry of the fan, image size, intensity model,
// noise model and seed. Read from JSON (a file or a built-in preset in
// renderer/presets/*.json, the same files the Blender add-on reads).
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace sonar {

enum class IntensityMode {
  Paper,       // plain sum of C*L*S over the elevation rays (paper eq. 3): brightness depends on Nr
  Normalized,  // quadrature of eq. 1: sum of w_k*C*L*S with sum(w_k) = 1 over the aperture, times gain
};

enum class ElevationScheme {
  Paper,       // rays equally spaced in elevation (midpoints), each hit adds to one bin
  Stratified,  // one ray jittered uniformly inside each equal elevation stratum
  Footprint,   // adjacent rays on one surface spread their energy over the range interval between their hits
};

enum class BeamPattern { Uniform /* S(phi) = 1, the paper */, Sinc /* S = sinc^2 of the elevation angle scaled to the -3 dB width */ };

// The beams' pattern in azimuth (imaging/azimuth_pattern.h): how a beam
// answers an echo at another bearing than its own.
enum class AzimuthPattern {
  None,   // each beam sees its own column alone (the paper)
  Sinc2,  // a uniform line array: B = sinc^2, first side lobe -13.3 dB
  Hann,   // a Hann-tapered array: wider main lobe (1.63 x), first side lobe -31.5 dB
};

// How a textured material's reflectivity is looked up (paper II.A reads the
// texture's red channel at each hit).
enum class TextureFilter {
  Footprint,  // the texture's mean over the footprint the ray or range bin stands for (mip-mapped)
  Point,      // a bilinear lookup at the hit alone, as the paper's ray cast does
};

enum class NoiseModel {
  None,
  Paper,    // Gaussian on zero pixels, Rayleigh on object pixels (paper II.C), drawn anew every frame
  Speckle,  // frozen, spatially correlated Rayleigh speckle on the echo plus receiver noise (imaging/speckle.h)
};
enum class NoiseCombine { Add /* pixel = I + offset + Rayleigh(sigma) */, Multiply /* pixel = I * (offset + Rayleigh(sigma)) / mode */ };

struct NoiseParams {
  NoiseModel model = NoiseModel::Paper;
  double gaussian_mean = 35.0;
  double gaussian_std = 8.0;
  double rayleigh_offset = 50.0;
  double rayleigh_mode = 70.0;   // offset + sigma: the peak of the Rayleigh part
  NoiseCombine combine = NoiseCombine::Add;
  // Speckle model only (imaging/speckle.h). Full widths at half maximum of
  // the point-spread function's intensity: along range (metres; 0 = one
  // range bin) and in azimuth (degrees; 0 = the beam spacing). The
  // scatterers' lattice spacing in the world (metres; 0 = one range bin).
  // The receiver noise's mean power, on the intensity scale (>= 0).
  double range_resolution_m = 0.0;
  double beam_width_deg = 0.0;
  double scatterer_spacing_m = 0.0;
  double receiver_noise = 0.0;
  // The water column's frame-to-frame correlation, 0..1 (0: every frame
  // draws it anew). Each frame's water-column noise is a frozen part per
  // pixel (seed, pixel) plus a fresh part per frame (seed, frame, pixel),
  // mixed so that its distribution is unchanged and two frames correlate by
  // this value: the paper model's Gaussian values, the speckle model's
  // receiver-noise power.
  double frame_correlation = 0.0;
  // Looks: the number of independent scatterer fields (each with its own
  // receiver noise, through the same point-spread function) whose powers
  // are averaged, as a sonar averaging incoherent looks does: the echo
  // power's std/mean becomes 1 / sqrt(looks). A fractional value
  // L (ceil(L) fields, unequal weights) keeps that std/mean exactly. 1..64.
  double looks = 1.0;
};

// Two-way propagation loss (imaging/propagation.h). Intensity (power) falls
// as (r / 1 m)^(-2 n) * 10^(-2 alpha r / 10) from the sonar to a scatterer
// at range r and back: n is the one-way spreading exponent of the intensity
// (2 = spherical, "20 log r" one way, 40 log r two way; 1 = cylindrical),
// alpha the one-way absorption in dB/m. Zeros everywhere: no loss, as in the
// paper's model (the default).
struct PropagationParams {
  double spreading_exponent = 0.0;  // n, 0..4
  // alpha given (dB/m, >= 0), or computed from frequency_khz (> 0) and the
  // water's temperature, salinity, depth and pH by Francois & Garrison
  // (1982); not both.
  double absorption_db_per_m = 0.0;
  double frequency_khz = 0.0;       // 0: no computed absorption
  double temperature_c = 10.0;      // -2..40
  double salinity_ppt = 35.0;       // 0..45
  double depth_m = 10.0;            // 0..12000
  double ph = 8.0;                  // 6..9
};

// Time-varying gain as sonars apply it: X log10(r / 1 m) + 2 alpha r dB on
// the received power (X = 40 undoes spherical spreading both ways, 20 the
// "20 log r" of cylindrical). With X = 20 n and the propagation's alpha the
// loss is undone exactly: a uniform seabed reads range-flat. Applied after
// the receiver noise (the speckle model), which the gain raises with range
// as in real sonars' images. Zeros: no gain (the default).
struct TvgParams {
  double spreading_db_per_decade = 0.0;  // X, 0..80
  double absorption_db_per_m = 0.0;      // alpha, >= 0
};

struct SonarDescription {
  std::string name;                   // e.g. "DIDSON 300"
  std::string description;            // free text, carried into the run's sonar.json
  std::string source;                 // where the figures come from
  double azimuth_aperture_deg = 29.0; // full width across all beams, (0, 360)
  double elevation_aperture_deg = 14.0; // full elevation width, (0, 180)
  int beams = 96;                     // Nb, 1..65536
  // The beams' bearings as sonars list them, port to starboard (column 0
  // first), degrees from the boresight, positive to starboard: beam b's
  // azimuth is theta_b = -bearing_b. Strictly increasing, within
  // +-azimuth_aperture_deg / 2, one per beam; empty = equally spaced beams
  // (theta_b = A/2 - (b + 1/2) A/Nb).
  std::vector<double> beam_bearings_deg;
  int rays_per_beam = 700;            // Nr, 1..1048576 (elevation samples per beam)
  int azimuth_samples = 1;            // azimuth supersampling per beam, 1..1024
                                      // (beams * azimuth_samples * rays_per_beam <= 2^28 rays a frame)
  int range_bins = 512;               // M, 1..1048576
  double range_min_m = 0.0;           // >= 0, finite
  double range_max_m = 5.0;           // > range_min_m, finite
  IntensityMode intensity_mode = IntensityMode::Paper;
  double gain = 1.0;                  // multiplies the intensity (both modes), > 0, finite
  double max_intensity = 255.0;       // clamp, > 0, finite  (JSON: intensity.max)
  // The 8-bit encoding: byte = 255 (value / max)^gamma, 0.1..1; 1 = linear
  // (JSON: intensity.gamma). Sonars encode echo power with gamma 0.5, the amplitude.
  double gamma = 1.0;
  ElevationScheme elevation_scheme = ElevationScheme::Paper;
  // Footprint scheme only: a depth jump (an occluding edge, a shadow, a hit
  // next to a miss) between two rays is located by bisection to within
  // 1 / 2^ceil(log2 n) of their interval, dividing the error at edges by at
  // least n, for ceil(log2 n) extra rays per jump; 1 = no refinement. 1..1024.
  int edge_subdivisions = 1;
  BeamPattern beam_pattern = BeamPattern::Uniform;
  // Sinc pattern: the elevation beam's full width at half power (degrees,
  // 0..180): S = 1/2 at +-width / 2. 0 = the elevation aperture (the -3 dB
  // points at its edges). A sonar whose beam is narrower than the fan the
  // rays cover sees the seabed brightest where the beam's axis meets it.
  double elevation_beam_width_deg = 0.0;
  // The beams' azimuth pattern (imaging/azimuth_pattern.h): its shape, its
  // full width at half power (degrees, 0..180; 0 = the mean beam spacing
  // A / Nb), and the level below which its taps are dropped (dB under the
  // peak, 3..60).
  AzimuthPattern azimuth_pattern = AzimuthPattern::None;
  double azimuth_beam_width_deg = 0.0;
  double azimuth_sidelobe_floor_db = 40.0;
  TextureFilter texture_filter = TextureFilter::Footprint;
  NoiseParams noise;
  PropagationParams propagation;
  TvgParams tvg;
  std::uint64_t seed = 1;             // any unsigned 64-bit integer
};

// Field-by-field equality (a description written by to_json and parsed again
// compares equal: the round trip is exact).
bool operator==(const NoiseParams& a, const NoiseParams& b);
bool operator!=(const NoiseParams& a, const NoiseParams& b);
bool operator==(const PropagationParams& a, const PropagationParams& b);
bool operator==(const TvgParams& a, const TvgParams& b);
bool operator==(const SonarDescription& a, const SonarDescription& b);
bool operator!=(const SonarDescription& a, const SonarDescription& b);

// Parse and validate. Unknown fields are an error (a typo must not pass
// silently); "name", "description" and "source" are free text. Missing fields
// take the defaults above; null is not a default but a wrong type. Integer
// fields take JSON integers (or integral numbers such as 96.0). Throws
// InputError with file = source_name, location = "field <dotted name>" and a
// one-line message, e.g. "field noise.gaussian_std", "must be >= 0, got -1".
SonarDescription parse_sonar_description(const nlohmann::json& j, const std::string& source_name);
// A missing file, JSON that does not parse (location "line L, column C") or a
// field given twice is an InputError too.
SonarDescription load_sonar_description_file(const std::string& path);

// The resolved description as JSON (every field, so the file alone reproduces
// the run). Exact: parse_sonar_description(to_json(d), ...) == d.
nlohmann::json to_json(const SonarDescription& d);

// Built-in presets: renderer/presets/<id>.json. `name_or_path` is a preset id
// (e.g. "didson300") or a path to a JSON file (anything containing '/' or
// ending in ".json"). An unknown id is an InputError listing the ids there are.
std::vector<std::string> list_presets();                 // ids, sorted
// $SONAR_PRESET_DIR if set and not empty, else the installed presets (the
// program's folder/../share/sonarsim/presets) when there are, else the
// source tree's (a program run from its build folder).
std::string preset_directory();
SonarDescription resolve_sonar(const std::string& name_or_path);

// An upper bound on the taps of the azimuth pattern's cross-beam kernel,
// (2 R + 1) x beams (imaging/azimuth_pattern.h), from the farthest offset a
// kept tap can have over the finest beam spacing; 0 without a pattern. At
// most 2^25 (validate).
std::int64_t azimuth_kernel_taps_bound(const SonarDescription& d);

// Validate a description built in code (the same checks as parsing).
void validate(const SonarDescription& d, const std::string& source_name);

}  // namespace sonar
