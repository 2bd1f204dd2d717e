// Printing for the vector types.
#include <ostream>

#include "gimbal/math/point3.hpp"
#include "gimbal/math/point4.hpp"

namespace gimbal {

std::ostream& operator<<(std::ostream& os, const point3& p) {
  return os << "(" << p.x << ", " << p.y << ", " << p.z << ")";
}

std::ostream& operator<<(std::ostream& os, const point4& p) {
  return os << "(" << p.x << ", " << p.y << ", " << p.z << ", " << p.w << ")";
}

}  // namespace gimbal
