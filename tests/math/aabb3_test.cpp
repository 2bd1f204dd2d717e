// aabb3: emptiness, growth, measures, containment, the slab ray test against a face-by-face
// oracle, and transforms against the box of the transformed corners.
#include "gimbal/math/aabb3.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <vector>

#include "math/test_util.hpp"

namespace gimbal {
namespace {

using test::Rng;

constexpr float kInf = std::numeric_limits<float>::infinity();

TEST(Aabb3, DefaultIsEmpty) {
  const aabb3 b;
  EXPECT_TRUE(b.IsEmpty());
  EXPECT_EQ(b.min, point3(kInf, kInf, kInf));
  EXPECT_EQ(b.max, point3(-kInf, -kInf, -kInf));
  EXPECT_EQ(b.Volume(), 0.0f);
  EXPECT_EQ(b.SurfaceArea(), 0.0f);
  EXPECT_FALSE(b.Contains(point3(0, 0, 0)));
  const aabb3 unit(point3(0, 0, 0), point3(1, 1, 1));
  EXPECT_FALSE(b.Overlaps(unit));
  EXPECT_FALSE(unit.Overlaps(b));
  EXPECT_FALSE(b.Overlaps(b));
  EXPECT_TRUE(aabb3::FromPoints({}).IsEmpty());
  // Inverted on one axis is empty too.
  EXPECT_TRUE(aabb3(point3(0, 0, 0), point3(1, -1, 1)).IsEmpty());
  // A single point is not empty.
  EXPECT_FALSE(aabb3(point3(1, 2, 3), point3(1, 2, 3)).IsEmpty());
}

TEST(Aabb3, ExpandAndUnion) {
  aabb3 b;
  b.Expand(point3(1, 2, 3));
  EXPECT_FALSE(b.IsEmpty());
  EXPECT_EQ(b.min, point3(1, 2, 3));
  EXPECT_EQ(b.max, point3(1, 2, 3));
  b.Expand(point3(-1, 5, 3)).Expand(point3(0, 0, 7));
  EXPECT_EQ(b.min, point3(-1, 0, 3));
  EXPECT_EQ(b.max, point3(1, 5, 7));
  // Expanding by an empty box changes nothing; an empty box expanded by b becomes b.
  const aabb3 before = b;
  b.Expand(aabb3());
  EXPECT_EQ(b.min, before.min);
  EXPECT_EQ(b.max, before.max);
  aabb3 e;
  e.Expand(b);
  EXPECT_EQ(e.min, b.min);
  EXPECT_EQ(e.max, b.max);

  const aabb3 p(point3(0, 0, 0), point3(1, 1, 1)), q(point3(2, -1, 0.5f), point3(3, 0.5f, 4));
  const aabb3 u = Union(p, q);
  EXPECT_EQ(u.min, point3(0, -1, 0));
  EXPECT_EQ(u.max, point3(3, 1, 4));
  EXPECT_EQ(Union(p, aabb3()).min, p.min);
  EXPECT_EQ(Union(aabb3(), p).max, p.max);
  EXPECT_TRUE(Union(aabb3(), aabb3()).IsEmpty());

  Rng rng(1);
  std::vector<point3> pts;
  point3 lo(kInf, kInf, kInf), hi(-kInf, -kInf, -kInf);
  for (int i = 0; i < 500; ++i) {
    const point3 v = rng.Point(100.0f);
    pts.push_back(v);
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], v[k]);
      hi[k] = std::max(hi[k], v[k]);
    }
  }
  const aabb3 f = aabb3::FromPoints(pts);
  EXPECT_EQ(f.min, lo);
  EXPECT_EQ(f.max, hi);
  for (const point3& v : pts) EXPECT_TRUE(f.Contains(v));
}

