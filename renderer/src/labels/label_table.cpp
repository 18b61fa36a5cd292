#include "labels/label_table.h"

#include "common/error.h"

namespace sonar {

LabelTable make_label_table(const Scene& scene, const ClassCatalogue& catalogue, const std::string& scene_file) {
  if (scene.labelled.empty())
    throw InputError(scene_file, "extras.sonar_class",
                     "no node has a class, so --labels has nothing to label (give objects a sonar_class)");
  if (scene.labelled.size() > kMaxInstances)
    throw InputError(scene_file, scene.labelled[kMaxInstances].where,
                     "more than " + std::to_string(kMaxInstances) + " labelled nodes (instance ids are 16-bit)");
  LabelTable t;
  t.category_of_instance.push_back(0);
  for (std::size_t i = 0; i < scene.labelled.size(); ++i) {
    const LabelledObject& o = scene.labelled[i];
    const ObjectClass* c = catalogue.find(o.class_name);
    if (!c)
      throw InputError(scene_file, o.where,
                       "unknown class '" + o.class_name + "' (" + catalogue.path + ": " + catalogue.names() + ")");
    t.instances.push_back(
        {static_cast<std::uint16_t>(i + 1), o.node, o.name, o.class_name, static_cast<std::uint16_t>(c->id)});
    t.category_of_instance.push_back(static_cast<std::uint16_t>(c->id));
  }
  t.instance_of_mesh.reserve(scene.meshes.size());
  for (const Mesh& m : scene.meshes)
    t.instance_of_mesh.push_back(m.instance <= scene.labelled.size() ? static_cast<std::uint16_t>(m.instance) : 0);
  return t;
}

nlohmann::json labels_manifest(const LabelTable& table, const ClassCatalogue& catalogue) {
  nlohmann::json instances = nlohmann::json::array();
  for (const LabelledInstance& i : table.instances)
    instances.push_back(
        {{"id", i.id}, {"node", i.node}, {"name", i.name}, {"class", i.class_name}, {"category_id", i.category_id}});
  return {{"classes", to_json(catalogue)}, {"instances", instances}};
}

}  // namespace sonar
