// AVX2 tile kernels. This file is compiled for the baseline ISA: only the functions marked
// GIMBAL_AVX2 use the wider instructions (so no inline function of a shared header is emitted
// with them), and the renderer calls them only where the CPU has AVX2. No lambdas: they would
// not inherit the target.
#include "tile_avx2.hpp"

#include <immintrin.h>

#include <algorithm>
#include <bit>
#include <cstdint>

#if defined(__x86_64__)

#define GIMBAL_AVX2 __attribute__((target("avx2")))

namespace gimbal::detail {
namespace {

GIMBAL_AVX2 inline __m256i Lanes8() { return _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7); }

GIMBAL_AVX2 inline int Mask(__m256i m) { return _mm256_movemask_ps(_mm256_castsi256_ps(m)); }

// ----------------------------------------------------------------------------------------------
// Shading (Fragment4 / Sample4 / Surface4 and the Shade4 shaders, eight lanes)

struct Fragment8 {
  Fragment f;
  __m256 uv[2][2][3];  // textured: the vertices' u and v of both sets, across the lanes
  // Per set: level 0 of its texture when every pixel samples it (Fragment::levelZero) and its
  // addressing needs no division (LaneAddressable), so that no group checks either again.
  const Texture::Level* level0[2];
  __m256 size0[2][2];  // and that level's width and height as floats
  __m256 dx, dy;       // At: the pixel centres' offsets from vertex 0
  __m256 b0, b1, b2, invW;
};

// Fragment::Begin, plus what only the eight-lane shaders use: the magnification bound over the
// pixel centres in [x0, x1] x [y0, y1], and the texture coordinates ready for the lanes.
GIMBAL_AVX2 inline void Begin8(Fragment8& q, const TriSetup& t, const FrameMaterial& m, float x0,
                               float y0, float x1, float y1) {
  q.f.Begin(t, m);
  q.f.FindLevelZero(x0, y0, x1, y1);
  q.level0[0] = q.level0[1] = nullptr;
  if (m.texture == nullptr && m.lightmap == nullptr) return;
  for (int set = 0; set < 2; ++set) {
    const Texture* tex = set == 0 ? m.texture : m.lightmap;
    if (tex != nullptr && q.f.levelZero[set] && LaneAddressable(*tex, tex->levels[0])) {
      q.level0[set] = &tex->levels[0];
      q.size0[set][0] = _mm256_set1_ps(float(tex->levels[0].width));
      q.size0[set][1] = _mm256_set1_ps(float(tex->levels[0].height));
    }
  }
  for (int k = 0; k < 3; ++k) {
    const Varying& v = t.V(k);
    q.uv[0][0][k] = _mm256_set1_ps(v.uv0.u);
    q.uv[0][1][k] = _mm256_set1_ps(v.uv0.v);
    q.uv[1][0][k] = _mm256_set1_ps(v.uv1.u);
    q.uv[1][1][k] = _mm256_set1_ps(v.uv1.v);
  }
}

// Fragment::PlaneAt's first sum, p0 + p2 dy, across the lanes.
GIMBAL_AVX2 inline __m256 RowPlane(float p0, float p2, __m256 dy) {
  return _mm256_add_ps(_mm256_set1_ps(p0), _mm256_mul_ps(_mm256_set1_ps(p2), dy));
}

// Fragment::PlaneAt across the lanes, each at its own offsets dx and dy.
GIMBAL_AVX2 inline __m256 PlaneAt8(float p0, float p1, float p2, __m256 dx, __m256 dy) {
  return _mm256_add_ps(RowPlane(p0, p2, dy), _mm256_mul_ps(_mm256_set1_ps(p1), dx));
}

// The pixels' offsets and w only: what Gouraud's planes need.
GIMBAL_AVX2 inline void AtW(Fragment8& q, int x, int y) {
  const TriSetup& t = *q.f.tri;
  const __m256 px = _mm256_add_ps(
      _mm256_cvtepi32_ps(_mm256_add_epi32(_mm256_set1_epi32(x), Lanes8())), _mm256_set1_ps(0.5f));
  q.dx = _mm256_sub_ps(px, _mm256_set1_ps(t.refX));
  q.dy = _mm256_set1_ps((float(y) + 0.5f) - t.refY);
  const float* w = q.f.wPlane;
  q.invW = _mm256_div_ps(_mm256_set1_ps(1.0f), PlaneAt8(w[0], w[1], w[2], q.dx, q.dy));
}

GIMBAL_AVX2 inline void At(Fragment8& q, int x, int y) {
  const TriSetup& t = *q.f.tri;
  AtW(q, x, y);
  const __m256 dx = q.dx, dy = q.dy;
  const __m256 l1 = _mm256_add_ps(_mm256_mul_ps(_mm256_set1_ps(t.bA[0]), dx),
                                  _mm256_mul_ps(_mm256_set1_ps(t.bB[0]), dy));
  const __m256 l2 = _mm256_add_ps(_mm256_mul_ps(_mm256_set1_ps(t.bA[1]), dx),
                                  _mm256_mul_ps(_mm256_set1_ps(t.bB[1]), dy));
  const __m256 q0 = _mm256_mul_ps(_mm256_sub_ps(_mm256_sub_ps(_mm256_set1_ps(1.0f), l1), l2),
                                  _mm256_set1_ps(t.invW[0]));
  const __m256 q1 = _mm256_mul_ps(l1, _mm256_set1_ps(t.invW[1]));
  const __m256 q2 = _mm256_mul_ps(l2, _mm256_set1_ps(t.invW[2]));
  q.b0 = _mm256_mul_ps(q0, q.invW);
  q.b1 = _mm256_mul_ps(q1, q.invW);
  q.b2 = _mm256_mul_ps(q2, q.invW);
}

// Fragment::Mix with the vertex values across the lanes.
GIMBAL_AVX2 inline __m256 Mix(const Fragment8& q, const __m256 a[3]) {
  return _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(a[0], q.b0), _mm256_mul_ps(a[1], q.b1)),
                       _mm256_mul_ps(a[2], q.b2));
}