TEST(Aabb3, Measures) {
  const aabb3 b(point3(1, 2, 3), point3(4, 8, 5));
  EXPECT_EQ(b.Center(), point3(2.5f, 5, 4));
  EXPECT_EQ(b.Extent(), point3(3, 6, 2));
  EXPECT_FLOAT_EQ(b.SurfaceArea(), 72.0f);  // 2 (18 + 12 + 6)
  EXPECT_FLOAT_EQ(b.Volume(), 36.0f);
  EXPECT_EQ(b.LongestAxis(), 1);
  EXPECT_EQ(aabb3(point3(0, 0, 0), point3(5, 1, 2)).LongestAxis(), 0);
  EXPECT_EQ(aabb3(point3(0, 0, 0), point3(1, 2, 3)).LongestAxis(), 2);
  EXPECT_EQ(aabb3(point3(-9, 0, 0), point3(-8, 0.5f, 0.25f)).LongestAxis(), 0);
  // Flat and point boxes.
  const aabb3 flat(point3(0, 0, 0), point3(2, 3, 0));
  EXPECT_EQ(flat.Volume(), 0.0f);
  EXPECT_FLOAT_EQ(flat.SurfaceArea(), 12.0f);
  const aabb3 pt(point3(1, 1, 1), point3(1, 1, 1));
  EXPECT_EQ(pt.Volume(), 0.0f);
  EXPECT_EQ(pt.SurfaceArea(), 0.0f);
  EXPECT_EQ(pt.Center(), point3(1, 1, 1));
}

TEST(Aabb3, ContainsAndOverlaps) {
  const aabb3 b(point3(0, 0, 0), point3(2, 2, 2));
  EXPECT_TRUE(b.Contains(point3(1, 1, 1)));
  EXPECT_TRUE(b.Contains(point3(0, 0, 0)));  // boundary counts
  EXPECT_TRUE(b.Contains(point3(2, 2, 2)));
  EXPECT_TRUE(b.Contains(point3(2, 0, 1)));
  EXPECT_FALSE(b.Contains(point3(2.001f, 1, 1)));
  EXPECT_FALSE(b.Contains(point3(1, -0.001f, 1)));
  EXPECT_FALSE(b.Contains(point3(1, 1, 3)));

  EXPECT_TRUE(b.Overlaps(aabb3(point3(1, 1, 1), point3(3, 3, 3))));           // overlapping
  EXPECT_TRUE(b.Overlaps(aabb3(point3(2, 0, 0), point3(3, 2, 2))));           // touching faces
  EXPECT_TRUE(b.Overlaps(aabb3(point3(2, 2, 2), point3(3, 3, 3))));           // touching corners
  EXPECT_TRUE(b.Overlaps(aabb3(point3(0.5f, 0.5f, 0.5f), point3(1, 1, 1))));  // nested
  EXPECT_TRUE(aabb3(point3(0.5f, 0.5f, 0.5f), point3(1, 1, 1)).Overlaps(b));
  EXPECT_FALSE(b.Overlaps(aabb3(point3(2.5f, 0, 0), point3(3, 2, 2))));
  EXPECT_FALSE(b.Overlaps(aabb3(point3(0, 0, -3), point3(2, 2, -0.5f))));
  // Separated along one axis only still means disjoint.
  EXPECT_FALSE(b.Overlaps(aabb3(point3(-1, 3, -1), point3(3, 4, 3))));

  // Randomly: overlap iff some point is in both (checked on the intersection box).
  Rng rng(2);
  for (int i = 0; i < 500; ++i) {
    const point3 a0 = rng.Point(), b0 = rng.Point();
    const aabb3 p(a0, a0 + point3(rng.Uniform(0, 5), rng.Uniform(0, 5), rng.Uniform(0, 5)));
    const aabb3 q(b0, b0 + point3(rng.Uniform(0, 5), rng.Uniform(0, 5), rng.Uniform(0, 5)));
    const point3 lo = Max(p.min, q.min), hi = Min(p.max, q.max);
    const bool expected = lo.x <= hi.x && lo.y <= hi.y && lo.z <= hi.z;
    EXPECT_EQ(p.Overlaps(q), expected);
    EXPECT_EQ(q.Overlaps(p), expected);
    if (expected) {
      EXPECT_TRUE(p.Contains((lo + hi) * 0.5f) && q.Contains((lo + hi) * 0.5f));
    }
  }
}

