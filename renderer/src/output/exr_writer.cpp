// A frame's float layers as one multi-part OpenEXR file: part "rays" holds
// the per-ray layers (Nr x Nb*azimuth_samples), part "image" the polar image
// before and after noise (M x Nb). Only the layers the run produced are
// written.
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

template <typename V>
void require_size(const V& layer, std::size_t n, const char* name, const std::filesystem::path& path) {
  if (!layer.empty() && layer.size() != n)
    throw OutputError(path.string() + ": layer " + name + " has " + std::to_string(layer.size()) +
                      " values, expected " + std::to_string(n));
}

void add_ray_layers(const RayLayers& rays, const std::vector<float>& hit_as_float, Part& part) {
  part.add("range", Imf::FLOAT, rays.range.data());
  part.add("hit", Imf::FLOAT, hit_as_float.data());
  if (!rays.reflectivity.empty()) part.add("reflectivity", Imf::FLOAT, rays.reflectivity.data());
  if (!rays.incidence.empty()) part.add("incidence", Imf::FLOAT, rays.incidence.data());
  if (!rays.normal.empty()) {
    // Imath::V3f is three packed floats: each component is a strided slice.
    part.add("normal.X", Imf::FLOAT, &rays.normal[0].x, 3);
    part.add("normal.Y", Imf::FLOAT, &rays.normal[0].y, 3);
    part.add("normal.Z", Imf::FLOAT, &rays.normal[0].z, 3);
  }
  // Ids stay integers: a float would lose them past 2^24.
  if (!rays.surface_id.empty()) part.add("surface_id", Imf::UINT, rays.surface_id.data());
  part.describe("sonar:range_units", "m");
  part.describe("sonar:layout",
                "row 0 = top elevation ray (phi = +E/2), column 0 = port-most azimuth sample");
  part.describe("sonar:channels",
                "range: sonar to hit, 0 if no hit; hit: 1 where the ray hit; reflectivity: C in [0,1]; "
                "incidence: |cos| between ray and shading normal; normal: unit geometric normal in "
                "the sonar body frame (x forward, y port, z up); surface_id: the object hit, 1 + its glTF "
                "node index (manifest.json: surface_ids), 0 if none");
}

class ExrWriter final : public LayerWriter {
 public:
  std::string extension() const override { return ".exr"; }

  void write(const std::filesystem::path& path, const FrameLayers& layers) const override {
    std::vector<Part> parts;
    parts.reserve(2);
    std::vector<float> hit_as_float;

    if (const RayLayers* rays = layers.rays) {
      const std::size_t n = rays->size();
      if (rays->rows < 1 || rays->cols < 1 || rays->range.size() != n || rays->hit.size() != n)
        throw OutputError(path.string() + ": ray layers are empty or do not match their size");
      require_size(rays->reflectivity, n, "reflectivity", path);
      require_size(rays->incidence, n, "incidence", path);
      require_size(rays->normal, n, "normal", path);
      require_size(rays->surface_id, n, "surface_id", path);
      hit_as_float.assign(rays->hit.begin(), rays->hit.end());
      parts.emplace_back("rays", rays->cols, rays->rows);
      add_ray_layers(*rays, hit_as_float, parts.back());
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
      parts.emplace_back("image", cols, rows);
      Part& image = parts.back();
      if (layers.intensity) image.add("intensity", Imf::FLOAT, layers.intensity->values.data());
      if (layers.final_image) image.add("final", Imf::FLOAT, layers.final_image->values.data());
      image.describe("sonar:layout", "row 0 = farthest range bin, column 0 = port-most beam");
      image.describe("sonar:channels",
                     "intensity: summed echo before noise, unclamped; final: after noise, clamped "
                     "to [0, max_intensity]");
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
