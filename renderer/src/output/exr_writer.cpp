// A frame's layers as one multi-part OpenEXR file: part "rays" holds the
// per-ray layers (Nr x Nb*azimuth_samples), part "image" the polar image
// before and after noise and, when asked for, the per-pixel ground truth
// (M x Nb). The channels are the table's (output/frame_products.h); only
// those the run produced are written.
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfCompression.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfMultiPartOutputFile.h>
#include <OpenEXR/ImfOutputPart.h>
#include <OpenEXR/ImfPartType.h>
#include <OpenEXR/ImfStdIO.h>
#include <OpenEXR/ImfStringAttribute.h>

#include <cerrno>
#include <cstring>
#include <exception>
#include <fstream>

#include "common/atomic_file.h"
#include "common/error.h"
#include "output/frame_products.h"
#include "output/image_writer.h"

namespace sonar {

namespace {

// One part under construction: its header and the frame buffer pointing at
// the caller's memory (no copies except where a layer's type must change).
class Part {
 public:
  Part(const char* name, int width, int height) : width_(width), height_(height) {
    header_ = Imf::Header(width, height);
    header_.setName(name);
    header_.setType(Imf::SCANLINEIMAGE);
    header_.compression() = Imf::ZIP_COMPRESSION;
    // Float layers of noisy data barely compress (ZIP saves about a quarter
    // at any level); level 1 costs about 20 % less time than the default 4.
    header_.zipCompressionLevel() = 1;
  }

  // `stride` in elements of T between horizontally adjacent samples.
  template <typename T>
  void add(const char* channel, Imf::PixelType type, const T* first, std::size_t stride = 1) {
    header_.channels().insert(channel, Imf::Channel(type));
    const std::size_t x_stride = sizeof(T) * stride;
    frame_buffer_.insert(channel, Imf::Slice(type, const_cast<char*>(reinterpret_cast<const char*>(first)),
                                             x_stride, x_stride * width_));
  }
  void describe(const char* key, const std::string& text) {
    header_.insert(key, Imf::StringAttribute(text));
  }

  Imf::Header& header() { return header_; }
  const Imf::FrameBuffer& frame_buffer() const { return frame_buffer_; }
  int height() const { return height_; }

 private:
  int width_, height_;
  Imf::Header header_;
  Imf::FrameBuffer frame_buffer_;
};

// The part's products of the frame (from the table of frame products): every
// one the frame carries, checked against the part's size. Byte flags become
// floats in `converted` (kept alive until the file is written).
void add_products(ProductPart which, const FrameLayers& frame, std::size_t n, Part& part,
                  std::vector<std::vector<float>>& converted, const std::filesystem::path& path) {
  std::string channels;
  for (const FrameProduct& p : frame_products()) {
    if (p.part != which) continue;
    const ProductData data = p.data(frame);
    if (!data.first) continue;
    if (data.count != n)
      throw OutputError(path.string() + ": layer " + p.name + " has " + std::to_string(data.count) +
                        " values, expected " + std::to_string(n));
    const std::vector<std::string> names = channel_names(p);
    const char* first = static_cast<const char*>(data.first);
    for (std::size_t k = 0; k < names.size(); ++k) {
      const char* component = first + k * sizeof(float);
      switch (p.type) {
        case ProductType::Float:
          part.add(names[k].c_str(), Imf::FLOAT, component, data.stride);
          break;
        case ProductType::Uint:
          part.add(names[k].c_str(), Imf::UINT, component, data.stride);
          break;
        case ProductType::ByteFlag: {
          const auto* bytes = reinterpret_cast<const std::uint8_t*>(component);
          converted.emplace_back(n);
          for (std::size_t i = 0; i < n; ++i) converted.back()[i] = bytes[i * data.stride];
          part.add(names[k].c_str(), Imf::FLOAT, reinterpret_cast<const char*>(converted.back().data()), sizeof(float));
          break;
        }
      }
    }
    channels += (channels.empty() ? "" : "; ") + std::string(p.name) + (*p.unit ? std::string(" (") + p.unit + ")" : "") +
                ": " + p.description;
  }
  part.describe("sonar:channels", channels);
}

class ExrWriter final : public LayerWriter {
 public:
  std::string extension() const override { return ".exr"; }

