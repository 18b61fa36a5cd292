#include "gltf/gltf_primitives.h"

#include <cmath>

#include "gltf/gltf_accessors.h"

namespace sonar::gltf {
namespace {

std::string primitive_name(int mesh, int primitive) {
  return element("meshes", mesh) + ".primitives[" + std::to_string(primitive) + "]";
}

int attribute(const tinygltf::Primitive& p, const std::string& name) {
  const auto it = p.attributes.find(name);
  return it == p.attributes.end() ? -1 : it->second;
}

// Vertex indices of the primitive as a TRIANGLES list, in the winding the
// glTF spec gives strips and fans.
std::vector<std::uint32_t> triangle_list(const Context& ctx, const tinygltf::Primitive& p, std::size_t vertices,
                                         const std::string& user) {
  std::vector<std::uint32_t> v;
  if (p.indices >= 0 || p.indices < -1) {
    const std::string where = user + ".indices";
    v = read_indices(ctx, p.indices, where);
    for (std::size_t i = 0; i < v.size(); ++i)
      if (v[i] >= vertices)
        ctx.fail(where, "index " + std::to_string(v[i]) + " at position " + std::to_string(i) +
                            " is out of range (" + std::to_string(vertices) + " vertices)");
  } else {
    v.resize(vertices);
    for (std::size_t i = 0; i < vertices; ++i) v[i] = static_cast<std::uint32_t>(i);
  }
  const int mode = p.mode < 0 ? TINYGLTF_MODE_TRIANGLES : p.mode;
  if (mode == TINYGLTF_MODE_TRIANGLES) {
    if (v.size() % 3 != 0) {
      const bool indexed = p.indices != -1;
      ctx.fail(indexed ? user + ".indices" : user + ".attributes.POSITION",
               std::to_string(v.size()) + (indexed ? " indices" : " vertices") + " are not a whole number of triangles");
    }
    return v;
  }
  std::vector<std::uint32_t> out;
  if (v.size() < 3) return out;
  out.reserve(3 * (v.size() - 2));
  for (std::size_t i = 0; i + 2 < v.size(); ++i) {
    std::uint32_t a, b, c;
    if (mode == TINYGLTF_MODE_TRIANGLE_STRIP) {
      a = v[i];
      b = v[i + 1 + i % 2];
      c = v[i + 2 - i % 2];
    } else {  // fan
      a = v[i + 1];
      b = v[i + 2];
      c = v[0];
    }
    if (a == b || b == c || a == c) continue;  // strip stitching, no area
    out.insert(out.end(), {a, b, c});
  }
  return out;
}

// Reads an attribute whose accessor must match the POSITION count.
std::vector<float> read_attribute(const Context& ctx, int accessor, const std::string& user, int type,
                                  bool normalized_integers, std::size_t vertices) {
  std::vector<float> v = read_floats(ctx, accessor, AccessorUse{user, type, normalized_integers});
  const std::size_t components = static_cast<std::size_t>(tinygltf::GetNumComponentsInType(type));
  if (v.size() != vertices * components)
    ctx.fail(user, element("accessors", accessor) + " has " + std::to_string(v.size() / components) +
                       " elements, POSITION has " + std::to_string(vertices));
  return v;
}

void check_finite(const Context& ctx, const std::vector<float>& v, std::size_t components, const std::string& user) {
  for (std::size_t i = 0; i < v.size(); ++i)
    if (!std::isfinite(v[i]))
      ctx.fail(user, "vertex " + std::to_string(i / components) + " holds NaN or Inf");
}

// Linear part of the node-to-world matrix and what normals need of it.
struct LinearMaps {
  Imath::M33d linear;   // row-vector convention, like Imath::M44d
  Imath::M33d normal;   // inverse transpose
  float handedness;     // -1 when the transform mirrors
};

LinearMaps linear_maps(const Imath::M44d& m) {
  LinearMaps r;
  r.linear = Imath::M33d(m[0][0], m[0][1], m[0][2], m[1][0], m[1][1], m[1][2], m[2][0], m[2][1], m[2][2]);
  r.normal = r.linear.inverse().transposed();
  r.handedness = r.linear.determinant() < 0.0 ? -1.0f : 1.0f;
  return r;
}

Imath::V3d times(const float* v, const Imath::M33d& m) {
  return Imath::V3d(v[0] * m[0][0] + v[1] * m[1][0] + v[2] * m[2][0], v[0] * m[0][1] + v[1] * m[1][1] + v[2] * m[2][1],
                    v[0] * m[0][2] + v[1] * m[1][2] + v[2] * m[2][2]);
}

Imath::V3f unit(const Imath::V3d& v) {
  const double len = v.length();
  return len > 0.0 ? Imath::V3f(static_cast<float>(v.x / len), static_cast<float>(v.y / len),
                                static_cast<float>(v.z / len))
                   : Imath::V3f(0.0f);
}

}  // namespace

const char* non_triangle_mode(const Context& ctx, int mode, const std::string& user) {
  switch (mode) {
    case -1:
    case TINYGLTF_MODE_TRIANGLES:
    case TINYGLTF_MODE_TRIANGLE_STRIP:
    case TINYGLTF_MODE_TRIANGLE_FAN: return nullptr;
    case TINYGLTF_MODE_POINTS: return "POINTS";
    case TINYGLTF_MODE_LINE: return "LINES";
    case TINYGLTF_MODE_LINE_LOOP: return "LINE_LOOP";
    case TINYGLTF_MODE_LINE_STRIP: return "LINE_STRIP";
    default: ctx.fail(user + ".mode", "invalid primitive mode " + std::to_string(mode));
  }
}

Mesh build_mesh(const Context& ctx, const MeshInstance& instance, int primitive, MaterialTable& materials) {
  const tinygltf::Node& node = ctx.model.nodes[static_cast<std::size_t>(instance.node)];
  const tinygltf::Primitive& p = ctx.model.meshes[static_cast<std::size_t>(node.mesh)].primitives[static_cast<std::size_t>(primitive)];
  const std::string user = primitive_name(node.mesh, primitive);
  const std::string attrs = user + ".attributes.";

  Mesh mesh;
  mesh.name = element("nodes", instance.node) + " '" + node.name + "' / " + user;
  mesh.node = instance.node;
  mesh.node_name = node.name;

  const int position_accessor = attribute(p, "POSITION");
  if (position_accessor == -1) ctx.fail(user + ".attributes", "no POSITION attribute");
  const std::vector<float> positions =
      read_floats(ctx, position_accessor, AccessorUse{attrs + "POSITION", TINYGLTF_TYPE_VEC3});
  check_finite(ctx, positions, 3, attrs + "POSITION");
  const std::size_t n = positions.size() / 3;
  mesh.indices = triangle_list(ctx, p, n, user);

  const MaterialUse& use = materials.use(p.material, user);
  mesh.material = use.material;

  const LinearMaps maps = linear_maps(instance.to_world);
  const Imath::M44d& m = instance.to_world;
  const Imath::V3d translation(m[3][0], m[3][1], m[3][2]);
  mesh.positions.resize(n);
  for (std::size_t i = 0; i < n; ++i) mesh.positions[i] = times(&positions[3 * i], maps.linear) + translation;

  if (const int a = attribute(p, "NORMAL"); a != -1) {
    const std::vector<float> normals = read_attribute(ctx, a, attrs + "NORMAL", TINYGLTF_TYPE_VEC3, false, n);
    check_finite(ctx, normals, 3, attrs + "NORMAL");
    mesh.normals.resize(n);
    for (std::size_t i = 0; i < n; ++i) mesh.normals[i] = unit(times(&normals[3 * i], maps.normal));
  }

  if (const int a = attribute(p, "TANGENT"); a != -1 && use.needs_tangents) {
    const std::vector<float> tangents = read_attribute(ctx, a, attrs + "TANGENT", TINYGLTF_TYPE_VEC4, false, n);
    check_finite(ctx, tangents, 4, attrs + "TANGENT");
    mesh.tangents.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      const Imath::V3f t = unit(times(&tangents[4 * i], maps.linear));
      mesh.tangents[i] = Imath::V4f(t.x, t.y, t.z, (tangents[4 * i + 3] < 0.0f ? -1.0f : 1.0f) * maps.handedness);
    }
  }

