// FlatModel's eight-lane forms (Form8, shade_avx2.hpp), which give FlatModel::Shade's bytes: on
// a textured surface for the shade pass (shade_avx2.cpp), on a plain one for the plain triangles
// drawn in the raster pass (plain_avx2.cpp). The discipline of lanes_avx2.hpp holds: GIMBAL_AVX2
// functions only, no lambdas.
#pragma once

#include <immintrin.h>

#include "lanes_avx2.hpp"
#include "model_flat.hpp"
#include "shade_avx2.hpp"

#if defined(__x86_64__)

namespace gimbal::detail {
namespace {

// FlatModel::Shade across the lanes: its colour through Surface8.
template <bool kTextured>
GIMBAL_AVX2 inline __m256i ShadeFlat8(const Fragment8& q, int active) {
  const LitColor& lit = *q.f.flat;
  const Color8 d{_mm256_set1_ps(lit.diffuse.r), _mm256_set1_ps(lit.diffuse.g),
                 _mm256_set1_ps(lit.diffuse.b), _mm256_set1_ps(lit.diffuse.a)};
  const __m256 s[3] = {_mm256_set1_ps(lit.specular.r), _mm256_set1_ps(lit.specular.g),
                       _mm256_set1_ps(lit.specular.b)};
  return Surface8<kTextured>(q, d, s, active);
}

template <>
struct Form8<FlatModel> {
  using Record = LitColor;
  static void Begin(Fragment& f, const LitColor* record) { FlatModel::Begin(f, record); }
  GIMBAL_AVX2 static __m256i Shade(const Fragment8& q, int active) {
    return ShadeFlat8<true>(q, active);
  }
  // On a plain surface every pixel is one colour, packed once per triangle.
  struct Plain {
    const LitColor* record;
    __m256i flat;  // the packed colour

    GIMBAL_AVX2 void Begin(const TriSetup&) {
      Fragment8 q;
      q.f.flat = record;
      flat = ShadeFlat8<false>(q, 0xFF);
    }
    GIMBAL_AVX2 void Row(__m256) {}
    GIMBAL_AVX2 __attribute__((always_inline)) __m256i At(__m256, __m256) const { return flat; }
  };
};

}  // namespace
}  // namespace gimbal::detail

#endif
