// plane3: construction, classification, intersection, convex splitting and transforms.
#include "gimbal/math/plane3.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "math/test_util.hpp"

namespace gimbal {
namespace {

using test::Rng;

bool HasNaN(const plane3& p) {
  return std::isnan(p.n.x) || std::isnan(p.n.y) || std::isnan(p.n.z) || std::isnan(p.d);
}

// z = 0 with the front at +z.
const plane3 kZ0(point3(0.0f, 0.0f, 1.0f), 0.0f);

// --- construction ---------------------------------------------------------------------------

TEST(Plane3, ClockwiseTriangleSeenFromMinusZFacesMinusZ) {
  const plane3 p(point3(0, 0, 0), point3(0, 1, 0), point3(1, 0, 0));
  EXPECT_EQ(p.n, point3(0, 0, -1));
  EXPECT_EQ(p.d, 0.0f);
  EXPECT_TRUE(p.IsValid());
  // The viewer at -z sees the front.
  EXPECT_GT(p.Distance(point3(0.2f, 0.2f, -3.0f)), 0.0f);

  // Reversed winding flips the normal.
  const plane3 q(point3(0, 0, 0), point3(1, 0, 0), point3(0, 1, 0));
  EXPECT_EQ(q.n, point3(0, 0, 1));

  // Shifted to z = 5: -5 + d = 0.
  const plane3 s(point3(0, 0, 5), point3(0, 1, 5), point3(1, 0, 5));
  EXPECT_EQ(s.n, point3(0, 0, -1));
  EXPECT_FLOAT_EQ(s.d, 5.0f);
  EXPECT_FLOAT_EQ(s.Distance(point3(3, -2, 0)), 5.0f);
}

TEST(Plane3, FromRandomTrianglesPassesThroughTheVertices) {
  Rng rng(11);
  for (int iter = 0; iter < 200; ++iter) {
    const point3 a = rng.Point(), b = rng.Point(), c = rng.Point();
    const point3 cross = (b - a) ^ (c - a);
    if (cross.Mag() < 1e-2f) continue;
    const plane3 p(a, b, c);
    EXPECT_NEAR(p.n.Mag(), 1.0f, 1e-6f);
    EXPECT_NEAR(p.Distance(a), 0.0f, 1e-4f);
    EXPECT_NEAR(p.Distance(b), 0.0f, 1e-4f);
    EXPECT_NEAR(p.Distance(c), 0.0f, 1e-4f);
    // Same direction as (b - a) ^ (c - a).
    EXPECT_NEAR(p.n * cross, cross.Mag(), 1e-4f * cross.Mag());
  }
}

TEST(Plane3, CollinearOrCoincidentPointsGiveAnInvalidPlane) {
  const point3 cases[][3] = {
      {{1, 2, 3}, {2, 4, 6}, {3, 6, 9}},     // collinear
      {{1, 1, 1}, {1, 1, 1}, {4, -2, 7}},    // two equal
      {{-3, 5, 2}, {-3, 5, 2}, {-3, 5, 2}},  // all equal
      {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}},
  };
  for (const auto& c : cases) {
    const plane3 p(c[0], c[1], c[2]);
    EXPECT_FALSE(HasNaN(p));
    EXPECT_FALSE(p.IsValid());
    EXPECT_EQ(p.n, point3::Zero);
    EXPECT_EQ(p.d, 0.0f);
  }
}

TEST(Plane3, FromPointNormalNormalizes) {
  const plane3 p = plane3::FromPointNormal(point3(1, 2, 3), point3(0, 0, 5));
  EXPECT_EQ(p.n, point3(0, 0, 1));
  EXPECT_FLOAT_EQ(p.d, -3.0f);
  EXPECT_FLOAT_EQ(p.Distance(point3(7, -1, 3)), 0.0f);

  Rng rng(12);
  for (int iter = 0; iter < 100; ++iter) {
    const point3 o = rng.Point(), dir = rng.UnitVector() * rng.Uniform(0.01f, 100.0f);
    const plane3 q = plane3::FromPointNormal(o, dir);
    EXPECT_NEAR(q.n.Mag(), 1.0f, 1e-6f);
    EXPECT_NEAR(q.n * dir, dir.Mag(), 1e-5f * dir.Mag());
    EXPECT_NEAR(q.Distance(o), 0.0f, 1e-5f);
  }
}

TEST(Plane3, DistanceIsSignedAlongTheNormal) {
  Rng rng(13);
  for (int iter = 0; iter < 100; ++iter) {
    const point3 o = rng.Point();
    const plane3 p = plane3::FromPointNormal(o, rng.UnitVector());
    const float s = rng.Uniform(-20.0f, 20.0f);
    EXPECT_NEAR(p.Distance(o + p.n * s), s, 1e-4f);
    EXPECT_NEAR(p.Flipped().Distance(o + p.n * s), -s, 1e-4f);
  }
}

// --- classification -------------------------------------------------------------------------

TEST(Plane3, ClassifyPoint) {
  EXPECT_EQ(kZ0.Classify(point3(3, 4, 1)), PlaneSide::Front);
  EXPECT_EQ(kZ0.Classify(point3(3, 4, -1)), PlaneSide::Back);
  EXPECT_EQ(kZ0.Classify(point3(3, 4, 0)), PlaneSide::Coplanar);
  // Within the default epsilon (1e-5) counts as on the plane.
  EXPECT_EQ(kZ0.Classify(point3(3, 4, 0.5e-5f)), PlaneSide::Coplanar);
  EXPECT_EQ(kZ0.Classify(point3(3, 4, -0.5e-5f)), PlaneSide::Coplanar);
  EXPECT_EQ(kZ0.Classify(point3(3, 4, 2e-5f)), PlaneSide::Front);
  EXPECT_EQ(kZ0.Classify(point3(3, 4, -2e-5f)), PlaneSide::Back);
  // A custom epsilon.
  EXPECT_EQ(kZ0.Classify(point3(0, 0, 0.05f), 0.1f), PlaneSide::Coplanar);
  EXPECT_EQ(kZ0.Classify(point3(0, 0, 0.2f), 0.1f), PlaneSide::Front);
}

TEST(Plane3, ClassifyPolygon) {
  const std::vector<point3> front = {{0, 0, 1}, {1, 0, 2}, {0, 1, 3}};
  const std::vector<point3> back = {{0, 0, -1}, {1, 0, -2}, {0, 1, -3}};
  const std::vector<point3> on = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  const std::vector<point3> touchFront = {{0, 0, 0}, {1, 0, 0}, {0, 1, 3}};
  const std::vector<point3> touchBack = {{0, 0, 0}, {1, 0, -2}, {0, 1, 0}};
  const std::vector<point3> spanning = {{0, 0, -1}, {1, 0, 1}, {0, 1, 0}};
  // Vertices within epsilon of the plane do not make the polygon spanning.
  const std::vector<point3> nearlyOn = {{0, 0, 1e-6f}, {1, 0, -1e-6f}, {0, 1, 0}};
  const std::vector<point3> nearlyFront = {{0, 0, -5e-6f}, {1, 0, 1}, {0, 1, 2}};
  EXPECT_EQ(kZ0.Classify(std::span<const point3>(front)), PlaneSide::Front);
  EXPECT_EQ(kZ0.Classify(std::span<const point3>(back)), PlaneSide::Back);
  EXPECT_EQ(kZ0.Classify(std::span<const point3>(on)), PlaneSide::Coplanar);
  EXPECT_EQ(kZ0.Classify(std::span<const point3>(touchFront)), PlaneSide::Front);
  EXPECT_EQ(kZ0.Classify(std::span<const point3>(touchBack)), PlaneSide::Back);
  EXPECT_EQ(kZ0.Classify(std::span<const point3>(spanning)), PlaneSide::Spanning);
  EXPECT_EQ(kZ0.Classify(std::span<const point3>(nearlyOn)), PlaneSide::Coplanar);
  EXPECT_EQ(kZ0.Classify(std::span<const point3>(nearlyFront)), PlaneSide::Front);
  EXPECT_EQ(kZ0.Classify(std::span<const point3>()), PlaneSide::Coplanar);
  // A larger epsilon swallows a small crossing.
  const std::vector<point3> small = {{0, 0, -0.01f}, {1, 0, 0.01f}, {0, 1, 1}};
  EXPECT_EQ(kZ0.Classify(std::span<const point3>(small)), PlaneSide::Spanning);
  EXPECT_EQ(kZ0.Classify(std::span<const point3>(small), 0.05f), PlaneSide::Front);
}

TEST(Plane3, ClassifySphere) {
  EXPECT_EQ(kZ0.Classify(bSphere3(1.0f, point3(5, 5, 2))), PlaneSide::Front);
  EXPECT_EQ(kZ0.Classify(bSphere3(1.0f, point3(5, 5, -2))), PlaneSide::Back);
  EXPECT_EQ(kZ0.Classify(bSphere3(1.0f, point3(5, 5, 0.5f))), PlaneSide::Spanning);
  EXPECT_EQ(kZ0.Classify(bSphere3(1.0f, point3(5, 5, 0))), PlaneSide::Spanning);
  // Touching counts as spanning.
  EXPECT_EQ(kZ0.Classify(bSphere3(1.0f, point3(5, 5, 1))), PlaneSide::Spanning);
  EXPECT_EQ(kZ0.Classify(bSphere3(1.0f, point3(5, 5, -1))), PlaneSide::Spanning);
  // A point sphere.
  EXPECT_EQ(kZ0.Classify(bSphere3(0.0f, point3(0, 0, 0))), PlaneSide::Spanning);
  EXPECT_EQ(kZ0.Classify(bSphere3(0.0f, point3(0, 0, 0.25f))), PlaneSide::Front);
}

// --- intersection ---------------------------------------------------------------------------

TEST(Plane3, IntersectSegment) {
  // Crossing.
  auto t = kZ0.IntersectSegment(point3(0, 0, -1), point3(0, 0, 3));
  ASSERT_TRUE(t.has_value());
  EXPECT_FLOAT_EQ(*t, 0.25f);
  t = kZ0.IntersectSegment(point3(1, 2, 3), point3(5, 2, -1));
  ASSERT_TRUE(t.has_value());
  EXPECT_FLOAT_EQ(*t, 0.75f);
  // Touching at either endpoint.
  t = kZ0.IntersectSegment(point3(1, 1, 0), point3(1, 1, 2));
  ASSERT_TRUE(t.has_value());
  EXPECT_EQ(*t, 0.0f);
  t = kZ0.IntersectSegment(point3(1, 1, -2), point3(1, 1, 0));
  ASSERT_TRUE(t.has_value());
  EXPECT_EQ(*t, 1.0f);
  // Parallel, in the plane, same side.
  EXPECT_FALSE(kZ0.IntersectSegment(point3(0, 0, 1), point3(5, 3, 1)).has_value());
  EXPECT_FALSE(kZ0.IntersectSegment(point3(0, 0, 0), point3(5, 3, 0)).has_value());
  EXPECT_FALSE(kZ0.IntersectSegment(point3(0, 0, 1), point3(5, 3, 4)).has_value());
  EXPECT_FALSE(kZ0.IntersectSegment(point3(0, 0, -1), point3(5, 3, -4)).has_value());
}

TEST(Plane3, IntersectSegmentRandomCrossings) {
  Rng rng(21);
  for (int iter = 0; iter < 200; ++iter) {
    const plane3 p = plane3::FromPointNormal(rng.Point(), rng.UnitVector());
    const point3 a = rng.Point(20.0f), b = rng.Point(20.0f);
    const float da = p.Distance(a), db = p.Distance(b);
    const auto t = p.IntersectSegment(a, b);
    if (std::fabs(da) < 1e-3f || std::fabs(db) < 1e-3f) continue;
    ASSERT_EQ(t.has_value(), (da > 0) != (db > 0)) << da << " " << db;
    if (!t) continue;
    EXPECT_GE(*t, 0.0f);
    EXPECT_LE(*t, 1.0f);
    EXPECT_NEAR(p.Distance(Lerp(a, b, *t)), 0.0f, 1e-4f);
  }
}

TEST(Plane3, IntersectRay) {
  auto t = kZ0.IntersectRay(ray3(point3(1, 2, -2), point3(0, 0, 1)));
  ASSERT_TRUE(t.has_value());
  EXPECT_FLOAT_EQ(*t, 2.0f);
  // t counts multiples of dir.
  t = kZ0.IntersectRay(ray3(point3(1, 2, -2), point3(0, 0, 2)));
  ASSERT_TRUE(t.has_value());
  EXPECT_FLOAT_EQ(*t, 1.0f);
  // From the front side going back.
  t = kZ0.IntersectRay(ray3(point3(0, 0, 3), point3(0.5f, 0, -1)));
  ASSERT_TRUE(t.has_value());
  EXPECT_FLOAT_EQ(*t, 3.0f);
  // Behind the origin: t = -2 is outside [0, inf).
  EXPECT_FALSE(kZ0.IntersectRay(ray3(point3(0, 0, -2), point3(0, 0, -1))).has_value());
  EXPECT_TRUE(kZ0.IntersectRay(ray3(point3(0, 0, -2), point3(0, 0, -1), -5.0f)).has_value());
  // Range limits (inclusive).
  EXPECT_FALSE(kZ0.IntersectRay(ray3(point3(0, 0, -2), point3(0, 0, 1), 0.0f, 1.5f)).has_value());
  EXPECT_TRUE(kZ0.IntersectRay(ray3(point3(0, 0, -2), point3(0, 0, 1), 0.0f, 2.0f)).has_value());
  EXPECT_TRUE(kZ0.IntersectRay(ray3(point3(0, 0, -2), point3(0, 0, 1), 2.0f, 3.0f)).has_value());
  EXPECT_FALSE(kZ0.IntersectRay(ray3(point3(0, 0, -2), point3(0, 0, 1), 2.5f, 3.0f)).has_value());
  // Parallel, also when the origin is in the plane.
  EXPECT_FALSE(kZ0.IntersectRay(ray3(point3(0, 0, 1), point3(1, 1, 0))).has_value());
  EXPECT_FALSE(kZ0.IntersectRay(ray3(point3(0, 0, 0), point3(1, 1, 0))).has_value());
}

// --- splitting ------------------------------------------------------------------------------

// A convex polygon: sorted angles on an ellipse in the xy plane, then a random rigid motion.
std::vector<point3> RandomConvexPolygon(Rng& rng, int n, bool regular) {
  std::vector<float> angles;
  const float start = rng.Angle();
  for (int k = 0; k < n; ++k)
    angles.push_back(regular ? start + kTwoPi * static_cast<float>(k) / static_cast<float>(n)
                             : rng.Uniform(0.0f, kTwoPi));
  std::sort(angles.begin(), angles.end());
  const float rx = rng.Uniform(0.5f, 5.0f), ry = regular ? rx : rng.Uniform(0.5f, 5.0f);
  const matrix4 m = rng.Rigid();
  std::vector<point3> poly;
  for (float a : angles) poly.push_back(point3(rx * std::cos(a), ry * std::sin(a), 0.0f) * m);
  return poly;
}

float MaxCoord(std::span<const point3> poly) {
  float s = 1.0f;
  for (const point3& p : poly) s = std::max({s, std::fabs(p.x), std::fabs(p.y), std::fabs(p.z)});
  return s;
}

// Convex with the winding of `normal`: every turn bends the same way.
::testing::AssertionResult IsConvex(std::span<const point3> poly, const point3& normal, float tol) {
  if (poly.size() < 3)
    return ::testing::AssertionFailure() << "only " << poly.size() << " vertices";
  const size_t n = poly.size();
  for (size_t i = 0; i < n; ++i) {
    const point3 &a = poly[i], &b = poly[(i + 1) % n], &c = poly[(i + 2) % n];
    const float turn = ((b - a) ^ (c - b)) * normal;
    if (turn < -tol) return ::testing::AssertionFailure() << "reflex at " << i << ": " << turn;
  }
  return ::testing::AssertionSuccess();
}

bool Contains(std::span<const point3> poly, const point3& p) {
  return std::find(poly.begin(), poly.end(), p) != poly.end();
}

void CheckSplit(const std::vector<point3>& poly, const plane3& pl) {
  std::vector<point3> front, back;
  const PlaneSide side = pl.Split(poly, front, back);
  ASSERT_EQ(side, pl.Classify(std::span<const point3>(poly)));
  const float scale = MaxCoord(poly);
  const float tol = kEpsilon + 2e-6f * scale;
  const point3 normal = PolygonNormal(poly).Normalized();
  const plane3 own = plane3::FromPointNormal(poly[0], normal);
  const float area = PolygonArea(poly);

  switch (side) {
    case PlaneSide::Front:
      EXPECT_EQ(front, poly);
      EXPECT_TRUE(back.empty());
      return;
    case PlaneSide::Back:
      EXPECT_EQ(back, poly);
      EXPECT_TRUE(front.empty());
      return;
    case PlaneSide::Coplanar:
      ADD_FAILURE() << "random plane coplanar with the polygon";
      return;
    case PlaneSide::Spanning:
      break;
  }
  EXPECT_TRUE(IsConvex(front, normal, 1e-5f * scale * scale));
  EXPECT_TRUE(IsConvex(back, normal, 1e-5f * scale * scale));
  for (const point3& p : front) {
    EXPECT_GE(pl.Distance(p), -tol);
    EXPECT_NEAR(own.Distance(p), 0.0f, tol);
    // Every output vertex is an input vertex or a point on the splitting plane.
    if (!Contains(poly, p)) {
      EXPECT_NEAR(pl.Distance(p), 0.0f, tol);
    }
  }
  for (const point3& p : back) {
    EXPECT_LE(pl.Distance(p), tol);
    EXPECT_NEAR(own.Distance(p), 0.0f, tol);
    if (!Contains(poly, p)) {
      EXPECT_NEAR(pl.Distance(p), 0.0f, tol);
    }
  }
  // Every input vertex survives in the part of its side.
  for (const point3& p : poly) {
    const PlaneSide s = pl.Classify(p);
    if (s != PlaneSide::Back) {
      EXPECT_TRUE(Contains(front, p));
    }
    if (s != PlaneSide::Front) {
      EXPECT_TRUE(Contains(back, p));
    }
  }
  // Winding preserved; areas add up.
  EXPECT_GT(PolygonNormal(front) * normal, 0.0f);
  EXPECT_GT(PolygonNormal(back) * normal, 0.0f);
  EXPECT_NEAR(PolygonArea(front) + PolygonArea(back), area, 1e-4f * area);
}

TEST(Plane3, SplitRandomConvexPolygons) {
  Rng rng(31);
  int spanning = 0;
  for (int iter = 0; iter < 400; ++iter) {
    const int n = 3 + iter % 14;
    const std::vector<point3> poly = RandomConvexPolygon(rng, n, iter % 2 == 0);
    // A plane through a random interior point with a random normal.
    point3 inner;
    float wsum = 0.0f;
    for (const point3& p : poly) {
      const float w = rng.Uniform(0.0f, 1.0f);
      inner += p * w;
      wsum += w;
    }
    inner /= wsum;
    point3 dir = rng.UnitVector();
    const point3 pn = PolygonNormal(poly).Normalized();
    // Keep away from the polygon's own plane so the split is well conditioned.
    if (std::fabs(dir * pn) > 0.95f) continue;
    const plane3 pl = plane3::FromPointNormal(inner, dir);
    spanning += pl.Classify(std::span<const point3>(poly)) == PlaneSide::Spanning;
    SCOPED_TRACE(::testing::Message() << "iter " << iter << " n " << n);
    CheckSplit(poly, pl);
    CheckSplit(poly, pl.Flipped());
  }
  EXPECT_GT(spanning, 300);
}

TEST(Plane3, SplitThroughVerticesPutsThemInBothParts) {
  // Diamond split along x = 0 through two of its vertices: no new vertices.
  const std::vector<point3> diamond = {{1, 0, 0}, {0, 1, 0}, {-1, 0, 0}, {0, -1, 0}};
  const plane3 pl(point3(1, 0, 0), 0.0f);
  std::vector<point3> front, back;
  EXPECT_EQ(pl.Split(diamond, front, back), PlaneSide::Spanning);
  EXPECT_EQ(front, (std::vector<point3>{{1, 0, 0}, {0, 1, 0}, {0, -1, 0}}));
  EXPECT_EQ(back, (std::vector<point3>{{0, 1, 0}, {-1, 0, 0}, {0, -1, 0}}));

  // Random polygons cut through two non-adjacent vertices.
  Rng rng(32);
  for (int iter = 0; iter < 200; ++iter) {
    const int n = 4 + iter % 10;
    const std::vector<point3> poly = RandomConvexPolygon(rng, n, iter % 2 == 0);
    const size_t i = static_cast<size_t>(iter) % static_cast<size_t>(n);
    const size_t j = (i + 2 + static_cast<size_t>(iter / 2) % static_cast<size_t>(n - 3)) %
                     static_cast<size_t>(n);
    const point3 pn = PolygonNormal(poly).Normalized();
    const plane3 cut = plane3::FromPointNormal(poly[i], (poly[j] - poly[i]) ^ pn);
    SCOPED_TRACE(::testing::Message() << "iter " << iter << " n " << n << " i " << i << " j " << j);
    ASSERT_EQ(cut.Classify(poly[i]), PlaneSide::Coplanar);
    ASSERT_EQ(cut.Classify(poly[j]), PlaneSide::Coplanar);
    CheckSplit(poly, cut);
    std::vector<point3> f, b;
    if (cut.Split(poly, f, b) == PlaneSide::Spanning) {
      EXPECT_TRUE(Contains(f, poly[i]) && Contains(b, poly[i]));
      EXPECT_TRUE(Contains(f, poly[j]) && Contains(b, poly[j]));
    }
  }
}

TEST(Plane3, SplitSharedEdgeGivesBothPolygonsTheSamePoint) {
  // Two triangles sharing the edge p-q walk it in opposite directions; a cut across it must
  // give both the same new vertex, bit for bit, or the pieces crack apart along the edge.
  Rng rng(77);
  int differentIfNaive = 0;
  for (int iter = 0; iter < 2000; ++iter) {
    const point3 p = rng.Point(10.0f), q = rng.Point(10.0f);
    const point3 r = rng.Point(10.0f), s = rng.Point(10.0f);
    const point3 mid = Lerp(p, q, 0.3f + 0.4f * float(iter % 7) / 7.0f);
    const plane3 cut = plane3::FromPointNormal(mid, (q - p) + rng.Point(1.0f));
    if (cut.Classify(p) == cut.Classify(q) || cut.Classify(p) == PlaneSide::Coplanar ||
        cut.Classify(q) == PlaneSide::Coplanar)
      continue;
    const std::vector<point3> one = {p, q, r}, two = {q, p, s};
    std::vector<point3> f1, b1, f2, b2;
    cut.Split(one, f1, b1);
    cut.Split(two, f2, b2);
    // The point on p-q is in both parts of both triangles; find it in the first's front part.
    std::vector<point3> onEdge1, onEdge2;
    for (const point3& v : f1)
      if (Contains(b1, v) && v != p && v != q) onEdge1.push_back(v);
    for (const point3& v : f2)
      if (Contains(b2, v) && v != p && v != q) onEdge2.push_back(v);
    // Each triangle has one or two new vertices; exactly one of them lies on p-q, and it is
    // the same point in both.
    int shared = 0;
    for (const point3& v : onEdge1) shared += Contains(onEdge2, v);
    EXPECT_GE(shared, 1) << "iter " << iter;
    const float da = cut.Distance(p), db = cut.Distance(q);
    differentIfNaive += Lerp(p, q, da / (da - db)) != Lerp(q, p, db / (db - da));
  }
  // The test would catch a direction-dependent split: the two directions often round apart.
  EXPECT_GT(differentIfNaive, 50);
}

TEST(Plane3, SplitCoplanarPolygonFollowsItsWinding) {
  // Clockwise seen from -z: its winding normal is -z.
  const std::vector<point3> tri = {{0, 0, 0}, {0, 1, 0}, {1, 0, 0}};
  const plane3 facingMinusZ(point3(0, 0, -1), 0.0f);
  std::vector<point3> front, back;
  EXPECT_EQ(facingMinusZ.Split(tri, front, back), PlaneSide::Coplanar);
  EXPECT_EQ(front, tri);
  EXPECT_TRUE(back.empty());
  EXPECT_EQ(facingMinusZ.Flipped().Split(tri, front, back), PlaneSide::Coplanar);
  EXPECT_TRUE(front.empty());
  EXPECT_EQ(back, tri);
  // Within epsilon of the plane still counts as coplanar.
  const std::vector<point3> nearly = {{0, 0, 1e-6f}, {0, 1, -1e-6f}, {1, 0, 0}};
  EXPECT_EQ(facingMinusZ.Split(nearly, front, back), PlaneSide::Coplanar);
  EXPECT_EQ(front, nearly);
  EXPECT_TRUE(back.empty());
}

TEST(Plane3, SplitOverwritesReusedOutputs) {
  const std::vector<point3> junk = {{9, 9, 9}, {8, 8, 8}, {7, 7, 7}, {6, 6, 6}};
  std::vector<point3> front = junk, back = junk;
  const std::vector<point3> above = {{0, 0, 1}, {0, 1, 2}, {1, 0, 1}};
  const std::vector<point3> below = {{0, 0, -1}, {0, 1, -2}, {1, 0, -1}};
  const std::vector<point3> across = {{0, 0, -1}, {0, 1, 1}, {1, 0, 1}};
  EXPECT_EQ(kZ0.Split(above, front, back), PlaneSide::Front);
  EXPECT_EQ(front, above);
  EXPECT_TRUE(back.empty());
  front = junk;
  back = junk;
  EXPECT_EQ(kZ0.Split(below, front, back), PlaneSide::Back);
  EXPECT_TRUE(front.empty());
  EXPECT_EQ(back, below);
  front = junk;
  back = junk;
  EXPECT_EQ(kZ0.Split(across, front, back), PlaneSide::Spanning);
  EXPECT_EQ(front.size(), 4u);  // two kept vertices + two crossings
  EXPECT_EQ(back.size(), 3u);   // one kept vertex + two crossings
  for (const point3& p : front) EXPECT_FALSE(Contains(junk, p));
  for (const point3& p : back) EXPECT_FALSE(Contains(junk, p));
  // The same vectors again, now for a coplanar polygon.
  const std::vector<point3> flat = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};  // winding normal +z
  EXPECT_EQ(kZ0.Split(flat, front, back), PlaneSide::Coplanar);
  EXPECT_EQ(front, flat);
  EXPECT_TRUE(back.empty());
}

