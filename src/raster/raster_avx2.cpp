// The raster pass eight pixels at a time with AVX2 (RasterSmallSse2 / RasterLargeSse2 /
// DepthTest4 of raster_sse2.hpp, eight lanes): edge functions or exact row spans, the depth test
// and the visibility buffer, and a cut-out material's alpha. Compiled for the baseline ISA, as
// lanes_avx2.hpp says: only GIMBAL_AVX2 functions use AVX2, no lambdas.
#include "tile_avx2.hpp"

#include <immintrin.h>

#include <algorithm>
#include <bit>
#include <cstdint>

#include "lanes_avx2.hpp"
#include "sample_avx2.hpp"

#if defined(__x86_64__)

namespace gimbal::detail {
namespace {

// A cut-out material's texture, whose alpha the lanes that pass the depth test also sample.
struct CutOut8 {
  const Texture* texture;
  Fragment8 f;
};

GIMBAL_AVX2 inline void MakeCutOut(CutOut8& k, const TriSetup& t, const FrameMaterial* cut) {
  k.texture = cut != nullptr ? cut->texture : nullptr;
  if (k.texture != nullptr)
    Begin8(k.f, t, *cut, float(t.minX) + 0.5f, float(t.minY) + 0.5f, float(t.maxX) + 0.5f,
           float(t.maxY) + 0.5f);
}

// Edge k of a small triangle at the eight pixels from (sx, sy) (fixed-point sample positions)
// on: every value inside the box (and up to 7 pixels beyond it) fits in int32
// (TriSetup::small), so stepped sums stay exact.
GIMBAL_AVX2 inline __m256i EdgeStart(const TriSetup& t, int k, int64_t sx, int64_t sy) {
  return _mm256_add_epi32(
      _mm256_set1_epi32(static_cast<int32_t>(t.a[k] * sx + t.b[k] * sy + t.c[k])),
      _mm256_mullo_epi32(Lanes8(), _mm256_set1_epi32(t.a[k] * kSubPixel)));
}

// The depth test of one group (DepthTest4's operations) at the pixel centres `px` of a row whose
// depth at refX is zRow: the covered lanes (`inside`) whose depth is <= the buffer's take it and
// the triangle's id; with a cut-out, only where its texture's alpha is >= 1/2 as well (x, y:
// the group's first pixel). No branch without one: an empty mask stores what was there.
template <bool kCut>
GIMBAL_AVX2 inline void DepthGroup(CutOut8& k, __m256i inside, __m256 zRow, __m256 zA, __m256 refX,
                                   __m256 px, __m256i id8, int x, int y, float* d, uint32_t* i) {
  const __m256 z =
      _mm256_min_ps(_mm256_max_ps(_mm256_add_ps(zRow, _mm256_mul_ps(zA, _mm256_sub_ps(px, refX))),
                                  _mm256_setzero_ps()),
                    _mm256_set1_ps(1.0f));
  const __m256 old = _mm256_loadu_ps(d);
  __m256i pass = _mm256_and_si256(inside, _mm256_castps_si256(_mm256_cmp_ps(z, old, _CMP_LE_OQ)));
  if constexpr (kCut) {
    if (Mask(pass) == 0) return;
    At(k.f, x, y);
    const __m256 alpha = UnpackTexels8(SampleBytes8(k.f, *k.texture, 0, Mask(pass))).a;
    pass = _mm256_and_si256(
        pass, _mm256_castps_si256(_mm256_cmp_ps(alpha, _mm256_set1_ps(0.5f), _CMP_GE_OQ)));
    if (Mask(pass) == 0) return;
  }
  _mm256_storeu_ps(d, _mm256_blendv_ps(old, z, _mm256_castsi256_ps(pass)));
  auto* ip = reinterpret_cast<__m256i*>(i);
  _mm256_storeu_si256(ip, _mm256_blendv_epi8(_mm256_loadu_si256(ip), id8, pass));
}

// RasterSmallAvx2's loop, with or without a cut-out (`cut` set up): apart, the plain one
// keeps everything in registers.
template <bool kCut>
GIMBAL_AVX2 void RasterSmallRows(const TriSetup& t, uint32_t id, int x0, int x1, int y0, int y1,
                                 int tileX0, int tileY0, float* depth, uint32_t* ids,
                                 CutOut8& cut) {
  // Groups from the box's left edge (not a multiple of 8: a box up to 8 wide is one group per
  // row), kept inside the tile's row.
  const int gx0 = GroupStart(x0 - tileX0, x1 - tileX0), gx1 = x1 - tileX0;
  const int64_t sx = int64_t(tileX0 + gx0) * kSubPixel + kSubPixel / 2;
  const int64_t sy0 = int64_t(y0) * kSubPixel + kSubPixel / 2;
  // Edge values at the first group of row y0, stepped down the rows and along them.
  __m256i r0 = EdgeStart(t, 0, sx, sy0), r1 = EdgeStart(t, 1, sx, sy0),
          r2 = EdgeStart(t, 2, sx, sy0);
  const __m256i d0 = _mm256_set1_epi32(t.b[0] * kSubPixel),
                d1 = _mm256_set1_epi32(t.b[1] * kSubPixel),
                d2 = _mm256_set1_epi32(t.b[2] * kSubPixel);
  const __m256i s0 = _mm256_set1_epi32(8 * kSubPixel * t.a[0]),
                s1 = _mm256_set1_epi32(8 * kSubPixel * t.a[1]),
                s2 = _mm256_set1_epi32(8 * kSubPixel * t.a[2]);
  const __m256i lo = _mm256_set1_epi32(x0 - tileX0 - 1), hi = _mm256_set1_epi32(x1 - tileX0 + 1);
  const __m256i eight = _mm256_set1_epi32(8),
                first = _mm256_add_epi32(_mm256_set1_epi32(gx0), Lanes8());
  const __m256 px0 = _mm256_add_ps(
      _mm256_cvtepi32_ps(_mm256_add_epi32(first, _mm256_set1_epi32(tileX0))), _mm256_set1_ps(0.5f));
  const __m256 zA = _mm256_set1_ps(t.zA), refX = _mm256_set1_ps(t.refX);
  const __m256i id8 = _mm256_set1_epi32(static_cast<int>(id));
  for (int y = y0; y <= y1; ++y) {
    __m256i e0 = r0, e1 = r1, e2 = r2;
    r0 = _mm256_add_epi32(r0, d0);
    r1 = _mm256_add_epi32(r1, d1);
    r2 = _mm256_add_epi32(r2, d2);
    const float dy = (float(y) + 0.5f) - t.refY;
    const __m256 zRow = _mm256_set1_ps(t.z0 + t.zB * dy);
    const size_t at = size_t(y - tileY0) * kTileSize;
    __m256i gxs = first;
    __m256 px = px0;
    for (int gx = gx0; gx <= gx1; gx += 8) {
      const __m256i inRange =
          _mm256_and_si256(_mm256_cmpgt_epi32(gxs, lo), _mm256_cmpgt_epi32(hi, gxs));
      const __m256i inside = _mm256_andnot_si256(
          _mm256_srai_epi32(_mm256_or_si256(_mm256_or_si256(e0, e1), e2), 31), inRange);
      DepthGroup<kCut>(cut, inside, zRow, zA, refX, px, id8, tileX0 + gx, y,
                       depth + at + size_t(gx), ids + at + size_t(gx));
      e0 = _mm256_add_epi32(e0, s0);
      e1 = _mm256_add_epi32(e1, s1);
      e2 = _mm256_add_epi32(e2, s2);
      gxs = _mm256_add_epi32(gxs, eight);
      px = _mm256_add_ps(px, _mm256_set1_ps(8.0f));
    }
  }
}

}  // namespace

GIMBAL_AVX2 void RasterSmallAvx2(const TriSetup& t, uint32_t id, int x0, int x1, int y0, int y1,
                                 int tileX0, int tileY0, float* depth, uint32_t* ids,
                                 const FrameMaterial* cut) {
  CutOut8 cutOut;
  MakeCutOut(cutOut, t, cut);
  if (cutOut.texture != nullptr) {
    RasterSmallRows<true>(t, id, x0, x1, y0, y1, tileX0, tileY0, depth, ids, cutOut);
  } else {
    RasterSmallRows<false>(t, id, x0, x1, y0, y1, tileX0, tileY0, depth, ids, cutOut);
  }
}

namespace {

// RasterLargeAvx2's loop, with or without a cut-out (`cut` set up).
template <bool kCut>
GIMBAL_AVX2 void RasterLargeRows(const TriSetup& t, uint32_t id, int x0, int x1, int y0, int y1,
                                 int tileX0, int tileY0, float* depth, uint32_t* ids, CutOut8& cut,
                                 RowSpans& spans) {
  const __m256 zA = _mm256_set1_ps(t.zA), refX = _mm256_set1_ps(t.refX);
  const __m256i id8 = _mm256_set1_epi32(static_cast<int>(id));
  const __m256 lanePx =
      _mm256_add_ps(_mm256_cvtepi32_ps(_mm256_add_epi32(_mm256_set1_epi32(tileX0), Lanes8())),
                    _mm256_set1_ps(0.5f));
  for (int y = y0; y <= y1; ++y) {
    int lo = 0, hi = 0;
    const size_t r = size_t(y - tileY0);
    if (!SpanOfRow(t, y, x0, x1, lo, hi)) {
      spans.lo[r] = 1;
      spans.hi[r] = 0;
      continue;
    }
    const float dy = (float(y) + 0.5f) - t.refY;
    const __m256 zRow = _mm256_set1_ps(t.z0 + t.zB * dy);
    const size_t row = r * kTileSize;
    const int l = lo - tileX0, h = hi - tileX0;
    spans.lo[r] = static_cast<uint8_t>(l);
    spans.hi[r] = static_cast<uint8_t>(h);
    const __m256i loV = _mm256_set1_epi32(l - 1), hiV = _mm256_set1_epi32(h + 1);
    for (int gx = l & ~7; gx <= h; gx += 8) {
      const __m256i gxs = _mm256_add_epi32(_mm256_set1_epi32(gx), Lanes8());
      const __m256i inside =
          _mm256_and_si256(_mm256_cmpgt_epi32(gxs, loV), _mm256_cmpgt_epi32(hiV, gxs));
      // Pixel centres tileX0 + gx + lane + 1/2: exact (small integers + 1/2).
      const __m256 px = _mm256_add_ps(lanePx, _mm256_set1_ps(float(gx)));
      DepthGroup<kCut>(cut, inside, zRow, zA, refX, px, id8, tileX0 + gx, y,
                       depth + row + size_t(gx), ids + row + size_t(gx));
    }
  }
}

}  // namespace

GIMBAL_AVX2 void RasterLargeAvx2(const TriSetup& t, uint32_t id, int x0, int x1, int y0, int y1,
                                 int tileX0, int tileY0, float* depth, uint32_t* ids,
                                 const FrameMaterial* cut, RowSpans& spans) {
  CutOut8 cutOut;
  MakeCutOut(cutOut, t, cut);
  if (cutOut.texture != nullptr) {
    RasterLargeRows<true>(t, id, x0, x1, y0, y1, tileX0, tileY0, depth, ids, cutOut, spans);
  } else {
    RasterLargeRows<false>(t, id, x0, x1, y0, y1, tileX0, tileY0, depth, ids, cutOut, spans);
  }
}

}  // namespace gimbal::detail

#endif
