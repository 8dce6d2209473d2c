// Fixed point with 16 fractional bits: every coefficient is the formula's rounded to 1/65536, which keeps
// each value within 0.5 + 0.01 levels of the exact one. The loops are written for the compiler's
// vectoriser (two rows at a time, 32-bit integer arithmetic); an AVX2 clone is picked at run time.
#include "render/yuv.hpp"

#include <string>

#include "core/error.hpp"

namespace isc3 {

namespace {

constexpr int kShift = 16;
constexpr int32_t fixed(double c) { return int32_t(c * (1 << kShift) / 255.0 + (c < 0 ? -0.5 : 0.5)); }
constexpr int32_t kYr = fixed(65.481), kYg = fixed(128.553), kYb = fixed(24.966);
constexpr int32_t kUr = fixed(-37.797), kUg = fixed(-74.203), kUb = fixed(112.0);
constexpr int32_t kVr = fixed(112.0), kVg = fixed(-93.786), kVb = fixed(-18.214);
constexpr int32_t kHalf = 1 << (kShift - 1);
constexpr int32_t kYOffset = (16 << kShift) + kHalf, kCOffset = (128 << kShift) + kHalf;

// Two source rows (top and bottom of the output's row pair) to two Y rows and one Cb and one Cr row.
__attribute__((always_inline)) inline void row_pair(const uint8_t* __restrict top, const uint8_t* __restrict bottom, int width,
                                                    uint8_t* __restrict y0, uint8_t* __restrict y1, uint8_t* __restrict u,
                                                    uint8_t* __restrict v) {
  for (int x = 0; x < width; ++x) {
    const uint8_t* a = top + 4 * x;
    const uint8_t* b = bottom + 4 * x;
    y0[x] = uint8_t((kYr * a[0] + kYg * a[1] + kYb * a[2] + kYOffset) >> kShift);
    y1[x] = uint8_t((kYr * b[0] + kYg * b[1] + kYb * b[2] + kYOffset) >> kShift);
  }
  // The sums are 4x the means: shifting 2 bits further quarters them, and the offset is 4x too.
  for (int x = 0; x < width / 2; ++x) {
    const uint8_t* a = top + 8 * x;
    const uint8_t* b = bottom + 8 * x;
    const int32_t r = a[0] + a[4] + b[0] + b[4], g = a[1] + a[5] + b[1] + b[5], bl = a[2] + a[6] + b[2] + b[6];
    u[x] = uint8_t((kUr * r + kUg * g + kUb * bl + 4 * kCOffset) >> (kShift + 2));
    v[x] = uint8_t((kVr * r + kVg * g + kVb * bl + 4 * kCOffset) >> (kShift + 2));
  }
}

using RowPair = void (*)(const uint8_t*, const uint8_t*, int, uint8_t*, uint8_t*, uint8_t*, uint8_t*);

__attribute__((target("avx2"))) void row_pair_avx2(const uint8_t* top, const uint8_t* bottom, int width, uint8_t* y0,
                                                   uint8_t* y1, uint8_t* u, uint8_t* v) {
  row_pair(top, bottom, width, y0, y1, u, v);
}

void row_pair_sse2(const uint8_t* top, const uint8_t* bottom, int width, uint8_t* y0, uint8_t* y1, uint8_t* u, uint8_t* v) {
  row_pair(top, bottom, width, y0, y1, u, v);
}

}  // namespace

void rgba_to_yuv420p(const uint8_t* rgba, int width, int height, bool bottom_up, uint8_t* yuv) {
  if (width <= 0 || height <= 0 || width % 2 || height % 2)
    throw Error("rgba_to_yuv420p: size " + std::to_string(width) + "x" + std::to_string(height) + " must be positive and even");
  static const RowPair convert = __builtin_cpu_supports("avx2") ? row_pair_avx2 : row_pair_sse2;
  const size_t stride = size_t(width) * 4;
  uint8_t* y_plane = yuv;
  uint8_t* u_plane = yuv + size_t(width) * height;
  uint8_t* v_plane = u_plane + size_t(width / 2) * (height / 2);
  for (int j = 0; j < height / 2; ++j) {
    const int row0 = bottom_up ? height - 1 - 2 * j : 2 * j, row1 = bottom_up ? row0 - 1 : row0 + 1;
    convert(rgba + size_t(row0) * stride, rgba + size_t(row1) * stride, width, y_plane + size_t(2 * j) * width,
            y_plane + size_t(2 * j + 1) * width, u_plane + size_t(j) * (width / 2), v_plane + size_t(j) * (width / 2));
  }
}

}  // namespace isc3
