// The renderer's per-frame records, shared by its stages and the shader strategies.
#pragma once

#include <algorithm>
#include <cstdint>

#include "gimbal/math/color.hpp"
#include "gimbal/math/point3.hpp"
#include "gimbal/scene/scene.hpp"
#include "gimbal/shade/lighting.hpp"

namespace gimbal::detail {

inline constexpr int kTileShift = 6;
inline constexpr int kTileSize = 1 << kTileShift;  // 64 x 64 pixel tiles
inline constexpr int kSubPixelBits = 8;            // fixed-point screen coordinates
inline constexpr int kSubPixel = 1 << kSubPixelBits;
inline constexpr uint32_t kNoTriangle = 0xFFFFFFFFu;  // a tile's visibility buffer: no triangle

// Everything a vertex carries past the vertex stage (view space, the eye at the origin).
struct Varying {
  point3 position;
  point3 normal;
  uv2 uv0, uv1;
  color4 diffuse{1.0f, 1.0f, 1.0f, 1.0f};  // Gouraud: lit; otherwise the vertex colour or white
  color3 specular;                         // Gouraud: lit specular
};

// A material as the shaders use it.
struct FrameMaterial {
  SurfaceColors colors;
  const Texture* texture = nullptr;   // diffuse, with uv0
  const Texture* lightmap = nullptr;  // with uv1; such materials are not lit (baked light)
  bool vertexDiffuse = false;  // D3DMCS_COLOR1: the mesh's vertex colours are Cd (Phong reads it)
  bool alphaTest = false;      // the diffuse texture's alpha decides coverage
  bool plain = false;          // no texture or lightmap in use: nothing to sample, only lit colours
  uint32_t emissiveBytes = 0;  // lightmapped: the emissive colour as bytes (alpha 0)
  BlendMode blend = BlendMode::Opaque;  // not Opaque: drawn in the blend pass (BlendTile)
  bool twoSided = false;                // never culled
  // Material::skyFaces, when all six are usable: the tiles' sky pass draws the cube instead.
  const Texture* skyFaces[6] = {nullptr, nullptr, nullptr, nullptr, nullptr, nullptr};
  bool skyCube = false;
};

// A blended surface's colour `s` over the pixel `d` (bytes R, G, B, A), by Material's BlendMode
// formula per colour channel, in float, then rounded as Image::PackRgba8 does; the pixel keeps
// its alpha.
inline uint32_t BlendPixel(BlendMode mode, const color4& s, uint32_t d) {
  float out[3];
  const float src[3] = {s.r, s.g, s.b};
  for (int k = 0; k < 3; ++k) {
    const float dst = float((d >> (8 * k)) & 0xFFu) * (1.0f / 255.0f);
    switch (mode) {
      case BlendMode::Add:
        out[k] = src[k] + dst;
        break;
      case BlendMode::Multiply:
        out[k] = src[k] * dst;
        break;
      case BlendMode::Alpha:
        out[k] = src[k] * s.a + dst * (1.0f - s.a);
        break;
      case BlendMode::Opaque:
        out[k] = src[k];
        break;
    }
  }
  auto byte = [](float v) { return uint32_t(std::clamp(v, 0.0f, 1.0f) * 255.0f + 0.5f); };
  return byte(out[0]) | (byte(out[1]) << 8) | (byte(out[2]) << 16) | (d & 0xFF000000u);
}

// A triangle ready for the tiles: fixed-point screen vertices (8 sub-pixel bits) with edge
// functions positive inside, and float planes over pixel centres for depth and the screen-space
// barycentrics of vertices 1 and 2. Two cache lines: the setup writes one per triangle and the
// tiles read it back, on other cores (the shading model's record lives beside, in Chunk::records).
struct alignas(64) TriSetup {
  int64_t c[3];        // edge constants (top-left bias folded in)
  int32_t a[3], b[3];  // edge gradients: e = a * sx + b * sy + c at fixed-point sample (sx, sy)
  int16_t minX, minY, maxX, maxY;  // covered pixel range, inclusive (sides up to kMaxSide)
  // Planes over pixel centres (x, y), relative to vertex 0 at (refX, refY) for precision:
  // depth = z0 + zA * (x - refX) + zB * (y - refY); the screen-space barycentric of vertex k
  // (k = 1, 2) = bA[k - 1] * (x - refX) + bB[k - 1] * (y - refY).
  float refX, refY;
  float z0, zA, zB;
  float bA[2], bB[2];
  float invW[3];
  // The vertices: v0, and the others at v0 + dv[0] and v0 + dv[1] in the same array.
  const Varying* v0;
  int32_t dv[2];
  int32_t material;
  bool small;  // extents under 64 pixels: edge functions over its box fit in int32
  // Gouraud (MakeGouraudPlanes): every vertex's diffuse alpha is 1; no vertex has a specular
  // colour (its planes are 0).
  bool opaque, noSpecular;
  const Varying& V(int k) const { return k == 0 ? *v0 : v0[dv[k - 1]]; }
};
static_assert(sizeof(TriSetup) == 128);

// Gouraud's colour planes of one triangle (Fragment::Plane's p[0], p[1], p[2] as rows): diffuse
// r, g, b, a in lanes 0 to 3 and specular r, g, b in lanes 5 to 7 (lane 4 repeats alpha). The
// setup makes them beside the triangle's TriSetup, so that the tiles read no vertex.
struct alignas(32) GouraudPlanes {
  float p[3][8];
};

inline int64_t FloorDiv(int64_t n, int64_t d) {  // d > 0
  const int64_t q = n / d;
  return (n % d != 0 && n < 0) ? q - 1 : q;
}

// The pixels of row y in [x0, x1] where all three edge functions of `t` are >= 0 form one span,
// [lo, hi]: found exactly by solving each edge for x. False when it is empty.
inline bool SpanOfRow(const TriSetup& t, int y, int x0, int x1, int& lo, int& hi) {
  const int64_t sy = int64_t(y) * kSubPixel + kSubPixel / 2;
  int64_t l = x0, h = x1;
  for (int k = 0; k < 3 && l <= h; ++k) {
    // e(x) = 256 a x + K at pixel x.
    const int64_t a = t.a[k], K = a * (kSubPixel / 2) + int64_t(t.b[k]) * sy + t.c[k];
    if (a > 0) {
      l = std::max(l, -FloorDiv(K, a * kSubPixel));
    } else if (a < 0) {
      h = std::min(h, FloorDiv(K, -a * kSubPixel));
    } else if (K < 0) {
      h = l - 1;
    }
  }
  lo = static_cast<int>(l);
  hi = static_cast<int>(h);
  return l <= h;
}

}  // namespace gimbal::detail
