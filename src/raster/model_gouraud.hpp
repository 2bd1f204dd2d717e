// Gouraud shading: the vertices lit in the vertex stage, their colours interpolated.
//   vertex    LightVertex: each vertex's lit diffuse and specular in its Varying (untextured,
//             their sum as the diffuse: the pixel is diffuse + specular);
//   setup     Record: the colour planes (MakeGouraudPlanes), made from the lit vertices of each
//             triangle piece, and its opaque and no-specular flags;
//   fragment  Channel: the planes at the pixel, through Surface. Shade is the reference; Shade4
//             (SSE2) and Form8<GouraudModel> (model_gouraud_avx2.hpp: the shade pass and plain
//             triangles) give its bytes.
// A material whose light is baked (Baked) is not lit, and its triangles get no planes.
#pragma once

#include <emmintrin.h>
#include <xmmintrin.h>

#include <cstddef>

#include "shade_sse2.hpp"
#include "shaders.hpp"
#include "streaming.hpp"

namespace gimbal::detail {

// The setup's half of Gouraud: the colour planes of triangle `t` from its vertices' lit colours,
// four channels at a time with Fragment::Plane's operations, and its opaque and no-specular
// flags. Interpolated as planes of c/w, a pixel's colour takes one product per channel, where
// mixing by the barycentrics took three.
inline void MakeGouraudPlanes(TriSetup& t, const Varying* const v[3], GouraudPlanes& g) {
  static_assert(sizeof(color4) == 16 && sizeof(color3) == 12 &&
                offsetof(Varying, specular) == offsetof(Varying, diffuse) + 16);
  // Per vertex: diffuse r, g, b, a, then from diffuse.a on: (a, specular r, g, b).
  auto at = [&](int k, size_t offset) {
    return _mm_loadu_ps(reinterpret_cast<const float*>(reinterpret_cast<const char*>(v[k]) +
                                                       offsetof(Varying, diffuse) + offset));
  };
  const __m128 d0 = at(0, 0), d1 = at(1, 0), d2 = at(2, 0);
  const __m128 s0 = at(0, 12), s1 = at(1, 12), s2 = at(2, 12);
  const __m128 one = _mm_set1_ps(1.0f), zero = _mm_setzero_ps();
  const int ones = _mm_movemask_ps(
      _mm_and_ps(_mm_and_ps(_mm_cmpeq_ps(d0, one), _mm_cmpeq_ps(d1, one)), _mm_cmpeq_ps(d2, one)));
  const int zeros = _mm_movemask_ps(_mm_and_ps(
      _mm_and_ps(_mm_cmpeq_ps(s0, zero), _mm_cmpeq_ps(s1, zero)), _mm_cmpeq_ps(s2, zero)));
  t.opaque = (ones & 8) != 0;
  t.noSpecular = (zeros & 0xE) == 0xE;
  const __m128 i0 = _mm_set1_ps(t.invW[0]), i1 = _mm_set1_ps(t.invW[1]),
               i2 = _mm_set1_ps(t.invW[2]);
  const __m128 a1 = _mm_set1_ps(t.bA[0]), a2 = _mm_set1_ps(t.bA[1]);
  const __m128 b1 = _mm_set1_ps(t.bB[0]), b2 = _mm_set1_ps(t.bB[1]);
  auto planes = [&](__m128 c0, __m128 c1, __m128 c2, int lane) {
    const __m128 q0 = _mm_mul_ps(c0, i0);
    const __m128 k1 = _mm_sub_ps(_mm_mul_ps(c1, i1), q0);
    const __m128 k2 = _mm_sub_ps(_mm_mul_ps(c2, i2), q0);
    _mm_store_ps(g.p[0] + lane, q0);
    _mm_store_ps(g.p[1] + lane, _mm_add_ps(_mm_mul_ps(a1, k1), _mm_mul_ps(a2, k2)));
    _mm_store_ps(g.p[2] + lane, _mm_add_ps(_mm_mul_ps(b1, k1), _mm_mul_ps(b2, k2)));
  };
  planes(d0, d1, d2, 0);
  planes(s0, s1, s2, 4);
}

struct GouraudModel {
  // At the vertex: the lit colours of vertex `v` (position and normal in view space, diffuse its
  // vertex colour or white) of material `m`; `vertexColours`: the mesh has them, and they are
  // the diffuse colour (D3DMCS_COLOR1, Direct3D's default).
  static constexpr bool kLitVertices = true;
  static void LightVertex(const LightRig& rig, const FrameMaterial& m, bool textures,
                          bool vertexColours, Varying& v) {
    if (Baked(m, textures)) return;
    SurfaceColors colors = m.colors;
    if (vertexColours) colors.diffuse = v.diffuse;
    const LitColor lit = LightPoint(rig, colors, v.position, v.normal);
    v.diffuse = lit.diffuse;
    v.specular = lit.specular;
    if (m.texture == nullptr || !textures) {
      // Untextured, the pixel is diffuse + specular: the sum interpolates as well as its
      // terms, and a triangle with no specular left skips that interpolation.
      v.diffuse = color4(v.diffuse.r + v.specular.r, v.diffuse.g + v.specular.g,
                         v.diffuse.b + v.specular.b, v.diffuse.a);
      v.specular = color3();
    }
  }

