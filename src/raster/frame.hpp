// The renderer's per-frame records, shared by its stages and the shader strategies.
#pragma once

#include <cstdint>

#include "gimbal/math/color.hpp"
#include "gimbal/math/point3.hpp"
#include "gimbal/raster/lighting.hpp"
#include "gimbal/scene/scene.hpp"

namespace gimbal::detail {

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
  bool vertexDiffuse = false;         // D3DMCS_COLOR1: the mesh's vertex colours are Cd
  bool alphaTest = false;             // the diffuse texture's alpha decides coverage
};

// A triangle ready for the tiles: fixed-point screen vertices (8 sub-pixel bits) with edge
// functions positive inside, and float planes over pixel centres for depth and the screen-space
// barycentrics of vertices 1 and 2.
struct TriSetup {
  int64_t c[3];        // edge constants (top-left bias folded in)
  int32_t a[3], b[3];  // edge gradients: e = a * sx + b * sy + c at fixed-point sample (sx, sy)
  int32_t minX, minY, maxX, maxY;  // covered pixel range, inclusive
  // Planes over pixel centres (x, y), relative to vertex 0 at (refX, refY) for precision:
  // depth = z0 + zA * (x - refX) + zB * (y - refY); the screen-space barycentric of vertex k
  // (k = 1, 2) = bA[k - 1] * (x - refX) + bB[k - 1] * (y - refY).
  float refX, refY;
  float z0, zA, zB;
  float bA[2], bB[2];
  float invW[3];
  const Varying* v[3];
  uint32_t vIndex[3];  // before pointers are resolved: high bit = the chunk's clipped vertices
  int32_t material;
  bool small;     // extents under 64 pixels: edge functions over its box fit in int32
  LitColor flat;  // flat shading: the triangle's colour
};

}  // namespace gimbal::detail
