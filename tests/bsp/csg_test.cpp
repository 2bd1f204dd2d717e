#include "gimbal/bsp/csg.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <random>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include "gimbal/math/matrix4.hpp"
#include "gimbal/scene/primitives.hpp"

namespace gimbal {
namespace {

std::vector<triangle3> Tris(const Mesh& m, const matrix4& world = matrix4::Identity) {
  std::vector<triangle3> t;
  for (size_t i = 0; i + 2 < m.indices.size(); i += 3)
    t.emplace_back(m.positions[m.indices[i]] * world, m.positions[m.indices[i + 1]] * world,
                   m.positions[m.indices[i + 2]] * world);
  return t;
}

std::vector<triangle3> BoxAt(const point3& lo, const point3& hi) {
  const point3 half = (hi - lo) * 0.5f;
  return Tris(Box(half), matrix4::Translation((lo + hi) * 0.5f));
}

double Volume(const std::vector<triangle3>& t) {
  double v = 0;
  for (const triangle3& x : t) {
    const double ax = x.a.x, ay = x.a.y, az = x.a.z, bx = x.b.x, by = x.b.y, bz = x.b.z, cx = x.c.x,
                 cy = x.c.y, cz = x.c.z;
    v += (ax * (by * cz - bz * cy) + ay * (bz * cx - bx * cz) + az * (bx * cy - by * cx)) / 6.0;
  }
  return v;
}
double Area(const std::vector<triangle3>& t) {
  double a = 0;
  for (const triangle3& x : t) {
    const double ux = double(x.b.x) - x.a.x, uy = double(x.b.y) - x.a.y, uz = double(x.b.z) - x.a.z;
    const double vx = double(x.c.x) - x.a.x, vy = double(x.c.y) - x.a.y, vz = double(x.c.z) - x.a.z;
    const double nx = uy * vz - uz * vy, ny = uz * vx - ux * vz, nz = ux * vy - uy * vx;
    a += 0.5 * std::sqrt(nx * nx + ny * ny + nz * nz);
  }
  return a;
}

// Closed and consistently oriented, checked on positions (welded here by value, independently
// of the mesh's indices): every directed edge once and its reverse once; no triangle without
// area; a positive volume.
void ExpectClosed(const Mesh& m, const std::string& what) {
  using Key = std::tuple<float, float, float>;
  std::map<Key, uint32_t> ids;
  const auto id = [&](const point3& p) {
    return ids.emplace(Key{p.x, p.y, p.z}, uint32_t(ids.size())).first->second;
  };
  std::map<std::pair<uint32_t, uint32_t>, int> edges;
  size_t flat = 0;
  const std::vector<triangle3> t = Tris(m);
  for (const triangle3& x : t) {
    const std::array<uint32_t, 3> v = {id(x.a), id(x.b), id(x.c)};
    for (int e = 0; e < 3; ++e) ++edges[{v[size_t(e)], v[size_t((e + 1) % 3)]}];
    if (Area({x}) == 0.0) ++flat;
  }
  size_t bad = 0;
  for (const auto& [e, n] : edges) {
    const auto r = edges.find({e.second, e.first});
    if (n != 1 || r == edges.end() || r->second != 1) ++bad;
  }
  EXPECT_EQ(bad, 0u) << what << ": directed edges not matched once each way";
  EXPECT_EQ(flat, 0u) << what << ": triangles with no area";
  if (!t.empty()) {
    EXPECT_GT(Volume(t), 0.0) << what;
  }
}

// Point in solid by ray parity along +x, the triangles binned over a y-z grid.
class Parity {
 public:
  explicit Parity(std::vector<triangle3> tris) : tris_(std::move(tris)) {
    for (const triangle3& t : tris_)
      for (const point3& p : {t.a, t.b, t.c}) box_.Expand(p);
    cells_.resize(kN * kN);
    for (uint32_t i = 0; i < tris_.size(); ++i) {
      const triangle3& t = tris_[i];
      const int y0 = Cell(std::min({t.a.y, t.b.y, t.c.y}), 1),
                y1 = Cell(std::max({t.a.y, t.b.y, t.c.y}), 1);
      const int z0 = Cell(std::min({t.a.z, t.b.z, t.c.z}), 2),
                z1 = Cell(std::max({t.a.z, t.b.z, t.c.z}), 2);
      for (int y = y0; y <= y1; ++y)
        for (int z = z0; z <= z1; ++z) cells_[size_t(y * kN + z)].push_back(i);
    }
  }
  bool Inside(double x, double y, double z) const {
    if (y < box_.min.y || y > box_.max.y || z < box_.min.z || z > box_.max.z) return false;
    int crossings = 0;
    for (const uint32_t i : cells_[size_t(Cell(float(y), 1) * kN + Cell(float(z), 2))]) {
      const triangle3& t = tris_[i];
      const auto orient = [&](const point3& p, const point3& q) {
        return (double(q.y) - p.y) * (z - p.z) - (double(q.z) - p.z) * (y - p.y);
      };
      const double w0 = orient(t.b, t.c), w1 = orient(t.c, t.a), w2 = orient(t.a, t.b);
      if (!((w0 > 0 && w1 > 0 && w2 > 0) || (w0 < 0 && w1 < 0 && w2 < 0))) continue;
      const double hit = (w0 * t.a.x + w1 * t.b.x + w2 * t.c.x) / (w0 + w1 + w2);
      if (hit > x) ++crossings;
    }
    return crossings % 2 == 1;
  }

