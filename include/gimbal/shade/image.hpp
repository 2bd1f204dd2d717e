// The images every renderer writes: 8-bit RGBA for pictures, float for depth and other
// per-pixel data. Reading and writing files is io's (gimbal/io/image.hpp).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "gimbal/math/color.hpp"

namespace gimbal {

// 8-bit RGBA, row-major from the top row; bytes R, G, B, A in memory. This is not the layout of
// color4::MakeDWord, the seed's D3DCOLOR (A8R8G8B8, 0xAARRGGBB): the names say which is which.
struct Image {
  int width = 0, height = 0;
  std::vector<uint32_t> pixels;  // RGBA8: 0xAABBGGRR read as a number on x86

  Image() = default;
  Image(int w, int h, uint32_t fill = 0xFF000000u);
  uint32_t& At(int x, int y) { return pixels[size_t(y) * size_t(width) + size_t(x)]; }
  uint32_t At(int x, int y) const { return pixels[size_t(y) * size_t(width) + size_t(x)]; }
  // Packs a colour (saturated, rounded) into the byte order above. Inline: the rasterizer calls
  // both per pixel.
  static uint32_t PackRgba8(const color4& c) {
    auto byte = [](float v) { return uint32_t(Saturate(v) * 255.0f + 0.5f); };
    return byte(c.r) | (byte(c.g) << 8) | (byte(c.b) << 16) | (byte(c.a) << 24);
  }
  static color4 UnpackRgba8(uint32_t rgba) {
    auto channel = [&](int i) { return float((rgba >> (8 * i)) & 0xFFu) * (1.0f / 255.0f); };
    return {channel(0), channel(1), channel(2), channel(3)};
  }
};

// Quake III's gamma ramp, as the game loads it into the display: each colour byte c becomes
// min(255, 2^overbrightBits * round(255 * (c / 255)^(1 / gamma))); alpha is kept. The game's
// defaults are overbrightBits 1 and gamma 1 (the frame doubled, clamped). gamma must be > 0 and
// overbrightBits in 0..8.
void ApplyGammaRamp(Image& image, float gamma, int overbrightBits);

// Float pixels with 1 (e.g. depth) or 3 channels, row-major from the top row.
struct ImageF {
  int width = 0, height = 0, channels = 1;
  std::vector<float> data;

  ImageF() = default;
  ImageF(int w, int h, int c, float fill = 0.0f);
  float& At(int x, int y, int c = 0) {
    return data[(size_t(y) * size_t(width) + size_t(x)) * size_t(channels) + size_t(c)];
  }
  float At(int x, int y, int c = 0) const {
    return data[(size_t(y) * size_t(width) + size_t(x)) * size_t(channels) + size_t(c)];
  }
};

}  // namespace gimbal
