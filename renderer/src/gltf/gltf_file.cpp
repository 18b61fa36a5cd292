#include "gltf/gltf_file.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string_view>
#include <unordered_set>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/error.h"
#include "common/input_file.h"
#include "common/json_depth.h"
#include "gltf/gltf_context.h"
#include "gltf/gltf_data_uris.h"

namespace sonar::gltf {
namespace {

std::vector<unsigned char> read_whole_file(const std::string& path) {
  const std::string irregular = irregular_file_reason(path);
  if (!irregular.empty()) throw InputError(path, "", irregular + ", not a scene file");
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) throw InputError(path, "", std::string("cannot open the scene file: ") + std::strerror(errno));
  const std::streamoff size = in.tellg();
  // tinygltf takes sizes in 32 bits: refused before the file is read.
  if (size > static_cast<std::streamoff>(std::numeric_limits<std::uint32_t>::max()))
    throw InputError(path, "", "scene files of 4 GiB and more are not supported");
  std::vector<unsigned char> bytes(static_cast<std::size_t>(size > 0 ? size : 0));
  in.seekg(0);
  if (!bytes.empty() && !in.read(reinterpret_cast<char*>(bytes.data()), size))
    throw InputError(path, "", "cannot read the scene file");
  return bytes;
}

// tinygltf's messages may span lines and quote whole data URIs: keep one
// short line.
std::string one_line(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c == '\n' || c == '\r') {
      if (!out.empty() && out.back() != ' ') out += "; ";
    } else {
      out += c;
    }
  }
  while (!out.empty() && (out.back() == ' ' || out.back() == ';')) out.pop_back();
  constexpr std::size_t kMax = 300;
  if (out.size() > kMax) out = out.substr(0, kMax) + "...";
  return out.empty() ? "tinygltf could not read it" : out;
}

std::uint32_t le32(const unsigned char* p) {
  return std::uint32_t(p[0]) | std::uint32_t(p[1]) << 8 | std::uint32_t(p[2]) << 16 | std::uint32_t(p[3]) << 24;
}

bool has_glb_magic(const std::vector<unsigned char>& bytes) {
  return bytes.size() >= 4 && std::memcmp(bytes.data(), "glTF", 4) == 0;
}

struct GlbChunks {
  std::size_t json_offset = 20, json_length = 0;
  std::int64_t bin_length = -1;  // -1: no BIN chunk
};

// The GLB container is checked here because tinygltf reports a truncated
// file only as "Invalid glTF binary".
GlbChunks check_glb_layout(const std::string& path, const std::vector<unsigned char>& bytes) {
  const std::string where = "GLB header";
  if (bytes.size() < 20)
    throw InputError(path, where, "file of " + std::to_string(bytes.size()) + " bytes is too short for a GLB");
  const std::uint32_t version = le32(&bytes[4]);
  const std::uint64_t length = le32(&bytes[8]);
  if (version != 2) throw InputError(path, where, "GLB version " + std::to_string(version) + ", only 2 is supported");
  if (length > bytes.size())
    throw InputError(path, where, "header says " + std::to_string(length) + " bytes but the file has " +
                                      std::to_string(bytes.size()) + " (truncated file?)");
  const std::uint64_t json_length = le32(&bytes[12]);
  if (le32(&bytes[16]) != 0x4E4F534Au)
    throw InputError(path, "GLB chunk 0", "first chunk is not JSON");
  if (20 + json_length > length)
    throw InputError(path, "GLB chunk 0", "JSON chunk of " + std::to_string(json_length) +
                                              " bytes runs past the end of the file (truncated file?)");
  GlbChunks chunks;
  chunks.json_length = static_cast<std::size_t>(json_length);
  const std::uint64_t bin_header = 20 + json_length;
  if (bin_header + 8 <= length) {
    const std::uint64_t bin_length = le32(&bytes[bin_header]);
    if (bin_header + 8 + bin_length > length)
      throw InputError(path, "GLB chunk 1", "BIN chunk of " + std::to_string(bin_length) +
                                                " bytes runs past the end of the file (truncated file?)");
    chunks.bin_length = static_cast<std::int64_t>(bin_length);
  }
  return chunks;
}

// Image loader for tinygltf: keeps the encoded bytes of embedded images and
// decodes nothing, so that images no material uses cost no decoding. Images
// in a bufferView are read from the (validated) buffer later instead, and
// external image files by decode_image (tinygltf only saw a stand-in for them).
bool keep_encoded_bytes(tinygltf::Image* image, const int, std::string*, std::string*, int, int,
                        const unsigned char* bytes, int size, void*) {
  if (image->bufferView < 0 && image->uri.empty() && bytes != nullptr && size > 0)
    image->image.assign(bytes, bytes + size);
  return true;
}

