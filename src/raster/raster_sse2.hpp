// The raster pass four pixels at a time with SSE2 (the x86-64 baseline): the scalar reference
// loop's float operations across the lanes, so that both write the same depths and ids.
#pragma once

#include <emmintrin.h>

#include <cstddef>
#include <cstdint>

#include "frame.hpp"

namespace gimbal::detail {

// The depth test of four pixels of one triangle (the scalar loop's float operations): covered
// lanes (`inside`) whose depth is <= the buffer's take the depth and the triangle's id.
struct DepthTest4 {
  __m128 zA, refX, half = _mm_set1_ps(0.5f), zero = _mm_setzero_ps(), one = _mm_set1_ps(1.0f);
  __m128i id4, tileX0;
  DepthTest4(const TriSetup& t, uint32_t id, int tileX)
      : zA(_mm_set1_ps(t.zA)),
        refX(_mm_set1_ps(t.refX)),
        id4(_mm_set1_epi32(static_cast<int>(id))),
        tileX0(_mm_set1_epi32(tileX)) {}
  void Group(__m128i gxs, __m128i inside, __m128 zRow, float* d, uint32_t* i) const {
    const __m128 px = _mm_add_ps(_mm_cvtepi32_ps(_mm_add_epi32(gxs, tileX0)), half);
    const __m128 z =
        _mm_min_ps(_mm_max_ps(_mm_add_ps(zRow, _mm_mul_ps(zA, _mm_sub_ps(px, refX))), zero), one);
    const __m128 old = _mm_load_ps(d);
    const __m128i pass = _mm_and_si128(inside, _mm_castps_si128(_mm_cmple_ps(z, old)));
    const __m128 passF = _mm_castsi128_ps(pass);
    _mm_store_ps(d, _mm_or_ps(_mm_and_ps(passF, z), _mm_andnot_ps(passF, old)));
    const __m128i oldId = _mm_load_si128(reinterpret_cast<const __m128i*>(i));
    _mm_store_si128(reinterpret_cast<__m128i*>(i),
                    _mm_or_si128(_mm_and_si128(pass, id4), _mm_andnot_si128(pass, oldId)));
  }
};

// Small triangles four pixels at a time: 32-bit edge functions, depth test and id writes across
// SSE2 lanes, the same comparisons and float operations as the scalar loop below.
inline void RasterSmallSse2(const TriSetup& t, uint32_t id, int x0, int x1, int y0, int y1,
                            int tileX0, int tileY0, float* depth, uint32_t* ids) {
  const int gx0 = (x0 - tileX0) & ~3, gx1 = x1 - tileX0;
  const int xs = tileX0 + gx0;
  const int64_t sx = int64_t(xs) * kSubPixel + kSubPixel / 2;
  __m128i lane[3], step4[3];
  for (int k = 0; k < 3; ++k) {
    const int32_t s = t.a[k] * kSubPixel;
    lane[k] = _mm_set_epi32(3 * s, 2 * s, s, 0);
    step4[k] = _mm_set1_epi32(4 * s);
  }
  const __m128i lanes = _mm_set_epi32(3, 2, 1, 0);
  const __m128i lo = _mm_set1_epi32(x0 - tileX0 - 1), hi = _mm_set1_epi32(x1 - tileX0 + 1);
  const DepthTest4 depthTest(t, id, tileX0);
  for (int y = y0; y <= y1; ++y) {
    const int64_t sy = int64_t(y) * kSubPixel + kSubPixel / 2;
    __m128i e[3];
    for (int k = 0; k < 3; ++k)
      e[k] = _mm_add_epi32(_mm_set1_epi32(static_cast<int32_t>(t.a[k] * sx + t.b[k] * sy + t.c[k])),
                           lane[k]);
    const float dy = (float(y) + 0.5f) - t.refY;
    const __m128 zRow = _mm_set1_ps(t.z0 + t.zB * dy);
    const size_t row = size_t(y - tileY0) * kTileSize;
    for (int gx = gx0; gx <= gx1; gx += 4) {
      const __m128i gxs = _mm_add_epi32(_mm_set1_epi32(gx), lanes);
      const __m128i inRange = _mm_and_si128(_mm_cmpgt_epi32(gxs, lo), _mm_cmpgt_epi32(hi, gxs));
      const __m128i inside = _mm_andnot_si128(
          _mm_srai_epi32(_mm_or_si128(_mm_or_si128(e[0], e[1]), e[2]), 31), inRange);
      for (int k = 0; k < 3; ++k) e[k] = _mm_add_epi32(e[k], step4[k]);
      if (_mm_movemask_ps(_mm_castsi128_ps(inside)) == 0) continue;
      depthTest.Group(gxs, inside, zRow, depth + row + size_t(gx), ids + row + size_t(gx));
    }
  }
}

// Large triangles row by row: the pixels where all three edge functions are >= 0 form one span
// (SpanOfRow), depth-tested four pixels at a time.
inline void RasterLargeSse2(const TriSetup& t, uint32_t id, int x0, int x1, int y0, int y1,
                            int tileX0, int tileY0, float* depth, uint32_t* ids) {
  const __m128i lanes = _mm_set_epi32(3, 2, 1, 0);
  const DepthTest4 depthTest(t, id, tileX0);
  for (int y = y0; y <= y1; ++y) {
    int lo = 0, hi = 0;
    if (!detail::SpanOfRow(t, y, x0, x1, lo, hi)) continue;
    const float dy = (float(y) + 0.5f) - t.refY;
    const __m128 zRow = _mm_set1_ps(t.z0 + t.zB * dy);
    const size_t row = size_t(y - tileY0) * kTileSize;
    const int l = lo - tileX0, h = hi - tileX0;
    const __m128i loV = _mm_set1_epi32(l - 1), hiV = _mm_set1_epi32(h + 1);
    for (int gx = l & ~3; gx <= h; gx += 4) {
      const __m128i gxs = _mm_add_epi32(_mm_set1_epi32(gx), lanes);
      const __m128i inside = _mm_and_si128(_mm_cmpgt_epi32(gxs, loV), _mm_cmpgt_epi32(hiV, gxs));
      depthTest.Group(gxs, inside, zRow, depth + row + size_t(gx), ids + row + size_t(gx));
    }
  }
}

}  // namespace gimbal::detail