TEST(Aabb3, FreeOverlapsAndUnionAgreeWithTheMembers) {
  const aabb3 b(point3(0, 0, 0), point3(2, 2, 2));
  // Touching faces, edges and corners count; a gap of one float step does not.
  EXPECT_TRUE(Overlaps(b, aabb3(point3(2, 0, 0), point3(3, 2, 2))));
  EXPECT_TRUE(Overlaps(b, aabb3(point3(2, 2, -1), point3(3, 3, 0))));
  EXPECT_TRUE(Overlaps(aabb3(point3(2, 2, 2), point3(3, 3, 3)), b));
  EXPECT_FALSE(Overlaps(b, aabb3(point3(std::nextafter(2.0f, 3.0f), 0, 0), point3(3, 2, 2))));
  EXPECT_FALSE(Overlaps(b, aabb3()));
  EXPECT_FALSE(Overlaps(aabb3(), aabb3()));
  static_assert(
      Overlaps(aabb3(point3(0, 0, 0), point3(1, 1, 1)), aabb3(point3(1, 1, 1), point3(2, 2, 2))));

  Rng rng(12);
  for (int i = 0; i < 2000; ++i) {
    const point3 a0 = rng.Point(), b0 = rng.Point();
    const aabb3 p(a0, a0 + point3(rng.Uniform(0, 8), rng.Uniform(0, 8), rng.Uniform(0, 8)));
    aabb3 q(b0, b0 + point3(rng.Uniform(0, 8), rng.Uniform(0, 8), rng.Uniform(0, 8)));
    // Every fourth pair shares a face plane exactly.
    if (i % 4 == 0) {
      q.max.x = p.max.x + (q.max.x - q.min.x);
      q.min.x = p.max.x;
    }
    EXPECT_EQ(Overlaps(p, q), p.Overlaps(q));
    EXPECT_EQ(Overlaps(q, p), p.Overlaps(q));
    const aabb3 u = Union(p, q);
    EXPECT_TRUE(u.Contains(p.min) && u.Contains(p.max) && u.Contains(q.min) && u.Contains(q.max));
    EXPECT_EQ(u.min, Min(p.min, q.min));
    EXPECT_EQ(u.max, Max(p.max, q.max));
  }
}

// --- IntersectRay ---------------------------------------------------------------------------

struct D3 {
  double v[3];
};

// The oracle: where the line crosses the six face rectangles (in double); the box interval is
// between the first and last crossing, clipped to the ray's range.
std::optional<std::pair<double, double>> FaceOracle(const aabb3& box, const ray3& r) {
  const D3 o{{r.origin.x, r.origin.y, r.origin.z}}, d{{r.dir.x, r.dir.y, r.dir.z}};
  const D3 lo{{box.min.x, box.min.y, box.min.z}}, hi{{box.max.x, box.max.y, box.max.z}};
  double first = std::numeric_limits<double>::infinity(), last = -first;
  for (int k = 0; k < 3; ++k) {
    if (d.v[k] == 0.0) continue;
    for (double plane : {lo.v[k], hi.v[k]}) {
      const double t = (plane - o.v[k]) / d.v[k];
      bool onFace = true;
      for (int j = 0; j < 3; ++j) {
        if (j == k) continue;
        const double q = o.v[j] + t * d.v[j];
        onFace &= q >= lo.v[j] - 1e-9 && q <= hi.v[j] + 1e-9;
      }
      if (onFace) {
        first = std::min(first, t);
        last = std::max(last, t);
      }
    }
  }
  if (first > last) return std::nullopt;
  first = std::max(first, static_cast<double>(r.tMin));
  last = std::min(last, static_cast<double>(r.tMax));
  if (first > last) return std::nullopt;
  return std::make_pair(first, last);
}

