// Texture lookups for the shaders: bilinear filtering inside the mip level nearest to the
// footprint (GL_LINEAR_MIPMAP_NEAREST), with each axis wrapped by the texture's mode.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "gimbal/math/color.hpp"
#include "gimbal/scene/scene.hpp"

namespace gimbal::detail {

inline int WrapCoord(int i, int n, WrapMode mode) {
  switch (mode) {
    case WrapMode::Clamp:
      return std::clamp(i, 0, n - 1);
    case WrapMode::Mirror: {
      const int period = 2 * n;
      int m = i % period;
      if (m < 0) m += period;
      return m < n ? m : period - 1 - m;
    }
    case WrapMode::Repeat:
    default: {
      const int m = i % n;
      return m < 0 ? m + n : m;
    }
  }
}

inline color4 UnpackTexel(uint32_t t) {
  constexpr float k = 1.0f / 255.0f;
  return {float(t & 0xFFu) * k, float((t >> 8) & 0xFFu) * k, float((t >> 16) & 0xFFu) * k,
          float(t >> 24) * k};
}

// `dudx` ... are the texture coordinate derivatives per pixel (in [0, 1] units).
inline color4 SampleTexture(const Texture& tex, float u, float v, float dudx, float dvdx,
                            float dudy, float dvdy) {
  const int levels = static_cast<int>(tex.levels.size());
  const float w0 = float(tex.levels[0].width), h0 = float(tex.levels[0].height);
  const float rx = (dudx * w0) * (dudx * w0) + (dvdx * h0) * (dvdx * h0);
  const float ry = (dudy * w0) * (dudy * w0) + (dvdy * h0) * (dvdy * h0);
  const float rho2 = std::max(rx, ry);
  int level = 0;
  // lambda = log2(rho); the nearest level is round(lambda), i.e. rho^2 >= 2^(2 level - 1).
  if (rho2 > 2.0f && levels > 1) {
    const float lambda = 0.5f * std::log2(rho2);
    level = std::min(static_cast<int>(lambda + 0.5f), levels - 1);
  }
  const Texture::Level& l = tex.levels[static_cast<size_t>(level)];
  if (!std::isfinite(u) || !std::isfinite(v)) return UnpackTexel(l.texels[0]);
  const float x = u * float(l.width) - 0.5f, y = v * float(l.height) - 0.5f;
  // Large coordinates: keep the integer part in range of int before wrapping.
  const float fx = std::floor(x), fy = std::floor(y);
  const float ax = x - fx, ay = y - fy;
  const float cx = std::fmod(fx, float(l.width) * 1024.0f),
              cy = std::fmod(fy, float(l.height) * 1024.0f);
  const int x0 = static_cast<int>(cx), y0 = static_cast<int>(cy);
  const int xa = WrapCoord(x0, l.width, tex.wrapU), xb = WrapCoord(x0 + 1, l.width, tex.wrapU);
  const int ya = WrapCoord(y0, l.height, tex.wrapV), yb = WrapCoord(y0 + 1, l.height, tex.wrapV);
  const uint32_t* row0 = l.texels.data() + size_t(ya) * size_t(l.width);
  const uint32_t* row1 = l.texels.data() + size_t(yb) * size_t(l.width);
  const color4 t00 = UnpackTexel(row0[xa]), t10 = UnpackTexel(row0[xb]);
  const color4 t01 = UnpackTexel(row1[xa]), t11 = UnpackTexel(row1[xb]);
  const float w00 = (1 - ax) * (1 - ay), w10 = ax * (1 - ay), w01 = (1 - ax) * ay, w11 = ax * ay;
  return {t00.r * w00 + t10.r * w10 + t01.r * w01 + t11.r * w11,
          t00.g * w00 + t10.g * w10 + t01.g * w01 + t11.g * w11,
          t00.b * w00 + t10.b * w10 + t01.b * w01 + t11.b * w11,
          t00.a * w00 + t10.a * w10 + t01.a * w01 + t11.a * w11};
}

}  // namespace gimbal::detail
