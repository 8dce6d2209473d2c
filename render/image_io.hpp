#pragma once
// PNG files (libpng): 8-bit RGB, rows top-down. Writes are atomic (temp file, then rename).
#include <cstdint>
#include <string>
#include <vector>

namespace isc3 {

struct RgbImage {
  int width = 0, height = 0;
  std::vector<uint8_t> rgb;  // (height x width x 3), first row is the top
  const uint8_t* pixel(int x, int y) const { return rgb.data() + (static_cast<size_t>(y) * width + x) * 3; }
};

// Encodes to PNG in memory (compression level 0..9; 1 is fast and still small for renders).
std::string encode_png_rgb(int width, int height, const uint8_t* rgb, int compression_level = 1);
void write_png_rgb(const std::string& path, int width, int height, const uint8_t* rgb, int compression_level = 1);
// Reads an 8-bit RGB or RGBA PNG (alpha dropped). Throws isc3::Error naming the file.
RgbImage read_png_rgb(const std::string& path);

}  // namespace isc3
