// Printing for the vector types.
#include <cmath>
#include <ostream>

#include "gimbal/math/point3.hpp"
#include "gimbal/math/point4.hpp"

namespace gimbal {

point3& point3::NormalizeRescaled() {
  const float mx = std::fmax(std::fabs(x), std::fmax(std::fabs(y), std::fabs(z)));
  // Zero, NaN or infinite: unchanged (fmax skips NaN, so test the squared length for it).
  if (!(mx > 0.0f) || !std::isfinite(mx) || std::isnan(MagSquared())) return *this;
  *this *= 1.0f / mx;  // largest component now +-1: the square is in range
  *this *= 1.0f / std::sqrt(MagSquared());
  return *this;
}

std::ostream& operator<<(std::ostream& os, const point3& p) {
  return os << "(" << p.x << ", " << p.y << ", " << p.z << ")";
}

std::ostream& operator<<(std::ostream& os, const point4& p) {
  return os << "(" << p.x << ", " << p.y << ", " << p.z << ", " << p.w << ")";
}

}  // namespace gimbal
