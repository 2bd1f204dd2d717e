#include "gimbal/scene/primitives.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <set>
#include <tuple>
#include <utility>
#include <vector>

#include "gimbal/math/scalar.hpp"

namespace gimbal {
namespace {

constexpr double kPiD = 3.14159265358979323846;

struct Tri {
  point3 a, b, c;
  // Faces the viewer who sees a, b, c clockwise: this is the front, and must point outward.
  point3 Normal() const { return (b - a) ^ (c - a); }
  point3 Centroid() const { return (a + b + c) / 3.0f; }
};

Tri TriangleAt(const Mesh& m, size_t t) {
  return {m.positions[m.indices[3 * t]], m.positions[m.indices[3 * t + 1]],
          m.positions[m.indices[3 * t + 2]]};
}

// Attribute arrays, the single range, index bounds, unit normals, texture coordinates, and no
// degenerate (or sliver) triangles.
void ExpectWellFormed(const Mesh& m, int material = 0) {
  ASSERT_FALSE(m.positions.empty());
  ASSERT_EQ(m.normals.size(), m.positions.size());
  ASSERT_EQ(m.uv0.size(), m.positions.size());
  ASSERT_EQ(m.indices.size() % 3, 0u);
  ASSERT_GT(m.indices.size(), 0u);
  ASSERT_EQ(m.ranges.size(), 1u);
  EXPECT_EQ(m.ranges[0].firstIndex, 0u);
  EXPECT_EQ(m.ranges[0].indexCount, m.indices.size());
  EXPECT_EQ(m.ranges[0].material, material);
  for (uint32_t i : m.indices) ASSERT_LT(i, m.positions.size());
  int badNormals = 0, badUvs = 0;
  for (size_t v = 0; v < m.positions.size(); ++v) {
    if (!(std::fabs(m.normals[v].Mag() - 1.0f) < 1e-5f)) ++badNormals;
    const uv2 uv = m.uv0[v];
    if (!(uv.u >= 0.0f && uv.u <= 1.0f && uv.v >= 0.0f && uv.v <= 1.0f)) ++badUvs;
  }
  EXPECT_EQ(badNormals, 0) << "normals not of unit length";
  EXPECT_EQ(badUvs, 0) << "uv outside [0, 1]";
  int degenerate = 0;
  for (size_t t = 0; t < m.TriangleCount(); ++t) {
    const Tri tri = TriangleAt(m, t);
    const float longest = std::max({DistanceSquared(tri.a, tri.b), DistanceSquared(tri.b, tri.c),
                                    DistanceSquared(tri.c, tri.a)});
    if (!(0.5f * tri.Normal().Mag() > 1e-6f * longest) || !(longest > 0.0f)) ++degenerate;
  }
  EXPECT_EQ(degenerate, 0) << "degenerate triangles";
}

// Every triangle's geometric normal has a positive component along outwardAt(triangle).
void ExpectOutward(const Mesh& m, const std::function<point3(const Tri&)>& outwardAt) {
  int inward = 0;
  size_t first = 0;
  for (size_t t = 0; t < m.TriangleCount(); ++t) {
    const Tri tri = TriangleAt(m, t);
    if (!(tri.Normal() * outwardAt(tri) > 0.0f) && inward++ == 0) first = t;
  }
  EXPECT_EQ(inward, 0) << "first inward-facing triangle: " << first;
}

// Watertight and consistently oriented by position: after welding equal positions, every
// directed edge occurs once and its reverse once.
void ExpectClosed(const Mesh& m) {
  std::map<std::tuple<float, float, float>, uint32_t> weld;
  std::vector<uint32_t> id(m.positions.size());
  for (size_t v = 0; v < m.positions.size(); ++v) {
    const point3& p = m.positions[v];
    id[v] = weld.emplace(std::make_tuple(p.x, p.y, p.z), uint32_t(weld.size())).first->second;
  }
  std::map<std::pair<uint32_t, uint32_t>, int> edges;
  for (size_t t = 0; t < m.TriangleCount(); ++t)
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = id[m.indices[3 * t + k]], b = id[m.indices[3 * t + (k + 1) % 3]];
      EXPECT_NE(a, b) << "triangle " << t << " collapses after welding";
      ++edges[{a, b}];
    }
  int bad = 0;
  for (const auto& [edge, count] : edges) {
    const auto reverse = edges.find({edge.second, edge.first});
    if (count != 1 || reverse == edges.end() || reverse->second != 1) ++bad;
  }
  EXPECT_EQ(bad, 0) << "directed edges without exactly one opposite twin";
}

// Each triangle's vertex normals lean the same way as its face.
void ExpectVertexNormalsFollowFaces(const Mesh& m, float minCos) {
  int bad = 0;
  for (size_t t = 0; t < m.TriangleCount(); ++t) {
    const point3 n = TriangleAt(m, t).Normal().Normalized();
    for (int k = 0; k < 3; ++k)
      if (!(m.normals[m.indices[3 * t + k]] * n > minCos)) ++bad;
  }
  EXPECT_EQ(bad, 0) << "vertex normals disagreeing with their faces";
}

void ExpectNormalsMatch(const Mesh& m, const std::function<point3(const point3&)>& analytic) {
  int bad = 0;
  for (size_t v = 0; v < m.positions.size(); ++v)
    if (!ApproxEqual(m.normals[v], analytic(m.positions[v]).Normalized(), 2e-5f)) ++bad;
  EXPECT_EQ(bad, 0) << "vertex normals away from the analytic normal";
}

double Area(const Mesh& m) {
  double area = 0.0;
  for (size_t t = 0; t < m.TriangleCount(); ++t) area += 0.5 * TriangleAt(m, t).Normal().Mag();
  return area;
}

// Divergence theorem: the sum of signed tetrahedra (origin, a, b, c). a . (b ^ c) equals
// a . ((b - a) ^ (c - a)), which is positive when that normal points away from the origin, so
// outward-facing triangles give a positive volume (the cross product's formula does not depend
// on handedness).
double Volume(const Mesh& m) {
  double volume = 0.0;
  for (size_t t = 0; t < m.TriangleCount(); ++t) {
    const Tri tri = TriangleAt(m, t);
    const double bc[3] = {double(tri.b.y) * tri.c.z - double(tri.b.z) * tri.c.y,
                          double(tri.b.z) * tri.c.x - double(tri.b.x) * tri.c.z,
                          double(tri.b.x) * tri.c.y - double(tri.b.y) * tri.c.x};
    volume += (tri.a.x * bc[0] + tri.a.y * bc[1] + tri.a.z * bc[2]) / 6.0;
  }
  return volume;
}

double RelativeError(double value, double expected) {
  return std::fabs(value - expected) / expected;
}

point3 FromOrigin(const point3& p) { return p; }
// For shapes convex around the origin: away from the origin through the centroid.
point3 CentroidFromOrigin(const Tri& t) { return t.Centroid(); }

TEST(Sphere, IsClosedOutwardAndRadial) {
  const std::tuple<float, int, int> cases[] = {
      {1.0f, 3, 2}, {1.0f, 8, 4}, {2.5f, 17, 9}, {0.3f, 64, 32}};
  for (const auto& [radius, slices, stacks] : cases) {
    SCOPED_TRACE(testing::Message()
                 << "Sphere(" << radius << ", " << slices << ", " << stacks << ")");
    const Mesh m = Sphere(radius, slices, stacks, 2);
    ExpectWellFormed(m, 2);
    // Two pole caps of one triangle per slice, two per slice on every other stack.
    EXPECT_EQ(m.TriangleCount(), size_t(2 * slices * (stacks - 1)));
    ExpectOutward(m, CentroidFromOrigin);
    ExpectClosed(m);
    ExpectNormalsMatch(m, FromOrigin);
    ExpectVertexNormalsFollowFaces(m, 0.0f);
    int offSphere = 0;
    for (const point3& p : m.positions)
      if (!(std::fabs(p.Mag() - radius) <= 1e-5f * radius)) ++offSphere;
    EXPECT_EQ(offSphere, 0);
    EXPECT_GT(Volume(m), 0.0);
  }
}

TEST(Sphere, AreaAndVolumeConverge) {
  const double exactArea = 4.0 * kPiD * 4.0, exactVolume = 4.0 / 3.0 * kPiD * 8.0;
  double lastArea = 1.0, lastVolume = 1.0;
  for (int n : {8, 16, 32, 64}) {
    const Mesh m = Sphere(2.0f, n, n / 2);
    const double areaError = RelativeError(Area(m), exactArea);
    const double volumeError = RelativeError(Volume(m), exactVolume);
    EXPECT_LT(areaError, lastArea) << n;
    EXPECT_LT(volumeError, lastVolume) << n;
    lastArea = areaError;
    lastVolume = volumeError;
  }
  EXPECT_LT(lastArea, 0.01);  // 64 x 32
  EXPECT_LT(lastVolume, 0.01);
}

TEST(Box, HasHardFacesAndExactMeasures) {
  const point3 cases[] = {{0.5f, 0.5f, 0.5f}, {1.0f, 2.0f, 3.0f}, {0.01f, 5.0f, 0.2f}};
  for (const point3& h : cases) {
    SCOPED_TRACE(testing::Message() << "Box(" << h << ")");
    const Mesh m = Box(h);
    ExpectWellFormed(m);
    EXPECT_EQ(m.positions.size(), 24u);
    EXPECT_EQ(m.TriangleCount(), 12u);
    ExpectOutward(m, CentroidFromOrigin);
    ExpectClosed(m);
    // Hard normals: each equals its face's normal.
    ExpectVertexNormalsFollowFaces(m, 1.0f - 1e-6f);
    for (const point3& p : m.positions)
      EXPECT_TRUE(std::fabs(p.x) == h.x && std::fabs(p.y) == h.y && std::fabs(p.z) == h.z) << p;
    const double x = h.x, y = h.y, z = h.z;
    EXPECT_NEAR(Area(m), 8.0 * (x * y + y * z + z * x), 1e-5 * (x * y + y * z + z * x));
    EXPECT_NEAR(Volume(m), 8.0 * x * y * z, 1e-5 * x * y * z);
  }
}

// The tube's centre line point nearest p.
point3 TubeCentre(const point3& p, float majorRadius) {
  return point3(p.x, 0.0f, p.z).Normalized() * majorRadius;
}

TEST(Torus, IsClosedAndFacesAwayFromTheTube) {
  const std::tuple<float, float, int, int> cases[] = {
      {1.0f, 0.25f, 3, 3}, {1.0f, 0.25f, 16, 8}, {3.0f, 1.0f, 64, 32}, {2.0f, 1.9f, 12, 5}};
  for (const auto& [major, minor, majorSegments, minorSegments] : cases) {
    SCOPED_TRACE(testing::Message() << "Torus(" << major << ", " << minor << ", " << majorSegments
                                    << ", " << minorSegments << ")");
    const Mesh m = Torus(major, minor, majorSegments, minorSegments);
    ExpectWellFormed(m);
    EXPECT_EQ(m.TriangleCount(), size_t(2 * majorSegments * minorSegments));
    // From the mean of the vertices' tube centres to the centroid; a centre line point taken
    // at the centroid's own angle is wrong for coarse rings (three major segments).
    ExpectOutward(m, [&](const Tri& t) {
      return t.Centroid() -
             (TubeCentre(t.a, major) + TubeCentre(t.b, major) + TubeCentre(t.c, major)) / 3.0f;
    });
    ExpectClosed(m);
    ExpectNormalsMatch(m, [&](const point3& p) { return p - TubeCentre(p, major); });
    ExpectVertexNormalsFollowFaces(m, 0.0f);
    EXPECT_GT(Volume(m), 0.0);
  }
}

TEST(Torus, AreaAndVolumeConverge) {
  const double major = 3.0, minor = 1.0;
  const double exactArea = 4.0 * kPiD * kPiD * major * minor;
  const double exactVolume = 2.0 * kPiD * kPiD * major * minor * minor;
  double lastArea = 1.0, lastVolume = 1.0;
  for (int n : {8, 16, 32, 64}) {
    const Mesh m = Torus(3.0f, 1.0f, n, n / 2);
    const double areaError = RelativeError(Area(m), exactArea);
    const double volumeError = RelativeError(Volume(m), exactVolume);
    EXPECT_LT(areaError, lastArea) << n;
    EXPECT_LT(volumeError, lastVolume) << n;
    lastArea = areaError;
    lastVolume = volumeError;
  }
  EXPECT_LT(lastArea, 0.01);
  EXPECT_LT(lastVolume, 0.01);
}

TEST(Plane, FacesUpAndCoversItsRectangle) {
  const std::tuple<float, float, int, int> cases[] = {
      {1.0f, 1.0f, 1, 1}, {4.0f, 2.0f, 3, 5}, {10.0f, 10.0f, 24, 24}};
  for (const auto& [width, depth, dx, dz] : cases) {
    SCOPED_TRACE(testing::Message()
                 << "Plane(" << width << ", " << depth << ", " << dx << ", " << dz << ")");
    const Mesh m = Plane(width, depth, dx, dz);
    ExpectWellFormed(m);
    EXPECT_EQ(m.positions.size(), size_t((dx + 1) * (dz + 1)));
    EXPECT_EQ(m.TriangleCount(), size_t(2 * dx * dz));
    ExpectOutward(m, [](const Tri&) { return point3::UnitY; });
    for (size_t v = 0; v < m.positions.size(); ++v) {
      EXPECT_EQ(m.positions[v].y, 0.0f);
      EXPECT_EQ(m.normals[v], point3::UnitY);
    }
    const aabb3 b = m.Bounds();
    EXPECT_TRUE(ApproxEqual(b.min, {-0.5f * width, 0.0f, -0.5f * depth}));
    EXPECT_TRUE(ApproxEqual(b.max, {0.5f * width, 0.0f, 0.5f * depth}));
    EXPECT_NEAR(Area(m), double(width) * depth, 1e-5 * width * depth);
  }
}

// Side normals are horizontal and radial; cap normals are +-y at the matching cap.
point3 CylinderNormal(const point3& p, const point3& n, float height) {
  if (n.y != 0.0f) return {0.0f, p.y > 0.0f ? 1.0f : -1.0f, 0.0f};
  EXPECT_FLOAT_EQ(std::fabs(p.y), 0.5f * height);
  return {p.x, 0.0f, p.z};
}

TEST(Cylinder, IsClosedOutwardWithHardCaps) {
  const std::tuple<float, float, int> cases[] = {
      {1.0f, 2.0f, 3}, {0.5f, 3.0f, 16}, {2.0f, 0.1f, 64}};
  for (const auto& [radius, height, segments] : cases) {
    SCOPED_TRACE(testing::Message()
                 << "Cylinder(" << radius << ", " << height << ", " << segments << ")");
    const Mesh m = Cylinder(radius, height, segments);
    ExpectWellFormed(m);
    EXPECT_EQ(m.TriangleCount(), size_t(4 * segments));
    ExpectOutward(m, CentroidFromOrigin);
    ExpectClosed(m);
    ExpectVertexNormalsFollowFaces(m, 0.0f);
    for (size_t v = 0; v < m.positions.size(); ++v)
      EXPECT_TRUE(ApproxEqual(m.normals[v],
                              CylinderNormal(m.positions[v], m.normals[v], height).Normalized()))
          << v;
    EXPECT_GT(Volume(m), 0.0);
  }
}

TEST(Cylinder, AreaAndVolumeConverge) {
  const double r = 1.5, h = 2.0;
  const Mesh m = Cylinder(1.5f, 2.0f, 128);
  EXPECT_LT(RelativeError(Area(m), 2.0 * kPiD * r * (r + h)), 1e-3);
  EXPECT_LT(RelativeError(Volume(m), kPiD * r * r * h), 1e-3);
  EXPECT_LT(RelativeError(Volume(m), kPiD * r * r * h),
            RelativeError(Volume(Cylinder(1.5f, 2.0f, 16)), kPiD * r * r * h));
}

TEST(Cone, IsClosedOutwardWithSlopedNormals) {
  const std::tuple<float, float, int> cases[] = {
      {1.0f, 2.0f, 3}, {0.5f, 3.0f, 16}, {2.0f, 0.5f, 64}};
  for (const auto& [radius, height, segments] : cases) {
    SCOPED_TRACE(testing::Message()
                 << "Cone(" << radius << ", " << height << ", " << segments << ")");
    const Mesh m = Cone(radius, height, segments);
    ExpectWellFormed(m);
    EXPECT_EQ(m.TriangleCount(), size_t(2 * segments));
    ExpectOutward(m, CentroidFromOrigin);
    ExpectClosed(m);
    ExpectVertexNormalsFollowFaces(m, 0.0f);
    // Side normals all make the slope's angle with the axis.
    const float slopeY = radius / std::hypot(radius, height);
    for (const point3& n : m.normals)
      EXPECT_TRUE(n == point3(0.0f, -1.0f, 0.0f) || std::fabs(n.y - slopeY) < 1e-5f) << n;
    EXPECT_GT(Volume(m), 0.0);
  }
}

TEST(Cone, AreaAndVolumeConverge) {
  const double r = 1.0, h = 2.0;
  const Mesh m = Cone(1.0f, 2.0f, 128);
  EXPECT_LT(RelativeError(Area(m), kPiD * r * (r + std::hypot(r, h))), 1e-3);
  EXPECT_LT(RelativeError(Volume(m), kPiD * r * r * h / 3.0), 1e-3);
}

// ---- teapot ----

constexpr float kTeapotDataHeight = 3.15f;  // Newell's data: bottom at 0, knob top at 3.15

// The reference: Bernstein polynomials in double, straight from the control points.
struct Point3d {
  double x, y, z;
};
Point3d BernsteinPatch(const std::array<point3, 16>& c, double u, double v) {
  auto basis = [](int k, double t) {
    const double s = 1.0 - t;
    const double b[4] = {s * s * s, 3.0 * s * s * t, 3.0 * s * t * t, t * t * t};
    return b[k];
  };
  double p[3] = {0.0, 0.0, 0.0};
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) {
      const double w = basis(i, u) * basis(j, v);
      const point3& q = c[static_cast<size_t>(4 * i + j)];
      p[0] += w * q.x, p[1] += w * q.y, p[2] += w * q.z;
    }
  return {p[0], p[1], p[2]};
}

