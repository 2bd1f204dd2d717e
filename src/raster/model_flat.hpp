// Flat shading: one colour per triangle, lit once at setup with the face normal at the centroid.
//   vertex    nothing lit (the vertex stage copies);
//   setup     Face: the colour of the whole triangle, before clipping, which every piece keeps
//             as its Record;
//   fragment  that colour through Surface. Shade is the reference; Shade4 (SSE2) and
//             Form8<FlatModel> (model_flat_avx2.hpp: the shade pass and plain triangles) give
//             its bytes.
#pragma once

#include <emmintrin.h>

#include "shade_sse2.hpp"
#include "shaders.hpp"

namespace gimbal::detail {

struct FlatModel {
  // At the vertex.
  static constexpr bool kLitVertices = false;

  // At setup.
  using Face = LitColor;
  using Record = LitColor;
  // The triangle (a, b, c) lit at its centroid with its face normal; with the mesh's vertex
  // colours (`vertexColours`), their mean is the diffuse colour.
  static LitColor MakeFace(const LightRig& rig, const FrameMaterial& m, bool vertexColours,
                           const Varying& a, const Varying& b, const Varying& c) {
    SurfaceColors colors = m.colors;
    if (vertexColours) colors.diffuse = (a.diffuse + b.diffuse + c.diffuse) * (1.0f / 3.0f);
    const point3 normal = ((b.position - a.position) ^ (c.position - a.position)).Normalized();
    return LightPoint(rig, colors, (a.position + b.position + c.position) * (1.0f / 3.0f), normal);
  }
  static bool ReadsVertices(const FrameMaterial&, bool) { return false; }
  static void MakeRecord(TriSetup&, const Varying* const[3], const LitColor& face,
                         const FrameMaterial&, bool, bool, LitColor& out) {
    out = face;
  }
  static constexpr bool kPrefetchRecord = false;  // read only where a plain triangle is drawn

  // At the fragment.
  static void Begin(Fragment& f, const LitColor* record) { f.flat = record; }
  static color4 Shade(const Fragment& f, const ShadeEnv& env) { return Surface(f, env, *f.flat); }
  // Shade across four lanes.
  static constexpr bool kFourLanes = true;
  __attribute__((always_inline)) static __m128i Shade4(const Fragment4& q, const ShadeEnv& env,
                                                       int active) {
    const LitColor& lit = *q.f.flat;
    const Color4x4 d{_mm_set1_ps(lit.diffuse.r), _mm_set1_ps(lit.diffuse.g),
                     _mm_set1_ps(lit.diffuse.b), _mm_set1_ps(lit.diffuse.a)};
    const __m128 s[3] = {_mm_set1_ps(lit.specular.r), _mm_set1_ps(lit.specular.g),
                         _mm_set1_ps(lit.specular.b)};
    return Surface4(q, env, d, s, active);
  }
  static constexpr bool kEightLanes = true;  // Form8<FlatModel>
};

}  // namespace gimbal::detail
