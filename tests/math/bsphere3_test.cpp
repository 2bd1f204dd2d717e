// bSphere3: seed construction, Welzl's tight sphere against a brute-force oracle, Ritter,
// merging, overlap tests and ray hits.
#include "gimbal/math/bsphere3.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <list>
#include <optional>
#include <type_traits>
#include <vector>

#include "math/test_util.hpp"

namespace gimbal {
namespace {

using test::Rng;

// --- double-precision brute force -----------------------------------------------------------

struct V {
  double x = 0, y = 0, z = 0;
};
V operator-(V a, V b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
V operator+(V a, V b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
V operator*(V a, double s) { return {a.x * s, a.y * s, a.z * s}; }
double Dot(V a, V b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
V ToV(const point3& p) { return {p.x, p.y, p.z}; }

// Centre of the smallest sphere through the points (the circumcentre in their affine hull),
// from the linear system (c - a) . (q - a) = |q - a|^2 / 2; empty when degenerate.
std::optional<V> Circumcentre(const std::vector<V>& s) {
  const V a = s[0];
  if (s.size() == 1) return a;
  if (s.size() == 2) return (s[0] + s[1]) * 0.5;
  if (s.size() == 3) {
    const V u = s[1] - a, v = s[2] - a;
    const double uu = Dot(u, u), uv = Dot(u, v), vv = Dot(v, v);
    const double det = uu * vv - uv * uv;
    if (det <= 1e-12 * uu * vv) return std::nullopt;
    const double p = 0.5 * uu, q = 0.5 * vv;
    const double su = (p * vv - uv * q) / det, sv = (uu * q - uv * p) / det;
    return a + u * su + v * sv;
  }
  const V u = s[1] - a, v = s[2] - a, w = s[3] - a;
  // Rows u, v, w; right-hand side half squared lengths; Cramer's rule.
  auto det3 = [](V r0, V r1, V r2) {
    return r0.x * (r1.y * r2.z - r1.z * r2.y) - r0.y * (r1.x * r2.z - r1.z * r2.x) +
           r0.z * (r1.x * r2.y - r1.y * r2.x);
  };
  const double det = det3(u, v, w);
  if (std::fabs(det) <= 1e-9 * std::sqrt(Dot(u, u) * Dot(v, v) * Dot(w, w))) return std::nullopt;
  const V b{0.5 * Dot(u, u), 0.5 * Dot(v, v), 0.5 * Dot(w, w)};
  const double x = det3({b.x, u.y, u.z}, {b.y, v.y, v.z}, {b.z, w.y, w.z}) / det;
  const double y = det3({u.x, b.x, u.z}, {v.x, b.y, v.z}, {w.x, b.z, w.z}) / det;
  const double z = det3({u.x, u.y, b.x}, {v.x, v.y, b.y}, {w.x, w.y, b.z}) / det;
  return a + V{x, y, z};
}

// The minimal radius: the optimal sphere is the circumsphere of 1..4 of the points, so the
// smallest "farthest point" distance over all those candidate centres is the answer.
double BruteForceRadius(std::span<const point3> points) {
  std::vector<V> p;
  for (const point3& q : points) p.push_back(ToV(q));
  const size_t n = p.size();
  double best = std::numeric_limits<double>::infinity();
  auto consider = [&](const std::vector<V>& support) {
    const auto c = Circumcentre(support);
    if (!c) return;
    double r2 = 0.0;
    for (const V& q : p) r2 = std::max(r2, Dot(q - *c, q - *c));
    best = std::min(best, std::sqrt(r2));
  };
  for (size_t i = 0; i < n; ++i) {
    consider({p[i]});
    for (size_t j = i + 1; j < n; ++j) {
      consider({p[i], p[j]});
      for (size_t k = j + 1; k < n; ++k) {
        consider({p[i], p[j], p[k]});
        for (size_t l = k + 1; l < n; ++l) consider({p[i], p[j], p[k], p[l]});
      }
    }
  }
  return best;
}

// Every point inside, with slack for the float centre.
::testing::AssertionResult ContainsAll(const bSphere3& s, std::span<const point3> points) {
  const float tol = 1e-6f * std::max(1.0f, s.radius + s.loc.Mag());
  for (size_t i = 0; i < points.size(); ++i)
    if (!s.Contains(points[i], tol))
      return ::testing::AssertionFailure()
             << "point " << i << " " << points[i] << " at distance " << Distance(points[i], s.loc)
             << " > radius " << s.radius;
  return ::testing::AssertionSuccess();
}

// Checks Tight on `points`: containment and minimality. For clouds too large for the brute
// force the points near the boundary are used: their minimal sphere is a lower bound.
void CheckTight(std::span<const point3> points) {
  const bSphere3 s = bSphere3::Tight(points);
  ASSERT_TRUE(IsFinite(s.loc));
  ASSERT_TRUE(std::isfinite(s.radius));
  EXPECT_TRUE(ContainsAll(s, points));
  std::vector<point3> subset;
  if (points.size() <= 10) {
    subset.assign(points.begin(), points.end());
  } else {
    for (const point3& p : points)
      if (Distance(p, s.loc) >= s.radius * (1.0f - 1e-5f)) subset.push_back(p);
    ASSERT_GE(subset.size(), 1u);
    ASSERT_LE(subset.size(), 12u) << "too many boundary points for the brute force";
  }
  const double lower = BruteForceRadius(subset);
  EXPECT_NEAR(s.radius, lower, 1e-4 * lower + 1e-6) << points.size() << " points";
}

std::vector<point3> Cloud(Rng& rng, size_t n) {
  const point3 centre = rng.Point(50.0f);
  const float r = rng.Uniform(0.1f, 20.0f);
  std::vector<point3> pts;
  for (size_t i = 0; i < n; ++i) pts.push_back(centre + rng.Point(r));
  return pts;
}

// --- seed constructor -----------------------------------------------------------------------

TEST(BSphere3, SeedConstructorUsesTheFarthestPoint) {
  const std::vector<point3> pts = {{1, 0, 0}, {0, -3, 0}, {0, 0, 2}, {1, 1, 1}};
  const bSphere3 s(point3::Zero, pts.begin(), pts.end());
  EXPECT_EQ(s.loc, point3::Zero);
  EXPECT_FLOAT_EQ(s.radius, 3.0f);
  // Any iterator type; the span overload agrees.
  const std::list<point3> lst(pts.begin(), pts.end());
  const point3 c(1, 1, 0);
  const bSphere3 a(c, lst.begin(), lst.end());
  const bSphere3 b(c, std::span<const point3>(pts));
  EXPECT_EQ(a.loc, c);
  EXPECT_FLOAT_EQ(a.radius, std::sqrt(17.0f));  // (0,-3,0): 1 + 16
  EXPECT_EQ(a.radius, b.radius);
  // No points: radius 0.
  EXPECT_EQ(bSphere3(c, pts.begin(), pts.begin()).radius, 0.0f);

  Rng rng(1);
  for (int iter = 0; iter < 50; ++iter) {
    const std::vector<point3> cloud = Cloud(rng, 1 + static_cast<size_t>(iter) * 7);
    const point3 centre = rng.Point(50.0f);
    const bSphere3 sp(centre, std::span<const point3>(cloud));
    double r2 = 0.0;
    for (const point3& p : cloud)
      r2 = std::max(r2, Dot(ToV(p) - ToV(centre), ToV(p) - ToV(centre)));
    EXPECT_NEAR(sp.radius, std::sqrt(r2), 1e-6 * std::sqrt(r2));
  }
}

// Centre and radius in either order make the same sphere; the iterator form takes iterators only.
TEST(BSphere3, RadiusAndCentreInEitherOrder) {
  const point3 c(1, -2, 3);
  constexpr bSphere3 a(2.5f, point3(1, -2, 3)), b(point3(1, -2, 3), 2.5f);
  static_assert(a.radius == 2.5f && b.radius == 2.5f && a.loc.y == -2.0f && b.loc.y == -2.0f);
  EXPECT_EQ(bSphere3(c, 0.5f).loc, c);
  EXPECT_EQ(bSphere3(c, 0.5f).radius, 0.5f);
  EXPECT_EQ(bSphere3(0.5f, c).loc, c);
  EXPECT_EQ(bSphere3(0.5f, c).radius, 0.5f);
  static_assert(!std::is_constructible_v<bSphere3, point3, int, int>);
  static_assert(std::is_constructible_v<bSphere3, point3, const point3*, const point3*>);
}

// --- Tight ----------------------------------------------------------------------------------

TEST(BSphere3, TightOfNothingOrOnePoint) {
  const bSphere3 e = bSphere3::Tight({});
  EXPECT_EQ(e.radius, 0.0f);
  EXPECT_EQ(e.loc, point3::Zero);
  const point3 p(3, -4, 5);
  const bSphere3 one = bSphere3::Tight(std::span<const point3>(&p, 1));
  EXPECT_EQ(one.radius, 0.0f);
  EXPECT_EQ(one.loc, p);
}

TEST(BSphere3, TightOfKnownSets) {
  // Two points: the diameter sphere.
  const std::vector<point3> two = {{-1, 2, 3}, {3, 2, 3}};
  bSphere3 s = bSphere3::Tight(two);
  EXPECT_FLOAT_EQ(s.radius, 2.0f);
  EXPECT_TRUE(ApproxEqual(s.loc, point3(1, 2, 3)));
  // Obtuse triangle: the longest side's diameter sphere, not the circumcircle.
  const std::vector<point3> obtuse = {{-2, 0, 0}, {2, 0, 0}, {0, 0.5f, 0}};
  s = bSphere3::Tight(obtuse);
  EXPECT_FLOAT_EQ(s.radius, 2.0f);
  EXPECT_TRUE(ApproxEqual(s.loc, point3(0, 0, 0)));
  // Equilateral triangle of side sqrt(3): circumradius 1.
  const float h = std::sqrt(3.0f) / 2.0f;
  const std::vector<point3> equi = {{1, 0, 0}, {-0.5f, h, 0}, {-0.5f, -h, 0}};
  s = bSphere3::Tight(equi);
  EXPECT_NEAR(s.radius, 1.0f, 1e-6f);
  EXPECT_TRUE(ApproxEqual(s.loc, point3(0, 0, 0), 1e-6f));
  // Regular tetrahedron (alternate cube corners): circumradius sqrt(3).
  const std::vector<point3> tet = {{1, 1, 1}, {1, -1, -1}, {-1, 1, -1}, {-1, -1, 1}};
  s = bSphere3::Tight(tet);
  EXPECT_NEAR(s.radius, std::sqrt(3.0f), 1e-6f);
  EXPECT_TRUE(ApproxEqual(s.loc, point3(0, 0, 0), 1e-6f));
  // The cube's eight corners plus its centre.
  std::vector<point3> cube = {{0, 0, 0}};
  for (int i = 0; i < 8; ++i)
    cube.push_back(point3(i & 1 ? 1.0f : -1.0f, i & 2 ? 1.0f : -1.0f, i & 4 ? 1.0f : -1.0f));
  s = bSphere3::Tight(cube);
  EXPECT_NEAR(s.radius, std::sqrt(3.0f), 1e-6f);
}

TEST(BSphere3, TightOfRandomCloudsIsMinimal) {
  Rng rng(2);
  for (size_t n : {1u, 2u, 3u, 4u, 5u, 6u, 8u, 10u}) {
    for (int iter = 0; iter < 40; ++iter) {
      SCOPED_TRACE(::testing::Message() << "n " << n << " iter " << iter);
      CheckTight(Cloud(rng, n));
    }
  }
  for (size_t n : {100u, 1000u, 10000u}) {
    for (int iter = 0; iter < 3; ++iter) {
      SCOPED_TRACE(::testing::Message() << "n " << n << " iter " << iter);
      CheckTight(Cloud(rng, n));
    }
  }
}

TEST(BSphere3, TightOfPointsOnASphere) {
  Rng rng(3);
  for (size_t n : {2u, 3u, 4u, 5u, 7u, 10u, 1000u}) {
    for (int iter = 0; iter < 10; ++iter) {
      SCOPED_TRACE(::testing::Message() << "n " << n << " iter " << iter);
      const point3 c = rng.Point(20.0f);
      const float r = rng.Uniform(0.5f, 10.0f);
      std::vector<point3> pts;
      for (size_t i = 0; i < n; ++i) pts.push_back(c + rng.UnitVector() * r);
      if (n <= 10) {
        CheckTight(pts);
      } else {
        // Many points all over the sphere: it is their minimal sphere.
        const bSphere3 s = bSphere3::Tight(pts);
        EXPECT_TRUE(ContainsAll(s, pts));
        EXPECT_NEAR(s.radius, r, 1e-5f * r);
        EXPECT_TRUE(ApproxEqual(s.loc, c, 1e-4f * r)) << s.loc << " vs " << c;
      }
    }
  }
}

TEST(BSphere3, TightOfDegenerateSets) {
  Rng rng(4);
  for (int iter = 0; iter < 30; ++iter) {
    const point3 o = rng.Point(20.0f), u = rng.UnitVector(), v = rng.UnitVector();
    const point3 w = (u ^ v).Normalized();
    const point3 v2 = (w ^ u).Normalized();
    for (size_t n : {3u, 5u, 10u, 200u}) {
      SCOPED_TRACE(::testing::Message() << "iter " << iter << " n " << n);
      // Collinear: the diameter sphere of the extremes.
      std::vector<point3> line;
      float lo = 1e30f, hi = -1e30f;
      for (size_t i = 0; i < n; ++i) {
        const float t = rng.Uniform(-10.0f, 10.0f);
        lo = std::min(lo, t);
        hi = std::max(hi, t);
        line.push_back(o + u * t);
      }
      const bSphere3 sl = bSphere3::Tight(line);
      EXPECT_TRUE(ContainsAll(sl, line));
      EXPECT_NEAR(sl.radius, 0.5f * (hi - lo), 1e-4f * (hi - lo) + 1e-5f);
      if (n <= 10) CheckTight(line);
      // Coplanar.
      std::vector<point3> flat;
      for (size_t i = 0; i < n; ++i)
        flat.push_back(o + u * rng.Uniform(-10.0f, 10.0f) + v2 * rng.Uniform(-10.0f, 10.0f));
      CheckTight(flat);
      // Cocircular: points on one circle.
      std::vector<point3> ring;
      const float r = rng.Uniform(1.0f, 10.0f);
      for (size_t i = 0; i < n; ++i) {
        const float a = rng.Angle();
        ring.push_back(o + u * (r * std::cos(a)) + v2 * (r * std::sin(a)));
      }
      if (n <= 10) CheckTight(ring);
      if (n >= 10) {
        const bSphere3 sr = bSphere3::Tight(ring);
        EXPECT_TRUE(ContainsAll(sr, ring));
        EXPECT_LE(sr.radius, r * (1.0f + 1e-5f));
      }
    }
  }
}

TEST(BSphere3, TightWithDuplicatedPoints) {
  Rng rng(5);
  for (int iter = 0; iter < 40; ++iter) {
    SCOPED_TRACE(::testing::Message() << "iter " << iter);
    // 2..5 distinct points, each repeated 2..3 times, shuffled by construction order.
    const size_t k = 2 + static_cast<size_t>(iter) % 4;
    const std::vector<point3> base = Cloud(rng, k);
    std::vector<point3> pts;
    for (int rep = 0; rep < 2 + iter % 2; ++rep)
      for (const point3& p : base) pts.push_back(p);
    const bSphere3 s = bSphere3::Tight(pts);
    EXPECT_TRUE(ContainsAll(s, pts));
    const double expected = BruteForceRadius(base);
    EXPECT_NEAR(s.radius, expected, 1e-4 * expected);
    if (pts.size() <= 10) CheckTight(pts);
  }
  // All identical.
  const point3 p(7.5f, -2.25f, 100.0f);
  const std::vector<point3> same(500, p);
  const bSphere3 s = bSphere3::Tight(same);
  EXPECT_EQ(s.loc, p);
  EXPECT_EQ(s.radius, 0.0f);
  EXPECT_TRUE(s.Contains(p));
}

TEST(BSphere3, TightIsOrderIndependent) {
  Rng rng(6);
  std::vector<point3> pts = Cloud(rng, 300);
  const bSphere3 a = bSphere3::Tight(pts);
  std::reverse(pts.begin(), pts.end());
  const bSphere3 b = bSphere3::Tight(pts);
  EXPECT_NEAR(a.radius, b.radius, 1e-5f * a.radius);
  EXPECT_TRUE(ApproxEqual(a.loc, b.loc, 1e-3f * a.radius));
}

// --- Ritter vs Tight vs seed ----------------------------------------------------------------

TEST(BSphere3, RitterIsBetweenTightAndLoose) {
  Rng rng(7);
  for (size_t n : {1u, 2u, 3u, 5u, 20u, 100u, 1000u, 10000u}) {
    for (int iter = 0; iter < (n <= 100 ? 20 : 2); ++iter) {
      SCOPED_TRACE(::testing::Message() << "n " << n << " iter " << iter);
      const std::vector<point3> pts = Cloud(rng, n);
      const bSphere3 tight = bSphere3::Tight(pts);
      const bSphere3 ritter = bSphere3::Ritter(pts);
      point3 centroid;
      for (const point3& p : pts) centroid += p;
      centroid /= static_cast<float>(n);
      const bSphere3 seed(centroid, std::span<const point3>(pts));
      EXPECT_TRUE(ContainsAll(ritter, pts));
      const float slack = 1e-6f * (1.0f + tight.radius);
      EXPECT_LE(tight.radius, ritter.radius + slack);
      EXPECT_LE(ritter.radius, 1.2f * tight.radius + slack);
      EXPECT_LE(tight.radius, seed.radius + slack);
    }
  }
  EXPECT_EQ(bSphere3::Ritter({}).radius, 0.0f);
}

// --- Merge, Intersect, Contains -------------------------------------------------------------

TEST(BSphere3, MergeIsTheSmallestSphereAroundBoth) {
  const bSphere3 a(1.0f, point3(0, 0, 0)), b(2.0f, point3(5, 0, 0));
  bSphere3 m = bSphere3::Merge(a, b);
  EXPECT_FLOAT_EQ(m.radius, 4.0f);  // spans x from -1 to 7
  EXPECT_TRUE(ApproxEqual(m.loc, point3(3, 0, 0)));
  // Nested: the outer one.
  const bSphere3 big(5.0f, point3(1, 1, 1)), small(1.0f, point3(2, 1, 1));
  m = bSphere3::Merge(big, small);
  EXPECT_EQ(m.radius, big.radius);
  EXPECT_EQ(m.loc, big.loc);
  m = bSphere3::Merge(small, big);
  EXPECT_EQ(m.radius, big.radius);
  EXPECT_EQ(m.loc, big.loc);
  // Identical and concentric.
  m = bSphere3::Merge(a, a);
  EXPECT_EQ(m.radius, a.radius);
  EXPECT_EQ(m.loc, a.loc);
  m = bSphere3::Merge(bSphere3(3.0f, point3(2, 2, 2)), bSphere3(1.0f, point3(2, 2, 2)));
  EXPECT_EQ(m.radius, 3.0f);

  Rng rng(8);
  for (int iter = 0; iter < 500; ++iter) {
    const bSphere3 p(rng.Uniform(0.0f, 5.0f), rng.Point()), q(rng.Uniform(0.0f, 5.0f), rng.Point());
    const bSphere3 s = bSphere3::Merge(p, q);
    const double d = Distance(p.loc, q.loc);
    const double expected = std::max({static_cast<double>(p.radius), static_cast<double>(q.radius),
                                      0.5 * (d + p.radius + q.radius)});
    EXPECT_NEAR(s.radius, expected, 1e-5 * expected);
    const float tol = 1e-5f * (1.0f + s.radius);
    EXPECT_LE(Distance(p.loc, s.loc) + p.radius, s.radius + tol);
    EXPECT_LE(Distance(q.loc, s.loc) + q.radius, s.radius + tol);
  }
}

TEST(BSphere3, Intersect) {
  const bSphere3 a(1.0f, point3(0, 0, 0));
  const bSphere3 separated(1.0f, point3(3, 0, 0)), touching(1.0f, point3(0, 2, 0)),
      overlapping(1.0f, point3(0, 0, 1.5f)), nested(0.25f, point3(0.1f, 0, 0));
  EXPECT_FALSE(bSphere3::Intersect(a, separated));
  EXPECT_FALSE(bSphere3::Intersect(separated, a));
  EXPECT_TRUE(bSphere3::Intersect(a, touching));
  EXPECT_TRUE(bSphere3::Intersect(touching, a));
  EXPECT_TRUE(bSphere3::Intersect(a, overlapping));
  EXPECT_TRUE(bSphere3::Intersect(a, nested));
  EXPECT_TRUE(bSphere3::Intersect(nested, a));
  EXPECT_TRUE(bSphere3::Intersect(a, a));
  EXPECT_FALSE(bSphere3::Intersect(a, bSphere3(1.0f, point3(2.001f, 0, 0))));
}

TEST(BSphere3, FreeMergeAndIntersectAgreeWithTheStatics) {
  const bSphere3 a(1.0f, point3(0, 0, 0));
  // Touching counts (exactly representable: centres 3 apart, radii 1 and 2).
  EXPECT_TRUE(Intersect(a, bSphere3(2.0f, point3(0, 3, 0))));
  EXPECT_TRUE(Intersect(bSphere3(2.0f, point3(0, 0, -3)), a));
  EXPECT_FALSE(Intersect(a, bSphere3(2.0f, point3(0, std::nextafter(3.0f, 4.0f), 0))));
  EXPECT_TRUE(Intersect(a, a));
  const bSphere3 m = Merge(a, bSphere3(2.0f, point3(5, 0, 0)));
  EXPECT_FLOAT_EQ(m.radius, 4.0f);
  EXPECT_TRUE(ApproxEqual(m.loc, point3(3, 0, 0)));

  Rng rng(13);
  for (int iter = 0; iter < 2000; ++iter) {
    const bSphere3 p(rng.Uniform(0.0f, 5.0f), rng.Point()), q(rng.Uniform(0.0f, 5.0f), rng.Point());
    EXPECT_EQ(Intersect(p, q), bSphere3::Intersect(p, q));
    EXPECT_EQ(Intersect(q, p), bSphere3::Intersect(p, q));
    const bSphere3 s = Merge(p, q), t = bSphere3::Merge(p, q);
    EXPECT_EQ(s.radius, t.radius);
    EXPECT_EQ(s.loc, t.loc);
    // The merged sphere holds both (within rounding) and meets each.
    const float tol = 1e-5f * (1.0f + s.radius);
    EXPECT_LE(Distance(p.loc, s.loc) + p.radius, s.radius + tol);
    EXPECT_LE(Distance(q.loc, s.loc) + q.radius, s.radius + tol);
    EXPECT_TRUE(Intersect(s, p) && Intersect(s, q));
  }
}

TEST(BSphere3, ContainsSphere) {
  const bSphere3 big(2.0f, point3(0, 0, 0));
  EXPECT_TRUE(big.Contains(bSphere3(1.0f, point3(0.5f, 0, 0))));
  EXPECT_TRUE(big.Contains(bSphere3(1.0f, point3(1, 0, 0))));  // internally tangent
  EXPECT_TRUE(big.Contains(big));
  EXPECT_FALSE(big.Contains(bSphere3(1.0f, point3(1.5f, 0, 0))));  // sticks out
  EXPECT_FALSE(big.Contains(bSphere3(3.0f, point3(0, 0, 0))));     // larger
  EXPECT_FALSE(big.Contains(bSphere3(0.5f, point3(5, 0, 0))));     // disjoint
  EXPECT_FALSE(bSphere3(1.0f, point3(0.5f, 0, 0)).Contains(big));
  // Points.
  EXPECT_TRUE(big.Contains(point3(0, 2, 0)));
  EXPECT_FALSE(big.Contains(point3(0, 2.001f, 0)));
  EXPECT_TRUE(big.Contains(point3(0, 2.001f, 0), 0.01f));
}

// --- IntersectRay ---------------------------------------------------------------------------

// Nearest root of |o + t d - c| = r within [tMin, tMax], in double.
std::optional<double> RayReference(const bSphere3& s, const ray3& r) {
  const V oc = ToV(r.origin) - ToV(s.loc), d = ToV(r.dir);
  const double a = Dot(d, d), b = Dot(oc, d), c = Dot(oc, oc) - double(s.radius) * s.radius;
  const double disc = b * b - a * c;
  if (disc < 0.0 || a == 0.0) return std::nullopt;
  const double t0 = (-b - std::sqrt(disc)) / a, t1 = (-b + std::sqrt(disc)) / a;
  if (t0 >= r.tMin && t0 <= r.tMax) return t0;
  if (t1 >= r.tMin && t1 <= r.tMax) return t1;
  return std::nullopt;
}

TEST(BSphere3, IntersectRayCases) {
  const bSphere3 s(1.0f, point3(0, 0, 5));
  // From outside: the entry.
  auto t = s.IntersectRay(ray3(point3(0, 0, 0), point3(0, 0, 1)));
  ASSERT_TRUE(t.has_value());
  EXPECT_FLOAT_EQ(*t, 4.0f);
  t = s.IntersectRay(ray3(point3(0, 0, 0), point3(0, 0, 2)));
  ASSERT_TRUE(t.has_value());
  EXPECT_FLOAT_EQ(*t, 2.0f);
  // From the far side.
  t = s.IntersectRay(ray3(point3(0, 0, 10), point3(0, 0, -1)));
  ASSERT_TRUE(t.has_value());
  EXPECT_FLOAT_EQ(*t, 4.0f);
  // Origin inside: the exit.
  t = s.IntersectRay(ray3(point3(0, 0, 5), point3(1, 0, 0)));
  ASSERT_TRUE(t.has_value());
  EXPECT_FLOAT_EQ(*t, 1.0f);
  t = s.IntersectRay(ray3(point3(0, 0, 5.5f), point3(0, 0, -1)));
  ASSERT_TRUE(t.has_value());
  EXPECT_FLOAT_EQ(*t, 1.5f);
  // Misses: sideways, pointing away.
  EXPECT_FALSE(s.IntersectRay(ray3(point3(0, 0, 0), point3(0, 1, 0))).has_value());
  EXPECT_FALSE(s.IntersectRay(ray3(point3(0, 0, 0), point3(0, 0, -1))).has_value());
  EXPECT_FALSE(s.IntersectRay(ray3(point3(0, 0, 0), point3(0, 0, 0))).has_value());
  // Nearly tangent: just inside and just outside the silhouette; exactly tangent.
  t = s.IntersectRay(ray3(point3(0.999f, 0, 0), point3(0, 0, 1)));
  ASSERT_TRUE(t.has_value());
  EXPECT_NEAR(*t, 5.0f - std::sqrt(1.0f - 0.999f * 0.999f), 1e-4f);
  EXPECT_FALSE(s.IntersectRay(ray3(point3(1.001f, 0, 0), point3(0, 0, 1))).has_value());
  t = s.IntersectRay(ray3(point3(1, 0, 0), point3(0, 0, 1)));
  ASSERT_TRUE(t.has_value());
  EXPECT_NEAR(*t, 5.0f, 1e-3f);
  // Range limits: entry at 4, exit at 6 (inclusive).
  EXPECT_FALSE(s.IntersectRay(ray3(point3(0, 0, 0), point3(0, 0, 1), 0.0f, 3.9f)).has_value());
  t = s.IntersectRay(ray3(point3(0, 0, 0), point3(0, 0, 1), 0.0f, 4.0f));
  ASSERT_TRUE(t.has_value());
  EXPECT_FLOAT_EQ(*t, 4.0f);
  t = s.IntersectRay(ray3(point3(0, 0, 0), point3(0, 0, 1), 4.5f));
  ASSERT_TRUE(t.has_value());
  EXPECT_FLOAT_EQ(*t, 6.0f);
  EXPECT_FALSE(s.IntersectRay(ray3(point3(0, 0, 0), point3(0, 0, 1), 6.5f)).has_value());
  EXPECT_FALSE(s.IntersectRay(ray3(point3(0, 0, 0), point3(0, 0, 1), 4.5f, 5.5f)).has_value());
  // A negative tMin reaches behind the origin.
  t = s.IntersectRay(ray3(point3(0, 0, 10), point3(0, 0, 1), -100.0f));
  ASSERT_TRUE(t.has_value());
  EXPECT_FLOAT_EQ(*t, -6.0f);
}

TEST(BSphere3, IntersectRayRandomMatchesReference) {
  Rng rng(9);
  int hits = 0;
  for (int iter = 0; iter < 2000; ++iter) {
    const bSphere3 s(rng.Uniform(0.1f, 5.0f), rng.Point());
    const point3 o = rng.Point(20.0f);
    // Aim near the sphere half the time.
    const point3 target = iter % 2 ? s.loc + rng.Point(1.5f * s.radius) : rng.Point(20.0f);
    const point3 d = (target - o) * rng.Uniform(0.1f, 3.0f);
    const float t0 = iter % 5 == 0 ? rng.Uniform(-2.0f, 2.0f) : 0.0f;
    const float t1 =
        iter % 7 == 0 ? rng.Uniform(0.0f, 3.0f) : std::numeric_limits<float>::infinity();
    const ray3 r(o, d, t0, t1);
    const auto got = s.IntersectRay(r);
    const auto ref = RayReference(s, r);
    // Skip grazing rays and roots on the range ends, where rounding decides.
    const V oc = ToV(o) - ToV(s.loc), dv = ToV(d);
    const double b = Dot(oc, dv), a = Dot(dv, dv), c = Dot(oc, oc) - double(s.radius) * s.radius;
    const double disc = b * b - a * c;
    if (std::fabs(disc) < 1e-3 * a * s.radius * s.radius) continue;
    if (disc > 0) {
      const double r0 = (-b - std::sqrt(disc)) / a, r1 = (-b + std::sqrt(disc)) / a;
      bool nearEnd = false;
      for (double root : {r0, r1})
        for (double end : {double(t0), double(t1)})
          nearEnd |= std::fabs(root - end) < 1e-4 * (1.0 + std::fabs(root));
      if (nearEnd) continue;
    }
    ASSERT_EQ(got.has_value(), ref.has_value()) << "iter " << iter;
    if (!got) continue;
    ++hits;
    EXPECT_NEAR(*got, *ref, 1e-5 * (1.0 + std::fabs(*ref))) << "iter " << iter;
  }
  EXPECT_GT(hits, 300);
}

TEST(BSphere3, IntersectRayFarAwaySphere) {
  // A unit sphere 1e4 away: cancellation must not lose the hit or its position.
  Rng rng(10);
  for (float dist : {1e3f, 1e4f, 3e4f}) {
    for (int iter = 0; iter < 200; ++iter) {
      const point3 dir = rng.UnitVector();
      const bSphere3 s(1.0f, dir * dist);
      // Aim at a point well within the silhouette.
      const point3 aim = s.loc + rng.UnitVector() * rng.Uniform(0.0f, 0.7f);
      const ray3 r(point3::Zero, aim.Normalized());
      const auto got = s.IntersectRay(r);
      const auto ref = RayReference(s, r);
      ASSERT_TRUE(ref.has_value());
      ASSERT_TRUE(got.has_value()) << "dist " << dist << " iter " << iter;
      // The float t cannot beat the spacing of floats near dist; allow a few ulps.
      EXPECT_NEAR(*got, *ref, 4.0 * dist * std::numeric_limits<float>::epsilon() + 1e-6)
          << "dist " << dist << " iter " << iter;
    }
  }
}

}  // namespace
}  // namespace gimbal
