// The normals view: the interpolated view-space normal as a colour, 0.5 + 0.5 n. Nothing at the
// vertex or at setup (PerPixel); no SIMD form.
#pragma once

#include "model_per_pixel.hpp"
#include "shaders.hpp"

namespace gimbal::detail {

struct NormalsModel : PerPixel {
  static color4 Shade(const Fragment& f, const ShadeEnv&) {
    const point3 n = f.Mix(&Varying::normal).Normalized();
    return color4(0.5f + 0.5f * n.x, 0.5f + 0.5f * n.y, 0.5f + 0.5f * n.z, 1.0f).Saturated();
  }
};

}  // namespace gimbal::detail
