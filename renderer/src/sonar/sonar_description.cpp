#include "sonar/sonar_description.h"

#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <set>
#include <sstream>

#include "common/data_path.h"
#include "common/error.h"
#include "common/input_file.h"
#include "common/json_depth.h"

#ifndef SONAR_PRESET_DIR
#define SONAR_PRESET_DIR "renderer/presets"
#endif

namespace sonar {
namespace {

using nlohmann::json;

// The limits of the description. The ray count bounds the per-frame ray
// layers (range, reflectivity, incidence, hit: ~16 bytes a ray -> 4 GiB at 2^28).
struct IntLimits {
  std::int64_t min, max;
};
constexpr IntLimits kBeamsLimits{1, 65536};
constexpr IntLimits kRaysPerBeamLimits{1, 1048576};
constexpr IntLimits kAzimuthSamplesLimits{1, 1024};
constexpr IntLimits kEdgeSubdivisionsLimits{1, 1024};
constexpr IntLimits kRangeBinsLimits{1, 1048576};
constexpr std::int64_t kMaxRaysPerFrame = std::int64_t(1) << 28;
// The image (range_bins x beams) bounds the per-frame images: sums (double),
// intensity and final values (float), pixels: ~17 bytes a pixel.
constexpr std::int64_t kMaxPixelsPerFrame = std::int64_t(1) << 28;
// The azimuth pattern's kernel: power and amplitude taps, 8 bytes a tap -> 256 MiB.
constexpr std::int64_t kMaxAzimuthKernelTaps = std::int64_t(1) << 25;

template <class E>
struct EnumName {
  E value;
  const char* name;
};
constexpr std::array<EnumName<IntensityMode>, 2> kIntensityModes{
    {{IntensityMode::Paper, "paper"}, {IntensityMode::Normalized, "normalized"}}};
constexpr std::array<EnumName<ElevationScheme>, 3> kElevationSchemes{
    {{ElevationScheme::Paper, "paper"},
     {ElevationScheme::Stratified, "stratified"},
     {ElevationScheme::Footprint, "footprint"}}};
constexpr std::array<EnumName<BeamPattern>, 2> kBeamPatterns{
    {{BeamPattern::Uniform, "uniform"}, {BeamPattern::Sinc, "sinc"}}};
constexpr std::array<EnumName<AzimuthPattern>, 3> kAzimuthPatterns{
    {{AzimuthPattern::None, "none"}, {AzimuthPattern::Sinc2, "sinc2"}, {AzimuthPattern::Hann, "hann"}}};
constexpr std::array<EnumName<TextureFilter>, 2> kTextureFilters{
    {{TextureFilter::Footprint, "footprint"}, {TextureFilter::Point, "point"}}};
constexpr std::array<EnumName<NoiseModel>, 3> kNoiseModels{
    {{NoiseModel::Paper, "paper"}, {NoiseModel::None, "none"}, {NoiseModel::Speckle, "speckle"}}};
constexpr std::array<EnumName<NoiseCombine>, 2> kNoiseCombines{
    {{NoiseCombine::Add, "add"}, {NoiseCombine::Multiply, "multiply"}}};

template <class E, std::size_t N>
const char* name_of(const std::array<EnumName<E>, N>& names, E value) {
  for (const auto& n : names)
    if (n.value == value) return n.name;
  return nullptr;
}

template <class E, std::size_t N>
std::string list_names(const std::array<EnumName<E>, N>& names) {
  std::string s;
  for (const auto& n : names) s += (s.empty() ? "" : ", ") + std::string(n.name);
  return s;
}

// Shortest text that reads back as the same double ("-1", "96.5", "inf").
std::string number_text(double v) {
  char buf[64];
  auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

// A JSON value quoted in an error message, kept short and on one line.
std::string value_text(const json& v) {
  std::string s = v.dump();
  if (s.size() > 40) s = s.substr(0, 37) + "...";
  return s;
}

[[noreturn]] void fail(const std::string& source, const std::string& field, const std::string& message) {
  throw InputError(source, "field " + field, message);
}

std::string range_message(IntLimits lim, const std::string& got) {
  return "must be between " + std::to_string(lim.min) + " and " + std::to_string(lim.max) + ", got " + got;
}

void check_int(const std::string& source, const std::string& field, std::int64_t v, IntLimits lim) {
  if (v < lim.min || v > lim.max) fail(source, field, range_message(lim, std::to_string(v)));
}

void check_finite(const std::string& source, const std::string& field, double v) {
  if (!std::isfinite(v)) fail(source, field, "must be finite, got " + number_text(v));
}

// Ranges are cast, and intensities noised and clamped, in float
// (acquisition/, imaging/noise.cpp): a value that is finite in double can be
// infinite or zero there, and the arithmetic on it NaN.
constexpr double kFloatMax = std::numeric_limits<float>::max();
// The Rayleigh radius and the Gaussian's |r cos| reach 5.9 (2^-24 uniforms).
constexpr double kLargestDraw = 6.0;

void check_float(const std::string& source, const std::string& field, double v) {
  check_finite(source, field, v);
  if (!(std::fabs(v) <= kFloatMax))
    fail(source, field, "must be within the float range (+-3.4e38) it is computed in, got " + number_text(v));
}

// Reads the fields of one JSON object and remembers which keys it consumed, so
// that whatever is left over (a typo, a field of another version) is reported.
class ObjectReader {
 public:
  ObjectReader(const json& object, std::string prefix, const std::string& source)
      : object_(object), prefix_(std::move(prefix)), source_(source) {}

  std::string field(const char* key) const { return prefix_ + key; }

  void text(const char* key, std::string& out) {
    if (const json* v = take(key)) {
      if (!v->is_string()) fail(source_, field(key), "must be a string, got " + value_text(*v));
      out = v->get<std::string>();
    }
  }

  void real(const char* key, double& out) {
    if (const json* v = take(key)) {
      if (!v->is_number()) fail(source_, field(key), "must be a number, got " + value_text(*v));
      out = v->get<double>();
    }
  }

  // An integer field; a float with an integral value (96.0) is accepted.
  void integer(const char* key, int& out, IntLimits lim) {
    if (const json* v = take(key)) {
      const double x = v->is_number() ? v->get<double>() : 0.0;
      if (!v->is_number() || (v->is_number_float() && std::floor(x) != x))
        fail(source_, field(key), "must be an integer, got " + value_text(*v));
      if (!(x >= double(lim.min) && x <= double(lim.max))) fail(source_, field(key), range_message(lim, value_text(*v)));
      out = int(x);
    }
  }

  void unsigned64(const char* key, std::uint64_t& out) {
    if (const json* v = take(key)) {
      const std::string what = "must be an unsigned 64-bit integer (0 to 18446744073709551615), got ";
      if (v->is_number_unsigned()) {
        out = v->get<std::uint64_t>();
      } else if (v->is_number_float() && std::floor(v->get<double>()) == v->get<double>() &&
                 v->get<double>() >= 0.0 && v->get<double>() < 18446744073709551616.0) {
        out = std::uint64_t(v->get<double>());
      } else {
        fail(source_, field(key), what + value_text(*v));
      }
    }
  }

  // An array of numbers.
  void reals(const char* key, std::vector<double>& out) {
    if (const json* v = take(key)) {
      if (!v->is_array()) fail(source_, field(key), "must be an array of numbers, got " + value_text(*v));
      out.clear();
      for (std::size_t i = 0; i < v->size(); ++i) {
        const json& x = (*v)[i];
        if (!x.is_number())
          fail(source_, field(key) + "[" + std::to_string(i) + "]", "must be a number, got " + value_text(x));
        out.push_back(x.get<double>());
      }
    }
  }

  template <class E, std::size_t N>
  void choice(const char* key, E& out, const std::array<EnumName<E>, N>& names) {
    if (const json* v = take(key)) {
      if (v->is_string()) {
        for (const auto& n : names) {
          if (*v == n.name) {
            out = n.value;
            return;
          }
        }
      }
      fail(source_, field(key), "must be one of " + list_names(names) + ", got " + value_text(*v));
    }
  }

  // A nested object, or nullptr when the field is absent.
  const json* object(const char* key) {
    const json* v = take(key);
    if (v && !v->is_object()) fail(source_, field(key), "must be an object, got " + value_text(*v));
    return v;
  }

  void reject_unknown() const {
    for (const auto& item : object_.items()) {
      if (known_.count(item.key())) continue;
      std::string all;
      for (const auto& k : known_) all += (all.empty() ? "" : ", ") + k;
      fail(source_, prefix_ + item.key(), "unknown field (known fields here: " + all + ")");
    }
  }

 private:
  const json* take(const char* key) {
    known_.insert(key);
    auto it = object_.find(key);
    return it == object_.end() ? nullptr : &*it;
  }

  const json& object_;
  std::string prefix_;
  const std::string& source_;
  std::set<std::string> known_;
};

void read_intensity(ObjectReader& r, SonarDescription& d) {
  r.choice("mode", d.intensity_mode, kIntensityModes);
  r.real("gain", d.gain);
  r.real("max", d.max_intensity);
  r.real("gamma", d.gamma);
}

void read_noise(ObjectReader& r, NoiseParams& n) {
  r.choice("model", n.model, kNoiseModels);
  r.real("gaussian_mean", n.gaussian_mean);
  r.real("gaussian_std", n.gaussian_std);
  r.real("rayleigh_offset", n.rayleigh_offset);
  r.real("rayleigh_mode", n.rayleigh_mode);
  r.choice("combine", n.combine, kNoiseCombines);
  r.real("range_resolution_m", n.range_resolution_m);
  r.real("beam_width_deg", n.beam_width_deg);
  r.real("scatterer_spacing_m", n.scatterer_spacing_m);
  r.real("receiver_noise", n.receiver_noise);
  r.real("looks", n.looks);
  r.real("frame_correlation", n.frame_correlation);
}

void read_propagation(ObjectReader& r, PropagationParams& p) {
  r.real("spreading_exponent", p.spreading_exponent);
  r.real("absorption_db_per_m", p.absorption_db_per_m);
  r.real("frequency_khz", p.frequency_khz);
  r.real("temperature_c", p.temperature_c);
  r.real("salinity_ppt", p.salinity_ppt);
  r.real("depth_m", p.depth_m);
  r.real("ph", p.ph);
}

void read_tvg(ObjectReader& r, TvgParams& t) {
  r.real("spreading_db_per_decade", t.spreading_db_per_decade);
  r.real("absorption_db_per_m", t.absorption_db_per_m);
}

template <class E, std::size_t N>
void check_enum(const std::string& source, const std::string& field, E value,
                const std::array<EnumName<E>, N>& names) {
  if (!name_of(names, value))
    fail(source, field, "holds no known value (expected one of " + list_names(names) + ")");
}

// Line and column (1-based) of the character at byte offset `index`.
std::pair<std::size_t, std::size_t> line_and_column(const std::string& text, std::size_t index) {
  index = std::min(index, text.size());
  const std::size_t line = 1 + std::count(text.begin(), text.begin() + index, '\n');
  const std::size_t line_start = index == 0 ? 0 : text.rfind('\n', index - 1);
  const std::size_t column = line_start == std::string::npos || index == 0 ? index + 1 : index - line_start;
  return {line, column};
}

// nlohmann's what() reads "[json.exception.parse_error.101] parse error at
// line 1, column 5: <detail>"; the location is ours, keep the detail.
std::string parse_error_detail(const nlohmann::json::parse_error& e) {
  std::string s = e.what();
  const auto bracket = s.find(']');
  const auto colon = s.find(": ", bracket == std::string::npos ? 0 : bracket);
  if (colon != std::string::npos) s = s.substr(colon + 2);
  std::replace(s.begin(), s.end(), '\n', ' ');
  return s;
}

// nlohmann keeps the last of repeated keys without a word; in a hand-edited
// description a repeated field is a mistake, so the parser callback refuses it.
json::parser_callback_t repeated_key_check(const std::string& path) {
  struct Object {
    std::string prefix;  // dotted name of the object, "" or "noise."
    std::set<std::string> keys;
    std::string last_key;
  };
  auto open = std::make_shared<std::vector<Object>>();
  return [open, path](int /*depth*/, json::parse_event_t event, json& parsed) {
    if (event == json::parse_event_t::object_start) {
      open->push_back({open->empty() ? "" : open->back().prefix + open->back().last_key + ".", {}, {}});
    } else if (event == json::parse_event_t::object_end) {
      open->pop_back();
    } else if (event == json::parse_event_t::key) {
      Object& o = open->back();
      o.last_key = parsed.get<std::string>();
      if (!o.keys.insert(o.last_key).second)
        throw InputError(path, "field " + o.prefix + o.last_key, "appears twice in the file");
    }
    return true;
  };
}

}  // namespace

std::int64_t azimuth_kernel_taps_bound(const SonarDescription& d) {
  if (d.azimuth_pattern == AzimuthPattern::None) return 0;
  constexpr double kPi = 3.14159265358979323846;
  // Past the main lobe |A| < 1 / (pi |u|); half power at u = 0.4429 (sinc2), 0.7203 (hann).
  const double half = d.azimuth_pattern == AzimuthPattern::Hann ? 0.7202 : 0.4429;
  const double u_max = std::max(2.0, 1.0 / (kPi * std::pow(10.0, -d.azimuth_sidelobe_floor_db / 20.0)));
  const double width = d.azimuth_beam_width_deg > 0.0 ? d.azimuth_beam_width_deg : d.azimuth_aperture_deg / d.beams;
  double finest = d.azimuth_aperture_deg / d.beams;
  for (std::size_t i = 1; i < d.beam_bearings_deg.size(); ++i)
    finest = std::min(finest, d.beam_bearings_deg[i] - d.beam_bearings_deg[i - 1]);
  const double reach_beams = u_max * 0.5 * width / half / finest;
  const std::int64_t radius =
      reach_beams >= d.beams ? d.beams - 1 : std::min<std::int64_t>(d.beams - 1, std::int64_t(std::ceil(reach_beams)));
  return (2 * radius + 1) * std::int64_t(d.beams);
}

bool operator==(const NoiseParams& a, const NoiseParams& b) {
  return a.model == b.model && a.gaussian_mean == b.gaussian_mean && a.gaussian_std == b.gaussian_std &&
         a.rayleigh_offset == b.rayleigh_offset && a.rayleigh_mode == b.rayleigh_mode && a.combine == b.combine &&
         a.range_resolution_m == b.range_resolution_m && a.beam_width_deg == b.beam_width_deg &&
         a.scatterer_spacing_m == b.scatterer_spacing_m && a.receiver_noise == b.receiver_noise &&
         a.looks == b.looks && a.frame_correlation == b.frame_correlation;
}
bool operator!=(const NoiseParams& a, const NoiseParams& b) { return !(a == b); }

bool operator==(const PropagationParams& a, const PropagationParams& b) {
  return a.spreading_exponent == b.spreading_exponent && a.absorption_db_per_m == b.absorption_db_per_m &&
         a.frequency_khz == b.frequency_khz && a.temperature_c == b.temperature_c &&
         a.salinity_ppt == b.salinity_ppt && a.depth_m == b.depth_m && a.ph == b.ph;
}

bool operator==(const TvgParams& a, const TvgParams& b) {
  return a.spreading_db_per_decade == b.spreading_db_per_decade && a.absorption_db_per_m == b.absorption_db_per_m;
}

bool operator==(const SonarDescription& a, const SonarDescription& b) {
  return a.name == b.name && a.description == b.description && a.source == b.source &&
         a.azimuth_aperture_deg == b.azimuth_aperture_deg && a.elevation_aperture_deg == b.elevation_aperture_deg &&
         a.beams == b.beams && a.beam_bearings_deg == b.beam_bearings_deg && a.rays_per_beam == b.rays_per_beam && a.azimuth_samples == b.azimuth_samples &&
         a.range_bins == b.range_bins && a.range_min_m == b.range_min_m && a.range_max_m == b.range_max_m &&
         a.intensity_mode == b.intensity_mode && a.gain == b.gain && a.max_intensity == b.max_intensity &&
         a.gamma == b.gamma &&
         a.elevation_scheme == b.elevation_scheme && a.edge_subdivisions == b.edge_subdivisions &&
         a.beam_pattern == b.beam_pattern &&
         a.elevation_beam_width_deg == b.elevation_beam_width_deg && a.azimuth_pattern == b.azimuth_pattern &&
         a.azimuth_beam_width_deg == b.azimuth_beam_width_deg &&
         a.azimuth_sidelobe_floor_db == b.azimuth_sidelobe_floor_db && a.texture_filter == b.texture_filter && a.noise == b.noise &&
         a.propagation == b.propagation && a.tvg == b.tvg && a.seed == b.seed;
}
bool operator!=(const SonarDescription& a, const SonarDescription& b) { return !(a == b); }

void validate(const SonarDescription& d, const std::string& source) {
  const double az = d.azimuth_aperture_deg, el = d.elevation_aperture_deg;
  if (!(az > 0.0 && az < 360.0))
    fail(source, "azimuth_aperture_deg", "must be in (0, 360) degrees, got " + number_text(az));
  if (!(el > 0.0 && el < 180.0))
    fail(source, "elevation_aperture_deg", "must be in (0, 180) degrees, got " + number_text(el));

  check_int(source, "beams", d.beams, kBeamsLimits);
  check_int(source, "rays_per_beam", d.rays_per_beam, kRaysPerBeamLimits);
  check_int(source, "azimuth_samples", d.azimuth_samples, kAzimuthSamplesLimits);
  check_int(source, "edge_subdivisions", d.edge_subdivisions, kEdgeSubdivisionsLimits);
  check_int(source, "range_bins", d.range_bins, kRangeBinsLimits);
  const std::int64_t rays = std::int64_t(d.beams) * d.azimuth_samples * d.rays_per_beam;
  if (rays > kMaxRaysPerFrame)
    fail(source, "rays_per_beam",
         "beams * azimuth_samples * rays_per_beam = " + std::to_string(d.beams) + " * " +
             std::to_string(d.azimuth_samples) + " * " + std::to_string(d.rays_per_beam) + " = " +
             std::to_string(rays) + " rays a frame, more than the limit of " + std::to_string(kMaxRaysPerFrame));

  if (!d.beam_bearings_deg.empty()) {
    const std::vector<double>& t = d.beam_bearings_deg;
    if (t.size() != static_cast<std::size_t>(d.beams))
      fail(source, "beam_bearings_deg",
           "must list one bearing per beam (" + std::to_string(d.beams) + "), got " + std::to_string(t.size()));
    for (std::size_t i = 0; i < t.size(); ++i) {
      const std::string field = "beam_bearings_deg[" + std::to_string(i) + "]";
      check_finite(source, field, t[i]);
      if (!(std::abs(t[i]) <= az / 2))
        fail(source, field, "must be within +-azimuth_aperture_deg / 2 (" + number_text(az / 2) + "), got " +
                                number_text(t[i]));
      if (i > 0 && !(t[i] > t[i - 1]))
        fail(source, field, "must be greater than the bearing before it (" + number_text(t[i - 1]) + "), got " +
                                number_text(t[i]));
    }
  }

  const std::int64_t pixels = std::int64_t(d.beams) * d.range_bins;
  if (pixels > kMaxPixelsPerFrame)
    fail(source, "range_bins",
         "beams * range_bins = " + std::to_string(d.beams) + " * " + std::to_string(d.range_bins) + " = " +
             std::to_string(pixels) + " pixels a frame, more than the limit of " + std::to_string(kMaxPixelsPerFrame));

  check_float(source, "range_min_m", d.range_min_m);
  if (!(d.range_min_m >= 0.0)) fail(source, "range_min_m", "must be >= 0, got " + number_text(d.range_min_m));
  check_float(source, "range_max_m", d.range_max_m);
  if (!(d.range_max_m > d.range_min_m))
    fail(source, "range_max_m",
         "must be > range_min_m (" + number_text(d.range_min_m) + "), got " + number_text(d.range_max_m));
  // Ranges are float: a bin narrower than a float step at range_max_m could
  // not be told from its neighbours.
  const double bin = (d.range_max_m - d.range_min_m) / d.range_bins;
  const double float_step = d.range_max_m * std::numeric_limits<float>::epsilon();
  if (!(bin >= float_step))
    fail(source, "range_bins",
         std::to_string(d.range_bins) + " bins over " + number_text(d.range_min_m) + "-" + number_text(d.range_max_m) +
             " m are " + number_text(bin) + " m wide, finer than float precision there (" + number_text(float_step) +
             " m)");

  check_enum(source, "intensity.mode", d.intensity_mode, kIntensityModes);
  check_float(source, "intensity.gain", d.gain);
  if (!(d.gain > 0.0)) fail(source, "intensity.gain", "must be > 0, got " + number_text(d.gain));
  // An echo of reflectivity 1 stays finite, and is not rounded to 0 (an empty pixel), in float.
  if (!(d.gain * 255.0 <= kFloatMax))
    fail(source, "intensity.gain", "must be at most 1.3e36 (gain * 255 within float), got " + number_text(d.gain));
  if (!(d.gain * 255.0 >= std::numeric_limits<float>::min()))
    fail(source, "intensity.gain", "must be at least 4.7e-41 (gain * 255 a normal float), got " + number_text(d.gain));
  check_float(source, "intensity.max", d.max_intensity);
  if (!(d.max_intensity > 0.0)) fail(source, "intensity.max", "must be > 0, got " + number_text(d.max_intensity));
  check_finite(source, "intensity.gamma", d.gamma);
  if (!(d.gamma >= 0.1 && d.gamma <= 1.0))
    fail(source, "intensity.gamma", "must be >= 0.1 and <= 1, got " + number_text(d.gamma));
  if (!(255.0 / d.max_intensity <= kFloatMax))  // the scale to 8 bits, 255 / max, is a float
    fail(source, "intensity.max", "must be at least 7.5e-37 (255 / max within float), got " + number_text(d.max_intensity));

  check_enum(source, "elevation_scheme", d.elevation_scheme, kElevationSchemes);
  check_enum(source, "beam_pattern", d.beam_pattern, kBeamPatterns);
  check_finite(source, "elevation_beam_width_deg", d.elevation_beam_width_deg);
  if (!(d.elevation_beam_width_deg >= 0.0 && d.elevation_beam_width_deg <= 180.0))
    fail(source, "elevation_beam_width_deg", "must be >= 0 and <= 180, got " + number_text(d.elevation_beam_width_deg));
  check_enum(source, "azimuth_pattern", d.azimuth_pattern, kAzimuthPatterns);
  check_finite(source, "azimuth_beam_width_deg", d.azimuth_beam_width_deg);
  if (!(d.azimuth_beam_width_deg >= 0.0 && d.azimuth_beam_width_deg <= 180.0))
    fail(source, "azimuth_beam_width_deg", "must be >= 0 and <= 180, got " + number_text(d.azimuth_beam_width_deg));
  check_finite(source, "azimuth_sidelobe_floor_db", d.azimuth_sidelobe_floor_db);
  if (!(d.azimuth_sidelobe_floor_db >= 3.0 && d.azimuth_sidelobe_floor_db <= 60.0))
    fail(source, "azimuth_sidelobe_floor_db",
         "must be >= 3 and <= 60, got " + number_text(d.azimuth_sidelobe_floor_db));
  const std::int64_t taps = azimuth_kernel_taps_bound(d);
  if (taps > kMaxAzimuthKernelTaps)
    fail(source, "azimuth_beam_width_deg",
         "the azimuth pattern's cross-beam kernel would hold up to " + std::to_string(taps) +
             " taps ((2 x reach + 1) x beams), more than the limit of " + std::to_string(kMaxAzimuthKernelTaps) +
             " (narrow the beam or lower azimuth_sidelobe_floor_db)");
  check_enum(source, "texture_filter", d.texture_filter, kTextureFilters);

  const NoiseParams& n = d.noise;
  check_enum(source, "noise.model", n.model, kNoiseModels);
  check_enum(source, "noise.combine", n.combine, kNoiseCombines);
  check_float(source, "noise.gaussian_mean", n.gaussian_mean);
  check_float(source, "noise.gaussian_std", n.gaussian_std);
  if (!(n.gaussian_std >= 0.0)) fail(source, "noise.gaussian_std", "must be >= 0, got " + number_text(n.gaussian_std));
  if (!(std::fabs(n.gaussian_mean) + kLargestDraw * n.gaussian_std <= kFloatMax))
    fail(source, "noise.gaussian_std",
         "|noise.gaussian_mean| + 6 std must be within float (3.4e38), got std " + number_text(n.gaussian_std));
  check_float(source, "noise.rayleigh_offset", n.rayleigh_offset);
  check_float(source, "noise.rayleigh_mode", n.rayleigh_mode);
  if (!(n.rayleigh_mode >= n.rayleigh_offset))
    fail(source, "noise.rayleigh_mode",
         "must be >= noise.rayleigh_offset (" + number_text(n.rayleigh_offset) + "), got " +
             number_text(n.rayleigh_mode));
  if (!(std::fabs(n.rayleigh_offset) + kLargestDraw * (n.rayleigh_mode - n.rayleigh_offset) <= kFloatMax))
    fail(source, "noise.rayleigh_mode",
         "|noise.rayleigh_offset| + 6 (mode - offset) must be within float (3.4e38), got mode " +
             number_text(n.rayleigh_mode));
  const std::pair<const char*, double> non_negative[] = {{"noise.range_resolution_m", n.range_resolution_m},
                                                         {"noise.beam_width_deg", n.beam_width_deg},
                                                         {"noise.scatterer_spacing_m", n.scatterer_spacing_m},
                                                         {"noise.receiver_noise", n.receiver_noise}};
  for (const auto& [field, value] : non_negative) {
    check_float(source, field, value);
    if (!(value >= 0.0)) fail(source, field, "must be >= 0, got " + number_text(value));
  }
  check_finite(source, "noise.looks", n.looks);
  if (!(n.looks >= 1.0 && n.looks <= 64.0))
    fail(source, "noise.looks", "must be >= 1 and <= 64, got " + number_text(n.looks));
  check_finite(source, "noise.frame_correlation", n.frame_correlation);
  if (!(n.frame_correlation >= 0.0 && n.frame_correlation <= 1.0))
    fail(source, "noise.frame_correlation", "must be >= 0 and <= 1, got " + number_text(n.frame_correlation));
  // With an azimuth pattern the speckle's point-spread function across the
  // beams is that pattern's (its amplitude): a second width would count the
  // beam twice.
  if (n.model == NoiseModel::Speckle && d.azimuth_pattern != AzimuthPattern::None && n.beam_width_deg > 0.0)
    fail(source, "noise.beam_width_deg",
         "must be 0 with an azimuth_pattern (the pattern is the speckle's point-spread function across beams), got " +
             number_text(n.beam_width_deg));

  // Bounds that keep the gains finite in float over any window and the
  // absorption formula within the waters it was fitted to.
  const PropagationParams& p = d.propagation;
  const struct {
    const char* field;
    double value, lo, hi;
  } bounded[] = {{"propagation.spreading_exponent", p.spreading_exponent, 0.0, 4.0},
                 {"propagation.absorption_db_per_m", p.absorption_db_per_m, 0.0, 1000.0},
                 {"propagation.frequency_khz", p.frequency_khz, 0.0, 10000.0},
                 {"propagation.temperature_c", p.temperature_c, -2.0, 40.0},
                 {"propagation.salinity_ppt", p.salinity_ppt, 0.0, 45.0},
                 {"propagation.depth_m", p.depth_m, 0.0, 12000.0},
                 {"propagation.ph", p.ph, 6.0, 9.0},
                 {"tvg.spreading_db_per_decade", d.tvg.spreading_db_per_decade, 0.0, 80.0},
                 {"tvg.absorption_db_per_m", d.tvg.absorption_db_per_m, 0.0, 1000.0}};
  for (const auto& b : bounded) {
    check_finite(source, b.field, b.value);
    if (!(b.value >= b.lo && b.value <= b.hi))
      fail(source, b.field, "must be >= " + number_text(b.lo) + " and <= " + number_text(b.hi) + ", got " +
                                number_text(b.value));
  }
  if (p.absorption_db_per_m > 0.0 && p.frequency_khz > 0.0)
    fail(source, "propagation.frequency_khz",
         "give either propagation.absorption_db_per_m or propagation.frequency_khz, not both");
}

SonarDescription parse_sonar_description(const nlohmann::json& j, const std::string& source_name) {
  if (!j.is_object())
    throw InputError(source_name, "", "a sonar description must be a JSON object, got " + value_text(j));
  SonarDescription d;
  ObjectReader r(j, "", source_name);
  r.text("name", d.name);
  r.text("description", d.description);
  r.text("source", d.source);
  r.real("azimuth_aperture_deg", d.azimuth_aperture_deg);
  r.real("elevation_aperture_deg", d.elevation_aperture_deg);
  r.integer("beams", d.beams, kBeamsLimits);
  r.reals("beam_bearings_deg", d.beam_bearings_deg);
  r.integer("rays_per_beam", d.rays_per_beam, kRaysPerBeamLimits);
  r.integer("azimuth_samples", d.azimuth_samples, kAzimuthSamplesLimits);
  r.integer("range_bins", d.range_bins, kRangeBinsLimits);
  r.real("range_min_m", d.range_min_m);
  r.real("range_max_m", d.range_max_m);
  if (const json* intensity = r.object("intensity")) {
    ObjectReader ri(*intensity, "intensity.", source_name);
    read_intensity(ri, d);
    ri.reject_unknown();
  }
  r.choice("elevation_scheme", d.elevation_scheme, kElevationSchemes);
  r.integer("edge_subdivisions", d.edge_subdivisions, kEdgeSubdivisionsLimits);
  r.choice("beam_pattern", d.beam_pattern, kBeamPatterns);
  r.real("elevation_beam_width_deg", d.elevation_beam_width_deg);
  r.choice("azimuth_pattern", d.azimuth_pattern, kAzimuthPatterns);
  r.real("azimuth_beam_width_deg", d.azimuth_beam_width_deg);
  r.real("azimuth_sidelobe_floor_db", d.azimuth_sidelobe_floor_db);
  r.choice("texture_filter", d.texture_filter, kTextureFilters);
  if (const json* noise = r.object("noise")) {
    ObjectReader rn(*noise, "noise.", source_name);
    read_noise(rn, d.noise);
    rn.reject_unknown();
  }
  if (const json* propagation = r.object("propagation")) {
    ObjectReader rp(*propagation, "propagation.", source_name);
    read_propagation(rp, d.propagation);
    rp.reject_unknown();
  }
  if (const json* tvg = r.object("tvg")) {
    ObjectReader rt(*tvg, "tvg.", source_name);
    read_tvg(rt, d.tvg);
    rt.reject_unknown();
  }
  r.unsigned64("seed", d.seed);
  r.reject_unknown();
  validate(d, source_name);
  return d;
}

SonarDescription load_sonar_description_file(const std::string& path) {
  const std::string text = read_input_file(path, "sonar description file");
  check_json_depth(text, path);
  json j;
  try {
    j = json::parse(text, repeated_key_check(path));
  } catch (const json::parse_error& e) {
    // e.byte counts the characters read, the offending one included.
    const auto [line, column] = line_and_column(text, e.byte == 0 ? 0 : e.byte - 1);
    throw InputError(path, "line " + std::to_string(line) + ", column " + std::to_string(column),
                     "invalid JSON: " + parse_error_detail(e));
  } catch (const json::exception& e) {  // e.g. out_of_range: a number too large for a double
    throw InputError(path, "", std::string("invalid JSON: ") + e.what());
  }
  return parse_sonar_description(j, path);
}

nlohmann::json to_json(const SonarDescription& d) {
  const NoiseParams& n = d.noise;
  return json{
      {"name", d.name},
      {"description", d.description},
      {"source", d.source},
      {"azimuth_aperture_deg", d.azimuth_aperture_deg},
      {"elevation_aperture_deg", d.elevation_aperture_deg},
      {"beams", d.beams},
      {"beam_bearings_deg", d.beam_bearings_deg},
      {"rays_per_beam", d.rays_per_beam},
      {"azimuth_samples", d.azimuth_samples},
      {"range_bins", d.range_bins},
      {"range_min_m", d.range_min_m},
      {"range_max_m", d.range_max_m},
      {"intensity",
       {{"mode", name_of(kIntensityModes, d.intensity_mode)}, {"gain", d.gain}, {"max", d.max_intensity}, {"gamma", d.gamma}}},
      {"elevation_scheme", name_of(kElevationSchemes, d.elevation_scheme)},
      {"edge_subdivisions", d.edge_subdivisions},
      {"beam_pattern", name_of(kBeamPatterns, d.beam_pattern)},
      {"elevation_beam_width_deg", d.elevation_beam_width_deg},
      {"azimuth_pattern", name_of(kAzimuthPatterns, d.azimuth_pattern)},
      {"azimuth_beam_width_deg", d.azimuth_beam_width_deg},
      {"azimuth_sidelobe_floor_db", d.azimuth_sidelobe_floor_db},
      {"texture_filter", name_of(kTextureFilters, d.texture_filter)},
      {"noise",
       {{"model", name_of(kNoiseModels, n.model)},
        {"gaussian_mean", n.gaussian_mean},
        {"gaussian_std", n.gaussian_std},
        {"rayleigh_offset", n.rayleigh_offset},
        {"rayleigh_mode", n.rayleigh_mode},
        {"combine", name_of(kNoiseCombines, n.combine)},
        {"range_resolution_m", n.range_resolution_m},
        {"beam_width_deg", n.beam_width_deg},
        {"scatterer_spacing_m", n.scatterer_spacing_m},
        {"receiver_noise", n.receiver_noise},
        {"looks", n.looks},
        {"frame_correlation", n.frame_correlation}}},
      {"propagation",
       {{"spreading_exponent", d.propagation.spreading_exponent},
        {"absorption_db_per_m", d.propagation.absorption_db_per_m},
        {"frequency_khz", d.propagation.frequency_khz},
        {"temperature_c", d.propagation.temperature_c},
        {"salinity_ppt", d.propagation.salinity_ppt},
        {"depth_m", d.propagation.depth_m},
        {"ph", d.propagation.ph}}},
      {"tvg",
       {{"spreading_db_per_decade", d.tvg.spreading_db_per_decade},
        {"absorption_db_per_m", d.tvg.absorption_db_per_m}}},
      {"seed", d.seed},
  };
}

std::string preset_directory() {
#ifdef SONAR_INSTALLED_PRESET_DIR
  return data_path("SONAR_PRESET_DIR", SONAR_INSTALLED_PRESET_DIR, SONAR_PRESET_DIR);
#else
  return data_path("SONAR_PRESET_DIR", nullptr, SONAR_PRESET_DIR);
#endif
}

std::vector<std::string> list_presets() {
  std::vector<std::string> ids;
  std::error_code ec;
  for (std::filesystem::directory_iterator it(preset_directory(), ec), end; !ec && it != end; it.increment(ec)) {
    const auto& p = it->path();
    if (p.extension() == ".json" && it->is_regular_file(ec)) ids.push_back(p.stem().string());
  }
  std::sort(ids.begin(), ids.end());
  return ids;
}

SonarDescription resolve_sonar(const std::string& name_or_path) {
  const bool is_path = name_or_path.find('/') != std::string::npos ||
                       (name_or_path.size() >= 5 && name_or_path.compare(name_or_path.size() - 5, 5, ".json") == 0);
  if (is_path) return load_sonar_description_file(name_or_path);

  const auto ids = list_presets();
  if (std::find(ids.begin(), ids.end(), name_or_path) == ids.end()) {
    std::string available;
    for (const auto& id : ids) available += (available.empty() ? "" : ", ") + id;
    if (available.empty()) available = "none found in " + preset_directory();
    throw InputError("", "",
                     "unknown sonar preset '" + name_or_path + "' (available presets: " + available +
                         "; a description file must contain '/' or end in .json)");
  }
  return load_sonar_description_file((std::filesystem::path(preset_directory()) / (name_or_path + ".json")).string());
}

}  // namespace sonar
