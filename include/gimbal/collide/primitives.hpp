// Collision tests between a sphere and the math core's shapes: sphere, plane (a half-space),
// triangle and box, each a static test giving the penetration depth and contact normal, and the
// swept forms (a sphere moving along a segment) giving the first time of contact.
//
// Conventions shared by every function here:
//  - The sphere `s` is the moving or tested body; the other shape is the obstacle. A contact's
//    normal is unit length and points from the obstacle towards the sphere's centre: moving the
//    sphere by normal * depth separates the two (to touching).
//  - Touching counts as a contact of depth 0, as bSphere3::Intersect has it.
//  - A radius of 0 is a point. A negative radius, or a centre, radius, move or obstacle that is
//    not finite, gives no contact and no hit: the results never hold NaN.
//  - Ray against sphere is math's Intersect(ray3, bSphere3) (bsphere3.hpp), not repeated here.
//    So is the nearest point of a triangle, ClosestPoint (triangle3.hpp).
#pragma once

#include <optional>

#include "gimbal/math/aabb3.hpp"
#include "gimbal/math/bsphere3.hpp"
#include "gimbal/math/plane3.hpp"
#include "gimbal/math/point3.hpp"
#include "gimbal/math/triangle3.hpp"

namespace gimbal {

// A static contact: how deep the sphere is in the obstacle and which way is out.
struct Contact {
  point3 normal;       // unit, from the obstacle towards the sphere
  float depth = 0.0f;  // >= 0: move the sphere by normal * depth to leave it touching
  point3 point;        // the obstacle's surface point nearest the sphere's centre (for a
                       // centre inside a sphere or a box: where the normal leaves it)
};

// The first contact of a sphere moving from s.loc to s.loc + move.
struct SweepContact {
  float t = 0.0f;  // in [0, 1]: the sphere's centre is then s.loc + move * t
  point3 normal;   // unit, from the obstacle towards the centre at t
  point3 point;    // the obstacle's point touched at t
  // True when the sphere already penetrates the obstacle at t = 0 (depth > 0); t is then 0 and
  // normal and point are those of the static Collide (found in double here). A sphere touching at t
  // = 0 and moving in hits at t = 0 without it; one touching and moving away or along the surface
  // does not hit.
  bool startOverlap = false;
};

// The point of the solid box nearest p: p itself when inside. An empty box gives p. (The point of
// a triangle nearest p is math's ClosestPoint, triangle3.hpp, which the triangle tests use.)
point3 ClosestPoint(const aabb3& box, const point3& p);

// Sphere against sphere: normal from other's centre towards s's. Coincident centres get +y.
std::optional<Contact> Collide(const bSphere3& s, const bSphere3& other);
// Sphere against the solid half-space behind the plane (the side opposite its normal), a floor
// or a wall: depth = radius - signed distance of the centre, so a centre behind the plane is
// deeper still; normal = the plane's n; point = the centre projected onto the plane. A plane
// with a zero normal is never hit.
std::optional<Contact> Collide(const bSphere3& s, const plane3& plane);
// Sphere against a two-sided triangle: normal from the nearest point of the triangle towards the
// centre; a centre on the triangle (within a millionth of its size) gets the face's unit normal
// on the centre's side, the front ((b - a) ^ (c - a)) when on its plane, and +y when the
// triangle is degenerate too.
std::optional<Contact> Collide(const bSphere3& s, const triangle3& tri);
// Sphere against a solid box: normal from the nearest point of the box towards the centre; a
// centre inside the box is pushed out through the nearest face (the first of x, y, z, min before
// max, on ties), depth = radius + distance to that face. An empty box is never hit.
std::optional<Contact> Collide(const bSphere3& s, const aabb3& box);

// Swept spheres: the first t in [0, 1] at which the moving sphere touches the obstacle, computed
// in double precision. A zero move hits only when the sphere starts overlapping. Empty when the
// path never touches it.
std::optional<SweepContact> Sweep(const bSphere3& s, const point3& move, const bSphere3& other);
// Both spheres moving over the same time step: s by `move`, other by `otherMove`. The hit's point
// and normal are where they touch at t (other then at other.loc + otherMove * t).
std::optional<SweepContact> Sweep(const bSphere3& s, const point3& move, const bSphere3& other,
                                  const point3& otherMove);
// Against the solid half-space behind the plane, as Collide has it.
std::optional<SweepContact> Sweep(const bSphere3& s, const point3& move, const plane3& plane);
// Against a two-sided triangle: its face, its three edges and its three corners. A degenerate
// triangle is its segment or point.
std::optional<SweepContact> Sweep(const bSphere3& s, const point3& move, const triangle3& tri);

}  // namespace gimbal
