#pragma once
// What a run writes, declared once. The options (FrameOutputs) and what they
// imply; every file a frame can have (its name, the option that writes it):
// the renderer, the run's checks, the manifest, --overwrite and the README's
// table of a frame's files come from frame_files(). Every product a frame's
// layer file can carry: its channel name, the EXR part it goes in, its type
// and size, unit and description. The EXR writer, the manifest and the
// README's table of channels all come from frame_products(); which ray layers
// a run casts (and so writes) comes from imaging/layer_needs, which the
// caster's request comes from too.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "acquisition/ray_layers.h"
#include "output/image_writer.h"

namespace sonar {

// What a run writes besides the 8-bit polar image (the command line's options).
struct FrameOutputs {
  bool layers = false;  // multi-layer EXR of the ray layers and the float images (--exr)
  // The per-pixel ground truth (PixelTruth) in the EXR's image part (--ground-truth).
  bool ground_truth = false;
  bool fan = false;     // Cartesian fan PNG (--fan)
  int fan_height = 0;   // pixels; 0 = as many as range bins (--fan-height)
  bool labels = false;  // instance, class and shadow masks and boxes (--labels)
  PngCompression png_compression = PngCompression::Huffman;  // polar and fan PNGs
};

// The rules the options imply, stated here only.
// The layer file is written for --exr and for the ground truth it carries.
inline bool writes_layers(const FrameOutputs& o) { return o.layers || o.ground_truth; }
// The fan's height in pixels: --fan-height, else as many as range bins.
inline int fan_rows(const FrameOutputs& o, int range_bins) { return o.fan_height > 0 ? o.fan_height : range_bins; }
// Image formation records every pixel's echoes (imaging/echo_record) for the
// ground truth and for the labels' pixel rule.
inline bool records_echoes(const FrameOutputs& o) { return o.ground_truth || o.labels; }

// The files of a frame, in the order the manifest lists them.
enum class FrameFile {
  Polar, Fan, Layers,
  Instances, Classes, Shadows, FanInstances, FanClasses, FanShadows, Labels,
};
struct FrameFileRule {
  FrameFile file;
  const char* prefix;     // the name is prefix + frame number (6 digits at least) + extension
  const char* extension;
  const char* options;    // the options that write it, in the README's words ("" = always)
  bool (*written)(const FrameOutputs& outputs);
  const char* description;  // the README's
};
const std::vector<FrameFileRule>& frame_files();
const FrameFileRule& frame_file_rule(FrameFile file);
// "frame_000042.png"
std::string frame_file_name(FrameFile file, std::int64_t frame);
// The names of the files a frame of a run with `outputs` has, in the table's order.
std::vector<std::string> frame_file_names_of(std::int64_t frame, const FrameOutputs& outputs);
// Whether `name` is a frame file's (some row's prefix, a frame number, its extension).
bool is_frame_file_name(const std::string& name);
// The README's rows of a frame's files (no header), in Markdown.
std::string frame_files_markdown();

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
