// The parser against the committed schema of the sonar description
// (python/sonarsim/sonar_description.schema.json, which sonarsim reads too):
// the same fields and defaults, every static limit accepted at its bound and
// refused past it, every enumerated name, and the per-frame ray and pixel
// limits. A field, default or limit changed on one side only fails here.
#include <gtest/gtest.h>

#include <cstdint>
#include <fstream>
#include <limits>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/error.h"
#include "sonar/sonar_description.h"

namespace sonar {
namespace {

using nlohmann::json;

json schema() {
  std::ifstream in(std::string(SONAR_SOURCE_DIR) + "/python/sonarsim/sonar_description.schema.json");
  EXPECT_TRUE(in);
  return json::parse(in);
}

// Each leaf field as (dotted path, its schema).
void leaves(const json& properties, const std::string& prefix, std::vector<std::pair<std::string, json>>& out) {
  for (const auto& [key, spec] : properties.items()) {
    if (spec.value("type", "") == "object")
      leaves(spec.at("properties"), prefix + key + ".", out);
    else
      out.emplace_back(prefix + key, spec);
  }
}

json::json_pointer pointer_of(std::string path) {
  for (char& c : path)
    if (c == '.') c = '/';
  return json::json_pointer("/" + path);
}

// A description with one field set (the others at their defaults).
json with(const std::string& path, const json& value) {
  json d = json::object();
  d[pointer_of(path)] = value;
  return d;
}

bool accepted(const json& d) {
  try {
    parse_sonar_description(d, "schema_test.json");
    return true;
  } catch (const InputError&) {
    return false;
  }
}

// Refused, with the message naming the field.
void expect_refused(const json& d, const std::string& field) {
  try {
    parse_sonar_description(d, "schema_test.json");
    ADD_FAILURE() << d.dump() << " accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.location(), "field " + field) << d.dump() << ": " << e.what();
  }
}

TEST(SonarSchema, SameFieldsAndDefaults) {
  const json s = schema();
  const json defaults = to_json(SonarDescription{});
  std::vector<std::pair<std::string, json>> fields;
  leaves(s.at("properties"), "", fields);
  std::set<std::string> in_schema;
  for (const auto& [path, spec] : fields) {
    in_schema.insert(path);
    const json::json_pointer at = pointer_of(path);
    ASSERT_TRUE(defaults.contains(at)) << path << " is in the schema, not in the renderer's description";
    EXPECT_EQ(defaults.at(at), spec.at("default")) << path;
  }
  const json flat = defaults.flatten();
  for (auto it = flat.begin(); it != flat.end(); ++it) {
    const json& value = it.value();
    std::string path = it.key().substr(1);
    for (char& c : path)
      if (c == '/') c = '.';
    if (path.size() > 2 && path.compare(path.size() - 2, 2, ".0") == 0) continue;  // array items
    EXPECT_TRUE(in_schema.count(path) || value.is_array()) << path << " is in the renderer's description, not in the schema";
  }
  EXPECT_FALSE(s.at("additionalProperties").get<bool>());
  expect_refused(json{{"bogus", 1}}, "bogus");
  expect_refused(json{{"noise", {{"bogus", 1}}}}, "noise.bogus");
}

TEST(SonarSchema, LimitsAndNamesAreTheParsers) {
  std::vector<std::pair<std::string, json>> fields;
  leaves(schema().at("properties"), "", fields);
  int checked = 0;
  for (const auto& [path, spec] : fields) {
    const std::string type = spec.at("type");
    if (type == "integer") {
      const auto lo = spec.at("minimum").get<std::int64_t>();
      const auto hi = spec.at("maximum").get<std::uint64_t>();
      // As a file gives them (0 parses as unsigned there).
      const auto number = [](auto v) { return json::parse(std::to_string(v)); };
      EXPECT_TRUE(accepted(with(path, number(lo)))) << path << " = " << lo;
      if (lo > std::numeric_limits<std::int64_t>::min()) expect_refused(with(path, number(lo - 1)), path);
      EXPECT_TRUE(accepted(with(path, number(hi)))) << path << " = " << hi;
      if (hi < std::numeric_limits<std::uint64_t>::max()) expect_refused(with(path, number(hi + 1)), path);
      ++checked;
    } else if (type == "number") {
      const double step = 1e-3;
      if (spec.contains("minimum")) {
        EXPECT_TRUE(accepted(with(path, spec["minimum"].get<double>()))) << path;
        expect_refused(with(path, spec["minimum"].get<double>() - step), path);
      }
      if (spec.contains("maximum")) {
        EXPECT_TRUE(accepted(with(path, spec["maximum"].get<double>()))) << path;
        expect_refused(with(path, spec["maximum"].get<double>() + step), path);
      }
      if (spec.contains("exclusiveMinimum")) {
        expect_refused(with(path, spec["exclusiveMinimum"].get<double>()), path);
        EXPECT_TRUE(accepted(with(path, spec["exclusiveMinimum"].get<double>() + step))) << path;
      }
      if (spec.contains("exclusiveMaximum")) {
        expect_refused(with(path, spec["exclusiveMaximum"].get<double>()), path);
        EXPECT_TRUE(accepted(with(path, spec["exclusiveMaximum"].get<double>() - step))) << path;
      }
      expect_refused(with(path, "1"), path);
      ++checked;
    } else if (spec.contains("enum")) {
      for (const json& name : spec.at("enum")) EXPECT_TRUE(accepted(with(path, name))) << path << " = " << name;
      expect_refused(with(path, "no-such-name"), path);
      ++checked;
    }
  }
  EXPECT_GE(checked, 25);
}

TEST(SonarSchema, PerFrameLimits) {
  const json s = schema();
  const auto rays = s.at("x-max-rays-per-frame").get<std::int64_t>();
  const auto pixels = s.at("x-max-pixels-per-frame").get<std::int64_t>();
  const std::int64_t per_beam = 1 << 20;  // a power of two dividing both limits
  ASSERT_EQ(rays % per_beam, 0);
  json d = {{"beams", rays / per_beam}, {"rays_per_beam", per_beam}, {"azimuth_samples", 1}};
  EXPECT_TRUE(accepted(d));
  d["beams"] = rays / per_beam + 1;
  expect_refused(d, "rays_per_beam");
  const std::int64_t bins = 4096;
  ASSERT_EQ(pixels % bins, 0);
  json p = {{"beams", pixels / bins}, {"range_bins", bins}, {"rays_per_beam", 1}};
  EXPECT_TRUE(accepted(p));
  p["range_bins"] = bins + 1;
  expect_refused(p, "range_bins");
}

}  // namespace
}  // namespace sonar