// --- transform ------------------------------------------------------------------------------

matrix4 RandomAffine(Rng& rng) {
  auto scale = [&] {
    const float s = rng.Uniform(0.3f, 3.0f);
    return rng.Uniform(0.0f, 1.0f) < 0.2f ? -s : s;
  };
  const matrix4 shear(1, 0, 0, 0, rng.Uniform(-0.5f, 0.5f), 1, 0, 0, rng.Uniform(-0.5f, 0.5f),
                      rng.Uniform(-0.5f, 0.5f), 1, 0, 0, 0, 0, 1);
  return matrix4::Scale(point3(scale(), scale(), scale())) * shear * rng.Rotation().ToMatrix() *
         matrix4::Translation(rng.Point());
}

TEST(Plane3, TransformKeepsPointsOnThePlaneAndSidesApart) {
  Rng rng(41);
  for (int iter = 0; iter < 200; ++iter) {
    const matrix4 m = iter < 20 ? rng.Rigid() : RandomAffine(rng);
    const point3 o = rng.Point();
    const plane3 pl = plane3::FromPointNormal(o, rng.UnitVector());
    const plane3 out = Transform(pl, m);
    ASSERT_TRUE(out.IsValid());
    EXPECT_NEAR(out.n.Mag(), 1.0f, 1e-5f);
    // Tangent basis of the plane.
    const point3 u = (std::fabs(pl.n.x) < 0.9f ? point3::UnitX : point3::UnitY) ^ pl.n;
    const point3 tu = u.Normalized(), tv = pl.n ^ tu;
    for (int k = 0; k < 10; ++k) {
      const point3 q = o + tu * rng.Uniform(-10.0f, 10.0f) + tv * rng.Uniform(-10.0f, 10.0f);
      const point3 qm = q * m;
      EXPECT_NEAR(out.Distance(qm), 0.0f, 2e-5f * (1.0f + qm.Mag()))
          << "iter " << iter << " q " << q;
      // Off-plane points keep their side (the inverse transpose preserves the sign).
      const float s = rng.Uniform(0.5f, 5.0f) * (k % 2 ? 1.0f : -1.0f);
      const float dm = out.Distance((q + pl.n * s) * m);
      EXPECT_GT(dm * s, 0.0f) << "iter " << iter;
    }
  }
}

