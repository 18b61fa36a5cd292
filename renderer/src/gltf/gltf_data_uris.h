#pragma once
// Base64 data URIs of buffers and images, decoded here rather than by
// tinygltf: tinygltf 2.7 searches a string for every character (about 5 s for
// a 50 MB buffer).
#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <tiny_gltf.h>

namespace sonar::gltf {

struct EmbeddedData {
  struct Item {
    std::size_t index;                 // into buffers or images
    std::vector<unsigned char> bytes;  // decoded
    std::uint64_t declared_length;     // byteLength of a buffer; 0 for an image
  };
  std::vector<Item> buffers, images;
};

// The document with every base64 data URI of buffers and images replaced by a
// 3-byte placeholder (and buffers' byteLength set to 3), the payloads decoded
// into `data`. Empty when the text is not a JSON object (tinygltf then reports
// the error). Throws InputError for invalid base64.
std::string take_data_uris(const std::string& path, std::string_view json, EmbeddedData& data);

// Swaps the placeholders of a model parsed from take_data_uris' output for
// the decoded bytes; a buffer whose data differs from its byteLength is an
// InputError.
void put_data_uris_back(const std::string& path, EmbeddedData& data, tinygltf::Model& model);

}  // namespace sonar::gltf
