// A triangle's geometry for the tiles: TriSetup's edge functions, box, depth and barycentric
// planes and `small`, from its snapped screen vertices in clockwise order (the y-down screen).
// The scalar form is the reference; the AVX2 form sets up eight triangles at a time and gives
// the same bytes (tests compare them).
#pragma once

#include <algorithm>
#include <cstdint>

#include "frame.hpp"

namespace gimbal::detail {

// Fixed-point vertices X, Y (kSubPixelBits fractional bits, within the renderer's guard band:
// |X|, |Y| < 2^23) and depths z, in a `width` x `height` frame. False when the box holds no
// pixel centre; otherwise fills t's edges, box, planes and `small`, and nothing else.
inline bool SetupGeometry(const int32_t X[3], const int32_t Y[3], const float z[3], int width,
                          int height, TriSetup& t) {
  const int32_t minXf = std::min({X[0], X[1], X[2]}), maxXf = std::max({X[0], X[1], X[2]});
  const int32_t minYf = std::min({Y[0], Y[1], Y[2]}), maxYf = std::max({Y[0], Y[1], Y[2]});
  // Pixel x covers the sample x * 256 + 128.
  constexpr int32_t kHalf = kSubPixel / 2;
  const int32_t x0 = std::max(0, (minXf - kHalf + kSubPixel - 1) >> kSubPixelBits);
  const int32_t x1 = std::min(width - 1, (maxXf - kHalf) >> kSubPixelBits);
  const int32_t y0 = std::max(0, (minYf - kHalf + kSubPixel - 1) >> kSubPixelBits);
  const int32_t y1 = std::min(height - 1, (maxYf - kHalf) >> kSubPixelBits);
  if (x0 > x1 || y0 > y1) return false;
  // Edge e runs between the two vertices other than e, a then b, in positive order.
  auto edge = [&](int e, int a, int b) {
    const int64_t A = int64_t(Y[a]) - Y[b], B = int64_t(X[b]) - X[a];
    const bool topLeft = A > 0 || (A == 0 && B > 0);
    t.a[e] = static_cast<int32_t>(A);
    t.b[e] = static_cast<int32_t>(B);
    t.c[e] = -(A * X[a] + B * Y[a]) - (topLeft ? 0 : 1);
  };
  edge(0, 1, 2);
  edge(1, 2, 0);
  edge(2, 0, 1);
  t.minX = static_cast<int16_t>(x0);
  t.maxX = static_cast<int16_t>(x1);
  t.minY = static_cast<int16_t>(y0);
  t.maxY = static_cast<int16_t>(y1);
  // Float planes from the snapped coordinates, relative to vertex 0, in double: every step of
  // the area is exact (the fixed-point area over 256^2).
  double fx[3], fy[3];
  for (int k = 0; k < 3; ++k) {
    fx[k] = double(X[k]) * (1.0 / kSubPixel);
    fy[k] = double(Y[k]) * (1.0 / kSubPixel);
  }
  const double areaD = (fx[1] - fx[0]) * (fy[2] - fy[0]) - (fy[1] - fy[0]) * (fx[2] - fx[0]);
  const double inv = 1.0 / areaD;
  // Barycentric of vertex 1 is the edge (2 -> 0) function over the area; of vertex 2, (0 -> 1).
  const double a1 = (fy[2] - fy[0]) * inv, b1 = (fx[0] - fx[2]) * inv;
  const double a2 = (fy[0] - fy[1]) * inv, b2 = (fx[1] - fx[0]) * inv;
  t.refX = static_cast<float>(fx[0]);
  t.refY = static_cast<float>(fy[0]);
  t.bA[0] = static_cast<float>(a1);
  t.bB[0] = static_cast<float>(b1);
  t.bA[1] = static_cast<float>(a2);
  t.bB[1] = static_cast<float>(b2);
  const double z0 = z[0], dz1 = double(z[1]) - z0, dz2 = double(z[2]) - z0;
  t.z0 = z[0];
  t.zA = static_cast<float>(dz1 * a1 + dz2 * a2);
  t.zB = static_cast<float>(dz1 * b1 + dz2 * b2);
  t.small = maxXf - minXf < 64 * kSubPixel && maxYf - minYf < 64 * kSubPixel;
  return true;
}

// Eight triangles' vertices as SetupGeometry takes them, lane k for triangle k.
struct Geometry8 {
  alignas(32) int32_t X[3][8];
  alignas(32) int32_t Y[3][8];
  alignas(32) float z[3][8];
};

// SetupGeometry of the eight triangles with AVX2 (for CPUs that have it; the caller checks):
// triangle k into out[k]. Returns a mask of those whose box holds a pixel centre (the others'
// out[k] is left unspecified).
int SetupGeometryAvx2(const Geometry8& in, int width, int height, TriSetup out[8]);

}  // namespace gimbal::detail
