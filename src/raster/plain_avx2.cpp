// Plain (untextured) triangles drawn whole in the raster pass with AVX2 (DrawPlainAvx2): the
// depth test and the shading model's colour in one pass, rows of eight for large triangles,
// 4 x 2 blocks for small ones. Compiled for the baseline ISA, as lanes_avx2.hpp says: only
// GIMBAL_AVX2 functions use AVX2, no lambdas.
#include "tile_avx2.hpp"

#include <immintrin.h>

#include <algorithm>
#include <bit>
#include <cstdint>

#include "lanes_avx2.hpp"
#include "model_flat_avx2.hpp"
#include "model_gouraud_avx2.hpp"
#include "shade_avx2.hpp"

#if defined(__x86_64__)

namespace gimbal::detail {
namespace {

// The depth test of eight pixels (DepthGroup's operations) whose depth planes' row sums are
// `zRow` and offsets from refX `dx`, the covered lanes `inside`: the lanes that pass, with
// their new depth stored through `lo` and `hi` (one pointer for a row of eight, or each row of
// a 4 x 2 block's half).
GIMBAL_AVX2 inline __m256i DepthPass(__m256i inside, __m256 zRow, __m256 zA, __m256 dx, float* lo,
                                     float* hi) {
  const __m256 z =
      _mm256_min_ps(_mm256_max_ps(_mm256_add_ps(zRow, _mm256_mul_ps(zA, dx)), _mm256_setzero_ps()),
                    _mm256_set1_ps(1.0f));
  const __m256 old = _mm256_setr_m128(_mm_loadu_ps(lo), _mm_loadu_ps(hi));
  const __m256i pass =
      _mm256_and_si256(inside, _mm256_castps_si256(_mm256_cmp_ps(z, old, _CMP_LE_OQ)));
  if (Mask(pass) != 0) {
    const __m256 out = _mm256_blendv_ps(old, z, _mm256_castsi256_ps(pass));
    _mm_storeu_ps(lo, _mm256_castps256_ps128(out));
    _mm_storeu_ps(hi, _mm256_extractf128_ps(out, 1));
  }
  return pass;
}

// Writes `packed` to the lanes `pass` of the colour (and, with kIds, kNoTriangle to their ids)
// through `lo` and `hi`, the two halves' addresses.
template <bool kIds>
GIMBAL_AVX2 inline void StorePass(__m256i pass, __m256i packed, uint32_t* lo, uint32_t* hi,
                                  uint32_t* idLo, uint32_t* idHi) {
  auto* l = reinterpret_cast<__m128i*>(lo);
  auto* h = reinterpret_cast<__m128i*>(hi);
  const __m256i out =
      _mm256_blendv_epi8(_mm256_setr_m128i(_mm_loadu_si128(l), _mm_loadu_si128(h)), packed, pass);
  _mm_storeu_si128(l, _mm256_castsi256_si128(out));
  _mm_storeu_si128(h, _mm256_extracti128_si256(out, 1));
  if constexpr (kIds) {
    auto* il = reinterpret_cast<__m128i*>(idLo);
    auto* ih = reinterpret_cast<__m128i*>(idHi);
    const __m256i ids = _mm256_or_si256(_mm256_setr_m128i(_mm_loadu_si128(il), _mm_loadu_si128(ih)),
                                        pass);  // pass: all ones
    _mm_storeu_si128(il, _mm256_castsi256_si128(ids));
    _mm_storeu_si128(ih, _mm256_extracti128_si256(ids, 1));
  }
}

// The pixels `pass` of a plain triangle (DepthPass's) at offsets dx, dy, shaded into `color` at
// `lo` and `hi` (the two halves' places; with kIds, their ids become kNoTriangle), after
// the model's Plain Begin and Row. Returns how many.
template <class Plain, bool kIds>
GIMBAL_AVX2 __attribute__((always_inline)) inline size_t DrawPass(const Plain& s, __m256i pass,
                                                                  __m256 dx, __m256 dy,
                                                                  uint32_t* color, uint32_t* ids,
                                                                  size_t lo, size_t hi) {
  const int active = Mask(pass);
  if (active == 0) return 0;
  StorePass<kIds>(pass, s.At(dx, dy), color + lo, color + hi, kIds ? ids + lo : nullptr,
                  kIds ? ids + hi : nullptr);
  return size_t(std::popcount(unsigned(active)));
}

// A small plain triangle in blocks of 4 x 2 pixels: over the bunny's triangles that takes a
// fifth fewer groups than rows of 8. Lanes 0 to 3 are row by, 4 to 7 row by + 1. Blocks start
// at the box's left edge and first row, shifted left and up where they would leave the tile;
// the pixels that shift adds lie outside the triangle's box (a box the tile cuts is never
// shifted on that side), where some edge function is negative, so the edges alone decide
// coverage. Every value there fits in int32 (TriSetup::small allows 7 pixels beyond the box).
template <class Plain, bool kIds>
GIMBAL_AVX2 size_t DrawPlainBlocks(Plain& s, const TriSetup& t, int x0, int x1, int y0, int y1,
                                   int tileX0, int tileY0, float* depth, uint32_t* color,
                                   uint32_t* ids) {
  const int left = x0 - tileX0, right = x1 - tileX0;
  const int bx0 = std::min(left, kTileSize - 4 * ((right - left) / 4 + 1));
  const int ly0 = y0 - tileY0, ly1 = y1 - tileY0;
  const int by0 = (ly1 - ly0) % 2 == 0 && ly1 == kTileSize - 1 ? ly0 - 1 : ly0;
  // Edge values at the first block's pixels, stepped 4 pixels along and 2 rows down.
  const int64_t sx = int64_t(tileX0 + bx0) * kSubPixel + kSubPixel / 2;
  const int64_t sy = int64_t(tileY0 + by0) * kSubPixel + kSubPixel / 2;
  const __m256i laneX = _mm256_setr_epi32(0, 1, 2, 3, 0, 1, 2, 3);
  const __m256i laneY = _mm256_setr_epi32(0, 0, 0, 0, 1, 1, 1, 1);
  __m256i r[3], stepX[3], stepY[3];
  for (int k = 0; k < 3; ++k) {
    const __m256i a = _mm256_set1_epi32(t.a[k] * kSubPixel),
                  b = _mm256_set1_epi32(t.b[k] * kSubPixel);
    r[k] = _mm256_add_epi32(
        _mm256_set1_epi32(static_cast<int32_t>(t.a[k] * sx + t.b[k] * sy + t.c[k])),
        _mm256_add_epi32(_mm256_mullo_epi32(laneX, a), _mm256_mullo_epi32(laneY, b)));
    stepX[k] = _mm256_slli_epi32(a, 2);
    stepY[k] = _mm256_slli_epi32(b, 1);
  }
  // The first block's pixel centres' dx (x = tileX0 + bx0 + lane % 4), stepped by 4: exact, as
  // the scalar one is (pixel centres minus refX, which has 8 fractional bits, within 2^16).
  const __m256 dx0 = _mm256_sub_ps(
      _mm256_add_ps(_mm256_cvtepi32_ps(_mm256_add_epi32(_mm256_set1_epi32(tileX0 + bx0), laneX)),
                    _mm256_set1_ps(0.5f)),
      _mm256_set1_ps(t.refX));
  const __m256 zA = _mm256_set1_ps(t.zA);
  s.Begin(t);
  size_t drawn = 0;
  for (int by = by0; by <= ly1; by += 2) {
    __m256i e0 = r[0], e1 = r[1], e2 = r[2];
    for (int k = 0; k < 3; ++k) r[k] = _mm256_add_epi32(r[k], stepY[k]);
    // The pixel centres' dy in each half, as the scalar At computes it row by row.
    const float dyA = (float(tileY0 + by) + 0.5f) - t.refY;
    const float dyB = (float(tileY0 + by + 1) + 0.5f) - t.refY;
    const __m256 dy = _mm256_setr_m128(_mm_set1_ps(dyA), _mm_set1_ps(dyB));
    const __m256 zRow =
        _mm256_setr_m128(_mm_set1_ps(t.z0 + t.zB * dyA), _mm_set1_ps(t.z0 + t.zB * dyB));
    const size_t at = size_t(by) * kTileSize;
    s.Row(dy);
    __m256 dx = dx0;
    for (int bx = bx0; bx <= right; bx += 4, dx = _mm256_add_ps(dx, _mm256_set1_ps(4.0f))) {
      const __m256i e = _mm256_or_si256(_mm256_or_si256(e0, e1), e2);
      e0 = _mm256_add_epi32(e0, stepX[0]);
      e1 = _mm256_add_epi32(e1, stepX[1]);
      e2 = _mm256_add_epi32(e2, stepX[2]);
      if (Mask(e) == 0xFF) continue;  // no pixel covered
      const size_t p = at + size_t(bx);
      const __m256i inside = _mm256_xor_si256(_mm256_srai_epi32(e, 31), _mm256_set1_epi32(-1));
      const __m256i pass = DepthPass(inside, zRow, zA, dx, depth + p, depth + p + kTileSize);
      drawn += DrawPass<Plain, kIds>(s, pass, dx, dy, color, ids, p, p + kTileSize);
    }
  }
  return drawn;
}

// A large plain triangle row by row, over each row's exact span (SpanOfRow) in groups of eight
// from a multiple of 8.
template <class Plain, bool kIds>
GIMBAL_AVX2 size_t DrawPlainRows(Plain& s, const TriSetup& t, int x0, int x1, int y0, int y1,
                                 int tileX0, int tileY0, float* depth, uint32_t* color,
                                 uint32_t* ids) {
  const __m256 zA = _mm256_set1_ps(t.zA);
  const __m256 lanePx =
      _mm256_add_ps(_mm256_cvtepi32_ps(_mm256_add_epi32(_mm256_set1_epi32(tileX0), Lanes8())),
                    _mm256_set1_ps(0.5f));
  s.Begin(t);
  size_t drawn = 0;
  for (int y = y0; y <= y1; ++y) {
    int lo = 0, hi = 0;
    if (!SpanOfRow(t, y, x0, x1, lo, hi)) continue;
    const float dyRow = (float(y) + 0.5f) - t.refY;
    const __m256 dy = _mm256_set1_ps(dyRow), zRow = _mm256_set1_ps(t.z0 + t.zB * dyRow);
    const size_t row = size_t(y - tileY0) * kTileSize;
    const int l = lo - tileX0, h = hi - tileX0;
    const __m256i loV = _mm256_set1_epi32(l - 1), hiV = _mm256_set1_epi32(h + 1);
    s.Row(dy);
    for (int gx = l & ~7; gx <= h; gx += 8) {
      const __m256i gxs = _mm256_add_epi32(_mm256_set1_epi32(gx), Lanes8());
      const __m256i inside =
          _mm256_and_si256(_mm256_cmpgt_epi32(gxs, loV), _mm256_cmpgt_epi32(hiV, gxs));
      // Pixel centres tileX0 + gx + lane + 1/2 (exact), less refX: exact as well.
      const __m256 dx =
          _mm256_sub_ps(_mm256_add_ps(lanePx, _mm256_set1_ps(float(gx))), _mm256_set1_ps(t.refX));
      const size_t p = row + size_t(gx);
      const __m256i pass = DepthPass(inside, zRow, zA, dx, depth + p, depth + p + 4);
      drawn += DrawPass<Plain, kIds>(s, pass, dx, dy, color, ids, p, p + 4);
    }
  }
  return drawn;
}

// A plain triangle of model `Model` (Form8<Model>::Plain), its record `record`.
template <class Model, bool kIds>
GIMBAL_AVX2 size_t DrawPlain(const TriSetup& t, int x0, int x1, int y0, int y1, int tileX0,
                             int tileY0, float* depth, uint32_t* color, uint32_t* ids,
                             const typename Form8<Model>::Record* record) {
  using Plain = typename Form8<Model>::Plain;
  Plain s;
  s.record = record;
  return t.small
             ? DrawPlainBlocks<Plain, kIds>(s, t, x0, x1, y0, y1, tileX0, tileY0, depth, color, ids)
             : DrawPlainRows<Plain, kIds>(s, t, x0, x1, y0, y1, tileX0, tileY0, depth, color, ids);
}

}  // namespace

GIMBAL_AVX2 size_t DrawPlainAvx2(FlatModel, const TriSetup& t, int x0, int x1, int y0, int y1,
                                 int tileX0, int tileY0, float* depth, uint32_t* color,
                                 uint32_t* ids, const LitColor* flat) {
  return ids != nullptr ? DrawPlain<FlatModel, true>(t, x0, x1, y0, y1, tileX0, tileY0, depth,
                                                     color, ids, flat)
                        : DrawPlain<FlatModel, false>(t, x0, x1, y0, y1, tileX0, tileY0, depth,
                                                      color, ids, flat);
}

GIMBAL_AVX2 size_t DrawPlainAvx2(GouraudModel, const TriSetup& t, int x0, int x1, int y0, int y1,
                                 int tileX0, int tileY0, float* depth, uint32_t* color,
                                 uint32_t* ids, const GouraudPlanes* planes) {
  return ids != nullptr ? DrawPlain<GouraudModel, true>(t, x0, x1, y0, y1, tileX0, tileY0, depth,
                                                        color, ids, planes)
                        : DrawPlain<GouraudModel, false>(t, x0, x1, y0, y1, tileX0, tileY0, depth,
                                                         color, ids, planes);
}

}  // namespace gimbal::detail

#endif