struct Color8 {
  __m256 r, g, b, a;
};

// The scalar ToByte (round(saturate(v) * 255)) of each lane, left in 32 bits with no lower
// clamp: the packs below saturate what is negative to 0, and min(1, v) keeps a NaN, whose
// conversion is negative too (saturate(NaN) is 0).
GIMBAL_AVX2 inline __m256i Byte8(__m256 v) {
  return _mm256_cvttps_epi32(
      _mm256_add_ps(_mm256_mul_ps(_mm256_min_ps(_mm256_set1_ps(1.0f), v), _mm256_set1_ps(255.0f)),
                    _mm256_set1_ps(0.5f)));
}

GIMBAL_AVX2 inline __m256i PackPixels8(const Color8& c) {
  // Per 128-bit half: r0..r3 g0..g3 b0..b3 a0..a3 as bytes, then pixel by pixel.
  const __m256i bytes = _mm256_packus_epi16(_mm256_packus_epi32(Byte8(c.r), Byte8(c.g)),
                                            _mm256_packus_epi32(Byte8(c.b), Byte8(c.a)));
  const __m256i order = _mm256_setr_epi8(0, 4, 8, 12, 1, 5, 9, 13, 2, 6, 10, 14, 3, 7, 11, 15,  //
                                         0, 4, 8, 12, 1, 5, 9, 13, 2, 6, 10, 14, 3, 7, 11, 15);
  return _mm256_shuffle_epi8(bytes, order);
}

GIMBAL_AVX2 inline __m256 Channel8(__m256i t, int shift) {
  const __m256i c = _mm256_and_si256(_mm256_srli_epi32(t, shift), _mm256_set1_epi32(0xFF));
  return _mm256_mul_ps(_mm256_cvtepi32_ps(c), _mm256_set1_ps(1.0f / 255.0f));
}