double TwiceArea(const Point3d& a, const Point3d& b, const Point3d& c) {
  const double e[3] = {b.x - a.x, b.y - a.y, b.z - a.z}, f[3] = {c.x - a.x, c.y - a.y, c.z - a.z};
  return std::hypot(e[1] * f[2] - e[2] * f[1], e[2] * f[0] - e[0] * f[2],
                    e[0] * f[1] - e[1] * f[0]);
}

// Brute force over every patch's (n + 1)^2 grid: two triangles per quad, dropping those of zero
// area (to rounding); counts what is kept and dropped, and lists the grid points the kept ones
// use.
struct TeapotReference {
  size_t triangles = 0, dropped = 0;
  std::vector<point3> points;
};
TeapotReference BruteForceTeapot(float size, int n) {
  TeapotReference r;
  const double tiny = 1e-12 * size * size;
  for (int patch = 0; patch < kTeapotPatchCount; ++patch) {
    const std::array<point3, 16> c = TeapotPatch(patch, size);
    std::vector<Point3d> grid;
    for (int i = 0; i <= n; ++i)
      for (int j = 0; j <= n; ++j) grid.push_back(BernsteinPatch(c, double(i) / n, double(j) / n));
    std::vector<bool> used(grid.size(), false);
    auto at = [&](int i, int j) { return size_t(i * (n + 1) + j); };
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        for (const auto& t :
             {std::array<size_t, 3>{at(i, j), at(i + 1, j), at(i, j + 1)},
              std::array<size_t, 3>{at(i, j + 1), at(i + 1, j), at(i + 1, j + 1)}}) {
          if (TwiceArea(grid[t[0]], grid[t[1]], grid[t[2]]) <= tiny) {
            ++r.dropped;
            continue;
          }
          ++r.triangles;
          for (size_t k : t) used[k] = true;
        }
    for (size_t k = 0; k < grid.size(); ++k)
      if (used[k])
        r.points.push_back({static_cast<float>(grid[k].x), static_cast<float>(grid[k].y),
                            static_cast<float>(grid[k].z)});
  }
  return r;
}