TEST(Plane3, TransformByTranslationAndUniformScale) {
  // z = 2 facing +z: n = (0,0,1), d = -2.
  const plane3 pl(point3(0, 0, 1), -2.0f);
  const plane3 moved = Transform(pl, matrix4::Translation(point3(1, 2, 3)));
  EXPECT_TRUE(ApproxEqual(moved.n, point3(0, 0, 1)));
  EXPECT_NEAR(moved.d, -5.0f, 1e-5f);
  const plane3 scaled = Transform(pl, matrix4::Scale(3.0f));
  EXPECT_TRUE(ApproxEqual(scaled.n, point3(0, 0, 1)));
  EXPECT_NEAR(scaled.d, -6.0f, 1e-5f);
  // Non-uniform scale tilts an oblique plane: x + y = 1 under Scale(2, 1, 1) is x/2 + y = 1.
  const plane3 oblique = plane3::FromPointNormal(point3(1, 0, 0), point3(1, 1, 0));
  const plane3 squashed = Transform(oblique, matrix4::Scale(point3(2, 1, 1)));
  const point3 expected = point3(0.5f, 1.0f, 0.0f).Normalized();
  EXPECT_TRUE(ApproxEqual(squashed.n, expected, 1e-5f)) << squashed.n;
  EXPECT_NEAR(squashed.Distance(point3(2, 0, 0)), 0.0f, 1e-5f);
  EXPECT_NEAR(squashed.Distance(point3(0, 1, 7)), 0.0f, 1e-5f);
}

