// The shade pass eight pixels at a time with AVX2 (ShadeTileSimd's SSE2 loop, eight lanes): the
// pixels the visibility buffer gives a textured or lightmapped triangle, shaded across the
// lanes. Compiled for the baseline ISA, as lanes_avx2.hpp says: only GIMBAL_AVX2 functions use
// AVX2, no lambdas.
#include "tile_avx2.hpp"

#include <immintrin.h>

#include <algorithm>
#include <bit>
#include <cstdint>

#include "lanes_avx2.hpp"
#include "sample_avx2.hpp"
#include "shade_avx2.hpp"

#if defined(__x86_64__)

namespace gimbal::detail {
namespace {

// Surface4 of a lightmapped material (with textures on) for eight lanes, packed: not lit, so
// whatever the shader.
GIMBAL_AVX2 inline __m256i Lightmapped8(const Fragment8& q, int active) {
  const FrameMaterial& m = *q.f.material;
  const __m256i c =
      m.texture != nullptr ? SampleBytes8(q, *m.texture, 0, active) : _mm256_set1_epi32(-1);
  return ModulateTexels8(c, SampleBytes8(q, *m.lightmap, 1, active), m.emissiveBytes);
}

// What the shade pass's triangles are made of: a lightmapped material, or one with a diffuse
// texture (plain ones, with neither, DrawPlainAvx2 draws in the raster pass).
enum class SurfaceKind { Baked, Textured };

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

}  // namespace gimbal::detail

#endif