TEST(Teapot, PatchDataHasTheTeapotsSymmetries) {
  // Newell's data is symmetric about the spout's plane: every patch has a mirror twin (z to -z)
  // with its columns reversed. Rim, body, lid and bottom are four copies turned by 90 degrees
  // about y. Both hold exactly, which checks the table's transcription.
  auto mirror = [](const point3& p) { return point3(p.x, p.y, -p.z); };
  for (int p = 0; p < kTeapotPatchCount; ++p) {
    const std::array<point3, 16> a = TeapotPatch(p, kTeapotDataHeight);
    int twins = 0;
    for (int q = 0; q < kTeapotPatchCount; ++q) {
      const std::array<point3, 16> b = TeapotPatch(q, kTeapotDataHeight);
      bool same = true;
      for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j) same = same && b[4 * i + j] == mirror(a[4 * i + 3 - j]);
      twins += same;
    }
    EXPECT_EQ(twins, 1) << "patch " << p;
  }
  const auto turn = [](const point3& p, float sense) {
    return point3(sense * p.z, p.y, -sense * p.x);
  };
  for (int first : {0, 4, 8, 20, 24, 28}) {
    SCOPED_TRACE(testing::Message() << "patches " << first << ".." << first + 3);
    const float sense = TeapotPatch(first + 1, kTeapotDataHeight)[15] ==
                                turn(TeapotPatch(first, kTeapotDataHeight)[15], 1.0f)
                            ? 1.0f
                            : -1.0f;
    for (int k = 0; k < 4; ++k) {
      const std::array<point3, 16> a = TeapotPatch(first + k, kTeapotDataHeight);
      const std::array<point3, 16> b = TeapotPatch(first + (k + 1) % 4, kTeapotDataHeight);
      for (int c = 0; c < 16; ++c) EXPECT_EQ(b[c], turn(a[c], sense)) << k << " " << c;
    }
  }
  // Extremes of the data: the bottom centre and the knob's top on the y axis.
  EXPECT_EQ(TeapotPatch(28, kTeapotDataHeight)[0], point3(0.0f, 0.0f, 0.0f));
  EXPECT_EQ(TeapotPatch(20, kTeapotDataHeight)[0], point3(0.0f, 3.15f, 0.0f));
}

