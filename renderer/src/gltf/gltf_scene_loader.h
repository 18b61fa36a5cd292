#pragma once
// glTF 2.0 (.gltf with external or embedded buffers, .glb) -> Scene.
#include <cstdint>
#include <string>
#include <vector>

#include "scene/scene.h"

namespace sonar {

struct SceneLoadResult {
  Scene scene;
  std::vector<std::string> warnings;  // e.g. skipped non-triangle primitives, "file: meshes[2].primitives[0]: mode LINES skipped"
};

// Loads the default scene (or scenes[0], or every root node when there is no
// scene) with the whole node hierarchy; a mesh instanced by several nodes
// gives one Mesh per node and primitive. The format is told by the content
// (GLB magic), not the extension. Throws InputError naming the file and the
// glTF element at fault ("accessors[4]", "bufferViews[1]", "images[0] (a.png)",
// "meshes[0].primitives[1].indices") for any malformed input, including a
// missing or unreadable image that a used material samples. Warnings are
// returned, not logged: the caller decides where they go.
//
// Not supported (an InputError when required by the file): Draco and meshopt
// compression, KHR_mesh_quantization. Skins and morph targets are ignored
// (the mesh is loaded in its bind pose / base shape).
// External buffers and images must lie inside the scene file's folder
// unless `allow_uris_outside` (see parse_gltf_file).
//
// `memory_limit` (bytes; 0: none) bounds the loaded meshes: each node
// instancing a mesh gets its own copy in world coordinates, so a small file
// whose nodes instance a large mesh many times could ask for any amount of
// memory. Loading stops with an InputError naming the node whose instance
// crosses the limit.
SceneLoadResult load_gltf_scene(const std::string& path, bool allow_uris_outside = false,
                                std::uint64_t memory_limit = 0);

}  // namespace sonar
