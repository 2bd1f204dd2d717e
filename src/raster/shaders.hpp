// What every shading model's fragment shares. The tile stage finds, for every covered pixel, its
// triangle and perspective-correct barycentrics (a Fragment) and asks the frame's shading model
// for a colour. The models themselves are one file each (models.hpp lists them): what each needs
// at the vertex, at setup and at the fragment is written there once. Textures modulate the lit
// diffuse colour, then the specular is added (D3D's default stage), in Surface below; lightmapped
// materials (Quake III levels) show texture * lightmap: their light is baked.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>

#include "frame.hpp"
#include "gimbal/shade/image.hpp"
#include "gimbal/shade/lighting.hpp"
#include "gimbal/shade/texture_sampler.hpp"
#include "lane_sampler.hpp"

namespace gimbal::detail {

struct ShadeEnv {
  const LightRig* rig = nullptr;
  const FrameMaterial* materials = nullptr;  // indexed by TriSetup::material
  bool textures = true;
  float zNear = 0.1f, zFar = 1000.0f;
};

// One covered pixel of one triangle.
struct Fragment {
  const TriSetup* tri;
  const LitColor* flat;  // FlatModel's per-triangle state (its Begin): the triangle's colour
  const FrameMaterial* material;
  float dx, dy;      // the pixel centre's offset from vertex 0 (refX, refY)
  float b[3];        // perspective-correct barycentrics (sum 1, to rounding)
  float W;           // 1/w, from wPlane
  float invW;        // 1 / W: the pixel's w
  float wPlane[3];   // the plane of 1/w over the screen (Plane)
  float dWdx, dWdy;  // its screen gradients, as the texture footprints use them
  // GouraudModel's per-triangle state (its Begin): the colour planes (GouraudPlanes::p), flags.
  const float (*gouraud)[8];
  bool opaque;             // every vertex's diffuse alpha is 1
  bool noSpecular;         // no vertex has a specular colour (its planes are 0)
  float dLdx[3], dLdy[3];  // gradients of the screen-space barycentrics
  float uvGrad[2][4];      // per UV set: d(u/w)/dx, d(u/w)/dy, d(v/w)/dx, d(v/w)/dy
  // Per UV set: its texture (set 0: the diffuse one, set 1: the lightmap) is magnified at every
  // pixel of the triangle, so every lookup uses level 0 (FindLevelZero; false until then).
  bool levelZero[2];
  // Per UV set, with levelZero: under 1/8 of a texel per pixel everywhere (FindLevelZero's
  // bound), so that eight neighbouring pixels mostly share one texel cell.
  bool fine[2];

  // The plane over the screen of c/w, for a value c0, c1, c2 at the vertices: affine there, as
  // 1/w is. Relative to vertex 0, and evaluated by PlaneAt in one order everywhere.
  static void Plane(const TriSetup& t, float c0, float c1, float c2, float p[3]) {
    const float q0 = c0 * t.invW[0], k1 = c1 * t.invW[1] - q0, k2 = c2 * t.invW[2] - q0;
    p[0] = q0;
    p[1] = t.bA[0] * k1 + t.bA[1] * k2;
    p[2] = t.bB[0] * k1 + t.bB[1] * k2;
  }
  // The plane (p0, p1, p2) at offset (dx, dy) from vertex 0. The SIMD forms compute
  // p0 + p2 dy once per row, then add p1 dx across the lanes.
  static float PlaneAt(float p0, float p1, float p2, float dx, float dy) {
    return (p0 + p2 * dy) + p1 * dx;
  }

