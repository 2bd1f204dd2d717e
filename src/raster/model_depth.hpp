// The depth view: grey by view-space depth, white at the near plane to black at the far one on a
// log scale. Nothing at the vertex or at setup (PerPixel); no SIMD form.
#pragma once

#include <algorithm>
#include <cmath>

#include "model_per_pixel.hpp"
#include "shaders.hpp"

namespace gimbal::detail {

struct DepthModel : PerPixel {
  static color4 Shade(const Fragment& f, const ShadeEnv& env) {
    const float z = f.Mix(&Varying::position).z;
    const float t = std::log(std::max(z, env.zNear) / env.zNear) / std::log(env.zFar / env.zNear);
    const float g = std::clamp(1.0f - t, 0.0f, 1.0f);
    return {g, g, g, 1.0f};
  }
};

}  // namespace gimbal::detail
