// plane3: the seed's plane n . p + d = 0 with unit normal n; the front side is where n points.
// Classification, intersection and convex-polygon splitting, the building blocks of BSP trees
// and clipping.
#pragma once

#include <optional>
#include <span>
#include <vector>

#include "gimbal/math/bsphere3.hpp"
#include "gimbal/math/hit3.hpp"
#include "gimbal/math/matrix4.hpp"
#include "gimbal/math/point3.hpp"
#include "gimbal/math/ray3.hpp"

namespace gimbal {

enum class PlaneSide { Front, Back, Coplanar, Spanning };

const char* ToString(PlaneSide side);

struct plane3 {
  point3 n;  // unit normal (zero for a degenerate plane)
  float d = 0.0f;

  constexpr plane3() = default;
  constexpr plane3(const point3& normal, float dist) : n(normal), d(dist) {}
  // Through a, b, c with n = normalize((b - a) ^ (c - a)): the normal faces a viewer who sees
  // a, b, c clockwise (Direct3D's front faces). Collinear points give n = 0, d = 0.
  plane3(const point3& a, const point3& b, const point3& c);
  // Through `p` with normal `normal` (normalized here).
  static plane3 FromPointNormal(const point3& p, const point3& normal);

  bool IsValid() const { return n.MagSquared() > 0.0f; }
  // Signed distance: positive in front.
  constexpr float Distance(const point3& p) const { return n * p + d; }
  constexpr plane3 Flipped() const { return {-n, -d}; }

  // Front, Back, or Coplanar within `epsilon`.
  PlaneSide Classify(const point3& p, float epsilon = kEpsilon) const;
  // Front or Back when every vertex is on that side or on the plane, Coplanar when all lie on
  // it, else Spanning. An empty polygon is Coplanar.
  PlaneSide Classify(std::span<const point3> polygon, float epsilon = kEpsilon) const;
  // Front, Back, or Spanning when the sphere touches or crosses the plane.
  PlaneSide Classify(const bSphere3& s) const;

  // Parameter t in [0, 1] where segment a -> b meets the plane; empty when both ends are on
  // the same side or the segment lies in the plane.
  std::optional<float> IntersectSegment(const point3& a, const point3& b) const;
  // Parameter t within the ray's range where it meets the plane; empty for parallel rays.
  std::optional<float> IntersectRay(const ray3& r) const;

  // Splits convex `polygon` into the part in front and the part behind. Vertices within
  // `epsilon` of the plane go to both parts. A coplanar polygon goes whole to the side its own
  // winding normal faces. Returns the polygon's classification; the outputs are overwritten
  // (an empty part is cleared), so their capacity can be reused across calls. A new vertex on
  // an edge is computed the same, to the bit, whichever way the edge is walked: two polygons
  // sharing an edge share its split point.
  PlaneSide Split(std::span<const point3> polygon, std::vector<point3>& front,
                  std::vector<point3>& back, float epsilon = kEpsilon) const;
};

// Ray queries (hit3.hpp): where the ray meets the plane within its range, from either side, as
// plane3::IntersectRay finds it; the record's normal is n. Parallel rays (n . dir == 0, also in
// the plane) never hit. IntersectP does the same work without the record.
std::optional<hit3> Intersect(const ray3& r, const plane3& p);
bool IntersectP(const ray3& r, const plane3& p);

// The plane in the space `m` maps to (affine m).
plane3 Transform(const plane3& p, const matrix4& m);

// Vector area of a planar polygon (fan of cross products): length = twice its area, direction
// as plane3(a, b, c) gives for its first three vertices.
point3 PolygonNormal(std::span<const point3> polygon);
float PolygonArea(std::span<const point3> polygon);

}  // namespace gimbal