  // The per-triangle constants, when the tile loop moves to another triangle.
  void Begin(const TriSetup& t, const FrameMaterial& m) {
    tri = &t;
    material = &m;
    levelZero[0] = levelZero[1] = false;
    fine[0] = fine[1] = false;
    Plane(t, 1.0f, 1.0f, 1.0f, wPlane);
    if (m.texture == nullptr && m.lightmap == nullptr) return;  // the rest is for textures
    dLdx[1] = t.bA[0];
    dLdx[2] = t.bA[1];
    dLdx[0] = -(t.bA[0] + t.bA[1]);
    dLdy[1] = t.bB[0];
    dLdy[2] = t.bB[1];
    dLdy[0] = -(t.bB[0] + t.bB[1]);
    dWdx = dLdx[0] * t.invW[0] + dLdx[1] * t.invW[1] + dLdx[2] * t.invW[2];
    dWdy = dLdy[0] * t.invW[0] + dLdy[1] * t.invW[1] + dLdy[2] * t.invW[2];
    for (int set = 0; set < 2; ++set) {
      float* g = uvGrad[set];
      g[0] = g[1] = g[2] = g[3] = 0.0f;
      for (int i = 0; i < 3; ++i) {
        const uv2& uv = set == 0 ? t.V(i).uv0 : t.V(i).uv1;
        const float qx = dLdx[i] * t.invW[i], qy = dLdy[i] * t.invW[i];
        g[0] += qx * uv.u;
        g[1] += qy * uv.u;
        g[2] += qx * uv.v;
        g[3] += qy * uv.v;
      }
    }
  }
  // Sets levelZero from a conservative bound of the footprint over the triangle's pixels whose
  // centres lie in [x0, x1] x [y0, y1] (after Begin; the SIMD paths use it to skip per-pixel mip
  // selection, and pass a tile's part of the triangle: nearer the eye than the rest, it is
  // more often magnified).
  void FindLevelZero(float x0, float y0, float x1, float y1) {
    if (material->texture == nullptr && material->lightmap == nullptr) return;
    const TriSetup& t = *tri;
    // W = 1/w is affine on the screen: its least over the rectangle is at a corner.
    auto wAt = [&](float x, float y) {
      return t.invW[0] + dWdx * (x - t.refX) + dWdy * (y - t.refY);
    };
    const float rectMinInvW = std::min({wAt(x0, y0), wAt(x1, y0), wAt(x0, y1), wAt(x1, y1)});
    for (int set = 0; set < 2; ++set) {
      const Texture* tex = set == 0 ? material->texture : material->lightmap;
      if (tex == nullptr) continue;
      float maxU = 0.0f, maxV = 0.0f, minInvW = t.invW[0];
      for (int i = 0; i < 3; ++i) {
        const uv2& uv = set == 0 ? t.V(i).uv0 : t.V(i).uv1;
        maxU = std::max(maxU, std::fabs(uv.u));
        maxV = std::max(maxV, std::fabs(uv.v));
        minInvW = std::min(minInvW, t.invW[i]);
      }
      minInvW = std::max(minInvW, rectMinInvW);  // both bound W from below on those pixels
      if (!(minInvW > 0.0f)) continue;
      const float* g = uvGrad[set];
      // Inside the triangle u and v lie within their vertices' ranges and w = 1/W within theirs,
      // so |du/dx| = |d(u/w)/dx - u dW/dx| w <= (|d(u/w)/dx| + max|u| |dW/dx|) max w, and
      // likewise for the others. With 2% to spare for rounding, rho^2 <= 2 everywhere means
      // MipLevel gives level 0 at every pixel.
      const float maxW = 1.0f / minInvW;
      auto bound = [&](float grad, float maxC, float dW) {
        return (std::fabs(grad) + maxC * std::fabs(dW)) * maxW;
      };
      const float w0 = float(tex->levels[0].width), h0 = float(tex->levels[0].height);
      const float ux = bound(g[0], maxU, dWdx) * w0, vx = bound(g[2], maxV, dWdx) * h0;
      const float uy = bound(g[1], maxU, dWdy) * w0, vy = bound(g[3], maxV, dWdy) * h0;
      const float rho2 = std::max(ux * ux + vx * vx, uy * uy + vy * vy);
      levelZero[set] = tex->levels.size() == 1 || rho2 * 1.02f <= 2.0f;
      fine[set] = rho2 * 1.02f <= 1.0f / 64.0f;
    }
  }
  // Perspective-correct barycentrics at the pixel centre (x + 1/2, y + 1/2).
  void At(int x, int y) {
    const TriSetup& t = *tri;
    dx = (float(x) + 0.5f) - t.refX;
    dy = (float(y) + 0.5f) - t.refY;
    const float l1 = t.bA[0] * dx + t.bB[0] * dy, l2 = t.bA[1] * dx + t.bB[1] * dy;
    const float q0 = (1.0f - l1 - l2) * t.invW[0], q1 = l1 * t.invW[1], q2 = l2 * t.invW[2];
    W = PlaneAt(wPlane[0], wPlane[1], wPlane[2], dx, dy);
    invW = 1.0f / W;
    b[0] = q0 * invW;
    b[1] = q1 * invW;
    b[2] = q2 * invW;
  }

  template <class T>
  T Mix(T Varying::*field) const {
    return tri->V(0).*field * b[0] + tri->V(1).*field * b[1] + tri->V(2).*field * b[2];
  }
  uv2 MixUv(uv2 Varying::*field) const {
    const uv2 &p = tri->V(0).*field, &q = tri->V(1).*field, &r = tri->V(2).*field;
    return {p.u * b[0] + q.u * b[1] + r.u * b[2], p.v * b[0] + q.v * b[1] + r.v * b[2]};
  }
  // A texture lookup with the uv footprint derived analytically from the triangle's planes:
  // d(u)/dx = (d(u/w)/dx - u * d(1/w)/dx) / (1/w). The filtered texel's bytes, or as a colour.
  uint32_t SampleBytes(const Texture& tex, int set) const {
    const uv2 uv = MixUv(set == 0 ? &Varying::uv0 : &Varying::uv1);
    const float* g = uvGrad[set];
    const float inv = invW;
    return SampleTexel(tex, uv.u, uv.v, (g[0] - uv.u * dWdx) * inv, (g[2] - uv.v * dWdx) * inv,
                       (g[1] - uv.u * dWdy) * inv, (g[3] - uv.v * dWdy) * inv);
  }
  color4 Sample(const Texture& tex, int set) const {
    return Image::UnpackRgba8(SampleBytes(tex, set));
  }
};

// A shading model's setup types when it has nothing to take from a triangle before clipping
// (Face) or to keep beside its TriSetup (Record).
struct NoFace {};
struct NoRecord {};

// Whether a material's light is baked into its lightmap, so that no model lights it.
inline bool Baked(const FrameMaterial& m, bool textures) {
  return m.lightmap != nullptr && textures;
}

// The colour of a lit fragment after texturing.
__attribute__((always_inline)) inline color4 Surface(const Fragment& f, const ShadeEnv& env,
                                                     const LitColor& lit) {
  const FrameMaterial& m = *f.material;
  if (Baked(m, env.textures)) {
    // In bytes (ModulateTexels); PackRgba8(UnpackRgba8(b)) gives b back.
    const uint32_t c = m.texture != nullptr ? f.SampleBytes(*m.texture, 0) : 0xFFFFFFFFu;
    return Image::UnpackRgba8(ModulateTexels(c, f.SampleBytes(*m.lightmap, 1), m.emissiveBytes));
  }
  if (m.texture != nullptr && env.textures) return Combine(lit, f.Sample(*m.texture, 0));
  return Combine(lit, color4::White);
}

}  // namespace gimbal::detail