TEST(Aabb3, IntersectRayKnownCases) {
  const aabb3 b(point3(-1, -1, -1), point3(1, 1, 1));
  auto hit = b.IntersectRay(ray3(point3(-5, 0, 0), point3(1, 0, 0)));
  ASSERT_TRUE(hit.has_value());
  EXPECT_FLOAT_EQ(hit->first, 4.0f);
  EXPECT_FLOAT_EQ(hit->second, 6.0f);
  // Negative direction.
  hit = b.IntersectRay(ray3(point3(0, 0, 5), point3(0, 0, -2)));
  ASSERT_TRUE(hit.has_value());
  EXPECT_FLOAT_EQ(hit->first, 2.0f);
  EXPECT_FLOAT_EQ(hit->second, 3.0f);
  // Starting inside: from tMin to the exit.
  hit = b.IntersectRay(ray3(point3(0.5f, 0, 0), point3(1, 0, 0)));
  ASSERT_TRUE(hit.has_value());
  EXPECT_EQ(hit->first, 0.0f);
  EXPECT_FLOAT_EQ(hit->second, 0.5f);
  // Axis-parallel ray outside a slab misses; inside it hits.
  EXPECT_FALSE(b.IntersectRay(ray3(point3(-5, 2, 0), point3(1, 0, 0))).has_value());
  EXPECT_TRUE(b.IntersectRay(ray3(point3(-5, 0.9f, -0.9f), point3(1, 0, 0))).has_value());
  // Along a face (origin on the boundary plane, zero component): boundary counts.
  hit = b.IntersectRay(ray3(point3(-5, 1, 0), point3(1, 0, 0)));
  ASSERT_TRUE(hit.has_value());
  EXPECT_FLOAT_EQ(hit->first, 4.0f);
  hit = b.IntersectRay(ray3(point3(-5, 0, -1), point3(1, 0, 0)));
  ASSERT_TRUE(hit.has_value());
  EXPECT_FLOAT_EQ(hit->second, 6.0f);
  // Pointing away, behind the origin.
  EXPECT_FALSE(b.IntersectRay(ray3(point3(-5, 0, 0), point3(-1, 0, 0))).has_value());
  // Range limits.
  EXPECT_FALSE(b.IntersectRay(ray3(point3(-5, 0, 0), point3(1, 0, 0), 0.0f, 3.5f)).has_value());
  hit = b.IntersectRay(ray3(point3(-5, 0, 0), point3(1, 0, 0), 4.5f, 5.0f));
  ASSERT_TRUE(hit.has_value());
  EXPECT_FLOAT_EQ(hit->first, 4.5f);
  EXPECT_FLOAT_EQ(hit->second, 5.0f);
  EXPECT_FALSE(b.IntersectRay(ray3(point3(-5, 0, 0), point3(1, 0, 0), 6.5f)).has_value());
  // Diagonal through a corner region that misses.
  EXPECT_FALSE(b.IntersectRay(ray3(point3(-3, 0, 0), point3(1, 2, 0))).has_value());
}

TEST(Aabb3, IntersectRayEmptyBoxIsNeverHit) {
  // An empty box holds no points, so no ray can be inside it over any interval.
  const aabb3 empty;
  EXPECT_FALSE(empty.IntersectRay(ray3(point3(0, 0, 0), point3(1, 0, 0))).has_value());
  EXPECT_FALSE(empty.IntersectRay(ray3(point3(0, 0, 0), point3(1, 1, 1))).has_value())
      << "an empty (default) box reported a hit for a ray with no zero direction component";
  EXPECT_FALSE(empty.IntersectRay(ray3(point3(3, -2, 1), point3(-0.5f, 0.25f, 2))).has_value());
}

TEST(Aabb3, IntersectRayMatchesFaceOracle) {
  Rng rng(3);
  int hits = 0, checked = 0;
  for (int iter = 0; iter < 5000; ++iter) {
    const point3 lo = rng.Point();
    const aabb3 box(
        lo, lo + point3(rng.Uniform(0.5f, 10), rng.Uniform(0.5f, 10), rng.Uniform(0.5f, 10)));
    const int kind = iter % 5;
    point3 o = rng.Point(25.0f);
    if (kind == 4)
      o = box.min +
          Mul(box.Extent(), point3(rng.Uniform(0, 1), rng.Uniform(0, 1), rng.Uniform(0, 1)));
    // Aim at the box most of the time.
    const point3 target =
        kind == 3
            ? rng.Point(25.0f)
            : box.min + Mul(box.Extent(), point3(rng.Uniform(-0.2f, 1.2f), rng.Uniform(-0.2f, 1.2f),
                                                 rng.Uniform(-0.2f, 1.2f)));
    point3 d = (target - o) * rng.Uniform(0.1f, 3.0f);
    // Axis-parallel: zero one or two components.
    if (kind == 1) d[iter % 3] = 0.0f;
    if (kind == 2) {
      d[iter % 3] = 0.0f;
      d[(iter + 1) % 3] = 0.0f;
    }
    if (d.MagSquared() == 0.0f) continue;
    float t0 = 0.0f, t1 = kInf;
    if (iter % 4 == 1) t0 = rng.Uniform(-1.0f, 1.0f);
    if (iter % 3 == 2) t1 = rng.Uniform(0.0f, 2.0f);
    const ray3 r(o, d, t0, t1);
    const auto got = box.IntersectRay(r);
    const auto ref = FaceOracle(box, r);
    // Skip near-ties (grazing edges, interval ends at the range ends, or near-empty intervals).
    const auto unclipped = FaceOracle(box, ray3(o, d, -kInf, kInf));
    if (unclipped) {
      const double a = unclipped->first, b = unclipped->second;
      const double eps = 1e-4 * (1.0 + std::fabs(a) + std::fabs(b));
      if (b - a < eps || std::fabs(a - t1) < eps || std::fabs(b - t0) < eps) continue;
    }
    bool grazing = false;
    for (int k = 0; k < 3; ++k)
      if (d[k] == 0.0f)
        grazing |= std::fabs(o[k] - box.min[k]) < 1e-4f || std::fabs(o[k] - box.max[k]) < 1e-4f;
    if (grazing) continue;
    ++checked;
    ASSERT_EQ(got.has_value(), ref.has_value()) << "iter " << iter;
    if (!got) continue;
    ++hits;
    const double tol = 1e-4 * (1.0 + std::fabs(ref->first) + std::fabs(ref->second));
    EXPECT_NEAR(got->first, ref->first, tol) << "iter " << iter;
    EXPECT_NEAR(got->second, ref->second, tol) << "iter " << iter;
    // Sample the returned interval: inside the box (within rounding), outside just beyond it.
    const float slack = 1e-4f * (1.0f + box.max.Mag() + box.min.Mag());
    const aabb3 grown(box.min - point3(slack, slack, slack), box.max + point3(slack, slack, slack));
    for (int s = 0; s <= 16; ++s) {
      const float t = got->first + (got->second - got->first) * static_cast<float>(s) / 16.0f;
      if (std::isfinite(t)) {
        EXPECT_TRUE(grown.Contains(r.At(t))) << "iter " << iter << " t " << t;
      }
    }
    const float step = 0.01f * (got->second - got->first);
    if (got->first > t0 && std::isfinite(step)) {
      EXPECT_FALSE(box.Contains(r.At(got->first - step)));
    }
    if (got->second < t1 && std::isfinite(step)) {
      EXPECT_FALSE(box.Contains(r.At(got->second + step)));
    }
  }
  EXPECT_GT(checked, 4000);
  EXPECT_GT(hits, 1500);
}

