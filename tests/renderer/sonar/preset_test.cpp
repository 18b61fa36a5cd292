// The built-in presets: renderer/presets/<id>.json, looked up by id or path.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include "common/error.h"
#include "support/process_temp_dir.h"
#include "sonar/sonar_description.h"

namespace sonar {
namespace {

using nlohmann::json;

// Runs a test with SONAR_PRESET_DIR set to `value` (or unset), restoring it afterwards.
class PresetDirEnv {
 public:
  explicit PresetDirEnv(const std::optional<std::string>& value) {
    if (const char* old = std::getenv("SONAR_PRESET_DIR")) old_ = old;
    if (value)
      ::setenv("SONAR_PRESET_DIR", value->c_str(), 1);
    else
      ::unsetenv("SONAR_PRESET_DIR");
  }
  ~PresetDirEnv() {
    if (old_)
      ::setenv("SONAR_PRESET_DIR", old_->c_str(), 1);
    else
      ::unsetenv("SONAR_PRESET_DIR");
  }

 private:
  std::optional<std::string> old_;
};

class Presets : public ::testing::Test {
 protected:
  PresetDirEnv env_{std::nullopt};  // the compiled-in folder, whatever the caller's environment
};

const std::vector<std::string> kPresetIds = {"aris3000", "blueview_p900_130", "didson300", "didson300_paper", "gemini720i",
                                             "oculus_m1200d_2mhz", "oculus_m750d"};

TEST_F(Presets, CompiledInDirectoryIsTheRepositoryFolder) {
  EXPECT_EQ(std::filesystem::canonical(preset_directory()),
            std::filesystem::canonical(std::filesystem::path(SONAR_SOURCE_DIR) / "renderer" / "presets"));
}

TEST_F(Presets, ListsEveryPresetSorted) { EXPECT_EQ(list_presets(), kPresetIds); }

TEST_F(Presets, EveryPresetLoadsValidatesAndRoundTrips) {
  for (const std::string& id : list_presets()) {
    SCOPED_TRACE(id);
    const SonarDescription d = resolve_sonar(id);
    EXPECT_NO_THROW(validate(d, id));
    EXPECT_FALSE(d.name.empty());
    EXPECT_FALSE(d.description.empty());
    EXPECT_FALSE(d.source.empty());
    EXPECT_EQ(parse_sonar_description(to_json(d), id), d);
  }
}

// The add-on reads the same files without the C++ defaults: every field must be written out.
TEST_F(Presets, EveryPresetFileSpellsOutEveryField) {
  const json all = to_json(SonarDescription{});
  for (const std::string& id : list_presets()) {
    SCOPED_TRACE(id);
    std::ifstream in(std::filesystem::path(preset_directory()) / (id + ".json"));
    const json j = json::parse(in);
    for (const auto& item : all.items()) {
      EXPECT_TRUE(j.contains(item.key())) << item.key();
      if (item.value().is_object() && j.contains(item.key())) {
        for (const auto& sub : item.value().items())
          EXPECT_TRUE(j[item.key()].contains(sub.key())) << item.key() << "." << sub.key();
      }
    }
  }
}

// The paper (sect. III): DIDSON 300, 29 x 14 deg, 96 beams, 512 x 96 pixels, 0-255, 700 rays
// per beam; noise Gaussian (35, 8), Rayleigh offset 50 with its peak at 70.
void expect_didson_geometry_and_noise(const SonarDescription& d) {
  EXPECT_EQ(d.azimuth_aperture_deg, 29.0);
  EXPECT_EQ(d.elevation_aperture_deg, 14.0);
  EXPECT_EQ(d.beams, 96);
  EXPECT_EQ(d.range_bins, 512);
  EXPECT_EQ(d.azimuth_samples, 1);
  EXPECT_EQ(d.max_intensity, 255.0);
  EXPECT_EQ(d.range_min_m, 0.0);
  EXPECT_EQ(d.range_max_m, 5.0);
  EXPECT_EQ(d.beam_pattern, BeamPattern::Uniform);
  EXPECT_EQ(d.noise.model, NoiseModel::Paper);
  EXPECT_EQ(d.noise.gaussian_mean, 35.0);
  EXPECT_EQ(d.noise.gaussian_std, 8.0);
  EXPECT_EQ(d.noise.rayleigh_offset, 50.0);
  EXPECT_EQ(d.noise.rayleigh_mode, 70.0);
  EXPECT_NE(d.description.find("truncat"), std::string::npos) << "the description says the paper truncates the window";
}

TEST_F(Presets, Didson300PaperReproducesThePaper) {
  const SonarDescription d = resolve_sonar("didson300_paper");
  expect_didson_geometry_and_noise(d);
  EXPECT_EQ(d.rays_per_beam, 700);
  EXPECT_EQ(d.intensity_mode, IntensityMode::Paper);
  EXPECT_EQ(d.gain, 1.0);
  EXPECT_EQ(d.elevation_scheme, ElevationScheme::Paper);
  EXPECT_EQ(d.edge_subdivisions, 1);
}

// The default DIDSON 300: the paper's sonar with the integration the study picks
// (docs/study): footprint splatting, 64 rays, 64 sub-rays at depth jumps, and the
// paper's brightness at its 50 rays per degree (gain 700 in normalized mode).
TEST_F(Presets, Didson300HasThePapersSonarAndTheStudysIntegration) {
  const SonarDescription d = resolve_sonar("didson300");
  EXPECT_EQ(d.name, "DIDSON 300");
  expect_didson_geometry_and_noise(d);
  EXPECT_EQ(d.rays_per_beam, 64);
  EXPECT_EQ(d.elevation_scheme, ElevationScheme::Footprint);
  EXPECT_EQ(d.edge_subdivisions, 64);
  EXPECT_EQ(d.intensity_mode, IntensityMode::Normalized);
  EXPECT_EQ(d.gain, 700.0);
}

struct Documented {
  const char* id;
  double azimuth_deg, elevation_deg;
  int beams, rays_per_beam;
  double range_max_m;
};

// The figures of presets/README.md.
TEST_F(Presets, OthersHaveTheirDocumentedFigures) {
  for (const Documented& e : {Documented{"aris3000", 28, 14, 128, 64, 5},
                              Documented{"blueview_p900_130", 130, 20, 768, 96, 50},
                              Documented{"oculus_m750d", 130, 20, 512, 96, 120},
                              Documented{"gemini720i", 120, 20, 512, 96, 120}}) {
    SCOPED_TRACE(e.id);
    const SonarDescription d = resolve_sonar(e.id);
    EXPECT_EQ(d.azimuth_aperture_deg, e.azimuth_deg);
    EXPECT_EQ(d.elevation_aperture_deg, e.elevation_deg);
    EXPECT_EQ(d.beams, e.beams);
    EXPECT_EQ(d.rays_per_beam, e.rays_per_beam);
    // The paper's brightness at its 50 rays per degree of elevation (700 over 14 deg).
    EXPECT_EQ(d.gain, 50 * d.elevation_aperture_deg);
    EXPECT_EQ(d.range_bins, 512);
    EXPECT_EQ(d.range_min_m, 0.0);
    EXPECT_EQ(d.range_max_m, e.range_max_m);
    EXPECT_EQ(d.intensity_mode, IntensityMode::Normalized);
    EXPECT_EQ(d.elevation_scheme, ElevationScheme::Footprint);
    EXPECT_EQ(d.edge_subdivisions, 64);
    EXPECT_EQ(d.noise, NoiseParams{});
  }
}

TEST_F(Presets, LookupByPathGivesTheSameDescription) {
  const std::string path = preset_directory() + "/didson300.json";
  EXPECT_EQ(resolve_sonar(path), resolve_sonar("didson300"));
}

TEST_F(Presets, NameEndingInJsonIsAPath) {
  // No '/', but ".json": a file (here missing) in the working directory, not a preset id.
  try {
    resolve_sonar("didson300.json");
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "didson300.json");
    EXPECT_NE(e.message().find("cannot open"), std::string::npos) << e.what();
  }
}

TEST_F(Presets, UnknownPresetListsTheAvailableIds) {
  try {
    resolve_sonar("didson3000");
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("unknown sonar preset 'didson3000'"), std::string::npos) << what;
    for (const std::string& id : kPresetIds) EXPECT_NE(what.find(id), std::string::npos) << id;
    EXPECT_EQ(what.find('\n'), std::string::npos);
  }
}

TEST(PresetDirectory, EnvironmentOverridesTheCompiledInFolder) {
  const auto dir = test::process_temp_dir() / "presets";
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "tiny.json") << R"({"name": "Tiny", "beams": 4, "rays_per_beam": 2})";
  std::ofstream(dir / "notes.txt") << "not a preset";
  PresetDirEnv env(dir.string());
  EXPECT_EQ(preset_directory(), dir.string());
  EXPECT_EQ(list_presets(), std::vector<std::string>{"tiny"});
  const SonarDescription d = resolve_sonar("tiny");
  EXPECT_EQ(d.name, "Tiny");
  EXPECT_EQ(d.beams, 4);
  EXPECT_THROW(resolve_sonar("didson300"), InputError);
}

TEST(PresetDirectory, EmptyEnvironmentValueMeansUnset) {
  PresetDirEnv env(std::string{});
  EXPECT_EQ(preset_directory(), std::string(SONAR_PRESET_DIR));
}

TEST(PresetDirectory, MissingFolderListsNothingAndSaysWhere) {
  PresetDirEnv env(std::string("/nonexistent/presets"));
  EXPECT_TRUE(list_presets().empty());
  try {
    resolve_sonar("didson300");
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(e.message().find("/nonexistent/presets"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace sonar
