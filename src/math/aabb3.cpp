// aabb3 measures, ray slab test and transform.
#include "gimbal/math/aabb3.hpp"

#include <cmath>

namespace gimbal {

aabb3 aabb3::FromPoints(std::span<const point3> points) {
  aabb3 b;
  for (const point3& p : points) b.Expand(p);
  return b;
}

float aabb3::SurfaceArea() const {
  if (IsEmpty()) return 0.0f;
  const point3 e = Extent();
  return 2.0f * (e.x * e.y + e.y * e.z + e.z * e.x);
}

float aabb3::Volume() const {
  if (IsEmpty()) return 0.0f;
  const point3 e = Extent();
  return e.x * e.y * e.z;
}

int aabb3::LongestAxis() const {
  const point3 e = Extent();
  if (e.x >= e.y && e.x >= e.z) return 0;
  return e.y >= e.z ? 1 : 2;
}

std::optional<std::pair<float, float>> aabb3::IntersectRay(const ray3& r) const {
  if (IsEmpty()) return std::nullopt;  // its infinite slabs would not narrow the interval
  float t0 = r.tMin, t1 = r.tMax;
  for (int axis = 0; axis < 3; ++axis) {
    const float o = r.origin[axis], d = r.dir[axis];
    const float lo = min[axis], hi = max[axis];
    if (d == 0.0f) {
      if (o < lo || o > hi) return std::nullopt;
      continue;
    }
    const float inv = 1.0f / d;
    float tn = (lo - o) * inv, tf = (hi - o) * inv;
    if (tn > tf) std::swap(tn, tf);
    t0 = tn > t0 ? tn : t0;
    t1 = tf < t1 ? tf : t1;
    if (t0 > t1) return std::nullopt;
  }
  if (std::isnan(t0) || std::isnan(t1)) return std::nullopt;
  return std::make_pair(t0, t1);
}

aabb3 Transform(const aabb3& box, const matrix4& m) {
  if (box.IsEmpty()) return box;
  aabb3 out(m.GetLoc(), m.GetLoc());
  for (int j = 0; j < 3; ++j) {
    for (int i = 0; i < 3; ++i) {
      const float a = m(i, j) * box.min[i], b = m(i, j) * box.max[i];
      out.min[j] += a < b ? a : b;
      out.max[j] += a < b ? b : a;
    }
  }
  return out;
}

}  // namespace gimbal
