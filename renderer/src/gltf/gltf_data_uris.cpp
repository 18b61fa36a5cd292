#include "gltf/gltf_data_uris.h"

#include <array>

#include <nlohmann/json.hpp>

#include "gltf/gltf_context.h"

namespace sonar::gltf {
namespace {

bool decode_base64(std::string_view in, std::vector<unsigned char>& out) {
  static const std::array<signed char, 256> table = [] {
    std::array<signed char, 256> t{};
    t.fill(-1);
    const char* alphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    for (int i = 0; i < 64; ++i) t[static_cast<unsigned char>(alphabet[i])] = static_cast<signed char>(i);
    return t;
  }();
  while (!in.empty() && in.back() == '=') in.remove_suffix(1);
  out.clear();
  out.reserve(in.size() * 3 / 4);
  std::uint32_t acc = 0;
  int bits = 0;
  for (unsigned char c : in) {
    const int v = table[c];
    if (v < 0) return false;
    acc = (acc << 6) | static_cast<std::uint32_t>(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(static_cast<unsigned char>(acc >> bits));
    }
  }
  return true;
}

void take(const std::string& path, nlohmann::json& doc, const char* array, bool is_buffer,
          std::vector<EmbeddedData::Item>& decoded) {
  const auto items = doc.find(array);
  if (items == doc.end() || !items->is_array()) return;
  for (std::size_t i = 0; i < items->size(); ++i) {
    nlohmann::json& item = (*items)[i];
    if (!item.is_object() || !item.contains("uri") || !item["uri"].is_string()) continue;
    const std::string& uri = item["uri"].get_ref<const std::string&>();
    const auto marker = uri.find(";base64,");
    if (uri.rfind("data:", 0) != 0 || marker == std::string::npos) continue;
    EmbeddedData::Item taken{i, {}, 0};
    if (is_buffer) {
      const auto length = item.find("byteLength");
      if (length == item.end() || !length->is_number_unsigned()) continue;  // left for tinygltf to report
      taken.declared_length = length->get<std::uint64_t>();
    }
    if (!decode_base64(std::string_view(uri).substr(marker + 8), taken.bytes))
      throw InputError(path, element(array, i) + " (data URI)", "invalid base64 data");
    if (is_buffer) item["byteLength"] = 3;
    item["uri"] = uri.substr(0, marker + 8) + "AAAA";  // 3 zero bytes: tinygltf rejects empty data
    decoded.push_back(std::move(taken));
  }
}

}  // namespace

std::string take_data_uris(const std::string& path, std::string_view json, EmbeddedData& data) {
  nlohmann::json doc = nlohmann::json::parse(json.begin(), json.end(), nullptr, false);
  if (doc.is_discarded() || !doc.is_object()) return {};
  take(path, doc, "buffers", true, data.buffers);
  take(path, doc, "images", false, data.images);
  return doc.dump();
}

void put_data_uris_back(const std::string& path, EmbeddedData& data, tinygltf::Model& model) {
  for (EmbeddedData::Item& b : data.buffers) {
    const std::uint64_t size = b.bytes.size();
    if (size != b.declared_length)
      throw InputError(path, element("buffers", b.index) + " (data URI)",
                       "holds " + std::to_string(size) + " bytes but byteLength is " +
                           std::to_string(b.declared_length) + (size < b.declared_length ? " (truncated?)" : ""));
    model.buffers.at(b.index).data = std::move(b.bytes);
  }
  for (EmbeddedData::Item& img : data.images) model.images.at(img.index).image = std::move(img.bytes);
}

}  // namespace sonar::gltf