// --- Transform ------------------------------------------------------------------------------

TEST(Aabb3, TransformMatchesTheCornersBox) {
  Rng rng(4);
  for (int iter = 0; iter < 300; ++iter) {
    const point3 lo = rng.Point();
    const aabb3 box(lo, lo + point3(rng.Uniform(0, 8), rng.Uniform(0, 8), rng.Uniform(0, 8)));
    matrix4 m = rng.Rigid();
    if (iter % 2) {
      const point3 s(rng.Uniform(-3, 3), rng.Uniform(-3, 3), rng.Uniform(-3, 3));
      const matrix4 shear(1, rng.Uniform(-1, 1), 0, 0, 0, 1, rng.Uniform(-1, 1), 0, 0, 0, 1, 0, 0,
                          0, 0, 1);
      m = matrix4::Scale(s) * shear * m;
    }
    aabb3 expected;
    for (int c = 0; c < 8; ++c) {
      const point3 corner(c & 1 ? box.max.x : box.min.x, c & 2 ? box.max.y : box.min.y,
                          c & 4 ? box.max.z : box.min.z);
      expected.Expand(corner * m);
    }
    const aabb3 got = Transform(box, m);
    const float tol = 1e-5f * (1.0f + expected.min.Mag() + expected.max.Mag());
    EXPECT_TRUE(ApproxEqual(got.min, expected.min, tol)) << got.min << " vs " << expected.min;
    EXPECT_TRUE(ApproxEqual(got.max, expected.max, tol)) << got.max << " vs " << expected.max;
  }
  // Identity and pure translation are exact; an empty box stays empty.
  const aabb3 b(point3(-1, 2, -3), point3(4, 5, 6));
  EXPECT_EQ(Transform(b, matrix4::Identity).min, b.min);
  EXPECT_EQ(Transform(b, matrix4::Identity).max, b.max);
  const aabb3 t = Transform(b, matrix4::Translation(point3(1, 1, 1)));
  EXPECT_EQ(t.min, point3(0, 3, -2));
  EXPECT_EQ(t.max, point3(5, 6, 7));
  EXPECT_TRUE(Transform(aabb3(), rng.Rigid()).IsEmpty());
  // A quarter turn about z swaps x and y extents: (x, y) -> (-y, x).
  const aabb3 r = Transform(b, matrix4::ZRot(kHalfPi));
  EXPECT_TRUE(ApproxEqual(r.min, point3(-5, -1, -3), 1e-5f)) << r.min;
  EXPECT_TRUE(ApproxEqual(r.max, point3(-2, 4, 6), 1e-5f)) << r.max;
}

}  // namespace
}  // namespace gimbal