// --- area -----------------------------------------------------------------------------------

TEST(Plane3, PolygonAreaOfKnownShapes) {
  const std::vector<point3> square = {{0, 0, 0}, {0, 1, 0}, {1, 1, 0}, {1, 0, 0}};
  EXPECT_FLOAT_EQ(PolygonArea(square), 1.0f);
  // Clockwise seen from -z: the vector area points to -z, length twice the area.
  EXPECT_EQ(PolygonNormal(square), point3(0, 0, -2));
  const std::vector<point3> tri = {{0, 0, 0}, {2, 0, 0}, {0, 3, 0}};
  EXPECT_FLOAT_EQ(PolygonArea(tri), 3.0f);
  EXPECT_EQ(PolygonNormal(tri), point3(0, 0, 6));
  const std::vector<point3> rect = {{0, 0, 0}, {0, 0, 4}, {0, 2.5f, 4}, {0, 2.5f, 0}};
  EXPECT_FLOAT_EQ(PolygonArea(rect), 10.0f);
  // Fewer than three vertices have no area.
  EXPECT_EQ(PolygonArea(std::span<const point3>()), 0.0f);
  const std::vector<point3> seg = {{0, 0, 0}, {5, 5, 5}};
  EXPECT_EQ(PolygonArea(seg), 0.0f);

  // Regular n-gons under random rigid motions: n/2 r^2 sin(2 pi / n).
  Rng rng(51);
  for (int n = 3; n <= 24; ++n) {
    const float r = rng.Uniform(0.5f, 5.0f);
    const matrix4 m = rng.Rigid();
    std::vector<point3> poly;
    for (int k = 0; k < n; ++k) {
      const double a = 2.0 * 3.14159265358979323846 * k / n;
      poly.push_back(
          point3(r * static_cast<float>(std::cos(a)), r * static_cast<float>(std::sin(a)), 0) * m);
    }
    const double expected = 0.5 * n * r * r * std::sin(2.0 * 3.14159265358979323846 / n);
    EXPECT_NEAR(PolygonArea(poly), expected, 1e-5 * expected * 10) << "n " << n;
  }
}

}  // namespace
}  // namespace gimbal
