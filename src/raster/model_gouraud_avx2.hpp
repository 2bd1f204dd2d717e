// GouraudModel's eight-lane forms (Form8, shade_avx2.hpp), which give GouraudModel::Shade's
// bytes: on a textured surface for the shade pass (shade_avx2.cpp), on a plain one for the plain
// triangles drawn in the raster pass (plain_avx2.cpp). The discipline of lanes_avx2.hpp holds:
// GIMBAL_AVX2 functions only, no lambdas.
#pragma once

#include <immintrin.h>

#include "lanes_avx2.hpp"
#include "model_gouraud.hpp"
#include "shade_avx2.hpp"

#if defined(__x86_64__)

namespace gimbal::detail {
namespace {

// GouraudModel::Channel across the lanes, from Gouraud's planes `g`, at their offsets dx and dy
// and their w.
GIMBAL_AVX2 inline __m256 GouraudAt8(const float (*g)[8], int lane, __m256 dx, __m256 dy,
                                     __m256 invW) {
  return _mm256_mul_ps(PlaneAt8(g[0][lane], g[1][lane], g[2][lane], dx, dy), invW);
}
GIMBAL_AVX2 inline __m256 GouraudAt8(const Fragment8& q, int lane) {
  return GouraudAt8(q.f.gouraud, lane, q.dx, q.dy, q.invW);
}

// GouraudModel::Shade across the lanes on a textured surface.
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

template <>
struct Form8<GouraudModel> {
  using Record = GouraudPlanes;
  static void Begin(Fragment& f, const GouraudPlanes* record) { GouraudModel::Begin(f, record); }
  GIMBAL_AVX2 static __m256i Shade(const Fragment8& q, int active) {
    return ShadeGouraud8(q, active);
  }
  // On a plain surface: the planes with each one's p[1] held across the lanes and its row sum
  // p[0] + p[2] dy taken once per row (Row). Each in its own variable, so that they stay in
  // registers.
  struct Plain {
    const GouraudPlanes* record;
    bool opaque, noSpecular;  // TriSetup's flags
    float w[3];               // the plane of 1/w (Fragment::Begin's)
    __m256 aw, ar, ag, ab;    // p[1] of w, r, g, b across the lanes
    __m256 rw, rr, rg, rb;    // and their row sums

    GIMBAL_AVX2 void Begin(const TriSetup& t) {
      Fragment::Plane(t, 1.0f, 1.0f, 1.0f, w);
      opaque = t.opaque;
      noSpecular = t.noSpecular;
      const float(*g)[8] = record->p;
      aw = _mm256_set1_ps(w[1]);
      ar = _mm256_set1_ps(g[1][0]);
      ag = _mm256_set1_ps(g[1][1]);
      ab = _mm256_set1_ps(g[1][2]);
    }
    GIMBAL_AVX2 void Row(__m256 dy) {
      const float(*g)[8] = record->p;
      rw = RowPlane(w[0], w[2], dy);
      rr = RowPlane(g[0][0], g[2][0], dy);
      rg = RowPlane(g[0][1], g[2][1], dy);
      rb = RowPlane(g[0][2], g[2][2], dy);
    }
    // ShadeGouraud8's bytes (PlaneAt8 in two steps), at offsets dx and dy after Row(dy).
    GIMBAL_AVX2 __attribute__((always_inline)) __m256i At(__m256 dx, __m256 dy) const {
      const __m256 invW =
          _mm256_div_ps(_mm256_set1_ps(1.0f), _mm256_add_ps(rw, _mm256_mul_ps(aw, dx)));
      __m256 r = _mm256_mul_ps(_mm256_add_ps(rr, _mm256_mul_ps(ar, dx)), invW);
      __m256 g = _mm256_mul_ps(_mm256_add_ps(rg, _mm256_mul_ps(ag, dx)), invW);
      __m256 b = _mm256_mul_ps(_mm256_add_ps(rb, _mm256_mul_ps(ab, dx)), invW);
      if (!noSpecular) {  // Surface8's diffuse + specular (+ 0 without one: the same bytes)
        r = _mm256_add_ps(r, GouraudAt8(record->p, 5, dx, dy, invW));
        g = _mm256_add_ps(g, GouraudAt8(record->p, 6, dx, dy, invW));
        b = _mm256_add_ps(b, GouraudAt8(record->p, 7, dx, dy, invW));
      }
      const __m256 alpha = opaque ? _mm256_set1_ps(1.0f) : GouraudAt8(record->p, 3, dx, dy, invW);
      return PackPixels8({r, g, b, alpha});
    }
  };
};

}  // namespace
}  // namespace gimbal::detail

#endif
