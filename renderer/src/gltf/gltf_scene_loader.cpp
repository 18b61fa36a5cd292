#include "gltf/gltf_scene_loader.h"

#include <cmath>

#include "gltf/gltf_context.h"
#include "gltf/gltf_file.h"
#include "gltf/gltf_materials.h"
#include "gltf/gltf_nodes.h"
#include "gltf/gltf_primitives.h"

namespace sonar {

namespace {

std::uint64_t mesh_bytes(const Mesh& m) {
  std::uint64_t bytes = sizeof(Mesh) + m.name.size() + m.node_name.size() + m.positions.size() * sizeof(Imath::V3d) +
                        m.indices.size() * sizeof(std::uint32_t) + m.normals.size() * sizeof(Imath::V3f) +
                        m.tangents.size() * sizeof(Imath::V4f);
  for (const auto& set : m.texcoords) bytes += set.size() * sizeof(Imath::V2f);
  return bytes;
}

}  // namespace

SceneLoadResult load_gltf_scene(const std::string& path, bool allow_uris_outside, std::uint64_t memory_limit) {
  const tinygltf::Model model = gltf::parse_gltf_file(path, allow_uris_outside);
  SceneLoadResult result;
  const gltf::Context ctx{path, model, result.warnings};
  gltf::MaterialTable materials(ctx, result.scene);

  // A primitive's warnings are given once, not once per instance.
  std::vector<std::vector<bool>> reported(model.meshes.size());
  for (std::size_t i = 0; i < model.meshes.size(); ++i) reported[i].resize(model.meshes[i].primitives.size());

  std::vector<int> labelled_nodes;
  const std::vector<gltf::MeshInstance> instances = gltf::mesh_instances(ctx, &labelled_nodes);
  // The labelled objects, ids 1..K in node order.
  std::vector<std::uint32_t> instance_of_node(model.nodes.size(), 0);
  for (const int node : labelled_nodes) {
    const tinygltf::Node& n = model.nodes[static_cast<std::size_t>(node)];
    result.scene.labelled.push_back(
        {node, n.name, gltf::sonar_class_of(ctx, node), gltf::element("nodes", node) + ".extras.sonar_class"});
    instance_of_node[static_cast<std::size_t>(node)] = static_cast<std::uint32_t>(result.scene.labelled.size());
  }
  std::uint64_t loaded_bytes = 0;
  for (const gltf::MeshInstance& instance : instances) {
    const int mesh = model.nodes[static_cast<std::size_t>(instance.node)].mesh;
    const std::vector<tinygltf::Primitive>& primitives = model.meshes[static_cast<std::size_t>(mesh)].primitives;
    if (model.nodes[static_cast<std::size_t>(instance.node)].skin >= 0)
      ctx.warn(gltf::element("nodes", instance.node), "skin ignored: the mesh is placed by the node, in its bind pose");
    const double det = instance.to_world.determinant();
    if (!(std::abs(det) > 0.0) || !std::isfinite(det)) {
      ctx.warn(gltf::element("nodes", instance.node), "singular transform (zero scale): its mesh is skipped");
      continue;
    }
    for (std::size_t j = 0; j < primitives.size(); ++j) {
      const std::string user = gltf::element("meshes", mesh) + ".primitives[" + std::to_string(j) + "]";
      if (const char* mode = gltf::non_triangle_mode(ctx, primitives[j].mode, user)) {
        if (!reported[mesh][j]) ctx.warn(user, std::string("mode ") + mode + " is not triangles, skipped");
        reported[mesh][j] = true;
        continue;
      }
      if (!primitives[j].targets.empty() && !reported[mesh][j]) {
        ctx.warn(user, "morph targets ignored: the base shape is used");
        reported[mesh][j] = true;
      }
      Mesh m = gltf::build_mesh(ctx, instance, static_cast<int>(j), materials);
      if (instance.labelled_node >= 0) m.instance = instance_of_node[static_cast<std::size_t>(instance.labelled_node)];
      loaded_bytes += mesh_bytes(m);
      if (memory_limit > 0 && loaded_bytes > memory_limit)
        ctx.fail(gltf::element("nodes", instance.node),
                 "its instance of " + gltf::element("meshes", mesh) + " brings the loaded meshes to " +
                     std::to_string(loaded_bytes >> 20) + " MiB, more than the " + std::to_string(memory_limit >> 20) +
                     " MiB of memory available (each node instancing a mesh holds a copy of it)");
      if (!m.indices.empty()) result.scene.meshes.push_back(std::move(m));
    }
  }
  return result;
}

}  // namespace sonar
