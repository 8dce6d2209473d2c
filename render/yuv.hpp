#pragma once
// RGBA -> planar YUV 4:2:0 (yuv420p: the Y plane, then Cb, then Cr), as ffmpeg's swscale converts by
// default: ITU-R BT.601 coefficients, limited ("TV", MPEG) range. With R, G, B in 0..255:
//   Y  =  16 + ( 65.481 R + 128.553 G +  24.966 B) / 255
//   Cb = 128 + (-37.797 R -  74.203 G + 112.000 B) / 255
//   Cr = 128 + (112.000 R -  93.786 G -  18.214 B) / 255
// Y per pixel; Cb and Cr of the mean R, G, B of each 2x2 block (chroma sited at the block's centre);
// every value rounded to the nearest level. Alpha is ignored.
#include <cstddef>
#include <cstdint>

namespace isc3 {

inline size_t yuv420p_bytes(int width, int height) { return size_t(width) * size_t(height) * 3 / 2; }

// width and height even. bottom_up: the RGBA rows are bottom first (OpenGL) and the output is upright.
// yuv: yuv420p_bytes(width, height) bytes.
void rgba_to_yuv420p(const uint8_t* rgba, int width, int height, bool bottom_up, uint8_t* yuv);

}  // namespace isc3
