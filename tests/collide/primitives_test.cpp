// Sphere against sphere, half-space, triangle and box, static and swept, and math's ray against
// sphere: each against a double-precision reference written here (closest points from the
// triangle's Gram matrix, first contacts found by minimising the convex distance along the path
// and bisecting), over random cases with fixed seeds; then degenerate input: radius 0, zero
// moves, degenerate triangles, coordinates of 1e6, non-finite input. No NaN anywhere.
#include "gimbal/collide/primitives.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <optional>

#include "math/test_util.hpp"

namespace gimbal {
namespace {

using test::Cross;
using test::D3;
using test::Dot;
using test::Len;
using test::Rng;
using test::ToD;

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();

// --- double-precision references ----------------------------------------------------------------

D3 Clamp01Segment(D3 a, D3 b, D3 p) {
  const D3 e = b - a;
  const double ee = Dot(e, e);
  if (ee == 0.0) return a;
  const double s = std::clamp(Dot(p - a, e) / ee, 0.0, 1.0);
  return a + e * s;
}

// Nearest point of triangle abc to p: the unconstrained minimum of |a + s e1 + t e2 - p|^2 from
// the 2x2 normal equations; when (s, t) is outside the triangle (or the triangle is degenerate),
// the minimum lies on its boundary, the nearest of the three clamped segments.
D3 RefClosestTriangle(D3 a, D3 b, D3 c, D3 p) {
  const D3 e1 = b - a, e2 = c - a, w = p - a;
  const double g11 = Dot(e1, e1), g12 = Dot(e1, e2), g22 = Dot(e2, e2);
  const double det = g11 * g22 - g12 * g12;
  if (det > 1e-18 * g11 * g22) {
    const double r1 = Dot(w, e1), r2 = Dot(w, e2);
    const double s = (r1 * g22 - r2 * g12) / det, t = (r2 * g11 - r1 * g12) / det;
    if (s >= 0 && t >= 0 && s + t <= 1) return a + e1 * s + e2 * t;
  }
  D3 best = Clamp01Segment(a, b, p);
  for (D3 q : {Clamp01Segment(b, c, p), Clamp01Segment(c, a, p)})
    if (Len(q - p) < Len(best - p)) best = q;
  return best;
}

D3 RefClosestBox(D3 lo, D3 hi, D3 p) {
  return {std::clamp(p.x, lo.x, hi.x), std::clamp(p.y, lo.y, hi.y), std::clamp(p.z, lo.z, hi.z)};
}

// First t in [0, 1] where the convex function f (distance to a convex shape minus the radius)
// reaches 0: its minimum by golden-section search, then bisection before it. Empty when f stays
// above 0. `margin` reports how far the minimum is from 0, so near-grazing cases can be told.
struct RefSweep {
  std::optional<double> t;
  double minimum = 0;
};
RefSweep RefFirstContact(const std::function<double(double)>& f) {
  RefSweep out;
  if (f(0.0) <= 0.0) {
    out.t = 0.0;
    out.minimum = f(0.0);
    return out;
  }
  double lo = 0.0, hi = 1.0;
  const double g = (std::sqrt(5.0) - 1.0) / 2.0;
  double x1 = hi - g * (hi - lo), x2 = lo + g * (hi - lo), f1 = f(x1), f2 = f(x2);
  for (int i = 0; i < 200; ++i) {
    if (f1 < f2) {
      hi = x2, x2 = x1, f2 = f1, x1 = hi - g * (hi - lo), f1 = f(x1);
    } else {
      lo = x1, x1 = x2, f1 = f2, x2 = lo + g * (hi - lo), f2 = f(x2);
    }
  }
  double tMin = 0.5 * (lo + hi);
  if (f(1.0) < f(tMin)) tMin = 1.0;
  out.minimum = f(tMin);
  if (out.minimum > 0.0) return out;
  double a = 0.0, b = tMin;  // f(a) > 0 >= f(b)
  for (int i = 0; i < 200; ++i) {
    const double m = 0.5 * (a + b);
    (f(m) > 0.0 ? a : b) = m;
  }
  out.t = b;
  return out;
}

D3 At(D3 o, D3 d, double t) { return o + d * t; }

// --- closest points ---------------------------------------------------------------------------

TEST(CollidePrimitives, ClosestPointOnBox) {
  Rng rng(1303);
  for (int i = 0; i < 5000; ++i) {
    const point3 u = rng.Point(), v = rng.Point();
    const aabb3 box(Min(u, v), Max(u, v));
    const point3 p = rng.Point(20.0f);
    const D3 ref = RefClosestBox(ToD(box.min), ToD(box.max), ToD(p));
    EXPECT_LT(Len(ToD(ClosestPoint(box, p)) - ref), 1e-6) << i;
  }
  EXPECT_EQ(ClosestPoint(aabb3(), point3(1, 2, 3)), point3(1, 2, 3));  // empty box
}

// --- static contacts --------------------------------------------------------------------------

// Checks a contact against the reference nearest point q of the obstacle and the reference
// depth; `inside` when the reference says the centre is inside a solid (normal then given).
void ExpectContact(const std::optional<Contact>& c, double refDepth, D3 refNormal, double tol,
                   int i) {
  ASSERT_TRUE(c.has_value()) << i;
  EXPECT_NEAR(c->depth, refDepth, tol) << i;
  EXPECT_NEAR(Len(ToD(c->normal)), 1.0, 1e-5) << i;
  EXPECT_GT(Dot(ToD(c->normal), refNormal), 1.0 - 1e-3) << i;
}

TEST(CollidePrimitives, SphereSphereMatchesReference) {
  Rng rng(1304);
  int hits = 0;
  for (int i = 0; i < 20000; ++i) {
    const bSphere3 s(rng.Point(), rng.Uniform(0.0f, 6.0f));
    const bSphere3 o(rng.Point(), rng.Uniform(0.0f, 6.0f));
    const D3 d = ToD(s.loc) - ToD(o.loc);
    const double dist = Len(d), r = double(s.radius) + o.radius;
    const auto c = Collide(s, o);
    if (std::fabs(dist - r) < 1e-4) continue;  // touching within rounding: either answer
    ASSERT_EQ(c.has_value(), dist <= r) << i;
    if (!c) continue;
    ++hits;
    ExpectContact(c, r - dist, d * (1.0 / dist), 1e-5 * (1 + r), i);
    EXPECT_NEAR(Len(ToD(c->point) - ToD(o.loc)), o.radius, 1e-5 * (1 + r)) << i;
  }
  EXPECT_GT(hits, 2000);
}

TEST(CollidePrimitives, SpherePlaneMatchesReference) {
  Rng rng(1305);
  int hits = 0;
  for (int i = 0; i < 20000; ++i) {
    const bSphere3 s(rng.Point(), rng.Uniform(0.0f, 6.0f));
    const plane3 p = plane3::FromPointNormal(rng.Point(), rng.UnitVector());
    const D3 n = ToD(p.n);
    const double dist = Dot(n, ToD(s.loc)) + p.d;
    const auto c = Collide(s, p);
    if (std::fabs(dist - s.radius) < 1e-4) continue;
    ASSERT_EQ(c.has_value(), dist <= s.radius) << i;
    if (!c) continue;
    ++hits;
    ExpectContact(c, s.radius - dist, n, 1e-4, i);
    EXPECT_NEAR(Dot(n, ToD(c->point)) + p.d, 0.0, 1e-4) << i;
  }
  EXPECT_GT(hits, 5000);
}

TEST(CollidePrimitives, SphereTriangleMatchesReference) {
  Rng rng(1306);
  int hits = 0;
  for (int i = 0; i < 20000; ++i) {
    const triangle3 tri(rng.Point(), rng.Point(), rng.Point());
    const bSphere3 s(rng.Point(12.0f), rng.Uniform(0.0f, 8.0f));
    const D3 q = RefClosestTriangle(ToD(tri.a), ToD(tri.b), ToD(tri.c), ToD(s.loc));
    const D3 d = ToD(s.loc) - q;
    const double dist = Len(d);
    const auto c = Collide(s, tri);
    if (std::fabs(dist - s.radius) < 1e-4) continue;
    ASSERT_EQ(c.has_value(), dist <= s.radius) << i;
    if (!c) continue;
    ++hits;
    ExpectContact(c, s.radius - dist, d * (1.0 / dist), 1e-4, i);
    EXPECT_LT(Len(ToD(c->point) - q), 1e-3) << i;
  }
  EXPECT_GT(hits, 2000);
  // A centre on the face: the front normal, depth = radius.
  const triangle3 floor({0, 0, 0}, {0, 0, 1}, {1, 0, 0});  // clockwise from above: faces +y
  const auto c = Collide(bSphere3(point3(0.2f, 0, 0.2f), 0.5f), floor);
  ASSERT_TRUE(c);
  EXPECT_EQ(c->normal, point3(0, 1, 0));
  EXPECT_FLOAT_EQ(c->depth, 0.5f);
  // Just below the face: the back normal.
  const auto below = Collide(bSphere3(point3(0.3f, -1e-9f, 0.4f), 0.5f), floor);
  ASSERT_TRUE(below);
  EXPECT_EQ(below->normal, point3(0, -1, 0));
}

TEST(CollidePrimitives, SphereBoxMatchesReference) {
  Rng rng(1307);
  int hits = 0, inside = 0;
  for (int i = 0; i < 20000; ++i) {
    const point3 u = rng.Point(), v = rng.Point();
    const aabb3 box(Min(u, v), Max(u, v));
    const bSphere3 s(rng.Point(14.0f), rng.Uniform(0.0f, 6.0f));
    const D3 p = ToD(s.loc), lo = ToD(box.min), hi = ToD(box.max);
    const auto c = Collide(s, box);
    const bool in =
        p.x >= lo.x && p.x <= hi.x && p.y >= lo.y && p.y <= hi.y && p.z >= lo.z && p.z <= hi.z;
    if (in) {
      // Out through the nearest face.
      double best = 1e300;
      D3 n;
      for (int a = 0; a < 3; ++a) {
        const double toLo = p[a] - lo[a], toHi = hi[a] - p[a];
        D3 axis;
        (a == 0 ? axis.x : a == 1 ? axis.y : axis.z) = 1.0;
        if (toLo < best) best = toLo, n = axis * -1.0;
        if (toHi < best) best = toHi, n = axis;
      }
      ++inside;
      ExpectContact(c, s.radius + best, n, 1e-4, i);
      continue;
    }
    const D3 q = RefClosestBox(lo, hi, p);
    const D3 d = p - q;
    const double dist = Len(d);
    if (std::fabs(dist - s.radius) < 1e-4) continue;
    ASSERT_EQ(c.has_value(), dist <= s.radius) << i;
    if (!c) continue;
    ++hits;
    ExpectContact(c, s.radius - dist, d * (1.0 / dist), 1e-4, i);
    EXPECT_LT(Len(ToD(c->point) - q), 1e-5) << i;
  }
  EXPECT_GT(hits, 1000);
  EXPECT_GT(inside, 200);
  EXPECT_FALSE(Collide(bSphere3(point3(0, 0, 0), 1.0f), aabb3()));  // empty box
}

// Math's ray against sphere, which the collide module uses as its ray query, against the
// quadratic solved in double.
TEST(CollidePrimitives, RaySphereMatchesReference) {
  Rng rng(1308);
  int hits = 0;
  for (int i = 0; i < 20000; ++i) {
    const bSphere3 s(rng.Point(), rng.Uniform(0.1f, 6.0f));
    // Aimed near the sphere, so that about half hit.
    const point3 origin = rng.Point(15.0f);
    const point3 aim = (s.loc + rng.Point(6.0f) - origin).Normalized();
    const ray3 r(origin, aim * rng.Uniform(0.1f, 3.0f), 0.0f, 20.0f);
    const D3 m = ToD(r.origin) - ToD(s.loc), d = ToD(r.dir);
    const double a = Dot(d, d), b = Dot(m, d), c = Dot(m, m) - double(s.radius) * s.radius;
    const double disc = b * b - a * c;
    std::optional<double> ref;
    if (disc >= 0) {
      const double t0 = (-b - std::sqrt(disc)) / a, t1 = (-b + std::sqrt(disc)) / a;
      if (t0 >= 0 && t0 <= 20)
        ref = t0;
      else if (t1 >= 0 && t1 <= 20)
        ref = t1;
    }
    if (std::fabs(disc) < 1e-3 * a || std::fabs(c) < 1e-3) continue;  // grazing, or on the sphere
    const auto hit = Intersect(r, s);
    ASSERT_EQ(hit.has_value(), ref.has_value()) << i;
    if (!hit) continue;
    ++hits;
    EXPECT_NEAR(hit->t, *ref, 1e-4 * (1 + *ref)) << i;
  }
  EXPECT_GT(hits, 2000);
}

// --- sweeps -----------------------------------------------------------------------------------

// Compares a sweep with the reference first contact of f; returns false for a near-grazing case
// (the path's closest approach within `graze` of touching), where either answer is right.
bool CheckSweep(const std::optional<SweepContact>& hit, const std::function<double(double)>& f,
                double graze, int i, const std::function<D3(double)>& refNormal) {
  const RefSweep ref = RefFirstContact(f);
  if (std::fabs(ref.minimum) < graze || std::fabs(f(0.0)) < graze) return false;
  EXPECT_EQ(hit.has_value(), ref.t.has_value()) << i;
  if (!hit || !ref.t) return true;
  EXPECT_NEAR(hit->t, *ref.t, 1e-5) << i;
  EXPECT_EQ(hit->startOverlap, *ref.t == 0.0) << i;
  EXPECT_NEAR(Len(ToD(hit->normal)), 1.0, 1e-5) << i;
  EXPECT_GT(Dot(ToD(hit->normal), refNormal(*ref.t)), 1.0 - 1e-3)
      << i << " t " << hit->t << " ref " << *ref.t << " min " << ref.minimum << " f0 " << f(0.0)
      << " normal " << hit->normal << " point " << hit->point;
  return true;
}

TEST(CollidePrimitives, SweptSphereSphereMatchesReference) {
  Rng rng(1309);
  int checked = 0, hits = 0;
  for (int i = 0; i < 5000; ++i) {
    const bSphere3 s(rng.Point(), rng.Uniform(0.0f, 3.0f));
    const bSphere3 o(rng.Point(), rng.Uniform(0.0f, 3.0f));
    // Aimed near the other sphere, so that many hit.
    const point3 otherMove = i % 2 ? rng.Point(5.0f) : point3::Zero;
    const point3 move = (o.loc + rng.Point(4.0f) - s.loc) * rng.Uniform(0.3f, 1.5f) + otherMove;
    const D3 m = ToD(s.loc) - ToD(o.loc), d = ToD(move) - ToD(otherMove);
    const double r = double(s.radius) + o.radius;
    auto f = [&](double t) { return Len(At(m, d, t)) - r; };
    auto normal = [&](double t) { return At(m, d, t) * (1.0 / Len(At(m, d, t))); };
    const auto hit = Sweep(s, move, o, otherMove);
    if (CheckSweep(hit, f, 1e-4, i, normal)) ++checked;
    if (hit && !hit->startOverlap) ++hits;
  }
  EXPECT_GT(checked, 4900);
  EXPECT_GT(hits, 1500);
}

TEST(CollidePrimitives, SweptSpherePlaneMatchesReference) {
  Rng rng(1310);
  int checked = 0, hits = 0;
  for (int i = 0; i < 5000; ++i) {
    const bSphere3 s(rng.Point(), rng.Uniform(0.0f, 3.0f));
    const plane3 p = plane3::FromPointNormal(rng.Point(5.0f), rng.UnitVector());
    const point3 move = rng.Point(15.0f);
    const D3 n = ToD(p.n);
    auto f = [&](double t) { return Dot(n, At(ToD(s.loc), ToD(move), t)) + p.d - s.radius; };
    const auto hit = Sweep(s, move, p);
    if (CheckSweep(hit, f, 1e-4, i, [&](double) { return n; })) ++checked;
    if (hit && !hit->startOverlap) {
      ++hits;
      // The point touched is on the plane.
      EXPECT_NEAR(Dot(n, ToD(hit->point)) + p.d, 0.0, 1e-4) << i;
    }
  }
  EXPECT_GT(checked, 4900);
  EXPECT_GT(hits, 500);
}

TEST(CollidePrimitives, SweptSphereTriangleMatchesReference) {
  Rng rng(1311);
  int checked = 0, hits = 0;
  for (int i = 0; i < 5000; ++i) {
    const triangle3 tri(rng.Point(), rng.Point(), rng.Point());
    // Radius 0 (a ray-like sweep) for some cases.
    const bSphere3 s(rng.Point(15.0f), i % 10 == 0 ? 0.0f : rng.Uniform(0.0f, 3.0f));
    // Aimed near the triangle, so that many hit, faces, edges and corners.
    const point3 centroid = (tri.a + tri.b + tri.c) / 3.0f;
    const point3 move = (centroid + rng.Point(6.0f) - s.loc) * rng.Uniform(0.3f, 1.5f);
    const D3 a = ToD(tri.a), b = ToD(tri.b), c = ToD(tri.c);
    auto f = [&](double t) {
      const D3 p = At(ToD(s.loc), ToD(move), t);
      return Len(p - RefClosestTriangle(a, b, c, p)) - s.radius;
    };
    auto normal = [&](double t) {
      const D3 p = At(ToD(s.loc), ToD(move), t);
      const D3 d = p - RefClosestTriangle(a, b, c, p);
      if (Len(d) > 1e-3) return d * (1.0 / Len(d));
      // A point sphere on the face: the face's normal on the side it came from.
      D3 n = Cross(b - a, c - a);
      n = n * (1.0 / Len(n));
      return Dot(n, ToD(s.loc) - a) >= 0 ? n : n * -1.0;
    };
    const auto hit = Sweep(s, move, tri);
    if (CheckSweep(hit, f, 1e-4, i, normal)) ++checked;
    if (hit && !hit->startOverlap) {
      ++hits;
      const D3 centre = At(ToD(s.loc), ToD(move), hit->t);
      EXPECT_NEAR(Len(centre - ToD(hit->point)), s.radius, 1e-3) << i;
    }
  }
  EXPECT_GT(checked, 4800);
  EXPECT_GT(hits, 1000);
}

// --- degenerate input -------------------------------------------------------------------------

bool AllFinite(const std::optional<Contact>& c) {
  return !c || (IsFinite(c->normal) && std::isfinite(c->depth) && IsFinite(c->point));
}
bool AllFinite(const std::optional<SweepContact>& h) {
  return !h || (std::isfinite(h->t) && h->t >= 0.0f && h->t <= 1.0f && IsFinite(h->normal) &&
                IsFinite(h->point));
}

TEST(CollidePrimitives, ZeroRadiusAndZeroMoves) {
  const triangle3 floor({-1, 0, -1}, {-1, 0, 1}, {1, 0, -1});
  // A point sphere through the face: hits where the segment crosses it, normal facing the start.
  auto hit = Sweep(bSphere3(point3(-0.5f, 1, -0.5f), 0.0f), point3(0, -2, 0), floor);
  ASSERT_TRUE(hit);
  EXPECT_FLOAT_EQ(hit->t, 0.5f);
  EXPECT_EQ(hit->normal, point3(0, 1, 0));
  EXPECT_FALSE(hit->startOverlap);
  hit = Sweep(bSphere3(point3(-0.5f, -1, -0.5f), 0.0f), point3(0, 2, 0), floor);
  ASSERT_TRUE(hit);
  EXPECT_EQ(hit->normal, point3(0, -1, 0));
  // Two point spheres meeting head-on.
  hit = Sweep(bSphere3(point3(0, 0, 0), 0.0f), point3(2, 0, 0), bSphere3(point3(1, 0, 0), 0.0f));
  ASSERT_TRUE(hit);
  EXPECT_FLOAT_EQ(hit->t, 0.5f);
  EXPECT_EQ(hit->normal, point3(-1, 0, 0));
  // Zero moves: only a sphere already overlapping hits, at t = 0.
  const bSphere3 s(point3(0, 0.5f, 0), 1.0f);
  hit = Sweep(s, point3::Zero, floor);
  ASSERT_TRUE(hit);
  EXPECT_TRUE(hit->startOverlap);
  EXPECT_EQ(hit->t, 0.0f);
  EXPECT_FALSE(Sweep(bSphere3(point3(0, 2, 0), 1.0f), point3::Zero, floor));
  EXPECT_FALSE(
      Sweep(bSphere3(point3(0, 2, 0), 1.0f), point3::Zero, bSphere3(point3(0, 0, 0), 0.5f)));
  EXPECT_FALSE(Sweep(bSphere3(point3(0, 2, 0), 1.0f), point3::Zero, plane3(point3(0, 1, 0), 0.0f)));
  // Touching at the start: moving in hits at 0 without overlap, moving away does not hit.
  hit = Sweep(bSphere3(point3(0, 1, 0), 1.0f), point3(0, -1, 0), plane3(point3(0, 1, 0), 0.0f));
  ASSERT_TRUE(hit);
  EXPECT_EQ(hit->t, 0.0f);
  EXPECT_FALSE(hit->startOverlap);
  EXPECT_FALSE(Sweep(bSphere3(point3(0, 1, 0), 1.0f), point3(0, 1, 0), plane3(point3(0, 1, 0), 0)));
  // Coincident centres: +y, depth the radii's sum.
  const auto c = Collide(bSphere3(point3(1, 2, 3), 1.0f), bSphere3(point3(1, 2, 3), 2.0f));
  ASSERT_TRUE(c);
  EXPECT_EQ(c->normal, point3(0, 1, 0));
  EXPECT_FLOAT_EQ(c->depth, 3.0f);
}

TEST(CollidePrimitives, DegenerateTrianglesSweepAsSegmentsAndPoints) {
  Rng rng(1312);
  int hits = 0;
  for (int i = 0; i < 3000; ++i) {
    const point3 a = rng.Point(), b = rng.Point();
    const triangle3 tri = i % 3 == 0 ? triangle3(a, b, Lerp(a, b, 0.4f))
                                     : (i % 3 == 1 ? triangle3(a, a, b) : triangle3(a, a, a));
    const bSphere3 s(rng.Point(15.0f), rng.Uniform(0.1f, 3.0f));
    const point3 move = (a + rng.Point(3.0f) - s.loc) * rng.Uniform(0.3f, 1.5f);
    const auto hit = Sweep(s, move, tri);
    ASSERT_TRUE(AllFinite(hit)) << i;
    ASSERT_TRUE(AllFinite(Collide(s, tri))) << i;
    const D3 da = ToD(tri.a), db = ToD(tri.b), dc = ToD(tri.c);
    auto f = [&](double t) {
      const D3 p = At(ToD(s.loc), ToD(move), t);
      return Len(p - RefClosestTriangle(da, db, dc, p)) - s.radius;
    };
    auto normal = [&](double t) {
      const D3 p = At(ToD(s.loc), ToD(move), t);
      const D3 d = p - RefClosestTriangle(da, db, dc, p);
      return d * (1.0 / Len(d));
    };
    CheckSweep(hit, f, 1e-4, i, normal);
    if (hit) ++hits;
  }
  EXPECT_GT(hits, 500);
}

TEST(CollidePrimitives, LargeCoordinatesStayAccurate) {
  // Everything offset by 1e6: the float inputs keep about 0.06 of precision there, and the
  // results must be as good as that, with no NaN.
  Rng rng(1313);
  const point3 far(1e6f, -1e6f, 1e6f);
  for (int i = 0; i < 2000; ++i) {
    const triangle3 tri(far + rng.Point(), far + rng.Point(), far + rng.Point());
    const bSphere3 s(far + rng.Point(15.0f), rng.Uniform(0.5f, 3.0f));
    const point3 move = (tri.a + rng.Point(3.0f) - s.loc) * rng.Uniform(0.3f, 1.5f);
    const auto c = Collide(s, tri);
    ASSERT_TRUE(AllFinite(c)) << i;
    const D3 q = RefClosestTriangle(ToD(tri.a), ToD(tri.b), ToD(tri.c), ToD(s.loc));
    EXPECT_NEAR(Len(ToD(ClosestPoint(tri, s.loc)) - ToD(s.loc)), Len(q - ToD(s.loc)), 0.5) << i;
    const auto hit = Sweep(s, move, tri);
    ASSERT_TRUE(AllFinite(hit)) << i;
    // The sweep works in double: against the reference as tightly as at the origin.
    const D3 da = ToD(tri.a), db = ToD(tri.b), dc = ToD(tri.c);
    auto f = [&](double t) {
      const D3 p = At(ToD(s.loc), ToD(move), t);
      return Len(p - RefClosestTriangle(da, db, dc, p)) - s.radius;
    };
    auto normal = [&](double t) {
      const D3 p = At(ToD(s.loc), ToD(move), t);
      const D3 d = p - RefClosestTriangle(da, db, dc, p);
      return d * (1.0 / Len(d));
    };
    CheckSweep(hit, f, 1e-4, i, normal);
    const bSphere3 o(far + rng.Point(), rng.Uniform(0.5f, 3.0f));
    ASSERT_TRUE(AllFinite(Collide(s, o)));
    ASSERT_TRUE(AllFinite(Sweep(s, move, o)));
    const aabb3 box(far - point3(1, 1, 1), far + point3(1, 2, 3));
    ASSERT_TRUE(AllFinite(Collide(s, box)));
  }
}

TEST(CollidePrimitives, NonFiniteAndNegativeInputNeverHit) {
  const triangle3 tri({0, 0, 0}, {0, 0, 1}, {1, 0, 0});
  const plane3 floor(point3(0, 1, 0), 0.0f);
  const bSphere3 good(point3(0.2f, 0.1f, 0.2f), 1.0f);
  for (const bSphere3& bad : {bSphere3(point3(kNaN, 0, 0), 1.0f), bSphere3(point3(0, 0, 0), kNaN),
                              bSphere3(point3(0, kInf, 0), 1.0f), bSphere3(point3(0, 0, 0), kInf),
                              bSphere3(point3(0, 0, 0), -1.0f)}) {
    EXPECT_FALSE(Collide(bad, tri));
    EXPECT_FALSE(Collide(bad, floor));
    EXPECT_FALSE(Collide(bad, good));
    EXPECT_FALSE(Collide(good, bad));
    EXPECT_FALSE(Collide(bad, aabb3({-1, -1, -1}, {1, 1, 1})));
    EXPECT_FALSE(Sweep(bad, point3(0, -1, 0), tri));
    EXPECT_FALSE(Sweep(bad, point3(0, -1, 0), floor));
    EXPECT_FALSE(Sweep(bad, point3(0, -1, 0), good));
  }
  EXPECT_FALSE(Sweep(good, point3(kNaN, 0, 0), tri));
  EXPECT_FALSE(Collide(good, triangle3({kNaN, 0, 0}, {0, 0, 1}, {1, 0, 0})));
  EXPECT_FALSE(Collide(good, plane3(point3(0, 0, 0), 0.0f)));  // zero normal
  EXPECT_FALSE(Sweep(good, point3(0, -1, 0), plane3(point3(0, 0, 0), 0.0f)));
}

}  // namespace
}  // namespace gimbal
