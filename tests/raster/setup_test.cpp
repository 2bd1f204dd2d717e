// The triangle setup's eight-lane form against its scalar reference, field by field.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <random>
#include <vector>

#include "gimbal/core/cpu.hpp"
#include "raster/setup.hpp"

namespace gimbal::detail {
namespace {

struct Tri {
  int32_t X[3], Y[3];
  float z[3];
};

// Random clockwise triangles (positive area on the y-down screen): small ones at random
// sub-pixel spots, ones with vertices on pixel centres (edges along rows and columns, where
// the top-left rule decides), slivers whose box holds no pixel centre, and large ones reaching
// the guard band and beyond the frame.
std::vector<Tri> Triangles(int width, int height) {
  std::mt19937 rng(11);
  std::uniform_int_distribution<int32_t> small(-6 * kSubPixel, 6 * kSubPixel);
  std::uniform_int_distribution<int32_t> anywhere(-(1 << 22), 1 << 22);
  std::uniform_int_distribution<int32_t> pixel(0, width - 1), row(0, height - 1);
  std::uniform_real_distribution<float> depth(0.0f, 1.0f);
  std::vector<Tri> out;
  while (out.size() < 4000) {
    Tri t;
    const int kind = static_cast<int>(out.size() % 4);
    const int32_t cx = pixel(rng) * kSubPixel, cy = row(rng) * kSubPixel;
    for (int k = 0; k < 3; ++k) {
      switch (kind) {
        case 0:
          t.X[k] = cx + small(rng);
          t.Y[k] = cy + small(rng);
          break;
        case 1:  // on pixel centres
          t.X[k] = cx + (small(rng) / kSubPixel) * kSubPixel + kSubPixel / 2;
          t.Y[k] = cy + (small(rng) / kSubPixel) * kSubPixel + kSubPixel / 2;
          break;
        case 2:  // within a pixel: mostly no centre inside
          t.X[k] = cx + small(rng) / 16;
          t.Y[k] = cy + small(rng) / 16;
          break;
        default:
          t.X[k] = anywhere(rng);
          t.Y[k] = anywhere(rng);
      }
      t.z[k] = depth(rng);
    }
    const int64_t area = (int64_t(t.X[1]) - t.X[0]) * (int64_t(t.Y[2]) - t.Y[0]) -
                         (int64_t(t.Y[1]) - t.Y[0]) * (int64_t(t.X[2]) - t.X[0]);
    if (area == 0) continue;
    if (area < 0) {
      std::swap(t.X[1], t.X[2]);
      std::swap(t.Y[1], t.Y[2]);
      std::swap(t.z[1], t.z[2]);
    }
    out.push_back(t);
  }
  return out;
}

TEST(Setup, EightLaneGeometryGivesTheScalarBytes) {
  if (!IsSupported(SimdLevel::AVX2)) GTEST_SKIP() << "no AVX2 here";
  const int width = 301, height = 173;
  const std::vector<Tri> tris = Triangles(width, height);
  size_t live = 0, empty = 0, smallOnes = 0;
  for (size_t first = 0; first + 8 <= tris.size(); first += 8) {
    Geometry8 in;
    for (int k = 0; k < 8; ++k)
      for (int v = 0; v < 3; ++v) {
        in.X[v][k] = tris[first + size_t(k)].X[v];
        in.Y[v][k] = tris[first + size_t(k)].Y[v];
        in.z[v][k] = tris[first + size_t(k)].z[v];
      }
    TriSetup lanes[8];
    std::memset(static_cast<void*>(lanes), 0, sizeof(lanes));
    const int mask = SetupGeometryAvx2(in, width, height, lanes);
    for (int k = 0; k < 8; ++k) {
      const Tri& t = tris[first + size_t(k)];
      TriSetup scalar;
      std::memset(static_cast<void*>(&scalar), 0, sizeof(scalar));
      const bool some = SetupGeometry(t.X, t.Y, t.z, width, height, scalar);
      ASSERT_EQ(some, (mask & (1 << k)) != 0) << "triangle " << first + size_t(k);
      if (!some) {
        ++empty;
        continue;
      }
      ++live;
      smallOnes += scalar.small ? 1 : 0;
      ASSERT_EQ(std::memcmp(&scalar, &lanes[k], sizeof(TriSetup)), 0)
          << "triangle " << first + size_t(k);
    }
  }
  // Every kind took part: boxes with and without pixel centres, small and large triangles.
  EXPECT_GT(empty, 200u);
  EXPECT_GT(live, 2000u);
  EXPECT_GT(smallOnes, 1000u);
  EXPECT_GT(live - smallOnes, 300u);
}

}  // namespace
}  // namespace gimbal::detail
