// Private to math: the ray queries' shared rule for what a hit record can hold.
#pragma once

#include <cmath>
#include <optional>

namespace gimbal::detail {

// t when a record can hold it: a crossing beyond float's range (from a tiny direction) is no hit.
inline std::optional<float> FiniteT(std::optional<float> t) {
  return t && std::isfinite(*t) ? t : std::nullopt;
}

}  // namespace gimbal::detail
