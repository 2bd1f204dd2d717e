// Direct3D 9 fixed-function lighting: ambient, diffuse, specular and emissive terms from
// directional, point and spot lights (../shared/REFERENCE.md restates the formulas). The
// rasterizer evaluates it per triangle (flat), per vertex (Gouraud) or per pixel (Phong), always
// in view space with the eye at the origin.
#pragma once

#include <span>
#include <vector>

#include "gimbal/math/color.hpp"
#include "gimbal/math/matrix4.hpp"
#include "gimbal/math/point3.hpp"
#include "gimbal/scene/scene.hpp"

namespace gimbal {

struct LightingOptions {
  // D3DRS_LOCALVIEWER: the halfway vector uses the direction from the point to the eye. Without
  // it the view direction is the constant camera axis toward the viewer, (0, 0, -1) in view
  // space (as OpenGL's non-local viewer).
  bool localViewer = true;
  bool specular = true;  // D3DRS_SPECULARENABLE
};

// The material colours at one point (D3DMATERIAL9, or vertex colours where they replace it).
struct SurfaceColors {
  color4 ambient, diffuse, specular, emissive;
  float power = 0.0f;
};

// The two colours a lit point carries, each summed and then clamped to [0, 1] as Direct3D does:
// `diffuse` = emissive + ambient + diffuse (its alpha is the material's diffuse alpha),
// `specular` = the specular sum. Texturing modulates `diffuse` and adds `specular` afterwards.
struct LitColor {
  color4 diffuse;
  color3 specular;
};

// A light prepared for evaluation in one space (view space in the renderer): unit direction,
// cone cosines and the range squared precomputed.
struct PreparedLight {
  LightType type = LightType::Directional;
  color3 diffuse, specular, ambient;
  point3 position;
  point3 toLight;  // directional lights: unit vector toward the light (-direction)
  point3 axis;     // spot lights: unit direction the light travels
  float rangeSquared = 0.0f;
  float attenuation0 = 1.0f, attenuation1 = 0.0f, attenuation2 = 0.0f;
  float cosHalfTheta = 1.0f, cosHalfPhi = 1.0f, falloff = 1.0f;
};

// Lights and the global ambient (D3DRS_AMBIENT) in the space lighting happens in.
struct LightRig {
  std::vector<PreparedLight> lights;
  color3 globalAmbient;
  LightingOptions options;

  // Takes world-space lights into the space of `view` (a rigid world-to-view matrix; positions by
  // the matrix, directions by its 3x3 part).
  static LightRig Prepare(std::span<const Light> worldLights, const color4& globalAmbient,
                          const matrix4& view, const LightingOptions& options = {});
  // The same in place, reusing this rig's storage (no allocation once it has held as many).
  void Set(std::span<const Light> worldLights, const color4& globalAmbient, const matrix4& view,
           const LightingOptions& options = {});
};

// Lights a point at `position` with unit normal `normal` (both in the rig's space, the eye at
// the origin). A zero normal gets no diffuse or specular light.
LitColor LightPoint(const LightRig& rig, const SurfaceColors& surface, const point3& position,
                    const point3& normal);

// Sums a lit colour with a texel (modulating the diffuse part) and saturates: the colour a pixel
// gets under D3D's default texture stage (MODULATE) with the specular added after texturing.
inline color4 Combine(const LitColor& lit, const color4& texel) {
  return color4(lit.diffuse.r * texel.r + lit.specular.r, lit.diffuse.g * texel.g + lit.specular.g,
                lit.diffuse.b * texel.b + lit.specular.b, lit.diffuse.a * texel.a)
      .Saturated();
}

}  // namespace gimbal