// The files tinygltf would read for external images: the scene's folder and
// tinygltf's own fallback, ".", joined with the URI decoded as tinygltf 2.7
// decodes it ('+' as a space as well as %XX escapes).
std::unordered_set<std::string> external_image_files(std::string_view json, const std::string& base_dir) {
  std::unordered_set<std::string> files;
  if (json.find("\"images\"") == std::string_view::npos) return files;
  const nlohmann::json doc = nlohmann::json::parse(json.begin(), json.end(), nullptr, false);
  if (doc.is_discarded() || !doc.is_object()) return files;
  const auto images = doc.find("images");
  if (images == doc.end() || !images->is_array()) return files;
  const auto join = [](const std::string& dir, const std::string& name) {
    return dir.empty() ? name : dir.back() == '/' ? dir + name : dir + "/" + name;
  };
  for (const auto& image : *images) {
    if (!image.is_object() || image.contains("bufferView")) continue;
    const auto uri = image.find("uri");
    if (uri == image.end() || !uri->is_string()) continue;
    std::string name = uri->get<std::string>();
    if (name.empty() || name.rfind("data:", 0) == 0) continue;
    std::replace(name.begin(), name.end(), '+', ' ');
    name = percent_decoded(name);
    files.insert(join(base_dir, name));
    files.insert(join(".", name));
  }
  return files;
}

// Where a scene's URIs may read: its folder (canonical), or anywhere.
struct UriScope {
  std::filesystem::path folder;  // empty: anywhere
  bool contains(const std::filesystem::path& file) const {
    if (folder.empty()) return true;
    std::error_code ec;
    const std::filesystem::path p = std::filesystem::weakly_canonical(std::filesystem::absolute(file, ec), ec);
    if (ec) return false;
    return std::mismatch(folder.begin(), folder.end(), p.begin(), p.end()).first == folder.end();
  }
};

UriScope uri_scope(const std::string& scene, bool allow_outside) {
  if (allow_outside) return {};
  std::error_code ec;
  const std::filesystem::path dir = std::filesystem::path(scene).parent_path();
  UriScope s{std::filesystem::weakly_canonical(std::filesystem::absolute(dir.empty() ? "." : dir, ec), ec)};
  if (ec) throw InputError(scene, "", "cannot resolve the scene's folder: " + ec.message());
  return s;
}

// Every external buffer and image URI, as this loader and tinygltf decode
// it, must name a file in scope.
void check_uri_scope(const std::string& path, std::string_view json, const UriScope& scope) {
  if (scope.folder.empty() || json.find("\"uri\"") == std::string_view::npos) return;
  const nlohmann::json doc = nlohmann::json::parse(json.begin(), json.end(), nullptr, false);
  if (doc.is_discarded() || !doc.is_object()) return;  // tinygltf reports it
  for (const char* array : {"buffers", "images"}) {
    const auto items = doc.find(array);
    if (items == doc.end() || !items->is_array()) continue;
    for (std::size_t i = 0; i < items->size(); ++i) {
      const auto& item = (*items)[i];
      if (!item.is_object() || !item.contains("uri") || !item["uri"].is_string()) continue;
      const std::string uri = item["uri"].get<std::string>();
      if (uri.rfind("data:", 0) == 0) continue;
      std::string spaced = uri;
      std::replace(spaced.begin(), spaced.end(), '+', ' ');
      for (const std::string& u : {uri, spaced})
        if (!scope.contains(uri_file(path, u)))
          throw InputError(path, element(array, i) + " (" + uri + ")",
                           "names a file outside the scene's folder " + scope.folder.string() +
                               " (pass --allow-outside-uris to read it)");
    }
  }
}

// File callbacks for tinygltf: buffers are read; external images get a
// one-byte stand-in, and whether a file exists is asked without opening it.
// Files out of scope do not exist for tinygltf (nor does its fallback of
// the working folder, then).
struct FileAccess {
  std::unordered_set<std::string> images;
  UriScope scope;
};

bool file_exists(const std::string& path, void* access) {
  std::error_code ec;
  return static_cast<const FileAccess*>(access)->scope.contains(path) && std::filesystem::exists(path, ec);
}