TEST(Teapot, CountsMatchABruteForceTessellation) {
  for (int n : {2, 3, 8}) {
    SCOPED_TRACE(testing::Message() << "Teapot(2, " << n << ")");
    const Mesh m = Teapot(2.0f, n, 3);
    ExpectWellFormed(m, 3);
    EXPECT_EQ(m.name, "teapot");
    const TeapotReference ref = BruteForceTeapot(2.0f, n);
    // 32 patches of 2 n^2 triangles; the knob's and the bottom's four patches each have a row
    // collapsed to a point, which loses one triangle per quad along it.
    EXPECT_EQ(ref.triangles + ref.dropped, size_t(32 * 2 * n * n));
    EXPECT_EQ(ref.dropped, size_t(8 * n));
    EXPECT_EQ(m.TriangleCount(), ref.triangles);
    // Every patch's grid but the unused corner of each collapsed row.
    EXPECT_EQ(ref.points.size(), size_t(32 * (n + 1) * (n + 1) - 8));
    EXPECT_EQ(m.positions.size(), ref.points.size());
    // Each vertex is a point of the reference (and as many of them), within float rounding.
    std::vector<bool> matched(ref.points.size(), false);
    int unmatched = 0;
    for (const point3& p : m.positions) {
      bool found = false;
      for (size_t k = 0; k < ref.points.size() && !found; ++k)
        if (!matched[k] && Distance(p, ref.points[k]) < 2e-6f) found = matched[k] = true;
      unmatched += !found;
    }
    EXPECT_EQ(unmatched, 0);
  }
  EXPECT_EQ(Teapot(1.0f).TriangleCount(), 4032u);  // the default tessellation, 8
  EXPECT_EQ(Teapot(1.0f).positions.size(), 2584u);
}

