// Phong shading: normal and position interpolated, lit at every pixel (LightPoint, the scalar
// reference lighting), with the mesh's vertex colours as the diffuse colour
// (FrameMaterial::vertexDiffuse). Nothing at the vertex or at setup (PerPixel); no SIMD form.
#pragma once

#include "model_per_pixel.hpp"
#include "shaders.hpp"

namespace gimbal::detail {

struct PhongModel : PerPixel {
  static color4 Shade(const Fragment& f, const ShadeEnv& env) {
    const FrameMaterial& m = *f.material;
    if (Baked(m, env.textures)) return Surface(f, env, LitColor{});
    SurfaceColors colors = m.colors;
    if (m.vertexDiffuse) colors.diffuse = f.Mix(&Varying::diffuse);
    const LitColor lit = LightPoint(*env.rig, colors, f.Mix(&Varying::position),
                                    f.Mix(&Varying::normal).Normalized());
    return Surface(f, env, lit);
  }
};

}  // namespace gimbal::detail