bool read_unless_image(std::vector<unsigned char>* out, std::string* err, const std::string& path, void* access) {
  const FileAccess& files = *static_cast<const FileAccess*>(access);
  if (!files.scope.contains(path)) {
    *err = path + " is outside the scene's folder";
    return false;
  }
  if (files.images.count(path)) {
    out->assign(1, 0);
    return true;
  }
  if (const std::string irregular = irregular_file_reason(path); !irregular.empty()) {
    *err = path + " " + irregular;
    return false;
  }
  return tinygltf::ReadWholeFile(out, err, path, nullptr);
}

std::int64_t size_on_disk(const std::filesystem::path& p) {
  std::error_code ec;
  const auto size = std::filesystem::file_size(p, ec);
  return ec ? -1 : static_cast<std::int64_t>(size);
}

// tinygltf 2.9 (Debian 13) asks for a file's size before reading it, and
// takes file system callbacks only with that one set too; 2.5 (Debian 12)
// has no such member. A size it cannot get is left to the read, which then
// reports the file as it does with 2.5.
bool size_or_zero(std::size_t* out, std::string* /*err*/, const std::string& path, void*) {
  const std::int64_t size = size_on_disk(path);
  *out = size < 0 ? 0 : static_cast<std::size_t>(size);
  return true;
}
template <typename Callbacks>
auto with_file_size(Callbacks c, int) -> decltype((void)(c.GetFileSizeInBytes = &size_or_zero), Callbacks()) {
  c.GetFileSizeInBytes = &size_or_zero;
  return c;
}
template <typename Callbacks>
Callbacks with_file_size(Callbacks c, long) {
  return c;
}

std::int64_t base64_payload_size(const std::string& uri) {
  const auto comma = uri.find(',');
  if (comma == std::string::npos) return -1;
  std::int64_t n = static_cast<std::int64_t>(uri.size() - comma - 1);
  std::int64_t pad = 0;
  for (auto it = uri.rbegin(); it != uri.rend() && *it == '=' && pad < 2; ++it) ++pad;
  return n / 4 * 3 - pad;
}

// tinygltf failed: find the element at fault ourselves so that the message
// names it. Only runs on the failure path.
void diagnose(const std::string& path, const std::string& json_text, std::int64_t glb_bin_length) {
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(json_text);
  } catch (const nlohmann::json::exception& e) {  // parse errors, number overflow
    std::string what = e.what();
    const auto bracket = what.find("] ");
    if (what.rfind("[json.exception", 0) == 0 && bracket != std::string::npos) what = what.substr(bracket + 2);
    throw InputError(path, "JSON", what);
  }
  if (!doc.is_object()) throw InputError(path, "JSON", "the top level is not an object");
  const auto buffers = doc.find("buffers");
  if (buffers == doc.end() || !buffers->is_array()) return;
  const std::filesystem::path base = std::filesystem::path(path).parent_path();
  for (std::size_t i = 0; i < buffers->size(); ++i) {
    const auto& b = (*buffers)[i];
    if (!b.is_object() || !b.contains("byteLength") || !b["byteLength"].is_number_unsigned())
      throw InputError(path, element("buffers", i), "byteLength missing or not a non-negative integer");
    const std::uint64_t declared = b["byteLength"].get<std::uint64_t>();
    std::string uri = b.contains("uri") && b["uri"].is_string() ? b["uri"].get<std::string>() : "";
    std::int64_t actual;
    std::string name = element("buffers", i);
    if (uri.empty()) {
      actual = glb_bin_length;
      name += " (GLB BIN chunk)";
      if (actual < 0) throw InputError(path, name, "no uri and no GLB BIN chunk");
    } else if (uri.rfind("data:", 0) == 0) {
      actual = base64_payload_size(uri);
      name += " (data URI)";
    } else {
      name += " (" + uri + ")";
      const std::string irregular = irregular_file_reason((base / percent_decoded(uri)).string());
      if (!irregular.empty()) throw InputError(path, name, "the buffer file " + irregular);
      actual = size_on_disk(base / percent_decoded(uri));
      if (actual < 0) throw InputError(path, name, "cannot open the buffer file");
    }
    if (actual >= 0 && static_cast<std::uint64_t>(actual) < declared)
      throw InputError(path, name, "holds " + std::to_string(actual) + " bytes but byteLength is " +
                                       std::to_string(declared) + " (truncated?)");
    if (actual >= 0 && !uri.empty() && static_cast<std::uint64_t>(actual) != declared)
      throw InputError(path, name, "holds " + std::to_string(actual) + " bytes but byteLength is " +
                                       std::to_string(declared));
  }
}