TEST(Teapot, StandsOnTheFloorSizeHighAndMirrorSymmetric) {
  for (float size : {1.0f, 3.15f, 40.0f}) {
    SCOPED_TRACE(testing::Message() << "Teapot(" << size << ")");
    const Mesh m = Teapot(size, 6);
    const aabb3 b = m.Bounds();
    EXPECT_NEAR(b.min.y, 0.0f, 1e-6f * size);
    EXPECT_NEAR(b.max.y, size, 1e-6f * size);
    // The body's widest circle, radius 2 of 3.15, lies across z; spout and handle are narrower.
    EXPECT_NEAR(b.max.z, 2.0f / 3.15f * size, 1e-6f * size);
    EXPECT_NEAR(b.min.z, -2.0f / 3.15f * size, 1e-6f * size);
    // The spout reaches further out (+x) than the handle (-x), and higher.
    EXPECT_GT(b.max.x, -b.min.x);
    const auto farthest = [&](float sense) {
      return *std::max_element(
          m.positions.begin(), m.positions.end(),
          [&](const point3& p, const point3& q) { return sense * p.x < sense * q.x; });
    };
    EXPECT_GT(farthest(1.0f).y, 0.7f * size);
    EXPECT_LT(farthest(-1.0f).y, 0.7f * size);
    // Every vertex's mirror image across z = 0 is a vertex too, with the mirrored normal.
    int missing = 0;
    for (size_t v = 0; v < m.positions.size(); ++v) {
      const point3 p = m.positions[v], n = m.normals[v];
      bool found = false;
      for (size_t w = 0; w < m.positions.size() && !found; ++w)
        found = ApproxEqual(m.positions[w], {p.x, p.y, -p.z}, 1e-6f * size) &&
                ApproxEqual(m.normals[w], {n.x, n.y, -n.z}, 1e-3f);
      missing += !found;
    }
    EXPECT_EQ(missing, 0) << "vertices without a mirror twin";
  }
}

