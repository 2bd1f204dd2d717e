// Texture sampling eight lanes at a time with AVX2 (SampleTexel4 and Fragment::SampleBytes
// across eight pixels): bilinear filtering in 16-bit lanes, mip selection, wrapping, and the
// shortcuts that replace the gathers where the lanes' texels lie close together (a row window,
// one texel cell), which give the same bytes. ModulateTexels8 for lightmaps. The discipline of
// lanes_avx2.hpp holds: GIMBAL_AVX2 functions only, no lambdas.
#pragma once

#include <immintrin.h>

#include <algorithm>
#include <bit>
#include <cstdint>

#include "lanes_avx2.hpp"

#if defined(__x86_64__)

namespace gimbal::detail {
namespace {

GIMBAL_AVX2 inline __m256i Lerp16(__m256i a, __m256i b, __m256i f) {
  const __m256i g = _mm256_sub_epi16(_mm256_set1_epi16(256), f);
  return _mm256_srli_epi16(_mm256_add_epi16(_mm256_mullo_epi16(a, g), _mm256_mullo_epi16(b, f)), 8);
}

// Each pixel's weight in its four 16-bit channels, for the low or high pixel pair of each
// 128-bit half (the in-lane unpacks match the texels').
GIMBAL_AVX2 inline __m256i Spread(__m256i f, bool high) {
  // f < 256 in each 32-bit lane: its low byte, zero-extended, four times per pixel.
  constexpr char z = char(0x80);
  const __m256i lo = _mm256_setr_epi8(0, z, 0, z, 0, z, 0, z, 4, z, 4, z, 4, z, 4, z,  //
                                      0, z, 0, z, 0, z, 0, z, 4, z, 4, z, 4, z, 4, z);
  const __m256i hi = _mm256_setr_epi8(8, z, 8, z, 8, z, 8, z, 12, z, 12, z, 12, z, 12, z,  //
                                      8, z, 8, z, 8, z, 8, z, 12, z, 12, z, 12, z, 12, z);
  return _mm256_shuffle_epi8(f, high ? hi : lo);
}

GIMBAL_AVX2 inline __m256i BilerpTexels8(__m256i t00, __m256i t10, __m256i t01, __m256i t11,
                                         __m256i ax, __m256i ay) {
  const __m256i z = _mm256_setzero_si256();
  const __m256i fxLo = Spread(ax, false), fxHi = Spread(ax, true);
  const __m256i fyLo = Spread(ay, false), fyHi = Spread(ay, true);
  const __m256i lo =
      Lerp16(Lerp16(_mm256_unpacklo_epi8(t00, z), _mm256_unpacklo_epi8(t10, z), fxLo),
             Lerp16(_mm256_unpacklo_epi8(t01, z), _mm256_unpacklo_epi8(t11, z), fxLo), fyLo);
  const __m256i hi =
      Lerp16(Lerp16(_mm256_unpackhi_epi8(t00, z), _mm256_unpackhi_epi8(t10, z), fxHi),
             Lerp16(_mm256_unpackhi_epi8(t01, z), _mm256_unpackhi_epi8(t11, z), fxHi), fyHi);
  return _mm256_packus_epi16(lo, hi);
}

GIMBAL_AVX2 inline __m256i Floor8(__m256 v) {  // |v| < 2^31 (TexelCoord8 clamps)
  return _mm256_cvttps_epi32(_mm256_floor_ps(v));
}

GIMBAL_AVX2 inline __m256i MipLevel8(__m256 rho2, int levels) {
  if (levels <= 1) return _mm256_setzero_si256();
  const __m256i bits = _mm256_castps_si256(rho2);
  const __m256 exponent =
      _mm256_cvtepi32_ps(_mm256_sub_epi32(_mm256_srli_epi32(bits, 23), _mm256_set1_epi32(127)));
  const __m256 mantissa =
      _mm256_mul_ps(_mm256_cvtepi32_ps(_mm256_and_si256(bits, _mm256_set1_epi32(0x7FFFFF))),
                    _mm256_set1_ps(1.0f / 8388608.0f));
  const __m256 log2Rho2 = _mm256_add_ps(exponent, mantissa);
  const __m256i level = _mm256_cvttps_epi32(
      _mm256_add_ps(_mm256_mul_ps(_mm256_set1_ps(0.5f), log2Rho2), _mm256_set1_ps(0.5f)));
  const __m256i clamped = _mm256_min_epi32(level, _mm256_set1_epi32(levels - 1));
  const __m256i magnified =
      _mm256_castps_si256(_mm256_cmp_ps(rho2, _mm256_set1_ps(2.0f), _CMP_GT_OQ));
  return _mm256_and_si256(clamped, magnified);
}

// Texel coordinates with 8 fractional bits (FetchQuad's).
// `n`: the level's width or height as a float, across the lanes.
GIMBAL_AVX2 inline __m256i TexelCoord8(__m256 c, __m256 n) {
  const __m256 x = _mm256_sub_ps(_mm256_mul_ps(c, n), _mm256_set1_ps(0.5f));
  const __m256 limited =
      _mm256_min_ps(_mm256_max_ps(x, _mm256_set1_ps(-kTexelLimit)), _mm256_set1_ps(kTexelLimit));
  return Floor8(_mm256_mul_ps(limited, _mm256_set1_ps(256.0f)));
}

// WrapCoord for repeat over a power of two, or clamp.
GIMBAL_AVX2 inline __m256i Wrap8(__m256i i, WrapMode mode, int n) {
  const __m256i top = _mm256_set1_epi32(n - 1);
  if (mode == WrapMode::Repeat) return _mm256_and_si256(i, top);
  return _mm256_min_epi32(_mm256_max_epi32(i, _mm256_setzero_si256()), top);
}

// The texels at `index` and index + 1 for the eight lanes, as two vectors: four 64-bit loads for
// lanes 0, 1, 4, 5 and four for lanes 2, 3, 6, 7, so that the in-lane shuffles that split the
// pairs give the lanes back in order.
GIMBAL_AVX2 inline void GatherPairs(const uint32_t* texels, __m256i index, __m256i& first,
                                    __m256i& second) {
  const __m256i order = _mm256_setr_epi32(0, 1, 4, 5, 2, 3, 6, 7);
  const __m256i p = _mm256_permutevar8x32_epi32(index, order);
  const auto* base = reinterpret_cast<const long long*>(texels);
  const __m256 a = _mm256_castsi256_ps(_mm256_i32gather_epi64(base, _mm256_castsi256_si128(p), 4));
  const __m256 b =
      _mm256_castsi256_ps(_mm256_i32gather_epi64(base, _mm256_extracti128_si256(p, 1), 4));
  first = _mm256_castps_si256(_mm256_shuffle_ps(a, b, _MM_SHUFFLE(2, 0, 2, 0)));
  second = _mm256_castps_si256(_mm256_shuffle_ps(a, b, _MM_SHUFFLE(3, 1, 3, 1)));
}

// The mip level of each lane from its uv derivatives (SampleTexel4's).
GIMBAL_AVX2 inline __m256i LevelOf8(const Texture& tex, __m256 dudx, __m256 dvdx, __m256 dudy,
                                    __m256 dvdy) {
  const __m256 w0 = _mm256_set1_ps(float(tex.levels[0].width));
  const __m256 h0 = _mm256_set1_ps(float(tex.levels[0].height));
  const __m256 sx = _mm256_mul_ps(dudx, w0), tx = _mm256_mul_ps(dvdx, h0);
  const __m256 sy = _mm256_mul_ps(dudy, w0), ty = _mm256_mul_ps(dvdy, h0);
  const __m256 rx = _mm256_add_ps(_mm256_mul_ps(sx, sx), _mm256_mul_ps(tx, tx));
  const __m256 ry = _mm256_add_ps(_mm256_mul_ps(sy, sy), _mm256_mul_ps(ty, ty));
  // std::max(rx, ry) is rx < ry ? ry : rx; _mm256_max_ps(ry, rx) returns rx when unordered.
  return MipLevel8(_mm256_max_ps(ry, rx), static_cast<int>(tex.levels.size()));
}

// Texel i of a 16-texel window held as two vectors (i in [0, 15]).
GIMBAL_AVX2 inline __m256i Pick16(__m256i lo, __m256i hi, __m256i i) {
  return _mm256_blendv_epi8(_mm256_permutevar8x32_epi32(lo, i), _mm256_permutevar8x32_epi32(hi, i),
                            _mm256_cmpgt_epi32(i, _mm256_set1_epi32(7)));
}

// The common magnified or near 1:1 case, from the unwrapped texel coordinates x0, y0: all eight
// lanes on one texel row y0 (so the same two rows), and their columns within 16 texels of the
// leftmost with no wrap or clamp among them. Then loads and in-register permutes replace the
// gathers, and no lane needs its own wrap: one load per row when the columns fit in 8 texels
// (a magnified lightmap's always do), two otherwise. (Along a row of pixels u is monotonic, so
// the leftmost is lane 0's or lane 7's; every lane is checked all the same.)
GIMBAL_AVX2 inline bool RowWindow(const Texture& tex, const Texture::Level& l, __m256i x0,
                                  __m256i y0, __m256i& t00, __m256i& t10, __m256i& t01,
                                  __m256i& t11) {
  if (l.width < 8) return false;
  const int row = _mm256_cvtsi256_si32(y0);
  const int left = std::min(_mm256_cvtsi256_si32(x0), _mm256_extract_epi32(x0, 7));
  const __m256i d = _mm256_sub_epi32(x0, _mm256_set1_epi32(left));
  const __m256i ok =
      _mm256_and_si256(_mm256_cmpeq_epi32(y0, _mm256_set1_epi32(row)),
                       _mm256_cmpeq_epi32(_mm256_min_epu32(d, _mm256_set1_epi32(14)), d));
  if (Mask(ok) != 0xFF) return false;
  const bool narrow = Mask(_mm256_cmpgt_epi32(d, _mm256_set1_epi32(6))) == 0;
  // The window [left, left + 7 or 15] wrapped as one piece: repeat over a power of two moves it
  // whole when it does not straddle the edge; clamp leaves it alone when it is inside.
  const int base = tex.wrapU == WrapMode::Repeat ? left & (l.width - 1) : left;
  if (base < 0 || base + (narrow ? 8 : 16) > l.width) return false;
  const int rowA = WrapCoord(row, l.height, tex.wrapV),
            rowB = WrapCoord(row + 1, l.height, tex.wrapV);
  const auto* a = reinterpret_cast<const __m256i*>(l.texels.data() +
                                                   size_t(rowA) * size_t(l.width) + size_t(base));
  const auto* b = reinterpret_cast<const __m256i*>(l.texels.data() +
                                                   size_t(rowB) * size_t(l.width) + size_t(base));
  const __m256i e = _mm256_add_epi32(d, _mm256_set1_epi32(1));
  const __m256i a0 = _mm256_loadu_si256(a), b0 = _mm256_loadu_si256(b);
  if (narrow) {
    t00 = _mm256_permutevar8x32_epi32(a0, d);
    t10 = _mm256_permutevar8x32_epi32(a0, e);
    t01 = _mm256_permutevar8x32_epi32(b0, d);
    t11 = _mm256_permutevar8x32_epi32(b0, e);
    return true;
  }
  const __m256i a1 = _mm256_loadu_si256(a + 1), b1 = _mm256_loadu_si256(b + 1);
  t00 = Pick16(a0, a1, d);
  t10 = Pick16(a0, a1, e);
  t01 = Pick16(b0, b1, d);
  t11 = Pick16(b0, b1, e);
  return true;
}

// SampleTexel8 in one level l0 whose addressing needs no division, by gathers: what the row
// window does not cover. Out of line, so that the common path stays small where it is inlined.
GIMBAL_AVX2 inline __attribute__((noinline)) __m256i GatherTexels8(const Texture& tex,
                                                                   const Texture::Level& l0,
                                                                   __m256i x0, __m256i y0,
                                                                   __m256i ax, __m256i ay) {
  const __m256i one = _mm256_set1_epi32(1);
  __m256i t00, t10, t01, t11;
  const __m256i xa = Wrap8(x0, tex.wrapU, l0.width);
  const __m256i xb = Wrap8(_mm256_add_epi32(x0, one), tex.wrapU, l0.width);
  const __m128i shift = _mm_cvtsi32_si128(std::countr_zero(unsigned(l0.width)));
  const __m256i ya = _mm256_sll_epi32(Wrap8(y0, tex.wrapV, l0.height), shift);
  const __m256i yb =
      _mm256_sll_epi32(Wrap8(_mm256_add_epi32(y0, one), tex.wrapV, l0.height), shift);
  const __m256i i0 = _mm256_add_epi32(ya, xa), i1 = _mm256_add_epi32(yb, xa);
  if (Mask(_mm256_cmpeq_epi32(xb, _mm256_add_epi32(xa, one))) == 0xFF) {
    // Every lane's two texels of a row are neighbours in memory: one 64-bit load each.
    GatherPairs(l0.texels.data(), i0, t00, t10);
    GatherPairs(l0.texels.data(), i1, t01, t11);
  } else {
    const auto* base = reinterpret_cast<const int*>(l0.texels.data());
    t00 = _mm256_i32gather_epi32(base, i0, 4);
    t10 = _mm256_i32gather_epi32(base, _mm256_add_epi32(ya, xb), 4);
    t01 = _mm256_i32gather_epi32(base, i1, 4);
    t11 = _mm256_i32gather_epi32(base, _mm256_add_epi32(yb, xb), 4);
  }
  return BilerpTexels8(t00, t10, t01, t11, ax, ay);
}

// SampleTexel8 lane by lane: lanes in different levels, or addressing that needs a division.
GIMBAL_AVX2 inline __attribute__((noinline)) __m256i SampleLanes8(const Texture& tex, __m256 u,
                                                                  __m256 v, __m256i level,
                                                                  int active) {
  alignas(32) float us[8], vs[8];
  alignas(32) int32_t lv[8];
  _mm256_store_si256(reinterpret_cast<__m256i*>(lv), level);
  _mm256_store_ps(us, u);
  _mm256_store_ps(vs, v);
  LaneQuads<8> q;
  FetchLanes(tex, lv, us, vs, active, q);
  return BilerpTexels8(_mm256_load_si256(reinterpret_cast<const __m256i*>(q.t00)),
                       _mm256_load_si256(reinterpret_cast<const __m256i*>(q.t10)),
                       _mm256_load_si256(reinterpret_cast<const __m256i*>(q.t01)),
                       _mm256_load_si256(reinterpret_cast<const __m256i*>(q.t11)),
                       _mm256_load_si256(reinterpret_cast<const __m256i*>(q.ax)),
                       _mm256_load_si256(reinterpret_cast<const __m256i*>(q.ay)));
}

// When all eight lanes lie in one texel cell (x0, y0): its four texels for all of them. Every
// lane's WrapCoord is then the same.
GIMBAL_AVX2 inline bool OneCell(const Texture& tex, const Texture::Level& l, __m256i x0, __m256i y0,
                                __m256i& t00, __m256i& t10, __m256i& t01, __m256i& t11) {
  const int x = _mm256_cvtsi256_si32(x0), y = _mm256_cvtsi256_si32(y0);
  const __m256i same = _mm256_and_si256(_mm256_cmpeq_epi32(x0, _mm256_set1_epi32(x)),
                                        _mm256_cmpeq_epi32(y0, _mm256_set1_epi32(y)));
  if (Mask(same) != 0xFF) return false;
  const size_t xa = size_t(WrapCoord(x, l.width, tex.wrapU)),
               xb = size_t(WrapCoord(x + 1, l.width, tex.wrapU));
  const uint32_t* ra =
      l.texels.data() + size_t(WrapCoord(y, l.height, tex.wrapV)) * size_t(l.width);
  const uint32_t* rb =
      l.texels.data() + size_t(WrapCoord(y + 1, l.height, tex.wrapV)) * size_t(l.width);
  t00 = _mm256_set1_epi32(static_cast<int>(ra[xa]));
  t10 = _mm256_set1_epi32(static_cast<int>(ra[xb]));
  t01 = _mm256_set1_epi32(static_cast<int>(rb[xa]));
  t11 = _mm256_set1_epi32(static_cast<int>(rb[xb]));
  return true;
}

// SampleTexel4 for eight lanes all in level l0 of `tex`, whose addressing needs no division;
// `fine`: the lanes likely share one texel cell.
GIMBAL_AVX2 inline __m256i SampleLevel8(const Texture& tex, const Texture::Level& l0, __m256 u,
                                        __m256 v, bool fine, __m256 width, __m256 height) {
  const __m256i fx = TexelCoord8(u, width), fy = TexelCoord8(v, height);
  const __m256i mask8 = _mm256_set1_epi32(0xFF);
  const __m256i x0 = _mm256_srai_epi32(fx, 8), y0 = _mm256_srai_epi32(fy, 8);
  const __m256i ax = _mm256_and_si256(fx, mask8), ay = _mm256_and_si256(fy, mask8);
  __m256i t00, t10, t01, t11;
  if (fine && OneCell(tex, l0, x0, y0, t00, t10, t01, t11))
    return BilerpTexels8(t00, t10, t01, t11, ax, ay);
  if (!RowWindow(tex, l0, x0, y0, t00, t10, t01, t11))
    return GatherTexels8(tex, l0, x0, y0, ax, ay);
  return BilerpTexels8(t00, t10, t01, t11, ax, ay);
}

// SampleTexel4 for eight lanes in the mip levels `level`; `active` lanes only.
GIMBAL_AVX2 inline __m256i SampleTexel8(const Texture& tex, __m256 u, __m256 v, __m256i level,
                                        int active) {
  const int first = std::countr_zero(unsigned(active));
  const __m256i firstLevel = _mm256_permutevar8x32_epi32(level, _mm256_set1_epi32(first));
  const int same = Mask(_mm256_cmpeq_epi32(level, firstLevel));
  const Texture::Level& l0 = tex.levels[size_t(_mm256_cvtsi256_si32(firstLevel))];
  if ((same & active) != active || !LaneAddressable(tex, l0))
    return SampleLanes8(tex, u, v, level, active);
  return SampleLevel8(tex, l0, u, v, false, _mm256_set1_ps(float(l0.width)),
                      _mm256_set1_ps(float(l0.height)));  // one level for all lanes
}

GIMBAL_AVX2 inline __m256 Derivative(float g, __m256 c, __m256 wd, __m256 invW) {
  return _mm256_mul_ps(_mm256_sub_ps(_mm256_set1_ps(g), _mm256_mul_ps(c, wd)), invW);
}

// Fragment::SampleBytes across the lanes.
GIMBAL_AVX2 __attribute__((always_inline)) inline __m256i SampleBytes8(const Fragment8& q,
                                                                       const Texture& tex, int set,
                                                                       int active) {
  const __m256 u = Mix(q, q.uv[set][0]), v = Mix(q, q.uv[set][1]);
  if (q.level0[set] != nullptr)
    return SampleLevel8(tex, *q.level0[set], u, v, q.f.fine[set], q.size0[set][0], q.size0[set][1]);
  __m256i level = _mm256_setzero_si256();
  if (!q.f.levelZero[set]) {
    const float* g = q.f.uvGrad[set];
    const __m256 wx = _mm256_set1_ps(q.f.dWdx), wy = _mm256_set1_ps(q.f.dWdy);
    level = LevelOf8(tex, Derivative(g[0], u, wx, q.invW), Derivative(g[2], v, wx, q.invW),
                     Derivative(g[1], u, wy, q.invW), Derivative(g[3], v, wy, q.invW));
  }
  return SampleTexel8(tex, u, v, level, active);
}

GIMBAL_AVX2 inline __m256i Modulate16(__m256i a, __m256i b) {  // a * b + 128 < 2^16
  const __m256i x = _mm256_add_epi16(_mm256_mullo_epi16(a, b), _mm256_set1_epi16(128));
  return _mm256_srli_epi16(_mm256_add_epi16(x, _mm256_srli_epi16(x, 8)), 8);
}

// ModulateTexels across the lanes.
GIMBAL_AVX2 inline __m256i ModulateTexels8(__m256i c, __m256i l, uint32_t emissive) {
  const __m256i z = _mm256_setzero_si256();
  const __m256i m =
      _mm256_packus_epi16(Modulate16(_mm256_unpacklo_epi8(c, z), _mm256_unpacklo_epi8(l, z)),
                          Modulate16(_mm256_unpackhi_epi8(c, z), _mm256_unpackhi_epi8(l, z)));
  const __m256i lit = _mm256_adds_epu8(m, _mm256_set1_epi32(static_cast<int>(emissive)));
  const __m256i alpha = _mm256_set1_epi32(static_cast<int>(0xFF000000u));
  return _mm256_blendv_epi8(lit, c, alpha);
}

}  // namespace
}  // namespace gimbal::detail

#endif
