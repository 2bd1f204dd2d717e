// plane3 classification, intersection and polygon splitting.
#include "gimbal/math/plane3.hpp"

#include <cmath>
#include <tuple>

#include "finite_t.hpp"

namespace gimbal {

const char* ToString(PlaneSide side) {
  switch (side) {
    case PlaneSide::Front:
      return "front";
    case PlaneSide::Back:
      return "back";
    case PlaneSide::Coplanar:
      return "coplanar";
    case PlaneSide::Spanning:
      return "spanning";
  }
  return "?";
}

plane3::plane3(const point3& a, const point3& b, const point3& c) {
  n = ((b - a) ^ (c - a)).Normalized();
  d = n.MagSquared() > 0.0f ? -(n * a) : 0.0f;
}

plane3 plane3::FromPointNormal(const point3& p, const point3& normal) {
  const point3 u = normal.Normalized();
  return {u, -(u * p)};
}

PlaneSide plane3::Classify(const point3& p, float epsilon) const {
  const float dist = Distance(p);
  if (dist > epsilon) return PlaneSide::Front;
  if (dist < -epsilon) return PlaneSide::Back;
  return PlaneSide::Coplanar;
}

PlaneSide plane3::Classify(std::span<const point3> polygon, float epsilon) const {
  bool front = false, back = false;
  for (const point3& p : polygon) {
    const PlaneSide s = Classify(p, epsilon);
    front |= s == PlaneSide::Front;
    back |= s == PlaneSide::Back;
  }
  if (front && back) return PlaneSide::Spanning;
  if (front) return PlaneSide::Front;
  if (back) return PlaneSide::Back;
  return PlaneSide::Coplanar;
}

PlaneSide plane3::Classify(const bSphere3& s) const {
  const float dist = Distance(s.loc);
  if (dist > s.radius) return PlaneSide::Front;
  if (dist < -s.radius) return PlaneSide::Back;
  return PlaneSide::Spanning;
}

std::optional<float> plane3::IntersectSegment(const point3& a, const point3& b) const {
  const float da = Distance(a), db = Distance(b);
  if ((da > 0.0f && db > 0.0f) || (da < 0.0f && db < 0.0f)) return std::nullopt;
  const float denom = da - db;
  if (denom == 0.0f) return std::nullopt;  // in the plane (da == db == 0)
  const float t = da / denom;
  if (!(t >= 0.0f && t <= 1.0f)) return std::nullopt;
  return t;
}

std::optional<float> plane3::IntersectRay(const ray3& r) const {
  const float denom = n * r.dir;
  if (denom == 0.0f) return std::nullopt;
  const float t = -Distance(r.origin) / denom;
  if (!r.InRange(t)) return std::nullopt;
  return t;
}

std::optional<hit3> Intersect(const ray3& r, const plane3& p) {
  const std::optional<float> t = detail::FiniteT(p.IntersectRay(r));
  if (!t) return std::nullopt;
  hit3 h;
  h.t = *t;
  h.normal = p.n;
  return h;
}

bool IntersectP(const ray3& r, const plane3& p) {
  return detail::FiniteT(p.IntersectRay(r)).has_value();
}

PlaneSide plane3::Split(std::span<const point3> polygon, std::vector<point3>& front,
                        std::vector<point3>& back, float epsilon) const {
  front.clear();
  back.clear();
  const PlaneSide side = Classify(polygon, epsilon);
  switch (side) {
    case PlaneSide::Front:
      front.assign(polygon.begin(), polygon.end());
      return side;
    case PlaneSide::Back:
      back.assign(polygon.begin(), polygon.end());
      return side;
    case PlaneSide::Coplanar:
      (PolygonNormal(polygon) * n >= 0.0f ? front : back).assign(polygon.begin(), polygon.end());
      return side;
    case PlaneSide::Spanning:
      break;
  }
  const size_t count = polygon.size();
  for (size_t i = 0; i < count; ++i) {
    const point3& a = polygon[i];
    const point3& b = polygon[(i + 1) % count];
    const float da = Distance(a), db = Distance(b);
    const PlaneSide sa = Classify(a, epsilon), sb = Classify(b, epsilon);
    if (sa != PlaneSide::Back) front.push_back(a);
    if (sa != PlaneSide::Front) back.push_back(a);
    // A new vertex only where the edge crosses from strictly one side to strictly the other.
    if ((sa == PlaneSide::Front && sb == PlaneSide::Back) ||
        (sa == PlaneSide::Back && sb == PlaneSide::Front)) {
      // Computed from the lexicographically smaller end, so that the two polygons sharing this
      // edge (walking it in opposite directions) get the same bits: no crack along a split.
      const bool flip = std::tie(b.x, b.y, b.z) < std::tie(a.x, a.y, a.z);
      const point3 p = flip ? Lerp(b, a, db / (db - da)) : Lerp(a, b, da / (da - db));
      front.push_back(p);
      back.push_back(p);
    }
  }
  return side;
}

plane3 Transform(const plane3& p, const matrix4& m) {
  const point3 onPlane = p.n * -p.d;
  return plane3::FromPointNormal(onPlane * m, TransformVector(p.n, normalMatrix::Of(m).Matrix()));
}

point3 PolygonNormal(std::span<const point3> polygon) {
  // Sum of (v_i ^ v_i+1) relative to the first vertex: twice the vector area.
  point3 sum;
  if (polygon.size() < 3) return sum;
  const point3 o = polygon[0];
  for (size_t i = 1; i + 1 < polygon.size(); ++i) sum += (polygon[i] - o) ^ (polygon[i + 1] - o);
  return sum;
}

float PolygonArea(std::span<const point3> polygon) { return 0.5f * PolygonNormal(polygon).Mag(); }

}  // namespace gimbal