TEST(Teapot, NormalsAreUnitFiniteAndFaceOutward) {
  const float size = 1.5f;
  const Mesh m = Teapot(size, 8);
  for (const point3& n : m.normals) {
    ASSERT_TRUE(IsFinite(n)) << n;
    EXPECT_NEAR(n.Mag(), 1.0f, 1e-5f);
  }
  // Winding agrees with the vertex normals: (b - a) ^ (c - a) along their mean.
  size_t agree = 0;
  for (size_t t = 0; t < m.TriangleCount(); ++t) {
    const uint32_t* i = &m.indices[3 * t];
    const point3 mean = m.normals[i[0]] + m.normals[i[1]] + m.normals[i[2]];
    agree += TriangleAt(m, t).Normal() * mean > 0.0f;
  }
  EXPECT_EQ(agree, m.TriangleCount());
  // ... and the normals point outward, checked where the way out is plain: the knob's top is
  // +y, the bottom's centre -y, the body's widest points +-z; and the surface, nearly closed
  // (a gap at the lid, the spout's open tip), encloses a positive volume.
  int top = 0, bottom = 0, widest = 0;
  for (size_t v = 0; v < m.positions.size(); ++v) {
    const point3& p = m.positions[v];
    if (p == point3(0.0f, size, 0.0f)) {
      ++top;
      EXPECT_GT(m.normals[v].y, 0.999f) << v;
    }
    if (p == point3(0.0f, 0.0f, 0.0f)) {
      ++bottom;
      EXPECT_LT(m.normals[v].y, -0.999f) << v;
    }
    if (std::fabs(std::fabs(p.z) - 2.0f / 3.15f * size) < 1e-6f) {
      ++widest;
      EXPECT_GT(m.normals[v].z * p.z, 0.999f * std::fabs(p.z)) << v;
    }
  }
  EXPECT_GT(top, 0);
  EXPECT_GT(bottom, 0);
  EXPECT_GT(widest, 0);
  EXPECT_GT(Volume(m), 0.0);
}

