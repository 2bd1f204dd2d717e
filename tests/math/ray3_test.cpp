// Ray queries on planes, spheres and boxes: Intersect's hit3 record and IntersectP against
// double-precision references over random rays (fixed seeds), and the boundary cases: range
// ends, parallel rays, axis-parallel rays, origins inside or on a face, degenerate input.
#include "gimbal/math/hit3.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <optional>
#include <vector>

#include "math/test_util.hpp"

namespace gimbal {
namespace {

using test::Rng;

constexpr float kInf = std::numeric_limits<float>::infinity();

using test::D3;
using test::ToD;

// Intersect with the checks every record must pass: IntersectP agrees on hit or miss, t is
// finite and in range, nothing is NaN, u, v and the ids are as documented for these shapes.
template <typename Shape>
std::optional<hit3> Query(const ray3& r, const Shape& s) {
  const std::optional<hit3> h = Intersect(r, s);
  EXPECT_EQ(IntersectP(r, s), h.has_value()) << "IntersectP disagrees";
  if (h) {
    EXPECT_TRUE(std::isfinite(h->t)) << h->t;
    EXPECT_TRUE(r.InRange(h->t)) << h->t << " not in [" << r.tMin << ", " << r.tMax << "]";
    EXPECT_TRUE(IsFinite(h->normal)) << h->normal;
    EXPECT_EQ(h->u, 0.0f);
    EXPECT_EQ(h->v, 0.0f);
    EXPECT_EQ(h->primitive, hit3::kNoId);
    EXPECT_EQ(h->instance, hit3::kNoId);
  }
  return h;
}

bool FrontFace(const hit3& h, const ray3& r) { return h.normal * r.dir < 0.0f; }

TEST(Hit3, LayoutAndDefaults) {
  // The layout the header documents byte by byte (static_asserts there too).
  EXPECT_EQ(sizeof(hit3), 32u);
  EXPECT_EQ(offsetof(hit3, t), 0u);
  EXPECT_EQ(offsetof(hit3, u), 4u);
  EXPECT_EQ(offsetof(hit3, v), 8u);
  EXPECT_EQ(offsetof(hit3, primitive), 12u);
  EXPECT_EQ(offsetof(hit3, instance), 16u);
  EXPECT_EQ(offsetof(hit3, normal), 20u);
  const hit3 h;
  EXPECT_EQ(h.t, kInf);
  EXPECT_EQ(h.u, 0.0f);
  EXPECT_EQ(h.v, 0.0f);
  EXPECT_EQ(h.primitive, 0xFFFFFFFFu);
  EXPECT_EQ(h.instance, 0xFFFFFFFFu);
  EXPECT_EQ(h.normal, point3::Zero);
}

// --- planes ---------------------------------------------------------------------------------

const plane3 kZ0(point3(0, 0, 1), 0.0f);

TEST(RayPlane, KnownCases) {
  // From behind (z < 0) towards the front: the back face; t as the member finds it.
  ray3 r(point3(1, 2, -2), point3(0, 0, 1));
  auto h = Query(r, kZ0);
  ASSERT_TRUE(h.has_value());
  EXPECT_EQ(h->t, 2.0f);
  EXPECT_EQ(h->t, *kZ0.IntersectRay(r));
  EXPECT_EQ(h->normal, kZ0.n);
  EXPECT_FALSE(FrontFace(*h, r));
  // From the front: the front face; t in multiples of dir.
  r = ray3(point3(0, 0, 3), point3(0.5f, 0, -2));
  h = Query(r, kZ0);
  ASSERT_TRUE(h.has_value());
  EXPECT_EQ(h->t, 1.5f);
  EXPECT_TRUE(FrontFace(*h, r));
  EXPECT_EQ(r.At(h->t), point3(0.75f, 0, 0));
  // Range ends are inclusive, one float step beyond is out.
  const point3 o(0, 0, -2), d(0, 0, 1);
  EXPECT_TRUE(Query(ray3(o, d, 0.0f, 2.0f), kZ0).has_value());
  EXPECT_FALSE(Query(ray3(o, d, 0.0f, std::nextafter(2.0f, 0.0f)), kZ0).has_value());
  EXPECT_TRUE(Query(ray3(o, d, 2.0f), kZ0).has_value());
  EXPECT_FALSE(Query(ray3(o, d, std::nextafter(2.0f, 3.0f)), kZ0).has_value());
  // Behind the origin only with a negative tMin.
  EXPECT_FALSE(Query(ray3(o, -d), kZ0).has_value());
  h = Query(ray3(o, -d, -kInf), kZ0);
  ASSERT_TRUE(h.has_value());
  EXPECT_EQ(h->t, -2.0f);
  // Origin on the plane: t = 0.
  h = Query(ray3(point3(3, 4, 0), point3(1, 0, 1)), kZ0);
  ASSERT_TRUE(h.has_value());
  EXPECT_EQ(h->t, 0.0f);
  // Parallel rays never hit, also when they lie in the plane; nor does a zero direction or a
  // degenerate plane.
  EXPECT_FALSE(Query(ray3(point3(0, 0, 1), point3(1, 1, 0)), kZ0).has_value());
  EXPECT_FALSE(Query(ray3(point3(0, 0, 0), point3(1, 1, 0)), kZ0).has_value());
  EXPECT_FALSE(Query(ray3(point3(0, 0, 0), point3(1, 1, 0), -kInf), kZ0).has_value());
  EXPECT_FALSE(Query(ray3(point3(0, 0, 1), point3::Zero), kZ0).has_value());
  EXPECT_FALSE(Query(ray3(point3(0, 0, 1), point3(0, 0, -1)), plane3()).has_value());
  // A crossing beyond float's range (subnormal direction nearly parallel) is no hit.
  EXPECT_FALSE(Query(ray3(point3(0, 0, 1e3f), point3(1, 0, -1e-40f)), kZ0).has_value());
}

TEST(RayPlane, MatchesDoubleReference) {
  Rng rng(31);
  int hits = 0, checked = 0;
  for (int iter = 0; iter < 5000; ++iter) {
    const plane3 p = plane3::FromPointNormal(rng.Point(), rng.UnitVector());
    const point3 o = rng.Point(20.0f);
    point3 d = rng.UnitVector() * rng.Uniform(0.05f, 5.0f);
    // Every fifth ray nearly parallel to the plane.
    if (iter % 5 == 0) d = (d - p.n * (p.n * d)) + p.n * rng.Uniform(-1e-3f, 1e-3f);
    const float t0 = iter % 4 == 1 ? rng.Uniform(-10.0f, 5.0f) : 0.0f;
    const float t1 = iter % 3 == 2 ? rng.Uniform(0.0f, 20.0f) : kInf;
    const ray3 r(o, d, t0, t1);
    const std::optional<hit3> h = Query(r, p);
    if (h) {
      EXPECT_EQ(h->normal, p.n);
    }
    // The reference, in double from the same float inputs.
    const D3 n = ToD(p.n), od = ToD(o), dd = ToD(d);
    const double denom = Dot(n, dd);
    if (denom == 0.0) {
      EXPECT_FALSE(h.has_value()) << "iter " << iter;
      continue;
    }
    const double t = -(Dot(n, od) + p.d) / denom;
    // The float t's error bound: its numerator's and its denominator's rounding, scaled.
    const double tol =
        4e-6 * (Len(od) + std::fabs(p.d) + std::fabs(t) * Len(dd)) / std::fabs(denom);
    if (std::fabs(t - t0) <= tol || std::fabs(t - t1) <= tol) continue;
    if (std::fabs(t) > 1e30) continue;
    ++checked;
    const bool refHit = t >= t0 && t <= t1;
    ASSERT_EQ(h.has_value(), refHit) << "iter " << iter << " t " << t;
    if (!h) continue;
    ++hits;
    EXPECT_NEAR(h->t, t, tol) << "iter " << iter;
    EXPECT_EQ(FrontFace(*h, r), denom < 0.0) << "iter " << iter;
  }
  EXPECT_GT(checked, 4900);
  EXPECT_GT(hits, 1800);
}

// --- spheres --------------------------------------------------------------------------------

TEST(RaySphere, KnownCases) {
  const bSphere3 s(1.0f, point3(0, 0, 5));
  // From outside: the entry, the front face, its normal outward with length the radius.
  ray3 r(point3(0, 0, 0), point3(0, 0, 2));
  auto h = Query(r, s);
  ASSERT_TRUE(h.has_value());
  EXPECT_EQ(h->t, 2.0f);
  EXPECT_EQ(h->normal, point3(0, 0, -1));
  EXPECT_TRUE(FrontFace(*h, r));
  // Larger spheres: the normal is not normalised.
  h = Query(ray3(point3(0, 0, 0), point3(0, 0, 1)), bSphere3(2.0f, point3(0, 0, 5)));
  ASSERT_TRUE(h.has_value());
  EXPECT_EQ(h->normal, point3(0, 0, -2));
  // From inside: the exit, the back face.
  r = ray3(point3(0, 0, 5.5f), point3(1, 0, 0));
  h = Query(r, s);
  ASSERT_TRUE(h.has_value());
  EXPECT_NEAR(h->t, std::sqrt(0.75f), 1e-6f);
  EXPECT_FALSE(FrontFace(*h, r));
  EXPECT_NEAR(h->normal.Mag(), 1.0f, 1e-6f);
  // From the centre.
  h = Query(ray3(point3(0, 0, 5), point3(0, -3, 0)), s);
  ASSERT_TRUE(h.has_value());
  EXPECT_FLOAT_EQ(h->t, 1.0f / 3.0f);
  EXPECT_TRUE(ApproxEqual(h->normal, point3(0, -1, 0)));
  // Range ends (entry at 4, exit at 6) inclusive; between them from outside the range: none.
  const point3 o(0, 0, 0), d(0, 0, 1);
  EXPECT_EQ(Query(ray3(o, d, 0.0f, 4.0f), s).value().t, 4.0f);
  EXPECT_FALSE(Query(ray3(o, d, 0.0f, std::nextafter(4.0f, 0.0f)), s).has_value());
  EXPECT_EQ(Query(ray3(o, d, 4.5f), s).value().t, 6.0f);
  EXPECT_EQ(Query(ray3(o, d, 6.0f), s).value().t, 6.0f);
  EXPECT_FALSE(Query(ray3(o, d, std::nextafter(6.0f, 7.0f)), s).has_value());
  EXPECT_FALSE(Query(ray3(o, d, 4.5f, 5.5f), s).has_value());
  // Behind the origin with a negative tMin.
  EXPECT_EQ(Query(ray3(point3(0, 0, 10), d, -100.0f), s).value().t, -6.0f);
  // Misses, a zero direction, a tangent ray.
  EXPECT_FALSE(Query(ray3(o, point3(0, 1, 0)), s).has_value());
  EXPECT_FALSE(Query(ray3(o, -d), s).has_value());
  EXPECT_FALSE(Query(ray3(point3(0, 0, 5), point3::Zero), s).has_value());
  h = Query(ray3(point3(1, 0, 0), d), s);
  ASSERT_TRUE(h.has_value());
  EXPECT_NEAR(h->t, 5.0f, 1e-3f);
  EXPECT_TRUE(ApproxEqual(h->normal, point3(1, 0, 0), 1e-3f));
  // A point sphere: hit through its centre, with a zero (not NaN) normal.
  h = Query(ray3(o, d), bSphere3(0.0f, point3(0, 0, 5)));
  ASSERT_TRUE(h.has_value());
  EXPECT_EQ(h->t, 5.0f);
  EXPECT_EQ(h->normal, point3::Zero);
}

TEST(RaySphere, MatchesDoubleReference) {
  Rng rng(32);
  int hits = 0, inside = 0, checked = 0;
  for (int iter = 0; iter < 5000; ++iter) {
    const bSphere3 s(rng.Uniform(0.1f, 5.0f), rng.Point());
    // Every fourth origin inside the sphere.
    const point3 o = iter % 4 == 0 ? s.loc + rng.UnitVector() * (s.radius * rng.Uniform(0, 0.95f))
                                   : rng.Point(20.0f);
    const point3 target = iter % 2 ? s.loc + rng.Point(1.5f * s.radius) : rng.Point(20.0f);
    const point3 d = (target - o) * rng.Uniform(0.1f, 3.0f);
    if (d.MagSquared() == 0.0f) continue;
    const float t0 = iter % 5 == 1 ? rng.Uniform(-2.0f, 2.0f) : 0.0f;
    const float t1 = iter % 7 == 3 ? rng.Uniform(0.0f, 3.0f) : kInf;
    const ray3 r(o, d, t0, t1);
    const std::optional<hit3> h = Query(r, s);
    // Roots of |o + t d - c| = R in double; skip grazing rays and roots at the range ends.
    const D3 oc = ToD(o) - ToD(s.loc), dd = ToD(d);
    const double a = Dot(dd, dd), b = Dot(oc, dd), c = Dot(oc, oc) - double(s.radius) * s.radius;
    const double disc = b * b - a * c;
    if (std::fabs(disc) < 1e-3 * a * s.radius * s.radius) continue;
    std::optional<double> ref;
    bool entering = false, nearEnd = false;
    if (disc > 0) {
      const double r0 = (-b - std::sqrt(disc)) / a, r1 = (-b + std::sqrt(disc)) / a;
      for (double root : {r0, r1})
        for (double end : {double(t0), double(t1)})
          nearEnd |= std::fabs(root - end) < 1e-4 * (1.0 + std::fabs(root));
      entering = r0 >= t0 && r0 <= t1;
      if (entering)
        ref = r0;
      else if (r1 >= t0 && r1 <= t1)
        ref = r1;
    }
    if (nearEnd) continue;
    ++checked;
    ASSERT_EQ(h.has_value(), ref.has_value()) << "iter " << iter;
    if (!h) continue;
    ++hits;
    inside += c < 0.0;
    EXPECT_NEAR(h->t, *ref, 1e-5 * (1.0 + std::fabs(*ref))) << "iter " << iter;
    // The normal: the reference point minus the centre, outward, about the radius long.
    const D3 n = (ToD(o) + dd * *ref) - ToD(s.loc);
    const double tol = 1e-5 * (1.0 + Len(ToD(o)) + Len(dd) * std::fabs(*ref));
    EXPECT_NEAR(h->normal.x, n.x, tol) << "iter " << iter;
    EXPECT_NEAR(h->normal.y, n.y, tol) << "iter " << iter;
    EXPECT_NEAR(h->normal.z, n.z, tol) << "iter " << iter;
    // The smaller root enters through the front face, the larger one leaves through the back.
    EXPECT_EQ(FrontFace(*h, r), entering) << "iter " << iter;
  }
  EXPECT_GT(checked, 4800);
  EXPECT_GT(hits, 1800);
  EXPECT_GT(inside, 900);
}

// --- boxes ----------------------------------------------------------------------------------

const aabb3 kCube(point3(-1, -1, -1), point3(1, 1, 1));

TEST(RayBox, KnownCases) {
  // Entering through the min-x face: the front face, unit normal -x.
  ray3 r(point3(-5, 0, 0), point3(1, 0, 0));
  auto h = Query(r, kCube);
  ASSERT_TRUE(h.has_value());
  EXPECT_EQ(h->t, 4.0f);
  EXPECT_EQ(h->normal, point3(-1, 0, 0));
  EXPECT_TRUE(FrontFace(*h, r));
  h = Query(ray3(point3(0, 0, 5), point3(0, 0, -2)), kCube);
  ASSERT_TRUE(h.has_value());
  EXPECT_EQ(h->t, 2.0f);
  EXPECT_EQ(h->normal, point3(0, 0, 1));
  // Starting inside: the exit, the back face; the solid interval starts at tMin.
  r = ray3(point3(0.5f, 0, 0), point3(1, 0, 0));
  h = Query(r, kCube);
  ASSERT_TRUE(h.has_value());
  EXPECT_EQ(h->t, 0.5f);
  EXPECT_EQ(h->normal, point3(1, 0, 0));
  EXPECT_FALSE(FrontFace(*h, r));
  EXPECT_EQ(kCube.IntersectRay(r)->first, 0.0f);
  // Origin on a face: a crossing at t = 0, leaving or entering.
  h = Query(ray3(point3(1, 0.5f, 0), point3(1, 0, 0)), kCube);
  ASSERT_TRUE(h.has_value());
  EXPECT_EQ(h->t, 0.0f);
  EXPECT_EQ(h->normal, point3(1, 0, 0));
  h = Query(ray3(point3(1, 0.5f, 0), point3(-1, 0, 0)), kCube);
  ASSERT_TRUE(h.has_value());
  EXPECT_EQ(h->t, 0.0f);
  EXPECT_EQ(h->normal, point3(1, 0, 0));
  // Axis-parallel rays (zero components): outside a slab misses, inside hits.
  EXPECT_FALSE(Query(ray3(point3(-5, 2, 0), point3(1, 0, 0)), kCube).has_value());
  h = Query(ray3(point3(-5, 0.9f, -0.9f), point3(1, 0, 0)), kCube);
  ASSERT_TRUE(h.has_value());
  EXPECT_EQ(h->t, 4.0f);
  EXPECT_EQ(h->normal, point3(-1, 0, 0));
  // Along a face plane (origin on a slab face, zero component): the boundary counts.
  for (const point3& o : {point3(-5, 1, 0), point3(-5, -1, 1), point3(-5, 1, 1)}) {
    h = Query(ray3(o, point3(2, 0, 0)), kCube);
    ASSERT_TRUE(h.has_value()) << o;
    EXPECT_EQ(h->t, 2.0f) << o;
    EXPECT_EQ(h->normal, point3(-1, 0, 0)) << o;
  }
  EXPECT_FALSE(
      Query(ray3(point3(-5, std::nextafter(1.0f, 2.0f), 0), point3(1, 0, 0)), kCube).has_value());
  // Along the face plane y = 1 from inside that face: leaves through x = 1.
  h = Query(ray3(point3(0, 1, 0), point3(1, 0, 0)), kCube);
  ASSERT_TRUE(h.has_value());
  EXPECT_EQ(h->t, 1.0f);
  EXPECT_EQ(h->normal, point3(1, 0, 0));
  // Diagonal through an edge: x and y tie, x's face is reported.
  h = Query(ray3(point3(-5, -5, 0), point3(1, 1, 0)), kCube);
  ASSERT_TRUE(h.has_value());
  EXPECT_EQ(h->t, 4.0f);
  EXPECT_EQ(h->normal, point3(-1, 0, 0));
  // Range ends (entry at 4, exit at 6) inclusive.
  const point3 o(-5, 0, 0), d(1, 0, 0);
  EXPECT_EQ(Query(ray3(o, d, 0.0f, 4.0f), kCube).value().t, 4.0f);
  EXPECT_FALSE(Query(ray3(o, d, 0.0f, std::nextafter(4.0f, 0.0f)), kCube).has_value());
  h = Query(ray3(o, d, 4.5f), kCube);
  ASSERT_TRUE(h.has_value());
  EXPECT_EQ(h->t, 6.0f);
  EXPECT_EQ(h->normal, point3(1, 0, 0));
  EXPECT_EQ(Query(ray3(o, d, 6.0f), kCube).value().t, 6.0f);
  EXPECT_FALSE(Query(ray3(o, d, std::nextafter(6.0f, 7.0f)), kCube).has_value());
  // Inside over the whole range: no face crossed, though the solid interval is there.
  r = ray3(o, d, 4.5f, 5.5f);
  EXPECT_FALSE(Query(r, kCube).has_value());
  EXPECT_TRUE(kCube.IntersectRay(r).has_value());
  // Behind the origin with a negative tMin.
  h = Query(ray3(point3(5, 0, 0), d, -100.0f), kCube);
  ASSERT_TRUE(h.has_value());
  EXPECT_EQ(h->t, -6.0f);
  EXPECT_EQ(h->normal, point3(-1, 0, 0));
  // A zero direction never hits, even inside; nor does an empty box. A flat box is a rectangle.
  EXPECT_FALSE(Query(ray3(point3(0, 0, 0), point3::Zero, -kInf), kCube).has_value());
  EXPECT_FALSE(Query(ray3(point3(0, 0, -5), d), aabb3()).has_value());
  const aabb3 flat(point3(-1, -1, 2), point3(1, 1, 2));
  r = ray3(point3(0.5f, 0.5f, 5), point3(0, 0, -1));
  h = Query(r, flat);
  ASSERT_TRUE(h.has_value());
  EXPECT_EQ(h->t, 3.0f);
  EXPECT_EQ(h->normal, point3(0, 0, 1));
  // A crossing beyond float's range (subnormal direction component) is no hit.
  EXPECT_FALSE(Query(ray3(point3(0, 0, -5), point3(0, 0, 1e-40f)), kCube).has_value());
}

// The first face crossing in the ray's range, from the six face rectangles in double, with how
// close the ray comes to any edge of the box or any range end (to skip where rounding decides).
struct BoxReference {
  std::optional<double> t;
  point3 normal;
  double edgeMargin = std::numeric_limits<double>::infinity();
  double endMargin = std::numeric_limits<double>::infinity();
};

BoxReference BoxOracle(const aabb3& box, const ray3& r) {
  BoxReference ref;
  const D3 o = ToD(r.origin), d = ToD(r.dir), lo = ToD(box.min), hi = ToD(box.max);
  for (int k = 0; k < 3; ++k) {
    if (d[k] == 0.0) {
      // Exactly on a slab face counts as inside; close to one, rounding decides.
      const double m = std::min(std::fabs(o[k] - lo[k]), std::fabs(o[k] - hi[k]));
      if (m > 0.0) ref.edgeMargin = std::min(ref.edgeMargin, m);
      continue;
    }
    for (int side = 0; side < 2; ++side) {
      const double plane = side == 0 ? lo[k] : hi[k];
      const double t = (plane - o[k]) / d[k];
      double inFace = std::numeric_limits<double>::infinity();
      for (int j = 0; j < 3; ++j) {
        if (j == k) continue;
        const double q = o[j] + t * d[j];
        inFace = std::min(inFace, std::min(q - lo[j], hi[j] - q));
      }
      if (d[(k + 1) % 3] != 0.0 || d[(k + 2) % 3] != 0.0)
        ref.edgeMargin = std::min(ref.edgeMargin, std::fabs(inFace));
      if (inFace < 0.0) continue;
      ref.endMargin =
          std::min(ref.endMargin,
                   std::min(std::fabs(t - r.tMin), std::fabs(t - r.tMax)) / (1.0 + std::fabs(t)));
      if (t < r.tMin || t > r.tMax || (ref.t && *ref.t <= t)) continue;
      ref.t = t;
      ref.normal = point3::Zero;
      ref.normal[k] = side == 0 ? -1.0f : 1.0f;
    }
  }
  return ref;
}

TEST(RayBox, MatchesDoubleReference) {
  Rng rng(33);
  int hits = 0, exits = 0, checked = 0;
  for (int iter = 0; iter < 8000; ++iter) {
    const point3 lo = rng.Point();
    const aabb3 box(
        lo, lo + point3(rng.Uniform(0.5f, 10), rng.Uniform(0.5f, 10), rng.Uniform(0.5f, 10)));
    const int kind = iter % 6;
    const auto inBox = [&](float lo01, float hi01) {
      return box.min + Mul(box.Extent(), point3(rng.Uniform(lo01, hi01), rng.Uniform(lo01, hi01),
                                                rng.Uniform(lo01, hi01)));
    };
    // Origins outside, inside (kind 4), exactly on a face (kind 5).
    point3 o = kind == 4 || kind == 5 ? inBox(0, 1) : rng.Point(25.0f);
    if (kind == 5) o[iter % 3] = (iter / 3) % 2 ? box.min[iter % 3] : box.max[iter % 3];
    const point3 target = kind == 3 ? rng.Point(25.0f) : inBox(-0.2f, 1.2f);
    point3 d = (target - o) * rng.Uniform(0.1f, 3.0f);
    // Axis-parallel: one or two zero components (kind 5 keeps the face's own axis).
    if (kind == 1 || kind == 5) d[(iter + 1) % 3] = 0.0f;
    if (kind == 2) {
      d[iter % 3] = 0.0f;
      d[(iter + 1) % 3] = 0.0f;
    }
    if (d.MagSquared() == 0.0f) continue;
    const float t0 = iter % 4 == 1 ? rng.Uniform(-1.0f, 1.0f) : 0.0f;
    const float t1 = iter % 3 == 2 ? rng.Uniform(0.0f, 2.0f) : kInf;
    const ray3 r(o, d, t0, t1);
    const std::optional<hit3> h = Query(r, box);
    const BoxReference ref = BoxOracle(box, r);
    if (ref.edgeMargin < 1e-4 || ref.endMargin < 1e-5) continue;
    ++checked;
    ASSERT_EQ(h.has_value(), ref.t.has_value()) << "iter " << iter;
    if (!h) continue;
    ++hits;
    EXPECT_NEAR(h->t, *ref.t, 1e-5 * (1.0 + std::fabs(*ref.t))) << "iter " << iter;
    EXPECT_EQ(h->normal, ref.normal) << "iter " << iter;
    exits += !FrontFace(*h, r);
    // The solid interval holds the surface hit.
    const auto interval = box.IntersectRay(r);
    ASSERT_TRUE(interval.has_value()) << "iter " << iter;
    EXPECT_TRUE(h->t == interval->first || h->t == interval->second) << "iter " << iter;
  }
  EXPECT_GT(checked, 7000);
  EXPECT_GT(hits, 2500);
  EXPECT_GT(exits, 1200);
}

// --- all three ------------------------------------------------------------------------------

TEST(RayQueries, DegenerateInputGivesNoNaN) {
  // Rays and shapes at the edges of the domain: Query checks that every record is finite and
  // in range and that IntersectP agrees; here only that nothing breaks.
  const float tiny = std::numeric_limits<float>::denorm_min();
  const float big = 1e30f;
  std::vector<ray3> rays;
  for (const point3& o : {point3(0, 0, 0), point3(0, 0, -5), point3(1, 1, 1), point3(-big, 0, 0),
                          point3(0.5f, 0.25f, 0)})
    for (const point3& d :
         {point3::Zero, point3(tiny, 0, 0), point3(0, 0, tiny), point3(1, tiny, -tiny),
          point3(big, big, big), point3(1, 0, 0), point3(0, 0, 1), point3(1e-20f, 1e-20f, 1e-20f)})
      for (float t0 : {0.0f, -kInf, 1.0f})
        for (float t1 : {kInf, 0.0f, 2.0f}) rays.emplace_back(o, d, t0, t1);
  int hits = 0;
  for (const ray3& r : rays) {
    for (const plane3& p : {kZ0, plane3(), plane3(point3(1, 0, 0), -1.0f)})
      hits += Query(r, p).has_value();
    for (const bSphere3& s : {bSphere3(1.0f, point3(0, 0, 0)), bSphere3(0.0f, point3(0, 0, 0)),
                              bSphere3(big, point3(0, 0, 0))})
      hits += Query(r, s).has_value();
    for (const aabb3& b : {kCube, aabb3(), aabb3(point3(1, 1, 1), point3(1, 1, 1)),
                           aabb3(point3(-kInf, -1, -1), point3(kInf, 1, 1))})
      hits += Query(r, b).has_value();
  }
  EXPECT_GT(hits, 100);
}

}  // namespace
}  // namespace gimbal