GIMBAL_AVX2 inline Color8 UnpackTexels8(__m256i t) {
  return {
      Channel8(t, 0), Channel8(t, 8), Channel8(t, 16),
      _mm256_mul_ps(_mm256_cvtepi32_ps(_mm256_srli_epi32(t, 24)), _mm256_set1_ps(1.0f / 255.0f))};
}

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
GIMBAL_AVX2 __attribute__((noinline)) __m256i GatherTexels8(const Texture& tex,
                                                            const Texture::Level& l0, __m256i x0,
                                                            __m256i y0, __m256i ax, __m256i ay) {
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
GIMBAL_AVX2 __attribute__((noinline)) __m256i SampleLanes8(const Texture& tex, __m256 u, __m256 v,
                                                           __m256i level, int active) {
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

// Surface4 of a lightmapped material (with textures on) for eight lanes, packed: not lit, so
// whatever the shader.
GIMBAL_AVX2 inline __m256i Lightmapped8(const Fragment8& q, int active) {
  const FrameMaterial& m = *q.f.material;
  const __m256i c =
      m.texture != nullptr ? SampleBytes8(q, *m.texture, 0, active) : _mm256_set1_epi32(-1);
  return ModulateTexels8(c, SampleBytes8(q, *m.lightmap, 1, active), m.emissiveBytes);
}

// Surface4 of the other materials for eight lanes, packed: with the diffuse texture (out of
// line: the sampling dominates), or without (inline, so the untextured loop makes no calls).
GIMBAL_AVX2 __attribute__((noinline)) __m256i TexturedSurface8(const Fragment8& q,
                                                               const Color8& diffuse,
                                                               const __m256 specular[3],
                                                               int active) {
  const Color8 x = UnpackTexels8(SampleBytes8(q, *q.f.material->texture, 0, active));
  return PackPixels8({_mm256_add_ps(_mm256_mul_ps(diffuse.r, x.r), specular[0]),
                      _mm256_add_ps(_mm256_mul_ps(diffuse.g, x.g), specular[1]),
                      _mm256_add_ps(_mm256_mul_ps(diffuse.b, x.b), specular[2]),
                      _mm256_mul_ps(diffuse.a, x.a)});
}

template <bool kTextured>
GIMBAL_AVX2 inline __m256i Surface8(const Fragment8& q, const Color8& diffuse,
                                    const __m256 specular[3], int active) {
  if constexpr (kTextured) return TexturedSurface8(q, diffuse, specular, active);
  return PackPixels8({_mm256_add_ps(diffuse.r, specular[0]), _mm256_add_ps(diffuse.g, specular[1]),
                      _mm256_add_ps(diffuse.b, specular[2]), diffuse.a});
}

template <bool kTextured>
GIMBAL_AVX2 inline __m256i ShadeFlat8(const Fragment8& q, int active) {
  const LitColor& lit = *q.f.flat;
  const Color8 d{_mm256_set1_ps(lit.diffuse.r), _mm256_set1_ps(lit.diffuse.g),
                 _mm256_set1_ps(lit.diffuse.b), _mm256_set1_ps(lit.diffuse.a)};
  const __m256 s[3] = {_mm256_set1_ps(lit.specular.r), _mm256_set1_ps(lit.specular.g),
                       _mm256_set1_ps(lit.specular.b)};
  return Surface8<kTextured>(q, d, s, active);
}

// Fragment::GouraudAt across the lanes, from Gouraud's planes `g`, at their offsets dx and dy
// and their w.
GIMBAL_AVX2 inline __m256 GouraudAt8(const float (*g)[8], int lane, __m256 dx, __m256 dy,
                                     __m256 invW) {
  return _mm256_mul_ps(PlaneAt8(g[0][lane], g[1][lane], g[2][lane], dx, dy), invW);
}
GIMBAL_AVX2 inline __m256 GouraudAt8(const Fragment8& q, int lane) {
  return GouraudAt8(q.f.gouraud, lane, q.dx, q.dy, q.invW);
}

// Gouraud on a textured surface (plain ones are PlainShade8's).
GIMBAL_AVX2 inline __m256i ShadeGouraud8(const Fragment8& q, int active) {
  // With every vertex's alpha 1, the interpolated alpha is within a few ulps of 1, which gives
  // byte 255 (and byte k times a texel's k / 255) exactly as 1 does.
  const Color8 d{GouraudAt8(q, 0), GouraudAt8(q, 1), GouraudAt8(q, 2),
                 q.f.opaque ? _mm256_set1_ps(1.0f) : GouraudAt8(q, 3)};
  if (q.f.noSpecular) {
    const __m256 zero[3] = {_mm256_setzero_ps(), _mm256_setzero_ps(), _mm256_setzero_ps()};
    return TexturedSurface8(q, d, zero, active);  // x + 0 = x: the same bytes
  }
  const __m256 s[3] = {GouraudAt8(q, 5), GouraudAt8(q, 6), GouraudAt8(q, 7)};
  return TexturedSurface8(q, d, s, active);
}

// What the shade pass's triangles are made of: a lightmapped material, or one with a diffuse
// texture (plain ones, with neither, DrawPlainAvx2 draws in the raster pass).
enum class SurfaceKind { Baked, Textured };

// ----------------------------------------------------------------------------------------------
// Rasterization (RasterSmallSse2 / RasterLargeSse2 / DepthTest4, eight lanes)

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

namespace {

// ShadeTriangleAvx2's loop for one shader and kind of surface.
template <Shader8 kShader, SurfaceKind kKind>
GIMBAL_AVX2 size_t ShadeRows(const TriSetup& t, uint32_t id, const FrameMaterial& m, int gx0,
                             int gx1, int y0, int y1, int tileX0, int tileY0, const uint32_t* ids,
                             uint32_t* color, const RowSpans* spans, const GouraudPlanes* planes,
                             const LitColor* flat) {
  const __m256i id8 = _mm256_set1_epi32(static_cast<int>(id));
  Fragment8 q;
  bool begun = false;
  size_t shaded = 0;
  for (int y = y0; y <= y1; ++y) {
    const size_t r = size_t(y - tileY0), row = r * kTileSize;
    const int first = spans != nullptr ? spans->lo[r] & ~7 : gx0;
    const int last = spans != nullptr ? spans->hi[r] : gx1;
    for (int gx = first; gx <= last; gx += 8) {
      const __m256i hit = _mm256_cmpeq_epi32(
          _mm256_loadu_si256(reinterpret_cast<const __m256i*>(ids + row + size_t(gx))), id8);
      const int active = Mask(hit);
      if (active == 0) continue;
      if (!begun) {  // bounds over the triangle's part of the tile
        Begin8(q, t, m, float(std::max<int>(t.minX, tileX0 + gx0)) + 0.5f, float(y0) + 0.5f,
               float(tileX0 + gx1) + 0.5f, float(y1) + 0.5f);
        q.f.flat = flat;
        if constexpr (kShader == Shader8::Gouraud && kKind == SurfaceKind::Textured)
          q.f.BeginGouraud(*planes);
        begun = true;
      }
      At(q, tileX0 + gx, y);
      __m256i packed;
      if constexpr (kKind == SurfaceKind::Baked) {
        packed = Lightmapped8(q, active);
      } else if constexpr (kShader == Shader8::Flat) {
        packed = ShadeFlat8<true>(q, active);
      } else {
        packed = ShadeGouraud8(q, active);
      }
      auto* dst = reinterpret_cast<__m256i*>(color + row + size_t(gx));
      _mm256_storeu_si256(dst, _mm256_blendv_epi8(_mm256_loadu_si256(dst), packed, hit));
      shaded += size_t(std::popcount(unsigned(active)));
    }
  }
  return shaded;
}

// ----------------------------------------------------------------------------------------------
// Plain triangles drawn in one pass (DrawPlainAvx2)

// A plain triangle's shading across the lanes: flat's one colour, or Gouraud's planes with each
// one's p[1] held across the lanes and its row sum p[0] + p[2] dy taken once per row (Row). Each
// in its own variable, so that they stay in registers.
template <Shader8 kShader>
struct PlainShade8 {
  const LitColor* lit;          // flat shading's colour
  const GouraudPlanes* planes;  // Gouraud's
  __m256i flat;                 // flat: the packed colour
  bool opaque, noSpecular;      // Gouraud: TriSetup's flags
  float w[3];                   // the plane of 1/w (Fragment::Begin's)
  __m256 aw, ar, ag, ab;        // p[1] of w, r, g, b across the lanes
  __m256 rw, rr, rg, rb;        // and their row sums

  GIMBAL_AVX2 void Begin(const TriSetup& t) {
    if constexpr (kShader == Shader8::Flat) {
      Fragment8 q;
      q.f.flat = lit;
      flat = ShadeFlat8<false>(q, 0xFF);
    } else {
      Fragment::Plane(t, 1.0f, 1.0f, 1.0f, w);
      opaque = t.opaque;
      noSpecular = t.noSpecular;
      const float(*g)[8] = planes->p;
      aw = _mm256_set1_ps(w[1]);
      ar = _mm256_set1_ps(g[1][0]);
      ag = _mm256_set1_ps(g[1][1]);
      ab = _mm256_set1_ps(g[1][2]);
    }
  }
  GIMBAL_AVX2 void Row(__m256 dy) {
    if constexpr (kShader == Shader8::Gouraud) {
      const float(*g)[8] = planes->p;
      rw = RowPlane(w[0], w[2], dy);
      rr = RowPlane(g[0][0], g[2][0], dy);
      rg = RowPlane(g[0][1], g[2][1], dy);
      rb = RowPlane(g[0][2], g[2][2], dy);
    }
  }
  // ShadeGouraud8's bytes (PlaneAt8 in two steps), at offsets dx and dy after Row(dy).
  GIMBAL_AVX2 __attribute__((always_inline)) __m256i At(__m256 dx, __m256 dy) const {
    if constexpr (kShader == Shader8::Flat) return flat;
    const __m256 invW =
        _mm256_div_ps(_mm256_set1_ps(1.0f), _mm256_add_ps(rw, _mm256_mul_ps(aw, dx)));
    __m256 r = _mm256_mul_ps(_mm256_add_ps(rr, _mm256_mul_ps(ar, dx)), invW);
    __m256 g = _mm256_mul_ps(_mm256_add_ps(rg, _mm256_mul_ps(ag, dx)), invW);
    __m256 b = _mm256_mul_ps(_mm256_add_ps(rb, _mm256_mul_ps(ab, dx)), invW);
    if (!noSpecular) {  // Surface8's diffuse + specular (+ 0 without one: the same bytes)
      r = _mm256_add_ps(r, GouraudAt8(planes->p, 5, dx, dy, invW));
      g = _mm256_add_ps(g, GouraudAt8(planes->p, 6, dx, dy, invW));
      b = _mm256_add_ps(b, GouraudAt8(planes->p, 7, dx, dy, invW));
    }
    const __m256 alpha = opaque ? _mm256_set1_ps(1.0f) : GouraudAt8(planes->p, 3, dx, dy, invW);
    return PackPixels8({r, g, b, alpha});
  }
};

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
// PlainShade8's Begin and Row. Returns how many.
template <Shader8 kShader, bool kIds>
GIMBAL_AVX2 __attribute__((always_inline)) inline size_t DrawPass(const PlainShade8<kShader>& s,
                                                                  __m256i pass, __m256 dx,
                                                                  __m256 dy, uint32_t* color,
                                                                  uint32_t* ids, size_t lo,
                                                                  size_t hi) {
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
template <Shader8 kShader, bool kIds>
GIMBAL_AVX2 size_t DrawPlainBlocks(PlainShade8<kShader>& s, const TriSetup& t, int x0, int x1,
                                   int y0, int y1, int tileX0, int tileY0, float* depth,
                                   uint32_t* color, uint32_t* ids) {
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
      drawn += DrawPass<kShader, kIds>(s, pass, dx, dy, color, ids, p, p + kTileSize);
    }
  }
  return drawn;
}

// A large plain triangle row by row, over each row's exact span (SpanOfRow) in groups of eight
// from a multiple of 8.
template <Shader8 kShader, bool kIds>
GIMBAL_AVX2 size_t DrawPlainRows(PlainShade8<kShader>& s, const TriSetup& t, int x0, int x1, int y0,
                                 int y1, int tileX0, int tileY0, float* depth, uint32_t* color,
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
      drawn += DrawPass<kShader, kIds>(s, pass, dx, dy, color, ids, p, p + 4);
    }
  }
  return drawn;
}

