// The eight-lane basics the AVX2 tile kernels share (raster_avx2.cpp, shade_avx2.cpp,
// plain_avx2.cpp, and the sampling in sample_avx2.hpp): the target attribute, lane masks, the
// eight-lane fragment (Fragment4's barycentrics and Fragment's texture constants across eight
// pixels of a row) and colours packed to bytes.
//
// The files that include this are compiled for the baseline ISA: only the functions marked
// GIMBAL_AVX2 use the wider instructions (so no inline function of a shared header is emitted
// with them), and the renderer calls the kernels only where the CPU has AVX2. No lambdas in
// them: a lambda does not inherit the target.
//
// These headers (this one, sample_avx2.hpp, shade_avx2.hpp and the models' model_*_avx2.hpp)
// serve those three files only, and keep what they define in an unnamed namespace: with internal
// linkage each kernel file inlines them as it did when all of them were one file. With external
// linkage GCC kept RowWindow and SampleLevel8 out of line, which took ctf_inyard's frame from 454
// to 507 million instructions. Everything is declared inline (or a template), so that a file does
// not warn of what it leaves unused; the out-of-line samplers (noinline) are then in the raster and
// the shade pass's files each.
#pragma once

#include <immintrin.h>

#include <cstdint>

#include "shaders.hpp"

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

}  // namespace
}  // namespace gimbal::detail

#endif