  for (const int set : use.texcoord_sets) {
    const std::string name = "TEXCOORD_" + std::to_string(set);
    const int a = attribute(p, name);
    if (a == -1)
      ctx.fail(user + ".attributes", "its material " + element("materials", p.material) + " reads " + name +
                                         ", which the primitive does not have");
    // glTF numbers a primitive's sets from 0 without gaps (spec 3.7.2.1), so
    // a set is below the primitive's attribute count; Mesh::texcoords holds
    // one entry per set up to the highest read.
    if (static_cast<std::size_t>(set) >= p.attributes.size())
      ctx.fail(user + ".attributes." + name, "TEXCOORD sets are numbered from 0 without gaps, but the primitive has " +
                                                 std::to_string(p.attributes.size()) + " attributes in all");
    const std::vector<float> uv = read_attribute(ctx, a, attrs + name, TINYGLTF_TYPE_VEC2, true, n);
    if (mesh.texcoords.size() <= static_cast<std::size_t>(set)) mesh.texcoords.resize(static_cast<std::size_t>(set) + 1);
    std::vector<Imath::V2f>& out = mesh.texcoords[static_cast<std::size_t>(set)];
    out.resize(n);
    for (std::size_t i = 0; i < n; ++i) out[i] = Imath::V2f(uv[2 * i], uv[2 * i + 1]);
  }
  for (const auto& [set, t] : use.uv_bakes)
    for (Imath::V2f& uv : mesh.texcoords[static_cast<std::size_t>(set)])
      uv = Imath::V2f(t[0] * uv.x + t[1] * uv.y + t[2], t[3] * uv.x + t[4] * uv.y + t[5]);
  return mesh;
}

}  // namespace sonar::gltf
