#pragma once
// Every product a frame's layer file can carry, declared once: its channel
// name, the EXR part it goes in, its type and size, unit and description.
// The EXR writer, the manifest and the README's table of channels all come
// from this table; which ray layers a run casts (and so writes) comes from
// imaging/layer_needs, which the caster's request comes from too.
#include <cstddef>
#include <string>
#include <vector>

#include "acquisition/ray_layers.h"
#include "output/image_writer.h"

namespace sonar {

enum class ProductPart { Rays, Image };  // EXR parts "rays" (Nr x Nb*azimuth_samples) and "image" (M x Nb)
enum class ProductType {
  Float,      // 32-bit float
  Uint,       // 32-bit unsigned (ids: a float would lose them past 2^24)
  ByteFlag,   // 0/1 held as bytes, written as a float channel
};

// Where a product's values are in a frame's memory: `first` points at the
// first pixel's first component, `stride` bytes separate two pixels (the
// components of a vector are consecutive floats); null when absent.
struct ProductData {
  const void* first = nullptr;
  std::size_t count = 0;   // pixels
  std::size_t stride = 0;  // bytes
};

struct FrameProduct {
  const char* name;
  ProductPart part;
  ProductType type;
  int components;     // 1, or 3 for vectors (channels name.X, name.Y, name.Z)
  const char* unit;   // "" when unitless
  const char* description;
  // Ray products: the layer (null: always cast); the file carries it when
  // the run cast it, as imaging/layer_needs decides.
  bool LayerRequest::*request;
  // Image products: written only when the run asks for the per-pixel ground truth.
  bool ground_truth;
  ProductData (*data)(const FrameLayers& frame);
};

const std::vector<FrameProduct>& frame_products();

// The EXR channel names of a product (one, or name.X/.Y/.Z).
std::vector<std::string> channel_names(const FrameProduct& p);

// The README's table of the layer file's channels, in Markdown.
std::string frame_products_markdown();

}  // namespace sonar
