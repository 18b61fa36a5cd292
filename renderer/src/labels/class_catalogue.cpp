#include "labels/class_catalogue.h"

#include <regex>
#include <set>

#include "common/data_path.h"
#include "common/error.h"
#include "common/input_file.h"
#include "common/json_depth.h"

#ifndef SONAR_CLASSES_FILE
#define SONAR_CLASSES_FILE "renderer/classes/sonar_classes.json"
#endif

namespace sonar {

const ObjectClass* ClassCatalogue::find(const std::string& name) const {
  for (const ObjectClass& c : classes)
    if (c.name == name) return &c;
  return nullptr;
}

std::string ClassCatalogue::names() const {
  std::string s;
  for (const ObjectClass& c : classes) s += (s.empty() ? "" : ", ") + c.name;
  return s;
}

std::string default_class_catalogue_path() {
#ifdef SONAR_INSTALLED_CLASSES_FILE
  return data_path("SONAR_CLASSES_FILE", SONAR_INSTALLED_CLASSES_FILE, SONAR_CLASSES_FILE);
#else
  return data_path("SONAR_CLASSES_FILE", nullptr, SONAR_CLASSES_FILE);
#endif
}

ClassCatalogue load_class_catalogue(const std::string& path) {
  const std::string text = read_input_file(path, "class catalogue");
  check_json_depth(text, path);
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  if (j.is_discarded()) throw InputError(path, "", "not JSON");
  if (!j.is_object() || !j.contains("classes") || !j["classes"].is_array())
    throw InputError(path, "field classes",
                     "a list of classes is needed ({\"classes\": [{\"id\": 1, \"name\": ...}]})");
  static const std::regex kName("[a-z][a-z0-9_]*");
  ClassCatalogue catalogue;
  catalogue.path = path;
  std::set<int> ids;
  std::set<std::string> names;
  const nlohmann::json& list = j["classes"];
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string where = "field classes[" + std::to_string(i) + "]";
    const nlohmann::json& c = list[i];
    if (!c.is_object()) throw InputError(path, where, "must be an object with an id and a name");
    if (!c.contains("id") || !c["id"].is_number_integer() || c["id"].get<std::int64_t>() < 1 ||
        c["id"].get<std::int64_t>() > 65535)
      throw InputError(path, where + ".id", "must be an integer from 1 to 65535 (0 is the background)");
    if (!c.contains("name") || !c["name"].is_string() || !std::regex_match(c["name"].get<std::string>(), kName))
      throw InputError(path, where + ".name",
                       "must be a name of lower-case letters, digits and _, starting with a letter");
    const ObjectClass k{c["id"].get<int>(), c["name"].get<std::string>()};
    if (!ids.insert(k.id).second) throw InputError(path, where + ".id", "id " + std::to_string(k.id) + " given twice");
    if (!names.insert(k.name).second) throw InputError(path, where + ".name", "name '" + k.name + "' given twice");
    catalogue.classes.push_back(k);
  }
  if (catalogue.classes.empty()) throw InputError(path, "field classes", "no class");
  return catalogue;
}

nlohmann::json to_json(const ClassCatalogue& catalogue) {
  nlohmann::json list = nlohmann::json::array();
  for (const ObjectClass& c : catalogue.classes) list.push_back({{"id", c.id}, {"name", c.name}});
  return list;
}

}  // namespace sonar
