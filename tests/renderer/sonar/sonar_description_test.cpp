#include "sonar/sonar_description.h"

#include <gtest/gtest.h>

#include <sys/stat.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>

#include "common/error.h"
#include "support/error_of.h"
#include "support/process_temp_dir.h"

namespace sonar {
namespace {

using nlohmann::json;

std::filesystem::path write_temp(const std::string& name, const std::string& text) {
  const auto path = test::process_temp_dir() / name;
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

using test::error_of;

TEST(SonarDescription, EmptyObjectTakesThePaperDefaults) {
  const SonarDescription d = parse_sonar_description(json::object(), "t.json");
  EXPECT_EQ(d, SonarDescription{});
  EXPECT_EQ(d.azimuth_aperture_deg, 29.0);
  EXPECT_EQ(d.elevation_aperture_deg, 14.0);
  EXPECT_EQ(d.beams, 96);
  EXPECT_EQ(d.rays_per_beam, 700);
  EXPECT_EQ(d.range_bins, 512);
  EXPECT_EQ(d.max_intensity, 255.0);
  EXPECT_EQ(d.noise.gaussian_mean, 35.0);
  EXPECT_EQ(d.noise.gaussian_std, 8.0);
  EXPECT_EQ(d.noise.rayleigh_offset, 50.0);
  EXPECT_EQ(d.noise.rayleigh_mode, 70.0);
}

TEST(SonarDescription, ParsesEveryField) {
  const json j = json::parse(R"({
    "name": "Test", "description": "free text", "source": "made up",
    "azimuth_aperture_deg": 130, "elevation_aperture_deg": 20.5, "beams": 512, "rays_per_beam": 64,
    "azimuth_samples": 3, "range_bins": 1000, "range_min_m": 0.5, "range_max_m": 40,
    "intensity": {"mode": "normalized", "gain": 2.5, "max": 1000},
    "elevation_scheme": "footprint", "beam_pattern": "sinc",
    "noise": {"model": "none", "gaussian_mean": 1, "gaussian_std": 2, "rayleigh_offset": 3, "rayleigh_mode": 4,
              "combine": "multiply"},
    "seed": 18446744073709551615})");
  const SonarDescription d = parse_sonar_description(j, "t.json");
  EXPECT_EQ(d.name, "Test");
  EXPECT_EQ(d.description, "free text");
  EXPECT_EQ(d.source, "made up");
  EXPECT_EQ(d.azimuth_aperture_deg, 130.0);
  EXPECT_EQ(d.elevation_aperture_deg, 20.5);
  EXPECT_EQ(d.beams, 512);
  EXPECT_EQ(d.rays_per_beam, 64);
  EXPECT_EQ(d.azimuth_samples, 3);
  EXPECT_EQ(d.range_bins, 1000);
  EXPECT_EQ(d.range_min_m, 0.5);
  EXPECT_EQ(d.range_max_m, 40.0);
  EXPECT_EQ(d.intensity_mode, IntensityMode::Normalized);
  EXPECT_EQ(d.gain, 2.5);
  EXPECT_EQ(d.max_intensity, 1000.0);
  EXPECT_EQ(d.elevation_scheme, ElevationScheme::Footprint);
  EXPECT_EQ(d.beam_pattern, BeamPattern::Sinc);
  EXPECT_EQ(d.noise.model, NoiseModel::None);
  EXPECT_EQ(d.noise.gaussian_mean, 1.0);
  EXPECT_EQ(d.noise.gaussian_std, 2.0);
  EXPECT_EQ(d.noise.rayleigh_offset, 3.0);
  EXPECT_EQ(d.noise.rayleigh_mode, 4.0);
  EXPECT_EQ(d.noise.combine, NoiseCombine::Multiply);
  EXPECT_EQ(d.seed, std::numeric_limits<std::uint64_t>::max());
}

TEST(SonarDescription, IntegralFloatIsAnInteger) {
  EXPECT_EQ(parse_sonar_description(json{{"beams", 128.0}}, "t.json").beams, 128);
}

TEST(SonarDescription, EmptyNestedObjectsTakeDefaults) {
  const SonarDescription d = parse_sonar_description(json{{"intensity", json::object()}, {"noise", json::object()}}, "t");
  EXPECT_EQ(d, SonarDescription{});
}

struct BadField {
  const char* patch;     // merged into the default description
  const char* field;     // the location expected: "field <field>"
  const char* message;   // a part of the message expected
};

void PrintTo(const BadField& c, std::ostream* os) { *os << c.patch; }

class BadFieldTest : public ::testing::TestWithParam<BadField> {};

TEST_P(BadFieldTest, NamesTheFieldOnOneLine) {
  const BadField& c = GetParam();
  json j = to_json(SonarDescription{});
  j.merge_patch(json::parse(c.patch));
  const InputError e = error_of([&] { parse_sonar_description(j, "sonar.json"); });
  EXPECT_EQ(e.file(), "sonar.json");
  EXPECT_EQ(e.location(), std::string("field ") + c.field) << e.what();
  EXPECT_NE(e.message().find(c.message), std::string::npos) << e.what();
  EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
}

INSTANTIATE_TEST_SUITE_P(
    EveryCheck, BadFieldTest,
    ::testing::Values(
        BadField{R"({"azimuth_aperture_deg": "29"})", "azimuth_aperture_deg", "must be a number, got \"29\""},
        BadField{R"({"azimuth_aperture_deg": true})", "azimuth_aperture_deg", "must be a number"},
        BadField{R"({"azimuth_aperture_deg": 0})", "azimuth_aperture_deg", "(0, 360)"},
        BadField{R"({"azimuth_aperture_deg": 360})", "azimuth_aperture_deg", "got 360"},
        BadField{R"({"azimuth_aperture_deg": -5})", "azimuth_aperture_deg", "got -5"},
        BadField{R"({"elevation_aperture_deg": 180})", "elevation_aperture_deg", "(0, 180)"},
        BadField{R"({"elevation_aperture_deg": 0})", "elevation_aperture_deg", "got 0"},
        BadField{R"({"beams": 96.5})", "beams", "must be an integer, got 96.5"},
        BadField{R"({"beams": "96"})", "beams", "must be an integer"},
        BadField{R"({"beams": 0})", "beams", "between 1 and 65536, got 0"},
        BadField{R"({"beams": -3})", "beams", "got -3"},
        BadField{R"({"beams": 65537})", "beams", "got 65537"},
        BadField{R"({"beams": 18446744073709551615})", "beams", "got 18446744073709551615"},
        BadField{R"({"beams": 1e30})", "beams", "between 1 and 65536"},
        BadField{R"({"rays_per_beam": 0})", "rays_per_beam", "between 1 and 1048576"},
        BadField{R"({"rays_per_beam": 1048577})", "rays_per_beam", "got 1048577"},
        BadField{R"({"azimuth_samples": 0})", "azimuth_samples", "between 1 and 1024"},
        BadField{R"({"azimuth_samples": 1025})", "azimuth_samples", "got 1025"},
        BadField{R"({"edge_subdivisions": 0})", "edge_subdivisions", "between 1 and 1024"},
        BadField{R"({"edge_subdivisions": 16.5})", "edge_subdivisions", ""},
        BadField{R"({"range_bins": 0})", "range_bins", "between 1 and 1048576"},
        BadField{R"({"range_bins": 1048577})", "range_bins", "got 1048577"},
        BadField{R"({"beams": 65536, "azimuth_samples": 2, "rays_per_beam": 4096})", "rays_per_beam",
                 "536870912 rays a frame, more than the limit of 268435456"},
        BadField{R"({"range_min_m": -0.25})", "range_min_m", "must be >= 0, got -0.25"},
        BadField{R"({"range_min_m": {}})", "range_min_m", "must be a number, got {}"},
        BadField{R"({"range_max_m": 0})", "range_max_m", "must be > range_min_m (0), got 0"},
        BadField{R"({"range_min_m": 6, "range_max_m": 5})", "range_max_m", "(6), got 5"},
        BadField{R"({"intensity": 3})", "intensity", "must be an object, got 3"},
        BadField{R"({"intensity": {"mode": "Paper"}})", "intensity.mode",
                 "must be one of paper, normalized, got \"Paper\""},
        BadField{R"({"intensity": {"gain": 0}})", "intensity.gain", "must be > 0, got 0"},
        BadField{R"({"intensity": {"gain": "1"}})", "intensity.gain", "must be a number"},
        BadField{R"({"intensity": {"max": -1}})", "intensity.max", "must be > 0, got -1"},
        BadField{R"({"intensity": {"gian": 1}})", "intensity.gian", "unknown field"},
        BadField{R"({"elevation_scheme": "random"})", "elevation_scheme",
                 "must be one of paper, stratified, footprint, got \"random\""},
        BadField{R"({"beam_pattern": 1})", "beam_pattern", "must be one of uniform, sinc, got 1"},
        BadField{R"({"noise": []})", "noise", "must be an object"},
        BadField{R"({"noise": {"model": "gaussian"}})", "noise.model", "must be one of paper, none, speckle"},
        BadField{R"({"beams": 3, "beam_bearings_deg": [-1, 0]})", "beam_bearings_deg",
                 "must list one bearing per beam (3), got 2"},
        BadField{R"({"beams": 3, "beam_bearings_deg": [-1, 1, 1]})", "beam_bearings_deg[2]",
                 "must be greater than the bearing before it (1), got 1"},
        BadField{R"({"beams": 2, "beam_bearings_deg": [-15, 14.6]})", "beam_bearings_deg[0]",
                 "must be within +-azimuth_aperture_deg / 2 (14.5), got -15"},
        BadField{R"({"beams": 2, "beam_bearings_deg": [-1, "2"]})", "beam_bearings_deg[1]", "must be a number"},
        BadField{R"({"beam_bearings_deg": 3})", "beam_bearings_deg", "must be an array of numbers, got 3"},
        BadField{R"({"elevation_beam_width_deg": -2})", "elevation_beam_width_deg", "must be >= 0 and <= 180, got -2"},
        BadField{R"({"intensity": {"gamma": 0}})", "intensity.gamma", "must be >= 0.1 and <= 1, got 0"},
        BadField{R"({"intensity": {"gamma": 2.2}})", "intensity.gamma", "must be >= 0.1 and <= 1, got 2.2"},
        BadField{R"({"noise": {"range_resolution_m": -0.01}})", "noise.range_resolution_m", "must be >= 0, got -0.01"},
        BadField{R"({"noise": {"beam_width_deg": "1"}})", "noise.beam_width_deg", "must be a number"},
        BadField{R"({"noise": {"scatterer_spacing_m": -1}})", "noise.scatterer_spacing_m", "must be >= 0, got -1"},
        BadField{R"({"noise": {"receiver_noise": -3}})", "noise.receiver_noise", "must be >= 0, got -3"},
        BadField{R"({"noise": {"combine": "sum"}})", "noise.combine", "must be one of add, multiply"},
        BadField{R"({"noise": {"looks": 0.5}})", "noise.looks", "must be >= 1 and <= 64, got 0.5"},
        BadField{R"({"noise": {"frame_correlation": 1.5}})", "noise.frame_correlation", "must be >= 0 and <= 1, got 1.5"},
        BadField{R"({"azimuth_pattern": "sinc"})", "azimuth_pattern", "must be one of none, sinc2, hann"},
        BadField{R"({"azimuth_beam_width_deg": -1})", "azimuth_beam_width_deg", "must be >= 0 and <= 180, got -1"},
        BadField{R"({"azimuth_pattern": "sinc2", "beams": 8192, "azimuth_aperture_deg": 120, "azimuth_beam_width_deg": 20})",
                 "azimuth_beam_width_deg", "the azimuth pattern's cross-beam kernel would hold up to 134209536 taps"},
        BadField{R"({"azimuth_sidelobe_floor_db": 80})", "azimuth_sidelobe_floor_db", "must be >= 3 and <= 60, got 80"},
        BadField{R"({"azimuth_pattern": "sinc2", "noise": {"model": "speckle", "beam_width_deg": 0.5}})",
                 "noise.beam_width_deg", "must be 0 with an azimuth_pattern"},
        BadField{R"({"propagation": 2})", "propagation", "must be an object"},
        BadField{R"({"propagation": {"spreading_exponent": -1}})", "propagation.spreading_exponent",
                 "must be >= 0 and <= 4, got -1"},
        BadField{R"({"propagation": {"absorption_db_per_m": 0.1, "frequency_khz": 300}})",
                 "propagation.frequency_khz", "give either propagation.absorption_db_per_m or"},
        BadField{R"({"propagation": {"ph": 12}})", "propagation.ph", "must be >= 6 and <= 9, got 12"},
        BadField{R"({"propagation": {"alpha": 1}})", "propagation.alpha", "unknown field"},
        BadField{R"({"tvg": {"spreading_db_per_decade": 100}})", "tvg.spreading_db_per_decade",
                 "must be >= 0 and <= 80, got 100"},
        BadField{R"({"tvg": {"absorption_db_per_m": "1"}})", "tvg.absorption_db_per_m", "must be a number"},
        BadField{R"({"noise": {"gaussian_mean": "35"}})", "noise.gaussian_mean", "must be a number"},
        BadField{R"({"noise": {"gaussian_std": -1}})", "noise.gaussian_std", "must be >= 0, got -1"},
        BadField{R"({"noise": {"rayleigh_offset": "50"}})", "noise.rayleigh_offset", "must be a number"},
        BadField{R"({"noise": {"rayleigh_mode": 40}})", "noise.rayleigh_mode",
                 "must be >= noise.rayleigh_offset (50), got 40"},
        BadField{R"({"noise": {"rayleigh_std": 1}})", "noise.rayleigh_std", "unknown field"},
        BadField{R"({"seed": -1})", "seed", "unsigned 64-bit integer"},
        BadField{R"({"seed": 1.5})", "seed", "got 1.5"},
        BadField{R"({"seed": "1"})", "seed", "got \"1\""},
        BadField{R"({"name": 3})", "name", "must be a string, got 3"},
        BadField{R"({"description": ["a"]})", "description", "must be a string"},
        BadField{R"({"source": false})", "source", "must be a string"},
        BadField{R"({"beam": 96})", "beam", "unknown field"},
        // Each accepted before, and NaN or infinite in the float arithmetic of the images.
        BadField{R"({"beams": 65536, "rays_per_beam": 1, "range_bins": 1048576})", "range_bins",
                 "68719476736 pixels a frame, more than the limit of 268435456"},
        BadField{R"({"range_max_m": 1e300})", "range_max_m", "float range"},
        BadField{R"({"range_min_m": 999.99, "range_max_m": 1000, "range_bins": 1048576, "beams": 64})", "range_bins",
                 "finer than float precision"},
        BadField{R"({"intensity": {"max": 1e-300}})", "intensity.max", "at least 7.5e-37"},
        BadField{R"({"intensity": {"gain": 1e-300}})", "intensity.gain", "at least 4.7e-41"},
        BadField{R"({"intensity": {"max": 1e-37}})", "intensity.max", "255 / max within float"},
        BadField{R"({"intensity": {"max": 1e300}})", "intensity.max", "float range"},
        BadField{R"({"intensity": {"gain": 1e300, "max": 1e300}})", "intensity.gain", "float range"},
        BadField{R"({"intensity": {"gain": 1e37}})", "intensity.gain", "gain * 255 within float"},
        BadField{R"({"noise": {"gaussian_mean": -1e300, "gaussian_std": 1e300}})", "noise.gaussian_mean",
                 "float range"},
        BadField{R"({"noise": {"gaussian_mean": -3e38, "gaussian_std": 1e37}})", "noise.gaussian_std", "+ 6 std"},
        BadField{R"({"noise": {"rayleigh_offset": -1e38, "rayleigh_mode": 1e38}})", "noise.rayleigh_mode",
                 "6 (mode - offset)"}));

TEST(SonarDescription, UnknownFieldListsTheKnownOnes) {
  const InputError e = error_of([] { parse_sonar_description(json{{"rays_per_bem", 7}}, "s.json"); });
  EXPECT_NE(e.message().find("rays_per_beam"), std::string::npos) << e.what();
}

TEST(SonarDescription, NullIsNotADefault) {
  const InputError e = error_of([] { parse_sonar_description(json{{"range_max_m", nullptr}}, "s.json"); });
  EXPECT_EQ(e.location(), "field range_max_m");
  EXPECT_EQ(e.message(), "must be a number, got null");
}

TEST(SonarDescription, RootMustBeAnObject) {
  const InputError e = error_of([] { parse_sonar_description(json::array(), "s.json"); });
  EXPECT_EQ(e.file(), "s.json");
  EXPECT_NE(e.message().find("JSON object"), std::string::npos);
}

// A description far from the defaults, with doubles that have no short decimal form.
SonarDescription unusual_description() {
  SonarDescription d;
  d.name = "Odd \"name\" \u00e9";
  d.description = "line one, still line one";
  d.source = "none";
  d.azimuth_aperture_deg = 1.0 / 3.0;
  d.elevation_aperture_deg = 179.99999999999997;
  d.beams = 7;
  d.beam_bearings_deg = {-1.0 / 7.0, -0.1, 0.0, 1e-9, 0.1, 0.15, 0.16};
  d.rays_per_beam = 3;
  d.azimuth_samples = 5;
  d.range_bins = 11;
  d.range_min_m = 0.1;
  d.range_max_m = 0.30000000000000004;
  d.intensity_mode = IntensityMode::Normalized;
  d.gain = 1e-30;  // the smallest the float arithmetic of the images allows is 4.7e-41
  d.max_intensity = 65535.5;
  d.elevation_scheme = ElevationScheme::Stratified;
  d.beam_pattern = BeamPattern::Sinc;
  d.elevation_beam_width_deg = 7.25;
  d.azimuth_pattern = AzimuthPattern::Hann;
  d.azimuth_beam_width_deg = 0.3 + 1.0 / 7.0;
  d.azimuth_sidelobe_floor_db = 33.3;
  d.texture_filter = TextureFilter::Point;
  d.noise.model = NoiseModel::None;
  d.noise.gaussian_mean = -2.0 / 7.0;
  d.noise.gaussian_std = 0.0;
  d.noise.rayleigh_offset = 5e-324;
  d.noise.rayleigh_mode = 5e-324;
  d.noise.combine = NoiseCombine::Multiply;
  d.noise.range_resolution_m = 1.0 / 7.0;
  d.noise.beam_width_deg = 0.1;
  d.noise.scatterer_spacing_m = 3e-3;
  d.noise.receiver_noise = 2.0 / 3.0;
  d.noise.looks = 1.0 + 1.0 / 3.0;
  d.noise.frame_correlation = 0.3;
  d.propagation.spreading_exponent = 1.5;
  d.propagation.frequency_khz = 1.0 / 3.0;
  d.propagation.temperature_c = 4.25;
  d.propagation.salinity_ppt = 33.3;
  d.propagation.depth_m = 101.5;
  d.propagation.ph = 7.9;
  d.tvg.spreading_db_per_decade = 30.0;
  d.tvg.absorption_db_per_m = 0.07;
  d.gamma = 0.55;
  d.seed = 0xfedcba9876543210ull;
  return d;
}

TEST(SonarDescription, ToJsonRoundTripIsExact) {
  const SonarDescription d = unusual_description();
  EXPECT_EQ(parse_sonar_description(to_json(d), "t"), d);
  // Through text too, as sonar.json is written and read.
  EXPECT_EQ(parse_sonar_description(json::parse(to_json(d).dump(2)), "t"), d);
  EXPECT_EQ(parse_sonar_description(to_json(SonarDescription{}), "t"), SonarDescription{});
}

TEST(SonarDescription, ToJsonWritesEveryField) {
  const json j = to_json(SonarDescription{});
  for (const char* key : {"name", "description", "source", "azimuth_aperture_deg", "elevation_aperture_deg", "beams", "beam_bearings_deg",
                          "rays_per_beam", "azimuth_samples", "range_bins", "range_min_m", "range_max_m", "intensity",
                          "elevation_scheme", "edge_subdivisions", "beam_pattern", "elevation_beam_width_deg", "azimuth_pattern", "azimuth_beam_width_deg",
                          "azimuth_sidelobe_floor_db", "texture_filter", "noise", "propagation", "tvg", "seed"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j.size(), 25u);
  EXPECT_EQ(j["azimuth_pattern"], "none");
  EXPECT_EQ(j["beam_bearings_deg"], json::array());
  EXPECT_EQ(j["texture_filter"], "footprint");
  EXPECT_EQ(j["intensity"], (json{{"mode", "paper"}, {"gain", 1.0}, {"max", 255.0}, {"gamma", 1.0}}));
  EXPECT_EQ(j["noise"], (json{{"model", "paper"}, {"gaussian_mean", 35.0}, {"gaussian_std", 8.0},
                              {"rayleigh_offset", 50.0}, {"rayleigh_mode", 70.0}, {"combine", "add"},
                              {"range_resolution_m", 0.0}, {"beam_width_deg", 0.0}, {"scatterer_spacing_m", 0.0},
                              {"receiver_noise", 0.0}, {"looks", 1.0}, {"frame_correlation", 0.0}}));
  EXPECT_EQ(j["propagation"], (json{{"spreading_exponent", 0.0}, {"absorption_db_per_m", 0.0}, {"frequency_khz", 0.0},
                                    {"temperature_c", 10.0}, {"salinity_ppt", 35.0}, {"depth_m", 10.0}, {"ph", 8.0}}));
  EXPECT_EQ(j["tvg"], (json{{"spreading_db_per_decade", 0.0}, {"absorption_db_per_m", 0.0}}));
}

TEST(SonarDescription, EqualityComparesEveryField) {
  const SonarDescription base = unusual_description();
  SonarDescription d = base;
  d.noise.combine = NoiseCombine::Add;
  EXPECT_NE(d, base);
  d = base;
  d.source = "other";
  EXPECT_NE(d, base);
  d = base;
  d.seed ^= 1;
  EXPECT_NE(d, base);
  d = base;
  d.edge_subdivisions += 1;
  EXPECT_NE(d, base);
  d = base;
  d.texture_filter = d.texture_filter == TextureFilter::Point ? TextureFilter::Footprint : TextureFilter::Point;
  EXPECT_NE(d, base);
  d = base;
  d.beam_bearings_deg.back() = 0.165;
  EXPECT_NE(d, base);
  d = base;
  d.elevation_beam_width_deg = 0.0;
  EXPECT_NE(d, base);
  d = base;
  d.gamma = 1.0;
  EXPECT_NE(d, base);
  for (double NoiseParams::*field : {&NoiseParams::range_resolution_m, &NoiseParams::beam_width_deg,
                                      &NoiseParams::scatterer_spacing_m, &NoiseParams::receiver_noise,
                                      &NoiseParams::looks}) {
    d = base;
    d.noise.*field += 1.0;
    EXPECT_NE(d, base);
  }
  for (double PropagationParams::*field :
       {&PropagationParams::spreading_exponent, &PropagationParams::absorption_db_per_m,
        &PropagationParams::frequency_khz, &PropagationParams::temperature_c, &PropagationParams::salinity_ppt,
        &PropagationParams::depth_m, &PropagationParams::ph}) {
    d = base;
    d.propagation.*field += 0.5;
    EXPECT_NE(d, base);
  }
  for (double TvgParams::*field : {&TvgParams::spreading_db_per_decade, &TvgParams::absorption_db_per_m}) {
    d = base;
    d.tvg.*field += 0.5;
    EXPECT_NE(d, base);
  }
}

TEST(SonarDescription, ValidateChecksDescriptionsBuiltInCode) {
  EXPECT_NO_THROW(validate(SonarDescription{}, "code"));
  SonarDescription d;
  d.range_max_m = std::nan("");
  EXPECT_EQ(error_of([&] { validate(d, "code"); }).location(), "field range_max_m");
  d = SonarDescription{};
  d.gain = std::numeric_limits<double>::infinity();
  const InputError e = error_of([&] { validate(d, "code"); });
  EXPECT_EQ(e.location(), "field intensity.gain");
  EXPECT_EQ(e.file(), "code");
  d = SonarDescription{};
  d.range_min_m = -std::numeric_limits<double>::infinity();
  EXPECT_EQ(error_of([&] { validate(d, "code"); }).location(), "field range_min_m");
  d = SonarDescription{};
  d.noise.gaussian_std = std::nan("");
  EXPECT_EQ(error_of([&] { validate(d, "code"); }).location(), "field noise.gaussian_std");
  d = SonarDescription{};
  d.elevation_scheme = static_cast<ElevationScheme>(42);
  EXPECT_EQ(error_of([&] { validate(d, "code"); }).location(), "field elevation_scheme");
  d = SonarDescription{};
  d.beams = 0;
  EXPECT_EQ(error_of([&] { validate(d, "code"); }).message(), "must be between 1 and 65536, got 0");
}

TEST(SonarDescriptionFile, LoadsAFile) {
  const auto path = write_temp("ok.json", R"({"beams": 48, "seed": 7})");
  const SonarDescription d = load_sonar_description_file(path.string());
  EXPECT_EQ(d.beams, 48);
  EXPECT_EQ(d.seed, 7u);
}

TEST(SonarDescriptionFile, MissingFile) {
  const std::string path = "/nonexistent/dir/sonar.json";
  const InputError e = error_of([&] { load_sonar_description_file(path); });
  EXPECT_EQ(e.file(), path);
  EXPECT_NE(e.message().find("cannot open"), std::string::npos) << e.what();
}

TEST(SonarDescriptionFile, DirectoryIsNotAFile) {
  const auto dir = write_temp("x", "").parent_path();
  EXPECT_NE(error_of([&] { load_sonar_description_file(dir.string()); }).message().find("directory"),
            std::string::npos);
}

TEST(SonarDescriptionFile, SyntaxErrorGivesLineAndColumn) {
  // Line 3 is `  "range_bins": ,`: the comma is its 17th character.
  const auto path = write_temp("bad.json", "{\n  \"beams\": 96,\n  \"range_bins\": ,\n}\n");
  const InputError e = error_of([&] { load_sonar_description_file(path.string()); });
  EXPECT_EQ(e.file(), path.string());
  EXPECT_EQ(e.location(), "line 3, column 17");
  EXPECT_NE(e.message().find("invalid JSON"), std::string::npos);
  EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
}

TEST(SonarDescriptionFile, TruncatedFileIsAnErrorAtItsEnd) {
  const auto path = write_temp("truncated.json", "{\"beams\": 96");  // 12 characters
  EXPECT_EQ(error_of([&] { load_sonar_description_file(path.string()); }).location(), "line 1, column 13");
}

TEST(SonarDescriptionFile, EmptyFile) {
  const auto path = write_temp("empty.json", "");
  EXPECT_EQ(error_of([&] { load_sonar_description_file(path.string()); }).location(), "line 1, column 1");
}

TEST(SonarDescriptionFile, NumberTooLargeForADouble) {
  const auto path = write_temp("huge.json", R"({"range_max_m": 1e400})");
  const InputError e = error_of([&] { load_sonar_description_file(path.string()); });
  EXPECT_EQ(e.file(), path.string());
  EXPECT_NE(e.message().find("1e400"), std::string::npos) << e.what();
}

TEST(SonarDescriptionFile, RepeatedFieldIsAnError) {
  const auto path = write_temp("twice.json", R"({"beams": 96, "noise": {"gaussian_std": 8, "gaussian_std": 9}})");
  const InputError e = error_of([&] { load_sonar_description_file(path.string()); });
  EXPECT_EQ(e.location(), "field noise.gaussian_std");
  EXPECT_NE(e.message().find("twice"), std::string::npos);
  const auto top = write_temp("twice_top.json", R"({"beams": 96, "noise": {}, "beams": 48})");
  EXPECT_EQ(error_of([&] { load_sonar_description_file(top.string()); }).location(), "field beams");
}

TEST(SonarDescriptionFile, SameKeyInDifferentObjectsIsFine) {
  const auto path = write_temp("samekey.json", R"({"intensity": {"mode": "paper"}, "noise": {"model": "none"}})");
  EXPECT_EQ(load_sonar_description_file(path.string()).noise.model, NoiseModel::None);
}

TEST(SonarDescriptionFile, BadFieldNamesTheFile) {
  const auto path = write_temp("neg.json", R"({"noise": {"gaussian_std": -1}})");
  const InputError e = error_of([&] { load_sonar_description_file(path.string()); });
  EXPECT_EQ(std::string(e.what()), path.string() + ": field noise.gaussian_std: must be >= 0, got -1");
}


// 200 000 '[' overflowed the stack (in json::dump, echoing the value).
TEST(SonarDescriptionFile, DeeplyNestedJsonIsRefusedBeforeParsing) {
  const std::string text = "{\"beams\": " + std::string(200000, '[');
  const auto path = write_temp("nested.json", text);
  const InputError e = error_of([&] { load_sonar_description_file(path.string()); });
  EXPECT_EQ(e.file(), path.string());
  EXPECT_EQ(e.location(), "line 1, column 266") << e.what();  // level 257: the 256th '[', after {"beams": 
  EXPECT_NE(e.message().find("nested deeper than 256 levels"), std::string::npos) << e.what();
}

TEST(SonarDescriptionFile, BracketsInStringsDoNotCount) {
  const auto path = write_temp("brackets.json", "{\"name\": \"" + std::string(1000, '[') + "\"}");
  EXPECT_EQ(load_sonar_description_file(path.string()).name, std::string(1000, '['));
}

// A FIFO with no writer blocked the open forever.
TEST(SonarDescriptionFile, FifoIsNotAFile) {
  const auto path = test::process_temp_dir() / "sonar_fifo.json";
  std::filesystem::remove(path);
  ASSERT_EQ(::mkfifo(path.c_str(), 0600), 0);
  const InputError e = error_of([&] { load_sonar_description_file(path.string()); });
  EXPECT_EQ(e.file(), path.string());
  EXPECT_NE(e.message().find("not a regular file"), std::string::npos) << e.what();
}

}  // namespace
}  // namespace sonar
