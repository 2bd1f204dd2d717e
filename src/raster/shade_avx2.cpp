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
#include "model_flat_avx2.hpp"
#include "model_gouraud_avx2.hpp"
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

// The lightmapped materials' form (with textures on): Lightmapped8 whatever the model, which
// keeps nothing per triangle for them.
struct BakedForm8 {
  using Record = void;
  static void Begin(Fragment&, const void*) {}
  GIMBAL_AVX2 static __m256i Shade(const Fragment8& q, int active) {
    return Lightmapped8(q, active);
  }
};

// ShadeTriangleAvx2's loop for one form (Form8<Model> or BakedForm8), with its record.
template <class Form>
GIMBAL_AVX2 size_t ShadeRows(const TriSetup& t, uint32_t id, const FrameMaterial& m, int gx0,
                             int gx1, int y0, int y1, int tileX0, int tileY0, const uint32_t* ids,
                             uint32_t* color, const RowSpans* spans,
                             const typename Form::Record* record) {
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
        Form::Begin(q.f, record);
        begun = true;
      }
      At(q, tileX0 + gx, y);
      const __m256i packed = Form::Shade(q, active);
      auto* dst = reinterpret_cast<__m256i*>(color + row + size_t(gx));
      _mm256_storeu_si256(dst, _mm256_blendv_epi8(_mm256_loadu_si256(dst), packed, hit));
      shaded += size_t(std::popcount(unsigned(active)));
    }
  }
  return shaded;
}

}  // namespace

GIMBAL_AVX2 size_t ShadeTriangleAvx2(FlatModel, const TriSetup& t, uint32_t id,
                                     const FrameMaterial& m, const ShadeEnv& env, int gx0, int gx1,
                                     int y0, int y1, int tileX0, int tileY0, const uint32_t* ids,
                                     uint32_t* color, const RowSpans* spans, const LitColor* flat) {
  if (Baked(m, env.textures))
    return ShadeRows<BakedForm8>(t, id, m, gx0, gx1, y0, y1, tileX0, tileY0, ids, color, spans,
                                 nullptr);
  return ShadeRows<Form8<FlatModel>>(t, id, m, gx0, gx1, y0, y1, tileX0, tileY0, ids, color, spans,
                                     flat);
}

GIMBAL_AVX2 size_t ShadeTriangleAvx2(GouraudModel, const TriSetup& t, uint32_t id,
                                     const FrameMaterial& m, const ShadeEnv& env, int gx0, int gx1,
                                     int y0, int y1, int tileX0, int tileY0, const uint32_t* ids,
                                     uint32_t* color, const RowSpans* spans,
                                     const GouraudPlanes* planes) {
  if (Baked(m, env.textures))
    return ShadeRows<BakedForm8>(t, id, m, gx0, gx1, y0, y1, tileX0, tileY0, ids, color, spans,
                                 nullptr);
  return ShadeRows<Form8<GouraudModel>>(t, id, m, gx0, gx1, y0, y1, tileX0, tileY0, ids, color,
                                        spans, planes);
}

}  // namespace gimbal::detail

#endif