  void write(const std::filesystem::path& path, const FrameLayers& layers) const override {
    std::vector<Part> parts;
    parts.reserve(2);
    std::vector<std::vector<float>> converted;  // byte flags as floats
    converted.reserve(frame_products().size());

    if (const RayLayers* rays = layers.rays) {
      const std::size_t n = rays->size();
      if (rays->rows < 1 || rays->cols < 1 || rays->range.size() != n || rays->hit.size() != n)
        throw OutputError(path.string() + ": ray layers are empty or do not match their size");
      parts.emplace_back("rays", rays->cols, rays->rows);
      add_products(ProductPart::Rays, layers, n, parts.back(), converted, path);
      parts.back().describe("sonar:range_units", "m");
      parts.back().describe("sonar:layout",
                            "row 0 = top elevation ray (phi = +E/2), column 0 = port-most azimuth sample");
    }

    if (layers.intensity || layers.final_image) {
      const int rows = layers.intensity ? layers.intensity->rows : layers.final_image->rows;
      const int cols = layers.intensity ? layers.intensity->cols : layers.final_image->cols;
      const std::size_t n = static_cast<std::size_t>(rows) * cols;
      if (rows < 1 || cols < 1 ||
          (layers.intensity && layers.intensity->values.size() != n) ||
          (layers.final_image && (layers.final_image->rows != rows ||
                                  layers.final_image->cols != cols ||
                                  layers.final_image->values.size() != n)))
        throw OutputError(path.string() + ": image layers are empty or differ in size");
      if (layers.truth && (layers.truth->rows != rows || layers.truth->cols != cols))
        throw OutputError(path.string() + ": the ground truth differs in size from the image");
      parts.emplace_back("image", cols, rows);
      add_products(ProductPart::Image, layers, n, parts.back(), converted, path);
      parts.back().describe("sonar:layout", "row 0 = farthest range bin, column 0 = port-most beam");
    }

    if (parts.empty()) throw OutputError(path.string() + ": no layers to write");
    write_parts(path, parts);
  }

 private:
  static void write_parts(const std::filesystem::path& path, std::vector<Part>& parts) {
    // Parts share one display window; make it hold every part's data window.
    Imath::Box2i display;
    for (Part& p : parts) display.extendBy(p.header().dataWindow());
    std::vector<Imf::Header> headers;
    for (Part& p : parts) {
      p.header().displayWindow() = display;
      headers.push_back(p.header());
    }

    write_atomically(path, [&](const std::filesystem::path& tmp) {
      try {
        // Our own stream, so that a failure while OpenEXR finishes the file
        // in its destructors (which swallow exceptions) is still seen.
        std::ofstream os(tmp, std::ios::binary | std::ios::trunc);
        if (!os) throw OutputError(path.string() + ": cannot open for writing: " + std::strerror(errno));
        {
          Imf::StdOFStream stream(os, tmp.c_str());
          Imf::MultiPartOutputFile file(stream, headers.data(), static_cast<int>(headers.size()));
          for (std::size_t i = 0; i < parts.size(); ++i) {
            Imf::OutputPart out(file, static_cast<int>(i));
            out.setFrameBuffer(parts[i].frame_buffer());
            out.writePixels(parts[i].height());
          }
        }
        os.close();
        if (!os) throw OutputError(path.string() + ": write failed: " + std::strerror(errno ? errno : EIO));
      } catch (const OutputError&) {
        throw;
      } catch (const std::exception& e) {
        throw OutputError(path.string() + ": " + e.what());
      }
    });
  }
};

}  // namespace

std::unique_ptr<LayerWriter> make_exr_writer() { return std::make_unique<ExrWriter>(); }

}  // namespace sonar
