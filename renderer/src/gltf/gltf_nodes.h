#pragma once
// The node hierarchy of the scene to load, flattened to the nodes that carry
// a mesh, each with its node-to-world matrix.
#include <vector>

#include <Imath/ImathMatrix.h>

#include "gltf/gltf_context.h"

namespace sonar::gltf {

struct MeshInstance {
  int node;
  // Imath convention (row vectors, p_world = p_node * to_world), glTF Y-up
  // to world Z-up included.
  Imath::M44d to_world;
  // The node whose extras.sonar_class the mesh takes: its own node's, else
  // its nearest ancestor's with one; -1 for none.
  int labelled_node = -1;
};

// Nodes of the default scene (or scenes[0], or every root node when the file
// has no scene), depth first, in file order. Checks the hierarchy (indices,
// single parents, scene roots), every transform (finite, affine) and every
// extras.sonar_class of the nodes reached (a string). `labelled`, when given,
// receives the reached nodes with a (non-empty) class, in node order.
std::vector<MeshInstance> mesh_instances(const Context& ctx, std::vector<int>* labelled = nullptr);

// A node's extras.sonar_class: "" when it has none (or an empty one). Fails
// naming "nodes[i].extras.sonar_class" when it is not a string.
std::string sonar_class_of(const Context& ctx, int node);

}  // namespace sonar::gltf
