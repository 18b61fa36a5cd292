// 8-bit grey PNG through libpng.
#include <png.h>
#include <zlib.h>

#include <csetjmp>
#include <cstring>

#include "common/atomic_file.h"
#include "common/error.h"
#include "output/image_writer.h"

namespace sonar {

namespace {

// Frames are written hundreds per second and are mostly noise, which LZ77
// matching cannot shorten: Huffman coding alone, without row filters, gives
// the size of zlib level 1 (about 26 % below stored) in 60 % of its time on
// 512 x 96 frames of the paper's noise. OpenImageIO does not expose the zlib
// strategy, hence libpng directly.

struct ErrorText {
  char text[256] = "";
};

[[noreturn]] void on_error(png_structp png, png_const_charp message) {
  auto* e = static_cast<ErrorText*>(png_get_error_ptr(png));
  std::strncpy(e->text, message ? message : "unknown libpng error", sizeof e->text - 1);
  std::longjmp(png_jmpbuf(png), 1);
}

void on_warning(png_structp, png_const_charp) {}

void append(png_structp png, png_bytep data, png_size_t size) {
  static_cast<std::string*>(png_get_io_ptr(png))->append(reinterpret_cast<const char*>(data), size);
}

void flush(png_structp) {}

class PngWriter final : public GrayImageWriter {
 public:
  explicit PngWriter(PngCompression compression) : compression_(compression) {}

  std::string extension() const override { return ".png"; }

  void write(const std::filesystem::path& path, const GrayImage& image) const override {
    if (image.width < 1 || image.height < 1 ||
        image.pixels.size() != static_cast<std::size_t>(image.width) * image.height)
      throw OutputError(path.string() + ": image size does not match its pixel buffer");
    // Encoded in memory, then written (atomically) by us, so that a failed
    // write is always reported.
    write_file_atomically(path, encode(path, image));
  }

 private:
  PngCompression compression_;

  std::string encode(const std::filesystem::path& path, const GrayImage& image) const {
    std::string bytes;
    bytes.reserve(image.pixels.size() + image.pixels.size() / 8 + 1024);
    ErrorText error;
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &error, on_error, on_warning);
    if (!png) throw OutputError(path.string() + ": cannot create a PNG encoder");
    png_infop info = png_create_info_struct(png);
    if (!info) {
      png_destroy_write_struct(&png, nullptr);
      throw OutputError(path.string() + ": cannot create a PNG encoder");
    }
    // libpng reports errors by longjmp: nothing between here and the end
    // owns resources that a jump would leak, but for `bytes`, declared above.
    if (setjmp(png_jmpbuf(png))) {
      png_destroy_write_struct(&png, &info);
      throw OutputError(path.string() + ": cannot encode PNG: " + error.text);
    }
    png_set_write_fn(png, &bytes, append, flush);
    png_set_IHDR(png, info, static_cast<png_uint_32>(image.width), static_cast<png_uint_32>(image.height), 8,
                 PNG_COLOR_TYPE_GRAY, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_set_filter(png, PNG_FILTER_TYPE_BASE, PNG_FILTER_NONE);
    if (compression_ == PngCompression::None)
      png_set_compression_level(png, Z_NO_COMPRESSION);
    else
      png_set_compression_strategy(png, Z_HUFFMAN_ONLY);
    png_write_info(png, info);
    for (int row = 0; row < image.height; ++row)
      png_write_row(png, image.pixels.data() + static_cast<std::size_t>(row) * image.width);
    png_write_end(png, nullptr);
    png_destroy_write_struct(&png, &info);
    return bytes;
  }
};

}  // namespace

std::unique_ptr<GrayImageWriter> make_png_writer(PngCompression compression) {
  return std::make_unique<PngWriter>(compression);
}

}  // namespace sonar
