// Texture lookups, the scalar reference every renderer samples with: bilinear filtering inside
// the mip level nearest to the footprint (GL_LINEAR_MIPMAP_NEAREST), each axis wrapped by the
// texture's mode. Filtering is done on the 8-bit texels with 8-bit fixed-point weights, two
// channels per 32-bit operation, as rasterization hardware does it. The rasterizer's SIMD
// samplers mirror these functions byte for byte (its tests compare them).
#pragma once

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>

#include "gimbal/math/color.hpp"
#include "gimbal/scene/scene.hpp"

namespace gimbal {

inline int WrapCoord(int i, int n, WrapMode mode) {
  if (mode == WrapMode::Repeat) {
    if ((n & (n - 1)) == 0) return i & (n - 1);
    const int m = i % n;
    return m < 0 ? m + n : m;
  }
  if (mode == WrapMode::Clamp) return std::clamp(i, 0, n - 1);
  const int period = 2 * n;
  int m = i % period;
  if (m < 0) m += period;
  return m < n ? m : period - 1 - m;
}

// floor() for |v| < 2^31 without a library call (SSE2 has no rounding-mode instruction).
inline int FloorToInt(float v) {
  const int t = static_cast<int>(v);
  return t - (float(t) > v ? 1 : 0);
}

// Texel coordinates beyond +-2^22 are pulled into range, where any value is as good as another,
// and NaN goes to the lower limit (as SSE2's max/min order does).
inline constexpr float kTexelLimit = 4194304.0f;
inline float ClampTexelCoord(float x) {
  return x > -kTexelLimit ? (x < kTexelLimit ? x : kTexelLimit) : -kTexelLimit;
}

// a + (b - a) * f / 256 per byte, f in [0, 256].
inline uint32_t LerpTexel(uint32_t a, uint32_t b, uint32_t f) {
  const uint32_t g = 256 - f;
  const uint32_t rb = (((a & 0x00FF00FFu) * g + (b & 0x00FF00FFu) * f) >> 8) & 0x00FF00FFu;
  const uint32_t ag =
      ((((a >> 8) & 0x00FF00FFu) * g + ((b >> 8) & 0x00FF00FFu) * f) >> 8) & 0x00FF00FFu;
  return rb | (ag << 8);
}

// A lightmapped surface's colour from its texel c and lightmap texel l, in bytes as texture
// combiners do it: c * l / 255 per channel, rounded, plus the emissive bytes, saturated; the
// alpha is the texel's.
inline uint32_t ModulateTexels(uint32_t c, uint32_t l, uint32_t emissive) {
  uint32_t out = c & 0xFF000000u;
  for (int shift = 0; shift < 24; shift += 8) {
    const uint32_t x = ((c >> shift) & 0xFFu) * ((l >> shift) & 0xFFu) + 128u;
    const uint32_t m = ((x + (x >> 8)) >> 8) + ((emissive >> shift) & 0xFFu);
    out |= std::min(m, 255u) << shift;
  }
  return out;
}

// The nearest mip level to lambda = log2(rho), from rho^2: level = floor(lambda + 1/2), with
// log2 of the mantissa approximated linearly (as GPUs and llvmpipe do).
inline int MipLevel(float rho2, int levels) {
  if (!(rho2 > 2.0f)) return 0;  // magnified, or within half a level of level 0 (NaN too)
  const uint32_t bits = std::bit_cast<uint32_t>(rho2);
  const float log2Rho2 =
      float(int(bits >> 23) - 127) + float(bits & 0x7FFFFFu) * (1.0f / 8388608.0f);
  const int level = static_cast<int>(0.5f * log2Rho2 + 0.5f);
  return std::min(level, levels - 1);
}

// The four texels around (u, v) in one mip level, wrapped, and the 8-bit weights between them.
struct TexelQuad {
  uint32_t t00, t10, t01, t11;  // (x, y), (x + 1, y), (x, y + 1), (x + 1, y + 1)
  int ax, ay;
};

inline TexelQuad FetchQuad(const Texture& tex, const Texture::Level& l, float u, float v) {
  // Texel space with 8 fractional bits.
  const float x = ClampTexelCoord(u * float(l.width) - 0.5f);
  const float y = ClampTexelCoord(v * float(l.height) - 0.5f);
  const int fx = FloorToInt(x * 256.0f), fy = FloorToInt(y * 256.0f);
  const int x0 = fx >> 8, y0 = fy >> 8;
  const int xa = WrapCoord(x0, l.width, tex.wrapU), xb = WrapCoord(x0 + 1, l.width, tex.wrapU);
  const int ya = WrapCoord(y0, l.height, tex.wrapV), yb = WrapCoord(y0 + 1, l.height, tex.wrapV);
  const uint32_t* row0 = l.texels.data() + size_t(ya) * size_t(l.width);
  const uint32_t* row1 = l.texels.data() + size_t(yb) * size_t(l.width);
  return {row0[xa], row0[xb], row1[xa], row1[xb], fx & 0xFF, fy & 0xFF};
}

// `dudx` ... are the texture coordinate derivatives per pixel (in [0, 1] units). Returns the
// filtered texel, bytes R, G, B, A.
inline uint32_t SampleTexel(const Texture& tex, float u, float v, float dudx, float dvdx,
                            float dudy, float dvdy) {
  const int levels = static_cast<int>(tex.levels.size());
  const float w0 = float(tex.levels[0].width), h0 = float(tex.levels[0].height);
  const float rx = (dudx * w0) * (dudx * w0) + (dvdx * h0) * (dvdx * h0);
  const float ry = (dudy * w0) * (dudy * w0) + (dvdy * h0) * (dvdy * h0);
  const Texture::Level& l = tex.levels[size_t(MipLevel(std::max(rx, ry), levels))];
  const TexelQuad q = FetchQuad(tex, l, u, v);
  const auto ax = uint32_t(q.ax), ay = uint32_t(q.ay);
  return LerpTexel(LerpTexel(q.t00, q.t10, ax), LerpTexel(q.t01, q.t11, ax), ay);
}

}  // namespace gimbal
