// The eight-lane surface (Surface4 of shade_sse2.hpp, eight lanes) and the shape of a shading
// model's eight-lane forms (Form8), which the shade pass (shade_avx2.cpp) and the plain triangles
// drawn in the raster pass (plain_avx2.cpp) take from the models' files. The discipline of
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

// A shading model's eight-lane forms (model_flat_avx2.hpp, model_gouraud_avx2.hpp), for the
// models with kEightLanes:
//   Record         the model's;
//   Begin(f, r)    the model's Begin;
//   Shade(q, a)    its Shade on a textured surface for the lanes `a` of q (after At), packed;
//   Plain          its Shade on a plain surface (FrameMaterial::plain) for the plain kernels:
//                  `record`, then Begin(t) once per triangle, Row(dy) once per row and At(dx, dy)
//                  for eight pixels, packed.
template <class Model>
struct Form8;

}  // namespace
}  // namespace gimbal::detail

#endif
