// aabb3 measures, the ray slab test (solid interval and surface hit) and transform.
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

namespace {

// Where the ray's whole line enters and leaves the box, and the axes of those faces (-1 where
// no slab bounds that end: every direction component zero).
struct Slabs {
  float tNear = -aabb3::kInf, tFar = aabb3::kInf;
  int nearAxis = -1, farAxis = -1;
};

// The slab test, shared by the solid-box interval and the surface hit. Empty when the line
// misses the box, and for an empty box (its infinite slabs would not narrow the interval).
std::optional<Slabs> SlabTest(const aabb3& box, const ray3& r) {
  if (box.IsEmpty()) return std::nullopt;
  Slabs s;
  for (int axis = 0; axis < 3; ++axis) {
    const float o = r.origin[axis], d = r.dir[axis];
    const float lo = box.min[axis], hi = box.max[axis];
    if (d == 0.0f) {
      if (o < lo || o > hi) return std::nullopt;
      continue;
    }
    const float inv = 1.0f / d;
    float tn = (lo - o) * inv, tf = (hi - o) * inv;
    if (tn > tf) std::swap(tn, tf);
    // A NaN (0 * inf for a subnormal d) leaves the bounds as they were.
    if (tn > s.tNear) {
      s.tNear = tn;
      s.nearAxis = axis;
    }
    if (tf < s.tFar) {
      s.tFar = tf;
      s.farAxis = axis;
    }
    if (s.tNear > s.tFar) return std::nullopt;
  }
  return s;
}

// A face crossing: its t, and the outward normal as an axis and a sign.
struct Face {
  float t;
  int axis;
  float sign;
};

// The first face crossing in the ray's range: the entry, whose outward normal opposes the
// direction, else the exit, whose normal goes with it. A crossing beyond float's range (from a
// subnormal direction component) is none.
std::optional<Face> SurfaceHit(const aabb3& box, const ray3& r) {
  const std::optional<Slabs> s = SlabTest(box, r);
  if (!s) return std::nullopt;
  if (s->nearAxis >= 0 && r.InRange(s->tNear) && std::isfinite(s->tNear))
    return Face{s->tNear, s->nearAxis, r.dir[s->nearAxis] > 0.0f ? -1.0f : 1.0f};
  if (s->farAxis >= 0 && r.InRange(s->tFar) && std::isfinite(s->tFar))
    return Face{s->tFar, s->farAxis, r.dir[s->farAxis] > 0.0f ? 1.0f : -1.0f};
  return std::nullopt;
}

}  // namespace

std::optional<std::pair<float, float>> aabb3::IntersectRay(const ray3& r) const {
  const std::optional<Slabs> s = SlabTest(*this, r);
  if (!s) return std::nullopt;
  const float t0 = s->tNear > r.tMin ? s->tNear : r.tMin;
  const float t1 = s->tFar < r.tMax ? s->tFar : r.tMax;
  if (t0 > t1 || std::isnan(t0) || std::isnan(t1)) return std::nullopt;
  return std::make_pair(t0, t1);
}

std::optional<hit3> Intersect(const ray3& r, const aabb3& b) {
  const std::optional<Face> face = SurfaceHit(b, r);
  if (!face) return std::nullopt;
  hit3 h;
  h.t = face->t;
  h.normal[face->axis] = face->sign;
  return h;
}

bool IntersectP(const ray3& r, const aabb3& b) { return SurfaceHit(b, r).has_value(); }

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