template <Shader8 kShader, bool kIds>
GIMBAL_AVX2 size_t DrawPlain(const TriSetup& t, int x0, int x1, int y0, int y1, int tileX0,
                             int tileY0, float* depth, uint32_t* color, uint32_t* ids,
                             const GouraudPlanes* planes, const LitColor* flat) {
  PlainShade8<kShader> s;
  s.lit = flat;
  s.planes = planes;
  return t.small ? DrawPlainBlocks<kShader, kIds>(s, t, x0, x1, y0, y1, tileX0, tileY0, depth,
                                                  color, ids)
                 : DrawPlainRows<kShader, kIds>(s, t, x0, x1, y0, y1, tileX0, tileY0, depth, color,
                                                ids);
}

}  // namespace

GIMBAL_AVX2 size_t ShadeTriangleAvx2(Shader8 shader, const TriSetup& t, uint32_t id,
                                     const FrameMaterial& m, const ShadeEnv& env, int gx0, int gx1,
                                     int y0, int y1, int tileX0, int tileY0, const uint32_t* ids,
                                     uint32_t* color, const RowSpans* spans,
                                     const GouraudPlanes* planes, const LitColor* flat) {
  if (m.lightmap != nullptr && env.textures)
    return ShadeRows<Shader8::Gouraud, SurfaceKind::Baked>(t, id, m, gx0, gx1, y0, y1, tileX0,
                                                           tileY0, ids, color, spans, planes, flat);
  return shader == Shader8::Flat
             ? ShadeRows<Shader8::Flat, SurfaceKind::Textured>(
                   t, id, m, gx0, gx1, y0, y1, tileX0, tileY0, ids, color, spans, planes, flat)
             : ShadeRows<Shader8::Gouraud, SurfaceKind::Textured>(
                   t, id, m, gx0, gx1, y0, y1, tileX0, tileY0, ids, color, spans, planes, flat);
}

GIMBAL_AVX2 size_t DrawPlainAvx2(Shader8 shader, const TriSetup& t, int x0, int x1, int y0, int y1,
                                 int tileX0, int tileY0, float* depth, uint32_t* color,
                                 uint32_t* ids, const GouraudPlanes* planes, const LitColor* flat) {
  if (shader == Shader8::Flat)
    return ids != nullptr ? DrawPlain<Shader8::Flat, true>(t, x0, x1, y0, y1, tileX0, tileY0, depth,
                                                           color, ids, planes, flat)
                          : DrawPlain<Shader8::Flat, false>(t, x0, x1, y0, y1, tileX0, tileY0,
                                                            depth, color, ids, planes, flat);
  return ids != nullptr ? DrawPlain<Shader8::Gouraud, true>(t, x0, x1, y0, y1, tileX0, tileY0,
                                                            depth, color, ids, planes, flat)
                        : DrawPlain<Shader8::Gouraud, false>(t, x0, x1, y0, y1, tileX0, tileY0,
                                                             depth, color, ids, planes, flat);
}

}  // namespace gimbal::detail

#endif
