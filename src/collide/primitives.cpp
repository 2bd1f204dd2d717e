// Sphere against sphere, half-space, triangle and box: static contacts in float (the triangle's
// nearest point from math's ClosestPoint), sweeps in double precision.
#include "gimbal/collide/primitives.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace gimbal {
namespace {

constexpr double kInfD = std::numeric_limits<double>::infinity();

bool Valid(const bSphere3& s) {
  return IsFinite(s.loc) && std::isfinite(s.radius) && s.radius >= 0.0f;
}

bool Finite(const Contact& c) {
  return IsFinite(c.normal) && std::isfinite(c.depth) && IsFinite(c.point);
}

// --- double vectors for the sweeps -------------------------------------------------------------

struct V {
  double x = 0, y = 0, z = 0;
};
V operator+(V a, V b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
V operator-(V a, V b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
V operator*(V a, double s) { return {a.x * s, a.y * s, a.z * s}; }
double Dot(V a, V b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
V Cross(V a, V b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }
V ToV(const point3& p) { return {p.x, p.y, p.z}; }
point3 ToP(V v) { return {float(v.x), float(v.y), float(v.z)}; }

// First t >= 0 where |m + t d| = r, for a start outside or on the sphere (|m| >= r): the
// smaller root of (d.d) t^2 + 2 (m.d) t + (m.m - r^2), in the form without cancellation.
// Infinity when the path misses, moves away, or grazes along the surface.
double EntryTime(V m, V d, double r) {
  const double dd = Dot(d, d), b = Dot(m, d), c = Dot(m, m) - r * r;
  if (!(dd > 0.0) || !(b < 0.0)) return kInfD;
  const double disc = b * b - dd * c;
  if (disc < 0.0) return kInfD;
  return c / (std::sqrt(disc) - b);  // = (-b - sqrt(disc)) / dd, with -b > 0
}

// Closest point of segment [a, b] to p, all in double.
V ClosestOnSegment(V a, V b, V p) {
  const V e = b - a;
  const double ee = Dot(e, e);
  if (!(ee > 0.0)) return a;
  double s = Dot(p - a, e) / ee;
  s = s < 0.0 ? 0.0 : (s > 1.0 ? 1.0 : s);
  return a + e * s;
}

// Closest point of triangle abc to p, in double: the projection when it falls inside (a
// triangle of non-zero area), else the nearest of the three edges.
V ClosestOnTriangle(V a, V b, V c, V p) {
  const V n = Cross(b - a, c - a);
  const double nn = Dot(n, n);
  if (nn > 0.0) {
    const V q = p - n * (Dot(p - a, n) / nn);
    if (Dot(Cross(b - a, q - a), n) >= 0.0 && Dot(Cross(c - b, q - b), n) >= 0.0 &&
        Dot(Cross(a - c, q - c), n) >= 0.0)
      return q;
  }
  V best = ClosestOnSegment(a, b, p);
  double bestD = Dot(best - p, best - p);
  for (const V& q : {ClosestOnSegment(b, c, p), ClosestOnSegment(c, a, p)}) {
    const double d = Dot(q - p, q - p);
    if (d < bestD) best = q, bestD = d;
  }
  return best;
}

std::optional<SweepContact> FromContact(const std::optional<Contact>& c) {
  if (!c) return std::nullopt;
  SweepContact h;
  h.t = 0.0f;
  h.normal = c->normal;
  h.point = c->point;
  h.startOverlap = true;
  return h;
}

bool Finite(const SweepContact& h) {
  return std::isfinite(h.t) && IsFinite(h.normal) && IsFinite(h.point);
}

std::optional<SweepContact> Checked(const SweepContact& h) {
  return Finite(h) ? std::optional<SweepContact>(h) : std::nullopt;
}

// Unit direction in float; `fallback` (normalized, else +y) for a zero or non-finite one.
point3 UnitOr(V v, V fallback) {
  const double len = std::sqrt(Dot(v, v));
  if (len > 0.0 && std::isfinite(len)) return ToP(v * (1.0 / len));
  const double f = std::sqrt(Dot(fallback, fallback));
  if (f > 0.0 && std::isfinite(f)) return ToP(fallback * (1.0 / f));
  return point3::UnitY;
}

}  // namespace

// --- closest points ----------------------------------------------------------------------------

point3 ClosestPoint(const aabb3& box, const point3& p) {
  if (box.IsEmpty()) return p;
  return Min(Max(p, box.min), box.max);
}

// --- static contacts ---------------------------------------------------------------------------

std::optional<Contact> Collide(const bSphere3& s, const bSphere3& other) {
  if (!Valid(s) || !Valid(other)) return std::nullopt;
  const point3 d = s.loc - other.loc;
  const float r = s.radius + other.radius;
  const float d2 = d.MagSquared();
  if (!(d2 <= r * r)) return std::nullopt;
  const float dist = std::sqrt(d2);
  Contact c;
  c.normal = dist > 0.0f ? d / dist : point3::UnitY;
  if (!IsFinite(c.normal) || c.normal.MagSquared() == 0.0f) c.normal = point3::UnitY;
  c.depth = r - dist;
  if (c.depth < 0.0f) c.depth = 0.0f;
  c.point = other.loc + c.normal * other.radius;
  return Finite(c) ? std::optional<Contact>(c) : std::nullopt;
}

std::optional<Contact> Collide(const bSphere3& s, const plane3& plane) {
  if (!Valid(s) || !plane.IsValid() || !IsFinite(plane.n) || !std::isfinite(plane.d))
    return std::nullopt;
  const float dist = plane.Distance(s.loc);
  if (!(dist <= s.radius)) return std::nullopt;
  Contact c;
  c.normal = plane.n;
  c.depth = s.radius - dist;
  c.point = s.loc - plane.n * dist;
  return Finite(c) ? std::optional<Contact>(c) : std::nullopt;
}

std::optional<Contact> Collide(const bSphere3& s, const triangle3& tri) {
  if (!Valid(s) || !IsFinite(tri.a) || !IsFinite(tri.b) || !IsFinite(tri.c)) return std::nullopt;
  const point3 q = ClosestPoint(tri, s.loc);
  const point3 d = s.loc - q;
  const float d2 = d.MagSquared();
  if (!(d2 <= s.radius * s.radius)) return std::nullopt;
  const float dist = std::sqrt(d2);
  Contact c;
  // A centre on the triangle, to within the nearest point's rounding (a millionth of the
  // triangle's size), has no direction of its own to the triangle: the face's normal on the
  // centre's side (the front on the plane), or +y for a degenerate triangle.
  const float size =
      std::max({(tri.b - tri.a).Mag(), (tri.c - tri.a).Mag(), (tri.c - tri.b).Mag()});
  if (dist > 1e-6f * size) {
    c.normal = d / dist;
  } else {
    c.normal = tri.Normal().Normalized();
    if (c.normal.MagSquared() < 0.5f)
      c.normal = point3::UnitY;  // degenerate: no face normal
    else if (c.normal * (s.loc - tri.a) < 0.0f)
      c.normal = -c.normal;
  }
  if (!IsFinite(c.normal) || c.normal.MagSquared() == 0.0f) c.normal = point3::UnitY;
  c.depth = s.radius - dist;
  c.point = q;
  return Finite(c) ? std::optional<Contact>(c) : std::nullopt;
}

std::optional<Contact> Collide(const bSphere3& s, const aabb3& box) {
  if (!Valid(s) || box.IsEmpty() || !IsFinite(box.min) || !IsFinite(box.max)) return std::nullopt;
  Contact c;
  if (box.Contains(s.loc)) {
    // Out through the nearest face.
    float best = std::numeric_limits<float>::infinity();
    int axis = 0;
    float sign = -1.0f;
    for (int i = 0; i < 3; ++i) {
      const float toMin = s.loc[i] - box.min[i], toMax = box.max[i] - s.loc[i];
      if (toMin < best) best = toMin, axis = i, sign = -1.0f;
      if (toMax < best) best = toMax, axis = i, sign = 1.0f;
    }
    c.normal = point3::Zero;
    c.normal[axis] = sign;
    c.depth = s.radius + best;
    c.point = s.loc;
    c.point[axis] = sign < 0.0f ? box.min[axis] : box.max[axis];
  } else {
    const point3 q = ClosestPoint(box, s.loc);
    const point3 d = s.loc - q;
    const float d2 = d.MagSquared();
    if (!(d2 <= s.radius * s.radius)) return std::nullopt;
    const float dist = std::sqrt(d2);
    // Outside the box, d is not zero: some coordinate lies beyond a face.
    c.normal = dist > 0.0f ? d / dist : point3::UnitY;
    c.depth = s.radius - dist;
    c.point = q;
  }
  return Finite(c) ? std::optional<Contact>(c) : std::nullopt;
}

// --- sweeps ------------------------------------------------------------------------------------

std::optional<SweepContact> Sweep(const bSphere3& s, const point3& move, const bSphere3& other,
                                  const point3& otherMove) {
  if (!Valid(s) || !Valid(other) || !IsFinite(move) || !IsFinite(otherMove)) return std::nullopt;
  // In other's frame: s moves by move - otherMove from m = s.loc - other.loc.
  const V m = ToV(s.loc) - ToV(other.loc);
  const V d = ToV(move) - ToV(otherMove);
  const double r = double(s.radius) + double(other.radius);
  if (Dot(m, m) < r * r) return FromContact(Collide(s, other));
  const double t = EntryTime(m, d, r);
  if (!(t <= 1.0)) return std::nullopt;
  const V at = m + d * t;  // s's centre relative to other's, at t
  SweepContact h;
  h.t = float(t);
  h.normal = UnitOr(at, d * -1.0);  // two points (radius 0) meet head-on
  const V otherAt = ToV(other.loc) + ToV(otherMove) * t;
  h.point = ToP(otherAt + ToV(h.normal) * double(other.radius));
  return Checked(h);
}

std::optional<SweepContact> Sweep(const bSphere3& s, const point3& move, const bSphere3& other) {
  return Sweep(s, move, other, point3::Zero);
}

std::optional<SweepContact> Sweep(const bSphere3& s, const point3& move, const plane3& plane) {
  if (!Valid(s) || !IsFinite(move) || !plane.IsValid() || !IsFinite(plane.n) ||
      !std::isfinite(plane.d))
    return std::nullopt;
  const V n = ToV(plane.n);
  const double r = s.radius;
  const double dist0 = Dot(n, ToV(s.loc)) + double(plane.d);
  if (dist0 < r) return FromContact(Collide(s, plane));
  const double vn = Dot(n, ToV(move));
  if (!(vn < 0.0)) return std::nullopt;
  const double t = (dist0 - r) / -vn;
  if (!(t <= 1.0)) return std::nullopt;
  SweepContact h;
  h.t = float(t);
  h.normal = plane.n;
  h.point = ToP(ToV(s.loc) + ToV(move) * t - n * r);
  return Checked(h);
}

std::optional<SweepContact> Sweep(const bSphere3& s, const point3& move, const triangle3& tri) {
  if (!Valid(s) || !IsFinite(move) || !IsFinite(tri.a) || !IsFinite(tri.b) || !IsFinite(tri.c))
    return std::nullopt;
  // In the frame of the sphere's start: the centre moves from the origin along d.
  const V o = ToV(s.loc), d = ToV(move);
  const V a = ToV(tri.a) - o, b = ToV(tri.b) - o, c = ToV(tri.c) - o;
  const double r = s.radius;
  const V q0 = ClosestOnTriangle(a, b, c, V{});
  const V n0 = ToV(tri.Normal());
  if (Dot(q0, q0) < r * r) {
    // Penetrating at the start: the static contact, from the double nearest point.
    SweepContact h;
    h.normal = UnitOr(V{} - q0, n0);
    h.point = ToP(q0 + o);
    h.startOverlap = true;
    return Checked(h);
  }
  double best = kInfD;
  V faceNormal;  // towards the start's side, when the face is hit first
  bool face = false;
  // The face: the plane offset by r towards the side the centre starts on.
  const V n = Cross(b - a, c - a);
  const double nn = Dot(n, n);
  if (nn > 0.0) {
    V u = n * (1.0 / std::sqrt(nn));
    double dist0 = -Dot(u, a);  // signed distance of the centre from the plane
    if (dist0 < 0.0) u = u * -1.0, dist0 = -dist0;
    const double vn = Dot(u, d);
    if (dist0 >= r && vn < 0.0) {
      const double t = (dist0 - r) / -vn;
      if (t <= 1.0) {
        const V p = d * t - u * r;  // where the sphere touches the plane
        if (Dot(Cross(b - a, p - a), n) >= 0.0 && Dot(Cross(c - b, p - b), n) >= 0.0 &&
            Dot(Cross(a - c, p - c), n) >= 0.0)
          best = t, faceNormal = u, face = true;
      }
    }
  }
  // The edges: infinite cylinders of radius r, kept where the contact falls within the edge.
  const V verts[3] = {a, b, c};
  for (int i = 0; i < 3 && best > 0.0; ++i) {
    const V p0 = verts[i], e = verts[(i + 1) % 3] - p0;
    const double ee = Dot(e, e);
    if (!(ee > 0.0)) continue;
    const V m = V{} - p0;  // centre relative to the edge's start
    const double me = Dot(m, e), de = Dot(d, e);
    const double qa = ee * Dot(d, d) - de * de;
    const double qb = ee * Dot(m, d) - me * de;
    const double qc = ee * Dot(m, m) - me * me - r * r * ee;
    if (!(qa > 0.0) || !(qb < 0.0) || qc < 0.0) continue;
    const double disc = qb * qb - qa * qc;
    if (disc < 0.0) continue;
    const double t = qc / (std::sqrt(disc) - qb);
    if (!(t < best)) continue;
    const double along = (me + t * de) / ee;
    if (along >= 0.0 && along <= 1.0) best = t, face = false;
  }
  // The corners: spheres of radius r.
  for (const V& v : verts) {
    const double t = EntryTime(V{} - v, d, r);
    if (t < best) best = t, face = false;
  }
  if (!(best <= 1.0)) return std::nullopt;
  const V at = d * best;
  const V q = ClosestOnTriangle(a, b, c, at);
  SweepContact h;
  h.t = float(best);
  // A face hit's normal is the face's; an edge's or corner's points from the point touched to the
  // centre, or against the move for a point sphere (radius 0) that meets it.
  h.normal = face ? ToP(faceNormal) : UnitOr(at - q, d * -1.0);
  h.point = ToP(q + o);
  return Checked(h);
}

}  // namespace gimbal
