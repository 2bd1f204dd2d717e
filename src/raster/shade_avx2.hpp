// The shading models' eight-lane forms over a textured or plain surface (Surface4 and the
// Shade4 shaders of shade_sse2.hpp, eight lanes): the shade pass (shade_avx2.cpp) and the plain
// triangles drawn in the raster pass (plain_avx2.cpp) take them from here. The discipline of
// lanes_avx2.hpp holds: GIMBAL_AVX2 functions only, no lambdas.
#pragma once

#include <immintrin.h>

#include "lanes_avx2.hpp"
#include "sample_avx2.hpp"

#if defined(__x86_64__)

namespace gimbal::detail {
namespace {

// Surface4 of the other materials for eight lanes, packed: with the diffuse texture (out of
// line: the sampling dominates), or without (inline, so the untextured loop makes no calls).
GIMBAL_AVX2 inline __attribute__((noinline)) __m256i TexturedSurface8(const Fragment8& q,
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

}  // namespace
}  // namespace gimbal::detail

#endif
