// ray3: origin, direction and the parameter range [tMin, tMax] that counts as a hit.
#pragma once

#include <limits>

#include "gimbal/math/point3.hpp"

namespace gimbal {

struct ray3 {
  point3 origin;
  point3 dir;  // need not be unit length; t is measured in multiples of it
  float tMin = 0.0f;
  float tMax = std::numeric_limits<float>::infinity();

  constexpr ray3() = default;
  constexpr ray3(const point3& o, const point3& d, float t0 = 0.0f,
                 float t1 = std::numeric_limits<float>::infinity())
      : origin(o), dir(d), tMin(t0), tMax(t1) {}

  constexpr point3 At(float t) const { return origin + dir * t; }
  constexpr bool InRange(float t) const { return t >= tMin && t <= tMax; }
};

}  // namespace gimbal
