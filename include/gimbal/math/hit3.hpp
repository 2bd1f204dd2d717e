// hit3: what a ray query keeps of its closest hit, compact in tinybvh's manner (t, u, v,
// primitive, instance) plus the geometric normal: 32 bytes, two to a cache line.
//
// The queries are the pbrt-style pairs beside each shape: Intersect(ray, shape) returns the
// closest hit within [ray.tMin, ray.tMax] (inclusive) as a hit3, IntersectP(ray, shape) only
// whether there is one. Both faces count. Planes, spheres and boxes: plane3.hpp, bsphere3.hpp,
// aabb3.hpp; triangles (watertight): triangle3.hpp.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>

#include "gimbal/math/point3.hpp"

namespace gimbal {

struct hit3 {
  static constexpr uint32_t kNoId = 0xFFFFFFFFu;

  // Bytes 0-3: the ray parameter; the point hit is ray.At(t). Finite and within the ray's range
  // (a crossing beyond float's range is no hit); infinity until something is hit.
  float t = std::numeric_limits<float>::infinity();
  // Bytes 4-11: surface coordinates. Triangles: the barycentric weights of b and c, so that the
  // point is (1 - u - v) a + u b + v c. Planes, spheres and boxes: 0.
  float u = 0.0f;
  float v = 0.0f;
  // Bytes 12-15 and 16-19: the caller's ids. Intersect leaves them kNoId; a tracer writes the
  // index of the primitive it tested and of the instance holding it.
  uint32_t primitive = kNoId;
  uint32_t instance = kNoId;
  // Bytes 20-31: the geometric normal on the shape's front (outward) side, whichever side the ray
  // came from, and not normalised: plane: its n (unit); sphere: hit point - centre (length about
  // the radius); box: the unit axis of the face hit (the first of x, y, z at an edge); triangle:
  // (b - a) ^ (c - a) (twice its area). The side hit is in the sign: Dot(normal, ray.dir) < 0 for
  // the front face (the ray enters), > 0 for the back face (it leaves).
  point3 normal;
};

static_assert(sizeof(hit3) == 32);
static_assert(offsetof(hit3, u) == 4 && offsetof(hit3, v) == 8);
static_assert(offsetof(hit3, primitive) == 12 && offsetof(hit3, instance) == 16);
static_assert(offsetof(hit3, normal) == 20);

}  // namespace gimbal