  // At setup: the planes of each triangle piece from its vertices `v` (streamed with
  // `streaming`, StoreChooser's), for the materials that are lit.
  using Face = NoFace;
  using Record = GouraudPlanes;
  static NoFace MakeFace(const LightRig&, const FrameMaterial&, bool, const Varying&,
                         const Varying&, const Varying&) {
    return {};
  }
  // Whether MakeRecord reads the vertices (the setup fetches them ahead: the vertex stage wrote
  // them on any core).
  static bool ReadsVertices(const FrameMaterial& m, bool textures) { return !Baked(m, textures); }
  static void MakeRecord(TriSetup& t, const Varying* const v[3], NoFace, const FrameMaterial& m,
                         bool textures, bool streaming, GouraudPlanes& out) {
    if (Baked(m, textures)) return;
    if (streaming) {
      GouraudPlanes g;
      MakeGouraudPlanes(t, v, g);
      StreamStore(&out, g);
    } else {
      MakeGouraudPlanes(t, v, out);  // in place: no copy
    }
  }
  static constexpr bool kPrefetchRecord = true;  // every pixel of the triangle reads its planes

  // At the fragment: the planes of the triangle (after Fragment::Begin), then channel `lane` of
  // its colour at the pixel (after Fragment::At).
  static void Begin(Fragment& f, const GouraudPlanes* record) {
    f.gouraud = record->p;
    f.opaque = f.tri->opaque;
    f.noSpecular = f.tri->noSpecular;
  }
  static float Channel(const Fragment& f, int lane) {
    const float(*g)[8] = f.gouraud;
    return Fragment::PlaneAt(g[0][lane], g[1][lane], g[2][lane], f.dx, f.dy) * f.invW;
  }
  static color4 Shade(const Fragment& f, const ShadeEnv& env) {
    LitColor lit;
    lit.diffuse = color4(Channel(f, 0), Channel(f, 1), Channel(f, 2), Channel(f, 3));
    lit.specular = color3(Channel(f, 5), Channel(f, 6), Channel(f, 7));
    return Surface(f, env, lit);
  }
  // Shade across four lanes.
  static constexpr bool kFourLanes = true;
  __attribute__((always_inline)) static __m128i Shade4(const Fragment4& q, const ShadeEnv& env,
                                                       int active) {
    auto at = [&](int lane) {  // Channel
      const float(*g)[8] = q.f.gouraud;
      return _mm_mul_ps(q.PlaneAt(g[0][lane], g[1][lane], g[2][lane]), q.invW);
    };
    const Color4x4 d{at(0), at(1), at(2), at(3)};
    const __m128 s[3] = {at(5), at(6), at(7)};
    return Surface4(q, env, d, s, active);
  }
  static constexpr bool kEightLanes = true;  // Form8<GouraudModel>
};

}  // namespace gimbal::detail
