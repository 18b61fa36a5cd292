#pragma once
// A scene's labelled instances resolved against the class catalogue: ids
// 1..K in glTF node order (Scene::labelled), each with its class's category
// id, and for each scene mesh the instance it belongs to.
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "labels/class_catalogue.h"
#include "scene/scene.h"

namespace sonar {

// At most this many instances: their ids are 16-bit mask values.
constexpr std::size_t kMaxInstances = 65535;

struct LabelledInstance {
  std::uint16_t id = 0;  // 1..K
  int node = -1;
  std::string name, class_name;
  std::uint16_t category_id = 0;
};

struct LabelTable {
  std::vector<LabelledInstance> instances;      // instances[i].id == i + 1
  std::vector<std::uint16_t> instance_of_mesh;  // per Scene::meshes entry, 0 = background
  // Index: instance id -> its category id (0 -> 0).
  std::vector<std::uint16_t> category_of_instance;
};

// Throws InputError(scene_file, "nodes[i].extras.sonar_class", "unknown class 'x' (catalogue: a, b, ...)")
// for a class the catalogue lacks, InputError(scene_file, "extras.sonar_class", ...) when no node
// carries a class (nothing to label) or more than kMaxInstances do.
LabelTable make_label_table(const Scene& scene, const ClassCatalogue& catalogue, const std::string& scene_file);

// The manifest's labels section: {"classes": [...], "instances": [{"id", "node", "name", "class", "category_id"}]}.
nlohmann::json labels_manifest(const LabelTable& table, const ClassCatalogue& catalogue);

}  // namespace sonar