 private:
  static constexpr int kN = 64;
  int Cell(float v, int axis) const {
    const float lo = box_.min[axis], size = box_.max[axis] - lo;
    return std::clamp(int((v - lo) / size * kN), 0, kN - 1);
  }
  std::vector<triangle3> tris_;
  aabb3 box_;
  std::vector<std::vector<uint32_t>> cells_;
};

struct Estimate {
  double unite = 0, intersect = 0, subtract = 0;
};
// Stratified Monte Carlo over the operands' joint bounds: one random point in each of n^3 cells.
Estimate MonteCarlo(const std::vector<triangle3>& a, const std::vector<triangle3>& b, int n = 64) {
  const Parity pa(a), pb(b);
  aabb3 box;
  for (const auto* s : {&a, &b})
    for (const triangle3& t : *s)
      for (const point3& p : {t.a, t.b, t.c}) box.Expand(p);
  std::mt19937_64 random(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const point3 e = box.Extent();
  const double cell = double(e.x) * e.y * e.z / (double(n) * n * n);
  size_t inUnion = 0, inBoth = 0, inAOnly = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) {
        const double x = box.min.x + (i + u(random)) / n * e.x;
        const double y = box.min.y + (j + u(random)) / n * e.y;
        const double z = box.min.z + (k + u(random)) / n * e.z;
        const bool ia = pa.Inside(x, y, z), ib = pb.Inside(x, y, z);
        inUnion += ia || ib;
        inBoth += ia && ib;
        inAOnly += ia && !ib;
      }
  return {double(inUnion) * cell, double(inBoth) * cell, double(inAOnly) * cell};
}

struct Results {
  Mesh unite, intersect, subtract;
  double vu = 0, vi = 0, vs = 0;
};
Results All(const std::vector<triangle3>& a, const std::vector<triangle3>& b) {
  Results r;
  CsgStats stats;
  r.unite = Csg(a, b, CsgOperation::Union, &stats);
  EXPECT_TRUE(stats.closed);
  r.intersect = Csg(a, b, CsgOperation::Intersection, &stats);
  EXPECT_TRUE(stats.closed);
  r.subtract = Csg(a, b, CsgOperation::Difference, &stats);
  EXPECT_TRUE(stats.closed);
  ExpectClosed(r.unite, "union");
  ExpectClosed(r.intersect, "intersection");
  ExpectClosed(r.subtract, "difference");
  r.vu = Volume(Tris(r.unite));
  r.vi = Volume(Tris(r.intersect));
  r.vs = Volume(Tris(r.subtract));
  return r;
}

// Exact identities of polyhedral volumes: union + intersection = A + B, difference +
// intersection = A.
void ExpectConsistent(const Results& r, double va, double vb, double tol) {
  EXPECT_NEAR(r.vu + r.vi, va + vb, tol * (va + vb));
  EXPECT_NEAR(r.vs + r.vi, va, tol * va);
}

void ExpectMonteCarlo(const Results& r, const std::vector<triangle3>& a,
                      const std::vector<triangle3>& b) {
  const Estimate e = MonteCarlo(a, b);
  EXPECT_NEAR(r.vu, e.unite, 0.005 * e.unite);
  EXPECT_NEAR(r.vi, e.intersect, 0.005 * e.intersect);
  EXPECT_NEAR(r.vs, e.subtract, 0.005 * e.subtract);
}

TEST(Csg, OverlappingBoxesHaveTheAnalyticVolumes) {
  const auto a = BoxAt({-1, -1, -1}, {1, 1, 1});
  const auto b = BoxAt({0, -0.5f, -0.75f}, {2, 1.5f, 1.25f});
  const Results r = All(a, b);
  const double overlap = 1.0 * 1.5 * 1.75;
  EXPECT_NEAR(r.vi, overlap, 1e-5);
  EXPECT_NEAR(r.vu, 16.0 - overlap, 1e-5);
  EXPECT_NEAR(r.vs, 8.0 - overlap, 1e-5);
  // The surfaces too: no faces left inside.
  EXPECT_NEAR(Area(Tris(r.intersect)), 2 * (1.5 + 1.75 + 1.5 * 1.75), 1e-5);
}

TEST(Csg, RelativeEpsilonAtLargeAndSmallScales) {
  for (const float s : {1e4f, 1e-3f}) {
    const auto a = BoxAt(point3(-1, -1, -1) * s, point3(1, 1, 1) * s);
    const auto b = BoxAt(point3(0, -0.5f, -0.75f) * s, point3(2, 1.5f, 1.25f) * s);
    const Results r = All(a, b);
    const double s3 = double(s) * s * s, overlap = 1.0 * 1.5 * 1.75 * s3;
    EXPECT_NEAR(r.vi, overlap, 1e-5 * s3) << s;
    EXPECT_NEAR(r.vu, 16.0 * s3 - overlap, 1e-5 * s3) << s;
    EXPECT_NEAR(r.vs, 8.0 * s3 - overlap, 1e-5 * s3) << s;
    // A unit box far from the origin: the float spacing of its coordinates sets the epsilon.
    const point3 far(3e4f, -2e4f, 1e4f);
    const Results f = All(BoxAt(far - point3(1, 1, 1), far + point3(1, 1, 1)),
                          BoxAt(far + point3(0, -0.5f, -0.75f), far + point3(2, 1.5f, 1.25f)));
    EXPECT_NEAR(f.vi, 1.0 * 1.5 * 1.75, 1e-2);
  }
}

TEST(Csg, BoxesSharingAFace) {
  const auto a = BoxAt({0, 0, 0}, {1, 1, 1});
  const auto b = BoxAt({1, 0, 0}, {2, 1, 1});
  const Results r = All(a, b);
  EXPECT_NEAR(r.vu, 2.0, 1e-6);
  EXPECT_NEAR(Area(Tris(r.unite)), 10.0, 1e-5);  // the shared face is gone from inside
  EXPECT_EQ(r.intersect.TriangleCount(), 0u);    // they only touch
  EXPECT_NEAR(r.vs, 1.0, 1e-6);
  EXPECT_NEAR(Area(Tris(r.subtract)), 6.0, 1e-5);
}

TEST(Csg, BoxesWithCoplanarFacesOverlappingInPart) {
  const auto a = BoxAt({0, 0, 0}, {1, 1, 1});
  const auto b = BoxAt({0.5f, 0, 0}, {1.5f, 1, 1});  // top, bottom, front, back coplanar
  const Results r = All(a, b);
  EXPECT_NEAR(r.vu, 1.5, 1e-6);
  EXPECT_NEAR(Area(Tris(r.unite)), 8.0, 1e-5);
  EXPECT_NEAR(r.vi, 0.5, 1e-6);
  EXPECT_NEAR(Area(Tris(r.intersect)), 4.0, 1e-5);
  EXPECT_NEAR(r.vs, 0.5, 1e-6);
  EXPECT_NEAR(Area(Tris(r.subtract)), 4.0, 1e-5);
}

TEST(Csg, IdenticalBoxes) {
  const auto a = BoxAt({-1, -2, -3}, {1, 2, 3});
  const Results r = All(a, a);
  EXPECT_NEAR(r.vu, 48.0, 1e-5);
  EXPECT_NEAR(Area(Tris(r.unite)), Area(a), 1e-4);  // one copy of each face
  EXPECT_NEAR(r.vi, 48.0, 1e-5);
  EXPECT_NEAR(Area(Tris(r.intersect)), Area(a), 1e-4);
  EXPECT_EQ(r.subtract.TriangleCount(), 0u);
}

TEST(Csg, NestedBoxes) {
  const auto big = BoxAt({-2, -2, -2}, {2, 2, 2});
  const auto small = BoxAt({-1, -0.5f, -1}, {1, 1.5f, 1});  // inside, touching nothing
  const Results r = All(big, small);
  EXPECT_NEAR(r.vu, 64.0, 1e-5);
  EXPECT_NEAR(r.vi, 8.0, 1e-5);
  EXPECT_NEAR(r.vs, 56.0, 1e-5);  // a shell: two surfaces, the inner one facing in
  EXPECT_NEAR(Area(Tris(r.subtract)), 96.0 + 24.0, 1e-4);
  // Inside touching the top face from below: the hole opens.
  const auto hole = BoxAt({-1, 0, -1}, {1, 2, 1});
  const Results h = All(big, hole);
  EXPECT_NEAR(h.vs, 56.0, 1e-5);
  EXPECT_NEAR(Area(Tris(h.subtract)), 96.0 - 4.0 + 4.0 * 4.0 + 4.0, 1e-4);
}

TEST(Csg, SphereAndBox) {
  const auto a = Tris(Sphere(1.0f, 48, 24));
  const auto b = BoxAt({-0.2f, -0.4f, -0.3f}, {1.1f, 0.9f, 0.8f});
  const Results r = All(a, b);
  ExpectConsistent(r, Volume(a), Volume(b), 1e-5);
  ExpectMonteCarlo(r, a, b);
}

TEST(Csg, TwoSpheres) {
  const auto a = Tris(Sphere(1.0f, 48, 24));
  const auto b = Tris(Sphere(0.8f, 40, 20), matrix4::Translation({0.9f, 0.15f, -0.1f}));
  const Results r = All(a, b);
  ExpectConsistent(r, Volume(a), Volume(b), 1e-5);
  ExpectMonteCarlo(r, a, b);
}

TEST(Csg, TorusAndTurnedBox) {
  const auto a = Tris(Torus(1.0f, 0.4f, 32, 16));
  const auto b = Tris(Box({0.6f, 0.3f, 1.5f}), matrix4::YRot(0.4f) * matrix4::XRot(0.3f) *
                                                   matrix4::Translation({0.7f, 0.1f, 0}));
  const Results r = All(a, b);
  ExpectConsistent(r, Volume(a), Volume(b), 1e-5);
  ExpectMonteCarlo(r, a, b);
}

TEST(Csg, ResultsAreValidOperands) {
  // Results are closed by index, so they go straight back in.
  const auto a = BoxAt({-1, -1, -1}, {1, 1, 1});
  const auto b = Tris(Sphere(1.2f, 32, 16));
  const auto c = Tris(Cylinder(0.5f, 4.0f, 24));
  const auto ab = Tris(Csg(a, b, CsgOperation::Intersection));
  const Mesh m = Csg(ab, c, CsgOperation::Difference);
  ExpectClosed(m, "(A & B) - C");
  const Estimate e = MonteCarlo(ab, c);
  EXPECT_NEAR(Volume(Tris(m)), e.subtract, 0.005 * e.subtract);
  const Mesh n = Csg(Tris(m), Tris(Box({0.3f, 3, 0.3f})), CsgOperation::Union);
  ExpectClosed(n, "((A & B) - C) | D");
}

TEST(Csg, SceneOperandsTakeEveryInstanceInWorldSpace) {
  Scene a, b;
  a.meshes.push_back(Box({1, 1, 1}));
  a.instances.push_back({0, matrix4::Translation({5, 0, 0})});
  b.meshes.push_back(Box({1, 1, 1}));
  b.instances.push_back({0, matrix4::Translation({6, 0, 0})});
  CsgStats stats;
  const Scene out = Csg(a, b, CsgOperation::Union, &stats);
  ASSERT_EQ(out.meshes.size(), 1u);
  ASSERT_EQ(out.instances.size(), 1u);
  ASSERT_EQ(out.materials.size(), 1u);
  ASSERT_EQ(out.meshes[0].ranges.size(), 1u);
  EXPECT_EQ(out.meshes[0].ranges[0].material, 0);
  EXPECT_EQ(out.meshes[0].ranges[0].indexCount, out.meshes[0].indices.size());
  EXPECT_NEAR(Volume(Tris(out.meshes[0])), 12.0, 1e-5);
  EXPECT_TRUE(stats.closed);
  EXPECT_EQ(stats.trianglesA, 12u);
  EXPECT_GT(stats.epsilon, 0.0f);
}

std::string ErrorOf(const std::vector<triangle3>& a, const std::vector<triangle3>& b) {
  try {
    Csg(a, b, CsgOperation::Union);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "no error";
}

TEST(Csg, OperandsThatAreNotClosedAreRefused) {
  const auto box = BoxAt({0, 0, 0}, {1, 1, 1});
  auto open = box;
  open.pop_back();
  EXPECT_NE(ErrorOf(open, box).find("A: not closed: edge"), std::string::npos);
  EXPECT_NE(ErrorOf(open, box).find("shared by 1 triangle"), std::string::npos);
  auto doubled = box;
  doubled.push_back(box[0]);
  EXPECT_NE(ErrorOf(box, doubled).find("B: not closed"), std::string::npos);
  EXPECT_NE(ErrorOf(box, doubled).find("shared by 3 triangles"), std::string::npos);
  auto inverted = box;
  for (triangle3& t : inverted) std::swap(t.b, t.c);
  EXPECT_NE(ErrorOf(inverted, box).find("A: inside out"), std::string::npos);
  auto twisted = box;
  std::swap(twisted[0].b, twisted[0].c);
  EXPECT_NE(ErrorOf(box, twisted).find("B: not closed"), std::string::npos);
  EXPECT_NE(ErrorOf(box, twisted).find("same direction"), std::string::npos);
  auto nan = box;
  nan[3].a.x = std::numeric_limits<float>::quiet_NaN();
  EXPECT_NE(ErrorOf(box, nan).find("B: triangle 3 has a coordinate that is not finite"),
            std::string::npos);
  EXPECT_NE(ErrorOf({}, box).find("A: no triangle with area"), std::string::npos);
  const std::vector<triangle3> flat = {{{0, 0, 0}, {1, 0, 0}, {2, 0, 0}},
                                       {{0, 0, 0}, {2, 0, 0}, {1, 0, 0}}};
  EXPECT_NE(ErrorOf(box, flat).find("B: no triangle with area"), std::string::npos);
}

TEST(Csg, DegenerateTrianglesInAClosedOperand) {
  // A box whose top face has a T-junction closed by a zero-area triangle, and a triangle that
  // repeats a corner: both are accepted, and the result is closed.
  auto a = BoxAt({0, 0, 0}, {1, 1, 1});
  a.push_back({{0, 0, 0}, {0, 0, 0}, {1, 1, 1}});
  const auto b = BoxAt({0.5f, 0.5f, 0.5f}, {1.5f, 1.5f, 1.5f});
  const Results r = All(a, b);
  EXPECT_NEAR(r.vi, 0.125, 1e-6);
  EXPECT_NEAR(r.vu, 2.0 - 0.125, 1e-6);
}

TEST(Csg, ManyCoplanarFacesStayShallowEnough) {
  // A finely divided slab (a grid of coplanar triangles on each side) against a box: deep
  // chains of coplanar splits, with no recursion to overflow.
  const Mesh slab = Box({2, 0.1f, 2});
  // Eight cubes stacked in a column, each sharing faces with the next: the union is one box.
  std::vector<triangle3> column = BoxAt({0, 0, 0}, {1, 1, 1});
  for (int i = 1; i < 8; ++i) {
    const auto next = BoxAt({0, float(i), 0}, {1, float(i + 1), 1});
    const Mesh m = Csg(column, next, CsgOperation::Union);
    ExpectClosed(m, "column");
    column = Tris(m);
  }
  EXPECT_NEAR(Volume(column), 8.0, 1e-5);
  EXPECT_NEAR(Area(column), 34.0, 1e-4);
  const Results r = All(column, Tris(slab, matrix4::Translation({0.5f, 3.5f, 0.5f})));
  EXPECT_NEAR(r.vi, 0.2, 1e-5);
}

}  // namespace
}  // namespace gimbal
