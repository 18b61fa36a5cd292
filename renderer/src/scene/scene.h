#pragma once
// The plain scene description: what the renderer needs of a scene, with no
// trace of the file format it came from. Built by a loader at the edge
// (gltf/gltf_scene_loader.h) and consumed by acquisition/ray_caster.h.
//
// World frame: right-handed, Z up, metres (Blender's world). Loaders convert
// to it; everything downstream assumes it.
#include <cstdint>
#include <string>
#include <vector>

#include <Imath/ImathVec.h>

namespace sonar {

enum class WrapMode { Repeat, ClampToEdge, MirroredRepeat };

// A decoded texture image with its sampler. Only the channels a material
// needs are kept: 1 (red of a base colour texture, sRGB-decoded to linear) or
// 3 (a normal map: the raw codes / max in [0, 1]; the caster maps them to
// [-1, 1] as 2c - 1). Texels are floats, row 0 = top of the image (v = 0),
// row-major. Filtering is always bilinear (texture.h), whatever the file's
// sampler filters say.
struct Texture {
  std::string name;          // for messages, e.g. "images[2] (sand.png)"
  int width = 0;
  int height = 0;
  int channels = 0;          // 1 or 3
  std::vector<float> texels; // width * height * channels
  WrapMode wrap_s = WrapMode::Repeat;
  WrapMode wrap_t = WrapMode::Repeat;
};

// Acoustic material: reflectivity is the red channel of the base colour
// (paper II.A), i.e. base_color_red * texture.red(uv). A normal map perturbs
// the shading normal (macro-texture).
struct Material {
  std::string name;
  float base_color_red = 1.0f;    // baseColorFactor[0]
  int base_color_texture = -1;    // index into Scene::textures, -1 = none
  int base_color_texcoord = 0;    // TEXCOORD_n set used by it
  int normal_texture = -1;        // index into Scene::textures, -1 = none
  int normal_texcoord = 0;
  float normal_scale = 1.0f;
};

// One triangle mesh, already in world coordinates (all node transforms and
// the glTF Y-up -> Z-up change applied). Positions are double so that scenes
// far from the origin keep their precision until the ray caster recentres them.
struct Mesh {
  std::string name;                         // e.g. "nodes[3] 'Box' / meshes[1].primitives[0]"
  std::vector<Imath::V3d> positions;        // world, metres
  std::vector<std::uint32_t> indices;       // 3 per triangle, always present
  std::vector<Imath::V3f> normals;          // world, unit, per vertex; empty = use geometric normal
  std::vector<Imath::V4f> tangents;         // world xyz (unit) + handedness w = +-1, per vertex; empty = derive
                                            // from UVs. Only kept when the material has a normal texture.
  // texcoords[n] = TEXCOORD_n per vertex. Only the sets the material reads are
  // filled (others are empty vectors); KHR_texture_transform is already applied.
  std::vector<std::vector<Imath::V2f>> texcoords;
  int material = -1;                        // index into Scene::materials, -1 = default (reflectivity 1)
  // The object it belongs to: the glTF node that places it (its index among
  // the file's nodes, the same whatever a run casts) and that node's name.
  // -1 for meshes that no node placed (scenes built in code).
  int node = -1;
  std::string node_name;
  // The labelled object it belongs to: 1 + its index in Scene::labelled, 0
  // for background (no class on its node or the node's ancestors).
  std::uint32_t instance = 0;
};

// An object that carries a class for the labels (--labels): a glTF node with
// extras.sonar_class, together with its descendants that carry none of their
// own (an object made of several meshes is one instance).
struct LabelledObject {
  int node = -1;
  std::string name;         // the node's
  std::string class_name;   // extras.sonar_class, as written
  std::string where;        // for messages: "nodes[3].extras.sonar_class"
};

// The id the layers give hits on `mesh` (surface_id): 1 + its glTF node
// index, 0 for meshes of no node (and, in the layers, for rays that hit nothing).
inline std::uint32_t surface_id_of(const Mesh& mesh) {
  return mesh.node >= 0 ? static_cast<std::uint32_t>(mesh.node) + 1u : 0u;
}

// Only what the meshes use: materials no mesh refers to, and textures no such
// material samples, are left out (and their images never decoded).
struct Scene {
  std::vector<Mesh> meshes;
  std::vector<Material> materials;
  std::vector<Texture> textures;
  std::vector<LabelledObject> labelled;  // in glTF node order (ids 1..K)
};

}  // namespace sonar
