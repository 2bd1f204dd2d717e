// The tile stage's shading, four pixels at a time with SSE2 (baseline x86-64, so no dispatch).
// The scalar ShadeTile is the reference: every operation here mirrors its float operations in
// the same order (SSE2 has no fused multiply-add), so the two give the same bytes; tests compare
// them. The models with a Shade4 (kFourLanes: flat, Gouraud, in their files) run across the
// lanes on Surface4 below; the others (Phong, depth, normals) run their Shade lane by lane.
#pragma once

#include <emmintrin.h>

#include <bit>
#include <cstdint>

#include "shaders.hpp"

namespace gimbal::detail {

// Four horizontally adjacent pixels of one triangle: barycentrics across the lanes.
struct Fragment4 {
  Fragment f;  // the per-triangle constants (Fragment::Begin)
  __m128 dx;
  float dy;
  __m128 b0, b1, b2, w, invW;

  // Fragment::PlaneAt across the lanes.
  __m128 PlaneAt(float p0, float p1, float p2) const {
    return _mm_add_ps(_mm_set1_ps(p0 + p2 * dy), _mm_mul_ps(_mm_set1_ps(p1), dx));
  }
  void At(int x, int y) {
    const TriSetup& t = *f.tri;
    const __m128 px = _mm_add_ps(_mm_set_ps(float(x + 3), float(x + 2), float(x + 1), float(x)),
                                 _mm_set1_ps(0.5f));
    dx = _mm_sub_ps(px, _mm_set1_ps(t.refX));
    dy = (float(y) + 0.5f) - t.refY;
    const __m128 l1 = _mm_add_ps(_mm_mul_ps(_mm_set1_ps(t.bA[0]), dx), _mm_set1_ps(t.bB[0] * dy));
    const __m128 l2 = _mm_add_ps(_mm_mul_ps(_mm_set1_ps(t.bA[1]), dx), _mm_set1_ps(t.bB[1] * dy));
    const __m128 q0 =
        _mm_mul_ps(_mm_sub_ps(_mm_sub_ps(_mm_set1_ps(1.0f), l1), l2), _mm_set1_ps(t.invW[0]));
    const __m128 q1 = _mm_mul_ps(l1, _mm_set1_ps(t.invW[1]));
    const __m128 q2 = _mm_mul_ps(l2, _mm_set1_ps(t.invW[2]));
    w = PlaneAt(f.wPlane[0], f.wPlane[1], f.wPlane[2]);
    invW = _mm_div_ps(_mm_set1_ps(1.0f), w);
    b0 = _mm_mul_ps(q0, invW);
    b1 = _mm_mul_ps(q1, invW);
    b2 = _mm_mul_ps(q2, invW);
  }
  // a0 * b0 + a1 * b1 + a2 * b2 across the lanes, as Fragment::Mix computes it.
  __m128 Mix(float a0, float a1, float a2) const {
    return _mm_add_ps(_mm_add_ps(_mm_mul_ps(_mm_set1_ps(a0), b0), _mm_mul_ps(_mm_set1_ps(a1), b1)),
                      _mm_mul_ps(_mm_set1_ps(a2), b2));
  }
  // The scalar fragment of one lane, for shaders without a Shade4.
  Fragment Lane(int i) const {
    alignas(16) float c0[4], c1[4], c2[4], ww[4], iw[4], d[4];
    _mm_store_ps(d, dx);
    _mm_store_ps(c0, b0);
    _mm_store_ps(c1, b1);
    _mm_store_ps(c2, b2);
    _mm_store_ps(ww, w);
    _mm_store_ps(iw, invW);
    Fragment g = f;
    g.dx = d[i];
    g.dy = dy;
    g.b[0] = c0[i];
    g.b[1] = c1[i];
    g.b[2] = c2[i];
    g.W = ww[i];
    g.invW = iw[i];
    return g;
  }
};

// Four colours, one channel per register.
struct Color4x4 {
  __m128 r, g, b, a;
};

inline __m128 Saturate4(__m128 v) {
  // max(NaN, 0) is 0 (the second operand), as Saturate maps NaN to 0.
  return _mm_min_ps(_mm_max_ps(v, _mm_setzero_ps()), _mm_set1_ps(1.0f));
}

inline __m128i PackPixels(const Color4x4& c) {
  const __m128 k = _mm_set1_ps(255.0f), h = _mm_set1_ps(0.5f);
  auto bytes = [&](__m128 v) {
    return _mm_cvttps_epi32(_mm_add_ps(_mm_mul_ps(Saturate4(v), k), h));
  };
  return _mm_or_si128(_mm_or_si128(bytes(c.r), _mm_slli_epi32(bytes(c.g), 8)),
                      _mm_or_si128(_mm_slli_epi32(bytes(c.b), 16), _mm_slli_epi32(bytes(c.a), 24)));
}

inline Color4x4 UnpackTexels(__m128i t) {
  const __m128i m = _mm_set1_epi32(0xFF);
  const __m128 k = _mm_set1_ps(1.0f / 255.0f);
  return {_mm_mul_ps(_mm_cvtepi32_ps(_mm_and_si128(t, m)), k),
          _mm_mul_ps(_mm_cvtepi32_ps(_mm_and_si128(_mm_srli_epi32(t, 8), m)), k),
          _mm_mul_ps(_mm_cvtepi32_ps(_mm_and_si128(_mm_srli_epi32(t, 16), m)), k),
          _mm_mul_ps(_mm_cvtepi32_ps(_mm_srli_epi32(t, 24)), k)};
}

// (a * (256 - f) + b * f) >> 8 per byte, two pixels per register in 16-bit lanes: the same
// arithmetic as LerpTexel (no sum exceeds 255 * 256).
inline __m128i Lerp16(__m128i a, __m128i b, __m128i f) {
  const __m128i g = _mm_sub_epi16(_mm_set1_epi16(256), f);
  return _mm_srli_epi16(_mm_add_epi16(_mm_mullo_epi16(a, g), _mm_mullo_epi16(b, f)), 8);
}

inline __m128i BilerpTexels(__m128i t00, __m128i t10, __m128i t01, __m128i t11, __m128i ax,
                            __m128i ay) {
  const __m128i z = _mm_setzero_si128();
  // Each lane's weight in all four 16-bit channels of its pixel.
  auto spread = [](__m128i f, bool high) {
    const __m128i p = _mm_packs_epi32(f, f);     // f0 f1 f2 f3 f0 f1 f2 f3
    const __m128i q = _mm_unpacklo_epi16(p, p);  // f0 f0 f1 f1 f2 f2 f3 f3
    return high ? _mm_unpackhi_epi32(q, q) : _mm_unpacklo_epi32(q, q);
  };
  __m128i out[2];
  for (int h = 0; h < 2; ++h) {
    auto half = [&](__m128i t) { return h ? _mm_unpackhi_epi8(t, z) : _mm_unpacklo_epi8(t, z); };
    const __m128i fx = spread(ax, h == 1), fy = spread(ay, h == 1);
    const __m128i top = Lerp16(half(t00), half(t10), fx);
    const __m128i bottom = Lerp16(half(t01), half(t11), fx);
    out[h] = Lerp16(top, bottom, fy);
  }
  return _mm_packus_epi16(out[0], out[1]);
}

// floor() across the lanes (FloorToInt).
inline __m128i Floor4(__m128 v) {
  const __m128i t = _mm_cvttps_epi32(v);
  return _mm_add_epi32(t, _mm_castps_si128(_mm_cmpgt_ps(_mm_cvtepi32_ps(t), v)));
}

// MipLevel across the lanes.
inline __m128i MipLevel4(__m128 rho2, int levels) {
  const __m128i bits = _mm_castps_si128(rho2);
  const __m128 exponent =
      _mm_cvtepi32_ps(_mm_sub_epi32(_mm_srli_epi32(bits, 23), _mm_set1_epi32(127)));
  const __m128 mantissa = _mm_mul_ps(_mm_cvtepi32_ps(_mm_and_si128(bits, _mm_set1_epi32(0x7FFFFF))),
                                     _mm_set1_ps(1.0f / 8388608.0f));
  const __m128 log2Rho2 = _mm_add_ps(exponent, mantissa);
  __m128i level =
      _mm_cvttps_epi32(_mm_add_ps(_mm_mul_ps(_mm_set1_ps(0.5f), log2Rho2), _mm_set1_ps(0.5f)));
  const __m128i top = _mm_set1_epi32(levels - 1);
  const __m128i over = _mm_cmpgt_epi32(level, top);
  level = _mm_or_si128(_mm_and_si128(over, top), _mm_andnot_si128(over, level));
  // rho^2 <= 2 (or NaN), or a single level: level 0.
  const __m128i magnified = _mm_castps_si128(_mm_cmpgt_ps(rho2, _mm_set1_ps(2.0f)));
  return levels > 1 ? _mm_and_si128(level, magnified) : _mm_setzero_si128();
}

// SampleTexel for four lanes; `active` lanes only (the others read texel 0 of level 0).
inline __m128i SampleTexel4(const Texture& tex, __m128 u, __m128 v, __m128 dudx, __m128 dvdx,
                            __m128 dudy, __m128 dvdy, int active) {
  const int levels = static_cast<int>(tex.levels.size());
  const __m128 w0 = _mm_set1_ps(float(tex.levels[0].width));
  const __m128 h0 = _mm_set1_ps(float(tex.levels[0].height));
  auto square = [](__m128 a) { return _mm_mul_ps(a, a); };
  const __m128 rx = _mm_add_ps(square(_mm_mul_ps(dudx, w0)), square(_mm_mul_ps(dvdx, h0)));
  const __m128 ry = _mm_add_ps(square(_mm_mul_ps(dudy, w0)), square(_mm_mul_ps(dvdy, h0)));
  // std::max(rx, ry) is rx < ry ? ry : rx; _mm_max_ps(ry, rx) returns rx when unordered.
  alignas(16) int32_t level[4];
  _mm_store_si128(reinterpret_cast<__m128i*>(level), MipLevel4(_mm_max_ps(ry, rx), levels));

  int first = 0;
  while (first < 3 && (active & (1 << first)) == 0) ++first;
  bool sameLevel = true;
  for (int i = 0; i < 4; ++i)
    if ((active & (1 << i)) != 0 && level[i] != level[first]) sameLevel = false;
  const Texture::Level& l0 = tex.levels[size_t(level[first])];
  const bool simdAddress = sameLevel && LaneAddressable(tex, l0);
  const __m128 limit = _mm_set1_ps(kTexelLimit), negLimit = _mm_set1_ps(-kTexelLimit);
  auto texelCoord = [&](__m128 c, float n) {
    const __m128 x = _mm_sub_ps(_mm_mul_ps(c, _mm_set1_ps(n)), _mm_set1_ps(0.5f));
    return Floor4(_mm_mul_ps(_mm_min_ps(_mm_max_ps(x, negLimit), limit), _mm_set1_ps(256.0f)));
  };
  if (simdAddress) {
    // The common case (one level for all lanes): addresses across the lanes, WrapCoord's
    // arithmetic.
    const __m128i fx = texelCoord(u, float(l0.width)), fy = texelCoord(v, float(l0.height));
    const __m128i mask8 = _mm_set1_epi32(0xFF), one = _mm_set1_epi32(1);
    const __m128i x0 = _mm_srai_epi32(fx, 8), y0 = _mm_srai_epi32(fy, 8);
    auto wrap = [&](__m128i i, WrapMode mode, int n) {
      const __m128i top = _mm_set1_epi32(n - 1);
      if (mode == WrapMode::Repeat) return _mm_and_si128(i, top);
      const __m128i low = _mm_cmpgt_epi32(_mm_setzero_si128(), i);  // i < 0
      i = _mm_andnot_si128(low, i);
      const __m128i high = _mm_cmpgt_epi32(i, top);
      return _mm_or_si128(_mm_and_si128(high, top), _mm_andnot_si128(high, i));
    };
    const __m128i xa = wrap(x0, tex.wrapU, l0.width);
    const __m128i xb = wrap(_mm_add_epi32(x0, one), tex.wrapU, l0.width);
    const __m128i shift = _mm_cvtsi32_si128(std::countr_zero(unsigned(l0.width)));
    const __m128i ya = _mm_sll_epi32(wrap(y0, tex.wrapV, l0.height), shift);
    const __m128i yb = _mm_sll_epi32(wrap(_mm_add_epi32(y0, one), tex.wrapV, l0.height), shift);
    alignas(16) int32_t i00[4], i10[4], i01[4], i11[4];
    _mm_store_si128(reinterpret_cast<__m128i*>(i00), _mm_add_epi32(ya, xa));
    _mm_store_si128(reinterpret_cast<__m128i*>(i10), _mm_add_epi32(ya, xb));
    _mm_store_si128(reinterpret_cast<__m128i*>(i01), _mm_add_epi32(yb, xa));
    _mm_store_si128(reinterpret_cast<__m128i*>(i11), _mm_add_epi32(yb, xb));
    // Gathered straight into registers (scalar stores then a vector load would stall on store
    // forwarding).
    const auto* tx = reinterpret_cast<const int*>(l0.texels.data());
    auto gather = [&](const int32_t* i) {
      return _mm_set_epi32(tx[i[3]], tx[i[2]], tx[i[1]], tx[i[0]]);
    };
    const __m128i weightX = _mm_and_si128(fx, mask8), weightY = _mm_and_si128(fy, mask8);
    return BilerpTexels(gather(i00), gather(i10), gather(i01), gather(i11), weightX, weightY);
  }
  // Lanes in different levels, or addressing that needs a division: lane by lane.
  alignas(16) float us[4], vs[4];
  _mm_store_ps(us, u);
  _mm_store_ps(vs, v);
  LaneQuads<4> q;
  FetchLanes(tex, level, us, vs, active, q);
  auto load = [](const auto* p) { return _mm_load_si128(reinterpret_cast<const __m128i*>(p)); };
  return BilerpTexels(load(q.t00), load(q.t10), load(q.t01), load(q.t11), load(q.ax), load(q.ay));
}

// Fragment::SampleBytes across the lanes.
inline __m128i SampleBytes4(const Fragment4& q, const Texture& tex, int set, int active) {
  const TriSetup& t = *q.f.tri;
  const uv2 &p0 = set == 0 ? t.V(0).uv0 : t.V(0).uv1, &p1 = set == 0 ? t.V(1).uv0 : t.V(1).uv1,
            &p2 = set == 0 ? t.V(2).uv0 : t.V(2).uv1;
  const __m128 u = q.Mix(p0.u, p1.u, p2.u), v = q.Mix(p0.v, p1.v, p2.v);
  const float* g = q.f.uvGrad[set];
  const __m128 wx = _mm_set1_ps(q.f.dWdx), wy = _mm_set1_ps(q.f.dWdy);
  auto d = [&](float gi, __m128 c, __m128 wd) {
    return _mm_mul_ps(_mm_sub_ps(_mm_set1_ps(gi), _mm_mul_ps(c, wd)), q.invW);
  };
  return SampleTexel4(tex, u, v, d(g[0], u, wx), d(g[2], v, wx), d(g[1], u, wy), d(g[3], v, wy),
                      active);
}

// ModulateTexels across the lanes.
inline __m128i ModulateTexels4(__m128i c, __m128i l, uint32_t emissive) {
  const __m128i z = _mm_setzero_si128(), half = _mm_set1_epi16(128);
  auto modulate = [&](__m128i a, __m128i b) {  // 16-bit channels; a * b + 128 < 2^16
    const __m128i x = _mm_add_epi16(_mm_mullo_epi16(a, b), half);
    return _mm_srli_epi16(_mm_add_epi16(x, _mm_srli_epi16(x, 8)), 8);
  };
  const __m128i m = _mm_packus_epi16(modulate(_mm_unpacklo_epi8(c, z), _mm_unpacklo_epi8(l, z)),
                                     modulate(_mm_unpackhi_epi8(c, z), _mm_unpackhi_epi8(l, z)));
  const __m128i alpha = _mm_set1_epi32(static_cast<int>(0xFF000000u));
  const __m128i lit = _mm_adds_epu8(m, _mm_set1_epi32(static_cast<int>(emissive)));
  return _mm_or_si128(_mm_andnot_si128(alpha, lit), _mm_and_si128(alpha, c));
}

// Surface() across the lanes, packed: `lit` holds the lit diffuse (r, g, b, a) and specular
// (r, g, b).
__attribute__((always_inline)) inline __m128i Surface4(const Fragment4& q, const ShadeEnv& env,
                                                       const Color4x4& diffuse,
                                                       const __m128 specular[3], int active) {
  const FrameMaterial& m = *q.f.material;
  if (m.lightmap != nullptr && env.textures) {
    const __m128i c =
        m.texture != nullptr ? SampleBytes4(q, *m.texture, 0, active) : _mm_set1_epi32(-1);
    return ModulateTexels4(c, SampleBytes4(q, *m.lightmap, 1, active), m.emissiveBytes);
  }
  if (m.texture != nullptr && env.textures) {
    const Color4x4 x = UnpackTexels(SampleBytes4(q, *m.texture, 0, active));
    return PackPixels({_mm_add_ps(_mm_mul_ps(diffuse.r, x.r), specular[0]),
                       _mm_add_ps(_mm_mul_ps(diffuse.g, x.g), specular[1]),
                       _mm_add_ps(_mm_mul_ps(diffuse.b, x.b), specular[2]),
                       _mm_mul_ps(diffuse.a, x.a)});
  }
  // Combine with a white texel: the multiplications by 1 are exact.
  return PackPixels({_mm_add_ps(diffuse.r, specular[0]), _mm_add_ps(diffuse.g, specular[1]),
                     _mm_add_ps(diffuse.b, specular[2]), diffuse.a});
}

}  // namespace gimbal::detail
