#include "gltf/gltf_images.h"

#include <array>
#include <cerrno>
#include <climits>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <vector>

#include <stb_image.h>

#include "common/input_file.h"
#include "gltf/gltf_accessors.h"
#include "gltf/gltf_file.h"
#include "scene/texture.h"

namespace sonar::gltf {
namespace {

std::string image_label(const tinygltf::Image& img, int index) {
  std::string what;
  if (!img.uri.empty()) what = img.uri;
  else if (img.bufferView >= 0) what = element("bufferViews", img.bufferView);
  else what = img.name.empty() ? "embedded" : img.name;
  return element("images", index) + " (" + what + ")";
}

const std::array<float, 256>& srgb_table() {
  static const std::array<float, 256> table = [] {
    std::array<float, 256> t{};
    for (int i = 0; i < 256; ++i) t[static_cast<std::size_t>(i)] = srgb_to_linear(static_cast<float>(i) / 255.0f);
    return t;
  }();
  return table;
}

// Texels of one image (2^28: 1 GiB of float texels a channel).
constexpr std::uint64_t kMaxTexels = std::uint64_t(1) << 28;

struct StbFree {
  void operator()(void* p) const { stbi_image_free(p); }
};

// Copies the channels a role needs out of stb's interleaved pixels.
template <class T>
void extract(const T* pixels, int source_channels, TextureRole role, Texture& out) {
  const std::size_t n = static_cast<std::size_t>(out.width) * static_cast<std::size_t>(out.height);
  out.texels.resize(n * static_cast<std::size_t>(out.channels));
  float* o = out.texels.data();
  constexpr float kMax = sizeof(T) == 1 ? 255.0f : 65535.0f;
  if (role == TextureRole::BaseColor) {
    for (std::size_t i = 0; i < n; ++i) {
      const T code = pixels[i * static_cast<std::size_t>(source_channels)];
      if constexpr (sizeof(T) == 1) o[i] = srgb_table()[code];
      else o[i] = srgb_to_linear(static_cast<float>(code) / kMax);
    }
  } else {
    for (std::size_t i = 0; i < 3 * n; ++i) o[i] = static_cast<float>(pixels[i]) / kMax;
  }
}

}  // namespace

Texture decode_image(const Context& ctx, int index, TextureRole role) {
  const tinygltf::Image& img = ctx.model.images[static_cast<std::size_t>(index)];
  Texture tex;
  tex.name = image_label(img, index);
  const unsigned char* bytes = img.image.data();
  std::size_t size = img.image.size();
  std::vector<unsigned char> file;  // an external image, read now that a material samples it
  if (img.bufferView >= 0) {
    const Bytes view = buffer_view_bytes(ctx, img.bufferView, tex.name);
    bytes = view.data;
    size = view.size;
  } else if (!img.uri.empty()) {
    const std::filesystem::path p = uri_file(ctx.path, img.uri);
    if (const std::string irregular = irregular_file_reason(p.string()); !irregular.empty())
      ctx.fail(tex.name, "the image file " + p.string() + " " + irregular);
    std::ifstream in(p, std::ios::binary);
    std::error_code ec;
    if (!in || std::filesystem::is_directory(p, ec))
      ctx.fail(tex.name, "cannot read the image file " + p.string() + (in ? "" : std::string(": ") + std::strerror(errno)));
    file.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    if (in.bad()) ctx.fail(tex.name, "cannot read the image file " + p.string());
    bytes = file.data();
    size = file.size();
    if (size == 0) ctx.fail(tex.name, "the image file " + p.string() + " is empty");
  }
  if (size == 0) ctx.fail(tex.name, "no image data");
  if (size > static_cast<std::size_t>(INT_MAX)) ctx.fail(tex.name, "image data over 2 GiB");

  const int len = static_cast<int>(size);
  // Base colour: every channel is read and channel 0 kept (stb's 1-channel
  // conversion would give luminance, not red). Normal maps: 3 channels.
  const int wanted = role == TextureRole::Normal ? 3 : 0;
  int w = 0, h = 0, source_channels = 0;
  // The size the header declares, checked before stb allocates it.
  if (stbi_info_from_memory(bytes, len, &w, &h, &source_channels) &&
      static_cast<std::uint64_t>(w) * static_cast<std::uint64_t>(h) > kMaxTexels)
    ctx.fail(tex.name, "the image is " + std::to_string(w) + " x " + std::to_string(h) +
                           " pixels, more than the limit of " + std::to_string(kMaxTexels));
  const bool wide = stbi_is_16_bit_from_memory(bytes, len) != 0;
  std::unique_ptr<void, StbFree> pixels(
      wide ? static_cast<void*>(stbi_load_16_from_memory(bytes, len, &w, &h, &source_channels, wanted))
           : static_cast<void*>(stbi_load_from_memory(bytes, len, &w, &h, &source_channels, wanted)));
  if (!pixels) ctx.fail(tex.name, std::string("cannot decode the image: ") + stbi_failure_reason());
  if (wanted != 0) source_channels = wanted;
  tex.width = w;
  tex.height = h;
  tex.channels = role == TextureRole::Normal ? 3 : 1;
  if (wide) extract(static_cast<const std::uint16_t*>(pixels.get()), source_channels, role, tex);
  else extract(static_cast<const std::uint8_t*>(pixels.get()), source_channels, role, tex);
  return tex;
}

}  // namespace sonar::gltf
