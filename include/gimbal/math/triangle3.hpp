// triangle3 and the watertight ray/triangle test of Woop, Benthin and Wald, "Watertight
// Ray/Triangle Intersection" (JCGT 2(1), 2013). The ray is turned into the +z axis by a
// permutation of the axes and a shear, the triangle's three edge functions are evaluated where
// the ray pierces its plane, and an edge function that rounds to exactly 0 is recomputed in
// double, where it is exact. Triangles sharing an edge then compute that edge's function from
// the same two sheared vertices with opposite signs, so no ray slips between them: a ray that
// crosses a closed mesh hits at least one of its triangles, also through shared edges and
// vertices.
#pragma once

#include <optional>

#include "gimbal/math/hit3.hpp"
#include "gimbal/math/point3.hpp"
#include "gimbal/math/ray3.hpp"

namespace gimbal {

struct triangle3 {
  point3 a, b, c;

  constexpr triangle3() = default;
  constexpr triangle3(const point3& a_, const point3& b_, const point3& c_) : a(a_), b(b_), c(c_) {}

  // (b - a) ^ (c - a), twice the area long, on the front side: towards a viewer who sees a, b, c
  // clockwise, as plane3(a, b, c) has it.
  constexpr point3 Normal() const { return (b - a) ^ (c - a); }
};

// The per-ray constants of the watertight test, computed once per ray direction. kz is the axis
// of dir's largest |component| (the first of equals), kx and ky the next two in cyclic order,
// swapped when dir[kz] < 0 so that the permuted frame keeps its handedness (the sign of the
// test's determinant then tells the faces apart the same way for every ray). The shear takes dir
// to (0, 0, 1): x' = p[kx] - sx p[kz], y' = p[ky] - sy p[kz], z' = sz p[kz], with
// sx = dir[kx] / dir[kz], sy = dir[ky] / dir[kz], sz = 1 / dir[kz]. A direction for which these
// are not finite (zero, infinite or NaN, or a largest component whose reciprocal overflows) gets
// NaN shears, which no triangle passes.
struct WatertightRay {
  int kx = 0, ky = 1, kz = 2;
  float sx = 0.0f, sy = 0.0f, sz = 1.0f;

  constexpr WatertightRay() = default;  // for dir = (0, 0, 1)
  explicit WatertightRay(const ray3& r);
};

// Closest-hit and any-hit tests of one triangle (the queries of hit3.hpp). `w` must be
// WatertightRay(r); the origin and the range come from `r`, so a tracer builds `w` once per ray
// and narrows r.tMax as it finds hits. Both faces count, and the side is in the record's normal,
// (b - a) ^ (c - a): Dot(normal, r.dir) < 0 for the front face, > 0 for the back face (for rays
// grazing the plane that float sign may round either way). u and v are the barycentric weights
// of b and c, each in [0, 1]. t is in [tMin, tMax] and finite: the range test is done on the
// scaled distance before the division, and the quotient clamped into the range that test passed.
// Points on an edge or a vertex count as inside. A triangle seen edge-on is never hit, nor, as in
// pbrt, a degenerate one: collinear or repeated vertices, (b - a) ^ (c - a) = 0 computed in
// double (so tiny triangles keep their area). A mesh that closes a T-junction with such a
// triangle can let rays through along it. The triangle's id goes into the record's `primitive`
// from the caller. Coordinates whose float products overflow are redone in double. IntersectP
// skips the divisions and the normal.
std::optional<hit3> Intersect(const ray3& r, const WatertightRay& w, const triangle3& tri);
bool IntersectP(const ray3& r, const WatertightRay& w, const triangle3& tri);

// The point of the triangle (its inside, edges and corners) nearest to p, found by the Voronoi
// region of p: a corner, an edge or the face. Degenerate triangles (collinear or repeated
// vertices) give the nearest point of their edges; never NaN for finite input.
point3 ClosestPoint(const triangle3& tri, const point3& p);

// The same, computing WatertightRay(r) on each call.
inline std::optional<hit3> Intersect(const ray3& r, const triangle3& tri) {
  return Intersect(r, WatertightRay(r), tri);
}
inline bool IntersectP(const ray3& r, const triangle3& tri) {
  return IntersectP(r, WatertightRay(r), tri);
}

}  // namespace gimbal
