// PNG encoding and decoding with libpng. libpng's error callback throws isc3::Error instead of using
// setjmp/longjmp (which would skip C++ destructors); Debian's x86-64 C code has unwind tables, and every
// catch below destroys the libpng structs before rethrowing.
#include "render/image_io.hpp"

#include <png.h>

#include <cstdio>
#include <memory>

#include "core/error.hpp"
#include "core/fsutil.hpp"

namespace isc3 {

namespace {

[[noreturn]] void png_throw(png_structp, png_const_charp message) { throw Error(std::string("libpng: ") + message); }
void png_warn(png_structp, png_const_charp) {}

void append_to_string(png_structp png, png_bytep data, png_size_t length) {
  auto* out = static_cast<std::string*>(png_get_io_ptr(png));
  out->append(reinterpret_cast<const char*>(data), length);
}
void flush_nothing(png_structp) {}

}  // namespace

std::string encode_png_rgb(int width, int height, const uint8_t* rgb, int compression_level) {
  if (width <= 0 || height <= 0 || !rgb) throw Error("encode_png_rgb: empty image");
  std::string out;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, png_throw, png_warn);
  if (!png) throw Error("libpng: cannot create a write struct");
  png_infop info = png_create_info_struct(png);
  try {
    if (!info) throw Error("libpng: cannot create an info struct");
    png_set_write_fn(png, &out, append_to_string, flush_nothing);
    png_set_IHDR(png, info, static_cast<png_uint_32>(width), static_cast<png_uint_32>(height), 8, PNG_COLOR_TYPE_RGB,
                 PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_set_compression_level(png, compression_level);
    png_write_info(png, info);
    for (int y = 0; y < height; ++y)
      png_write_row(png, const_cast<png_bytep>(rgb + static_cast<size_t>(y) * width * 3));
    png_write_end(png, nullptr);
  } catch (...) {
    png_destroy_write_struct(&png, &info);
    throw;
  }
  png_destroy_write_struct(&png, &info);
  return out;
}

void write_png_rgb(const std::string& path, int width, int height, const uint8_t* rgb, int compression_level) {
  write_file_atomic(path, encode_png_rgb(width, height, rgb, compression_level));
}

RgbImage read_png_rgb(const std::string& path) {
  std::unique_ptr<FILE, int (*)(FILE*)> file(std::fopen(path.c_str(), "rb"), std::fclose);
  if (!file) throw Error("cannot open PNG " + path);
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, nullptr, png_throw, png_warn);
  if (!png) throw Error("libpng: cannot create a read struct");
  png_infop info = png_create_info_struct(png);
  RgbImage image;
  try {
    if (!info) throw Error("libpng: cannot create an info struct");
    png_init_io(png, file.get());
    png_read_info(png, info);
    const int colour_type = png_get_color_type(png, info);
    if (png_get_bit_depth(png, info) != 8 || (colour_type != PNG_COLOR_TYPE_RGB && colour_type != PNG_COLOR_TYPE_RGBA))
      throw Error("expected 8-bit RGB or RGBA");
    if (colour_type == PNG_COLOR_TYPE_RGBA) png_set_strip_alpha(png);
    png_read_update_info(png, info);
    image.width = static_cast<int>(png_get_image_width(png, info));
    image.height = static_cast<int>(png_get_image_height(png, info));
    image.rgb.resize(static_cast<size_t>(image.width) * image.height * 3);
    for (int y = 0; y < image.height; ++y) png_read_row(png, image.rgb.data() + static_cast<size_t>(y) * image.width * 3, nullptr);
    png_read_end(png, nullptr);
  } catch (const Error& e) {
    png_destroy_read_struct(&png, &info, nullptr);
    throw Error("cannot read PNG " + path + ": " + e.what());
  }
  png_destroy_read_struct(&png, &info, nullptr);
  return image;
}

}  // namespace isc3
