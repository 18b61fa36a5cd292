#include "gltf/gltf_nodes.h"

#include <cmath>
#include <utility>

#include <Imath/ImathQuat.h>

namespace sonar::gltf {
namespace {

bool all_finite(const std::vector<double>& v) {
  for (double x : v)
    if (!std::isfinite(x)) return false;
  return true;
}

void check_numbers(const Context& ctx, const std::string& where, const std::vector<double>& v, std::size_t size) {
  if (v.empty()) return;
  if (v.size() != size)
    ctx.fail(where, "has " + std::to_string(v.size()) + " numbers, expected " + std::to_string(size) +
                        " (tinygltf stops at the first non-number, e.g. the null that JSON writers emit for NaN)");
  if (!all_finite(v)) ctx.fail(where, "holds NaN or Inf");
}

// The node's local matrix, Imath convention. glTF's column-major array is,
// element by element, Imath's row-vector matrix.
Imath::M44d local_matrix(const Context& ctx, int index) {
  const tinygltf::Node& n = ctx.model.nodes[static_cast<std::size_t>(index)];
  const std::string where = element("nodes", index);
  if (!n.matrix.empty()) {
    check_numbers(ctx, where + ".matrix", n.matrix, 16);
    const std::vector<double>& m = n.matrix;
    constexpr double kTol = 1e-6;
    if (std::abs(m[3]) > kTol || std::abs(m[7]) > kTol || std::abs(m[11]) > kTol || std::abs(m[15] - 1.0) > kTol)
      ctx.fail(where + ".matrix", "not an affine transform (its last row must be 0 0 0 1)");
    return Imath::M44d(m[0], m[1], m[2], 0.0, m[4], m[5], m[6], 0.0, m[8], m[9], m[10], 0.0, m[12], m[13], m[14], 1.0);
  }
  check_numbers(ctx, where + ".translation", n.translation, 3);
  check_numbers(ctx, where + ".rotation", n.rotation, 4);
  check_numbers(ctx, where + ".scale", n.scale, 3);
  Imath::M44d s, r, t;
  if (!n.scale.empty()) s.setScale(Imath::V3d(n.scale[0], n.scale[1], n.scale[2]));
  if (!n.rotation.empty()) {
    Imath::Quatd q(n.rotation[3], n.rotation[0], n.rotation[1], n.rotation[2]);  // glTF: x, y, z, w
    const double len = q.length();
    if (!(len > 1e-12)) ctx.fail(where + ".rotation", "zero quaternion");
    r = (q / len).toMatrix44();
  }
  if (!n.translation.empty()) t.setTranslation(Imath::V3d(n.translation[0], n.translation[1], n.translation[2]));
  return s * r * t;  // scale, then rotate, then translate
}

// (x, y, z)_world = (x, -z, y)_glTF
const Imath::M44d kYUpToZUp(1, 0, 0, 0,
                            0, 0, 1, 0,
                            0, -1, 0, 0,
                            0, 0, 0, 1);

std::vector<int> scene_roots(const Context& ctx, const std::vector<int>& parent) {
  const tinygltf::Model& m = ctx.model;
  std::vector<int> roots;
  int scene = m.defaultScene;
  if (scene >= 0) check_index(ctx, scene, m.scenes, "scenes", "scene");
  else if (!m.scenes.empty()) scene = 0;
  if (scene < 0) {
    for (std::size_t i = 0; i < m.nodes.size(); ++i)
      if (parent[i] < 0) roots.push_back(static_cast<int>(i));
    return roots;
  }
  const std::string where = element("scenes", scene) + ".nodes";
  for (int r : m.scenes[static_cast<std::size_t>(scene)].nodes) {
    check_index(ctx, r, m.nodes, "nodes", where);
    if (parent[static_cast<std::size_t>(r)] >= 0)
      ctx.fail(where, element("nodes", r) + " is not a root node (it is a child of " +
                          element("nodes", parent[static_cast<std::size_t>(r)]) + ")");
    roots.push_back(r);
  }
  return roots;
}

const char* value_type(const tinygltf::Value& v) {
  if (v.IsBool()) return "a boolean";
  if (v.IsNumber()) return "a number";
  if (v.IsArray()) return "an array";
  if (v.IsObject()) return "an object";
  if (v.IsBinary()) return "binary data";
  return "null";
}

}  // namespace

std::string sonar_class_of(const Context& ctx, int node) {
  const tinygltf::Value& extras = ctx.model.nodes[static_cast<std::size_t>(node)].extras;
  if (!extras.IsObject() || !extras.Has("sonar_class")) return "";
  const tinygltf::Value& v = extras.Get("sonar_class");
  if (!v.IsString())
    ctx.fail(element("nodes", node) + ".extras.sonar_class",
             std::string("must be a string (a class name), got ") + value_type(v));
  return v.Get<std::string>();
}

std::vector<MeshInstance> mesh_instances(const Context& ctx, std::vector<int>* labelled) {
  const tinygltf::Model& m = ctx.model;
  std::vector<int> parent(m.nodes.size(), -1);
  for (std::size_t i = 0; i < m.nodes.size(); ++i) {
    for (int c : m.nodes[i].children) {
      check_index(ctx, c, m.nodes, "nodes", element("nodes", i) + ".children");
      int& p = parent[static_cast<std::size_t>(c)];
      if (p >= 0)
        ctx.fail(element("nodes", c), "has two parents (" + element("nodes", p) + " and " + element("nodes", i) + ")");
      p = static_cast<int>(i);
    }
  }
  // With one parent per node, the nodes reachable from roots form trees, so
  // the walk below terminates (a cycle has no root and is never reached).
  std::vector<MeshInstance> instances;
  struct Pending {
    int index;
    Imath::M44d parent_to_world;
    int labelled_node;  // the parent's
  };
  std::vector<Pending> stack;
  std::vector<char> reached(m.nodes.size(), 0), classed(m.nodes.size(), 0);
  const std::vector<int> roots = scene_roots(ctx, parent);
  for (auto it = roots.rbegin(); it != roots.rend(); ++it) stack.push_back({*it, kYUpToZUp, -1});
  while (!stack.empty()) {
    const Pending p = stack.back();
    stack.pop_back();
    const int index = p.index;
    reached[static_cast<std::size_t>(index)] = 1;
    const tinygltf::Node& n = m.nodes[static_cast<std::size_t>(index)];
    const Imath::M44d to_world = local_matrix(ctx, index) * p.parent_to_world;
    // A node's own class, else the one it inherits.
    const bool own_class = !sonar_class_of(ctx, index).empty();
    classed[static_cast<std::size_t>(index)] = own_class;
    const int labelled_node = own_class ? index : p.labelled_node;
    if (n.mesh >= 0 || n.mesh < -1) {
      check_index(ctx, n.mesh, m.meshes, "meshes", element("nodes", index) + ".mesh");
      instances.push_back(MeshInstance{index, to_world, labelled_node});
    }
    for (auto c = n.children.rbegin(); c != n.children.rend(); ++c) stack.push_back({*c, to_world, labelled_node});
  }
  if (labelled)
    for (std::size_t i = 0; i < classed.size(); ++i)
      if (classed[i]) labelled->push_back(static_cast<int>(i));
  // Without scenes every node belongs to the scene: the ones no root reaches
  // are in a parent cycle.
  if (m.scenes.empty() && m.defaultScene < 0) {
    std::size_t cycle = 0, first = 0;
    for (std::size_t i = 0; i < reached.size(); ++i)
      if (!reached[i] && cycle++ == 0) first = i;
    if (cycle > 0)
      ctx.warn(element("nodes", first), "is in a parent cycle with " + std::to_string(cycle - 1) +
                                            " other nodes (no root reaches them): they are skipped");
  }
  return instances;
}

}  // namespace sonar::gltf