TEST(Teapot, PatchBordersDuplicateVerticesBitForBit) {
  // Welding equal positions exactly merges as much as welding within a tolerance would.
  const Mesh m = Teapot(1.0f, 5);
  std::set<std::tuple<float, float, float>> exact;
  for (const point3& p : m.positions) exact.insert({p.x, p.y, p.z});
  std::vector<point3> near;
  for (const point3& p : m.positions)
    if (std::none_of(near.begin(), near.end(),
                     [&](const point3& q) { return Distance(p, q) < 1e-5f; }))
      near.push_back(p);
  EXPECT_EQ(exact.size(), near.size());
  EXPECT_LT(exact.size(), m.positions.size());
}

TEST(PrimitivesDeathTest, InvalidParametersFailTheCheck) {
  EXPECT_DEATH(Sphere(1.0f, 2, 4), "check failed");
  EXPECT_DEATH(Sphere(1.0f, 8, 1), "check failed");
  EXPECT_DEATH(Sphere(0.0f, 8, 4), "check failed");
  EXPECT_DEATH(Box({1.0f, 0.0f, 1.0f}), "check failed");
  EXPECT_DEATH(Torus(1.0f, 1.0f, 8, 8), "check failed");
  EXPECT_DEATH(Torus(2.0f, 1.0f, 8, 0), "check failed");
  EXPECT_DEATH(Plane(1.0f, 1.0f, 0, 1), "check failed");
  EXPECT_DEATH(Plane(1.0f, -1.0f), "check failed");
  EXPECT_DEATH(Cylinder(1.0f, 1.0f, 2), "check failed");
  EXPECT_DEATH(Cone(1.0f, NAN, 8), "check failed");
  EXPECT_DEATH(Teapot(0.0f, 8), "check failed");
  EXPECT_DEATH(Teapot(1.0f, 1), "check failed");
  EXPECT_DEATH(TeapotPatch(kTeapotPatchCount, 1.0f), "check failed");
}

}  // namespace
}  // namespace gimbal