// Extensions that change nothing the sonar sees (material looks, lights) or
// that the loader applies (texture transforms).
bool extension_is_supported(const std::string& name) {
  return name == "KHR_texture_transform" || name == "KHR_lights_punctual" ||
         name.rfind("KHR_materials_", 0) == 0;
}

}  // namespace

std::string percent_decoded(const std::string& uri) {
  std::string out;
  for (std::size_t i = 0; i < uri.size(); ++i) {
    if (uri[i] == '%' && i + 2 < uri.size() && std::isxdigit(static_cast<unsigned char>(uri[i + 1])) &&
        std::isxdigit(static_cast<unsigned char>(uri[i + 2]))) {
      out += static_cast<char>(std::stoi(uri.substr(i + 1, 2), nullptr, 16));
      i += 2;
    } else {
      out += uri[i];
    }
  }
  return out;
}

std::filesystem::path uri_file(const std::string& scene, const std::string& uri) {
  return std::filesystem::path(scene).parent_path() / percent_decoded(uri);
}

tinygltf::Model parse_gltf_file(const std::string& path, bool allow_outside) {
  const std::string base_dir = std::filesystem::path(path).parent_path().string();
  tinygltf::TinyGLTF parser;
  parser.SetImageLoader(&keep_encoded_bytes, nullptr);
  FileAccess access{{}, uri_scope(path, allow_outside)};
  std::unordered_set<std::string>& image_files = access.images;
  tinygltf::FsCallbacks callbacks{};
  callbacks.FileExists = &file_exists;
  callbacks.ExpandFilePath = &tinygltf::ExpandFilePath;
  callbacks.ReadWholeFile = &read_unless_image;
  callbacks.WriteWholeFile = &tinygltf::WriteWholeFile;
  callbacks.user_data = &access;
  parser.SetFsCallbacks(with_file_size(callbacks, 0));
  tinygltf::Model model;
  {
    // The file's bytes are dropped as soon as tinygltf has its own copy.
    const std::vector<unsigned char> bytes = read_whole_file(path);
    if (bytes.empty()) throw InputError(path, "", "the scene file is empty");
    const unsigned size = static_cast<unsigned>(bytes.size());
    std::string err, warn;  // tinygltf's warnings are about images it could not read; whether that
                            // matters depends on whether a material uses them, decided later.
    if (has_glb_magic(bytes)) {
      const GlbChunks chunks = check_glb_layout(path, bytes);
      const std::string_view json(reinterpret_cast<const char*>(&bytes[chunks.json_offset]), chunks.json_length);
      check_json_depth(json, path, "GLB chunk 0, ");
      check_uri_scope(path, json, access.scope);
      image_files = external_image_files(
          std::string_view(reinterpret_cast<const char*>(&bytes[chunks.json_offset]), chunks.json_length), base_dir);
      if (!parser.LoadBinaryFromMemory(&model, &err, &warn, bytes.data(), size, base_dir)) {
        diagnose(path, std::string(reinterpret_cast<const char*>(&bytes[chunks.json_offset]), chunks.json_length),
                 chunks.bin_length);
        throw InputError(path, "", one_line(err));
      }
    } else {
      if (std::filesystem::path(path).extension() == ".glb")
        throw InputError(path, "GLB header", "no 'glTF' magic: not a binary glTF file");
      const char* text = reinterpret_cast<const char*>(bytes.data());
      check_json_depth(std::string_view(text, bytes.size()), path);
      EmbeddedData embedded;
      std::string rewritten;
      if (std::string_view(text, bytes.size()).find("data:") != std::string_view::npos)
        rewritten = take_data_uris(path, std::string_view(text, bytes.size()), embedded);
      const char* json = rewritten.empty() ? text : rewritten.data();
      const std::size_t json_size = rewritten.empty() ? bytes.size() : rewritten.size();
      check_uri_scope(path, std::string_view(json, json_size), access.scope);  // data URIs taken out: a short parse
      image_files = external_image_files(std::string_view(json, json_size), base_dir);
      if (!parser.LoadASCIIFromString(&model, &err, &warn, json, static_cast<unsigned>(json_size), base_dir)) {
        diagnose(path, std::string(json, json_size), -1);
        throw InputError(path, "", one_line(err));
      }
      put_data_uris_back(path, embedded, model);
    }
  }
  for (const std::string& ext : model.extensionsRequired)
    if (!extension_is_supported(ext))
      throw InputError(path, "extensionsRequired", "extension " + ext + " is not supported");
  return model;
}

}  // namespace sonar::gltf
