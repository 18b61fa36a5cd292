#pragma once
// Reading a .gltf/.glb file into tinygltf's document model, with one-line
// errors naming the file. Images are not decoded here: the encoded bytes of
// embedded ones are kept, and external image files are not even read (see
// gltf_materials.h for which images are ever read and decoded).
#include <filesystem>
#include <string>

#include <tiny_gltf.h>

namespace sonar::gltf {

// allow_outside: URIs may name files outside the scene file's folder (by
// "../", percent-encoded or not, absolute paths or symbolic links); by
// default every external buffer and image must lie inside it.
tinygltf::Model parse_gltf_file(const std::string& path, bool allow_outside = false);

// A URI reference as a relative file path: %XX escapes decoded (RFC 3986;
// "a%20b.bin" -> "a b.bin", while '+' stays '+').
std::string percent_decoded(const std::string& uri);

// The file an external image or buffer URI of the scene file `scene` names.
std::filesystem::path uri_file(const std::string& scene, const std::string& uri);

}  // namespace sonar::gltf
