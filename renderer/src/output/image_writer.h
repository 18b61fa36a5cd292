#pragma once
// Output sinks: a small interface, so PNG, EXR or another format can be
// swapped without the renderer knowing. Every writer writes atomically
// (common/atomic_file.h) and throws OutputError on failure.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "acquisition/ray_layers.h"
#include "imaging/fan_image.h"
#include "imaging/image_formation.h"
#include "imaging/noise.h"

namespace sonar {

// A 16-bit single-channel image (label masks), row-major, row 0 at the top.
struct Gray16View {
  int width = 0, height = 0;
  const std::uint16_t* pixels = nullptr;  // width * height values
};

// Single-channel image writer (PNG by default): 8-bit images, and 16-bit
// ones (PNG's big-endian samples; label masks, whose long runs of one value
// zlib's run-length strategy codes).
class GrayImageWriter {
 public:
  virtual ~GrayImageWriter() = default;
  virtual std::string extension() const = 0;  // ".png"
  virtual void write(const std::filesystem::path& path, const GrayImage& image) const = 0;
  virtual void write(const std::filesystem::path& path, const Gray16View& image) const = 0;
};

// PNG compression. Huffman (the default): zlib's Huffman coding alone,
// without LZ77 matching or row filters, which frames of sonar noise cannot
// use: files about 26 % smaller than stored. None: stored deflate blocks,
// three to four times faster to write, for files 35 % larger.
enum class PngCompression { Huffman, None };

std::unique_ptr<GrayImageWriter> make_png_writer(PngCompression compression = PngCompression::Huffman);

// A 16-bit grey PNG read back (the run's own label masks, for its COCO
// files). Throws OutputError naming `path` when it is not one.
struct Gray16Image {
  int width = 0, height = 0;
  std::vector<std::uint16_t> pixels;
};
Gray16Image read_gray16_png(const std::filesystem::path& path);

// What goes into a frame's layer file. Null members are left out.
struct FrameLayers {
  const RayLayers* rays = nullptr;              // part "rays": Nr x (Nb*azimuth_samples)
  const IntensityImage* intensity = nullptr;    // part "image": channel "intensity" (before noise)
  const FinalImage* final_image = nullptr;      // part "image": channel "final" (after noise)
  const PixelTruth* truth = nullptr;            // part "image": the per-pixel ground truth (output/frame_products.h)
};

// Multi-layer (multi-part where sizes differ) float EXR writer.
class LayerWriter {
 public:
  virtual ~LayerWriter() = default;
  virtual std::string extension() const = 0;  // ".exr"
  virtual void write(const std::filesystem::path& path, const FrameLayers& layers) const = 0;
};

std::unique_ptr<LayerWriter> make_exr_writer();

}  // namespace sonar
