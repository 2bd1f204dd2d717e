// aabb3: axis-aligned bounding box. The default box is empty (min = +inf, max = -inf), so
// expanding it by the first point gives that point.
#pragma once

#include <limits>
#include <optional>
#include <span>
#include <utility>

#include "gimbal/math/hit3.hpp"
#include "gimbal/math/matrix4.hpp"
#include "gimbal/math/point3.hpp"
#include "gimbal/math/ray3.hpp"

namespace gimbal {

struct aabb3 {
  static constexpr float kInf = std::numeric_limits<float>::infinity();
  point3 min{kInf, kInf, kInf};
  point3 max{-kInf, -kInf, -kInf};

  constexpr aabb3() = default;
  constexpr aabb3(const point3& lo, const point3& hi) : min(lo), max(hi) {}
  static aabb3 FromPoints(std::span<const point3> points);

  constexpr bool IsEmpty() const { return min.x > max.x || min.y > max.y || min.z > max.z; }
  constexpr aabb3& Expand(const point3& p) {
    min = Min(min, p);
    max = Max(max, p);
    return *this;
  }
  constexpr aabb3& Expand(const aabb3& b) {
    min = Min(min, b.min);
    max = Max(max, b.max);
    return *this;
  }

  constexpr point3 Center() const { return (min + max) * 0.5f; }
  constexpr point3 Extent() const { return max - min; }
  float SurfaceArea() const;
  float Volume() const;
  // 0, 1 or 2 for x, y, z.
  int LongestAxis() const;

  constexpr bool Contains(const point3& p) const {
    return p.x >= min.x && p.x <= max.x && p.y >= min.y && p.y <= max.y && p.z >= min.z &&
           p.z <= max.z;
  }
  constexpr bool Overlaps(const aabb3& b) const {
    return min.x <= b.max.x && max.x >= b.min.x && min.y <= b.max.y && max.y >= b.min.y &&
           min.z <= b.max.z && max.z >= b.min.z;
  }

  // Slab test on the solid box: the parameter interval [t0, t1] inside it, clipped to the ray's
  // range (what a BVH's node test wants). Axis-parallel rays (zero direction components) are
  // handled; a ray along a face plane counts as inside.
  std::optional<std::pair<float, float>> IntersectRay(const ray3& r) const;
};

// Binary operations as free functions, GLM's and pbrt's spelling; the members stay the seed's.
constexpr aabb3 Union(const aabb3& a, const aabb3& b) { return aabb3(a).Expand(b); }
// True when the boxes share a point (touching faces, edges or corners count); an empty box
// overlaps nothing. Forwards to the member.
constexpr bool Overlaps(const aabb3& a, const aabb3& b) { return a.Overlaps(b); }

// Ray queries (hit3.hpp) on the box's surface: the first face crossing within the ray's range,
// which is the entry, or the exit for a ray starting inside (an origin on a face is a crossing at
// t = 0). A ray inside the box over its whole range crosses no face and does not hit, though
// IntersectRay reports its interval; a zero direction never hits, nor does an empty box. The
// same slab test as IntersectRay; IntersectP does the same work without the record.
std::optional<hit3> Intersect(const ray3& r, const aabb3& b);
bool IntersectP(const ray3& r, const aabb3& b);

// The box of the transformed box's eight corners (Arvo's method, exact for affine m).
aabb3 Transform(const aabb3& box, const matrix4& m);

}  // namespace gimbal
