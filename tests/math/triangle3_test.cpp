// The watertight ray/triangle test: against a double-precision Moller-Trumbore reference over
// random rays and triangles (fixed seeds); the watertightness promise on closed meshes and fans,
// with rays through shared vertices and shared edges; the double-precision fallback deciding
// the side of an edge exactly; range ends, degenerate triangles and directions, no NaN.
// ClosestPoint against a double-precision nearest point over random and degenerate triangles.
#include "gimbal/math/triangle3.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <optional>
#include <tuple>
#include <utility>
#include <vector>

#include "math/test_util.hpp"

namespace gimbal {
namespace {

using test::Rng;

constexpr float kInf = std::numeric_limits<float>::infinity();

using test::D3;
using test::ToD;

// Every entry point on one ray and triangle: with and without a prebuilt WatertightRay,
// Intersect and IntersectP agree on hit or miss and on the record, whose invariants hold.
std::optional<hit3> Query(const ray3& r, const triangle3& tri) {
  const WatertightRay w(r);
  const std::optional<hit3> h = Intersect(r, w, tri);
  EXPECT_EQ(IntersectP(r, w, tri), h.has_value()) << "IntersectP disagrees";
  EXPECT_EQ(IntersectP(r, tri), h.has_value()) << "IntersectP disagrees";
  const std::optional<hit3> again = Intersect(r, tri);
  EXPECT_EQ(again.has_value(), h.has_value());
  if (!h) return h;
  if (again) {
    EXPECT_EQ(again->t, h->t);
    EXPECT_EQ(again->u, h->u);
    EXPECT_EQ(again->v, h->v);
  }
  EXPECT_TRUE(std::isfinite(h->t)) << h->t;
  EXPECT_TRUE(r.InRange(h->t)) << h->t << " not in [" << r.tMin << ", " << r.tMax << "]";
  EXPECT_TRUE(h->u >= 0.0f && h->u <= 1.0f) << h->u;
  EXPECT_TRUE(h->v >= 0.0f && h->v <= 1.0f) << h->v;
  EXPECT_LE(h->u + h->v, 1.0f + 1e-6f);
  EXPECT_EQ(h->normal, tri.Normal());
  EXPECT_EQ(h->primitive, hit3::kNoId);
  EXPECT_EQ(h->instance, hit3::kNoId);
  return h;
}

bool FrontFace(const hit3& h, const ray3& r) { return h.normal * r.dir < 0.0f; }

// --- known cases ----------------------------------------------------------------------------

// Seen from the origin looking along +z, a -> b -> c runs up, then down to the right: clockwise,
// so its normal (0, 0, -1) faces the origin.
const triangle3 kTri(point3(0, 0, 5), point3(0, 1, 5), point3(1, 0, 5));

TEST(Triangle3, NormalFollowsTheConventions) {
  EXPECT_EQ(kTri.Normal(), point3(0, 0, -1));
  const plane3 p(kTri.a, kTri.b, kTri.c);
  EXPECT_EQ(p.n, point3(0, 0, -1));
}

TEST(Triangle3, WatertightRayConstants) {
  // The largest |component| is y, negative: kx, ky (z, x in cyclic order) swap to x, z.
  const WatertightRay w(ray3(point3(1, 2, 3), point3(1, -3, 2)));
  EXPECT_EQ(w.kz, 1);
  EXPECT_EQ(w.kx, 0);
  EXPECT_EQ(w.ky, 2);
  EXPECT_EQ(w.sx, 1.0f / -3.0f);
  EXPECT_EQ(w.sy, 2.0f / -3.0f);
  EXPECT_EQ(w.sz, 1.0f / -3.0f);
  // Positive: no swap; ties go to the first axis.
  const WatertightRay x(ray3(point3(), point3(2, 1, -2)));
  EXPECT_EQ(x.kz, 0);
  EXPECT_EQ(x.kx, 1);
  EXPECT_EQ(x.ky, 2);
  EXPECT_EQ(x.sx, 0.5f);
  EXPECT_EQ(x.sy, -1.0f);
  EXPECT_EQ(x.sz, 0.5f);
  const WatertightRay z(ray3(point3(), point3(0, 0, 4)));
  EXPECT_EQ(z.kz, 2);
  EXPECT_EQ(z.kx, 0);
  EXPECT_EQ(z.ky, 1);
  EXPECT_EQ(z.sz, 0.25f);
  // Directions with no finite shear: NaN constants.
  for (const point3& d : {point3::Zero, point3(kInf, 1, 0), point3(0, std::nanf(""), 1),
                          point3(0, 0, std::numeric_limits<float>::denorm_min())}) {
    const WatertightRay bad(ray3(point3(), d));
    EXPECT_TRUE(std::isnan(bad.sx) && std::isnan(bad.sy) && std::isnan(bad.sz)) << d;
  }
}

TEST(Triangle3, KnownCases) {
  // Inside: t, the barycentrics of b (y) and c (x), the front face.
  ray3 r(point3(0.25f, 0.5f, 0), point3(0, 0, 1));
  auto h = Query(r, kTri);
  ASSERT_TRUE(h.has_value());
  EXPECT_EQ(h->t, 5.0f);
  EXPECT_EQ(h->u, 0.5f);
  EXPECT_EQ(h->v, 0.25f);
  EXPECT_TRUE(FrontFace(*h, r));
  // From behind: the back face counts too.
  r = ray3(point3(0.25f, 0.5f, 10), point3(0, 0, -2));
  h = Query(r, kTri);
  ASSERT_TRUE(h.has_value());
  EXPECT_EQ(h->t, 2.5f);
  EXPECT_FALSE(FrontFace(*h, r));
  // Vertices and edges count; one float step outside an edge does not.
  for (const auto& [x, y, u, v] :
       {std::tuple(0.0f, 0.0f, 0.0f, 0.0f), std::tuple(0.0f, 1.0f, 1.0f, 0.0f),
        std::tuple(1.0f, 0.0f, 0.0f, 1.0f), std::tuple(0.5f, 0.5f, 0.5f, 0.5f),
        std::tuple(0.0f, 0.5f, 0.5f, 0.0f), std::tuple(0.5f, 0.0f, 0.0f, 0.5f)}) {
    h = Query(ray3(point3(x, y, 0), point3(0, 0, 1)), kTri);
    ASSERT_TRUE(h.has_value()) << x << " " << y;
    EXPECT_EQ(h->u, u);
    EXPECT_EQ(h->v, v);
  }
  const float out = std::nextafter(0.5f, 1.0f);
  EXPECT_FALSE(Query(ray3(point3(out, 0.5f, 0), point3(0, 0, 1)), kTri).has_value());
  EXPECT_FALSE(Query(ray3(point3(0.5f, out, 0), point3(0, 0, 1)), kTri).has_value());
  const float neg = -std::numeric_limits<float>::denorm_min();
  EXPECT_FALSE(Query(ray3(point3(neg, 0.5f, 0), point3(0, 0, 1)), kTri).has_value());
  EXPECT_FALSE(Query(ray3(point3(0.5f, neg, 0), point3(0, 0, 1)), kTri).has_value());
  // Range ends are inclusive, one float step beyond is out; behind the origin with tMin < 0.
  const point3 o(0.25f, 0.25f, 0), d(0, 0, 1);
  EXPECT_EQ(Query(ray3(o, d, 0.0f, 5.0f), kTri).value().t, 5.0f);
  EXPECT_FALSE(Query(ray3(o, d, 0.0f, std::nextafter(5.0f, 0.0f)), kTri).has_value());
  EXPECT_EQ(Query(ray3(o, d, 5.0f), kTri).value().t, 5.0f);
  EXPECT_FALSE(Query(ray3(o, d, std::nextafter(5.0f, 6.0f)), kTri).has_value());
  EXPECT_FALSE(Query(ray3(o, -d), kTri).has_value());
  EXPECT_EQ(Query(ray3(o, -d, -kInf), kTri).value().t, -5.0f);
  EXPECT_FALSE(Query(ray3(o, d, 1.0f, 0.0f), kTri).has_value());
  EXPECT_FALSE(Query(ray3(o, d, std::nanf(""), kInf), kTri).has_value());
  // In the triangle's plane and parallel to it: edge-on, no hit.
  EXPECT_FALSE(Query(ray3(point3(-1, 0.25f, 5), point3(1, 0, 0)), kTri).has_value());
  EXPECT_FALSE(Query(ray3(point3(-1, 0.25f, 5), point3(1, 1, 0)), kTri).has_value());
  EXPECT_FALSE(Query(ray3(point3(-1, 0.25f, 4), point3(1, 0, 0)), kTri).has_value());
  // Directions with no shear never hit.
  for (const point3& bad : {point3::Zero, point3(0, 0, kInf), point3(std::nanf(""), 0, 1)})
    EXPECT_FALSE(Query(ray3(o, bad), kTri).has_value()) << bad;
}

TEST(Triangle3, DegenerateTrianglesNeverHit) {
  // A repeated vertex, or three distinct collinear ones (on a grid of 1/64, so that p + k d is
  // exact): every ray aimed at the points, along the segment or near it misses, though the
  // sheared frame's rounding gives the collinear ones a sliver of area.
  Rng rng(41);
  const auto grid = [&](float r) {
    const point3 p = rng.Point(r) * 64.0f;
    return point3(std::round(p.x), std::round(p.y), std::round(p.z)) / 64.0f;
  };
  int rays = 0;
  for (int iter = 0; iter < 3000; ++iter) {
    const point3 p = grid(10.0f), d = grid(2.0f), q = p + d * 3.0f;
    if (d == point3::Zero) continue;
    const triangle3 tris[] = {{p, p, q},    {p, q, p},     {q, p, p},
                              {p, p, p},    {p, p + d, q}, {p + d * 2.0f, q, p},
                              {p, q, p - d}};
    const point3 o = rng.Point(30.0f);
    for (const point3& target :
         {p, q, p + d, Lerp(p, q, rng.Uniform(0, 1)), Lerp(p, q, 0.5f), p + rng.Point(1e-3f)}) {
      const ray3 r(o, target - o);
      for (const triangle3& tri : tris) {
        ++rays;
        EXPECT_FALSE(Query(r, tri).has_value())
            << "iter " << iter << " " << tri.a << tri.b << tri.c;
      }
    }
  }
  EXPECT_GT(rays, 3000 * 6 * 7 * 9 / 10);
}

// --- the reference --------------------------------------------------------------------------

// Moller-Trumbore in double from the same float inputs, with what the comparison needs to skip
// the cases rounding decides: the smallest barycentric weight (how far inside or outside an
// edge), the cosine between the ray and the plane, and the distance to a range end.
struct TriReference {
  bool hit = false;
  double t = 0, u = 0, v = 0;
  double edgeMargin = 0, cosine = 0, endMargin = 0;
};

TriReference MollerTrumbore(const ray3& r, const triangle3& tri) {
  TriReference ref;
  const D3 o = ToD(r.origin), d = ToD(r.dir), a = ToD(tri.a);
  const D3 e1 = ToD(tri.b) - a, e2 = ToD(tri.c) - a;
  const D3 p = Cross(d, e2);
  const double det = Dot(e1, p);
  if (det == 0.0) return ref;
  ref.cosine = std::fabs(det) / (Len(Cross(e1, e2)) * Len(d));
  const D3 s = o - a;
  const D3 q = Cross(s, e1);
  ref.u = Dot(s, p) / det;
  ref.v = Dot(d, q) / det;
  ref.t = Dot(e2, q) / det;
  ref.edgeMargin = std::min({ref.u, ref.v, 1.0 - ref.u - ref.v});
  ref.endMargin =
      std::min(std::fabs(ref.t - r.tMin), std::fabs(ref.t - r.tMax)) / (1.0 + std::fabs(ref.t));
  ref.hit = ref.edgeMargin >= 0.0 && ref.t >= r.tMin && ref.t <= r.tMax;
  return ref;
}

TEST(Triangle3, MatchesDoubleReference) {
  Rng rng(42);
  int checked = 0, hits = 0, backHits = 0, skipped = 0;
  for (int iter = 0; iter < 20000; ++iter) {
    // Triangles of sizes from 0.01 to 10, anywhere within 50, some long and thin.
    const point3 centre = rng.Point(50.0f);
    const float size = std::pow(10.0f, rng.Uniform(-2.0f, 1.0f));
    triangle3 tri(centre + rng.Point(size), centre + rng.Point(size), centre + rng.Point(size));
    if (iter % 7 == 0) tri.c = Lerp(tri.a, tri.b, rng.Uniform(0, 1)) + rng.Point(0.05f * size);
    // Aim at barycentric (s, t) in [-0.2, 1]: about a third inside.
    const float s = rng.Uniform(-0.2f, 1.0f), t = rng.Uniform(-0.2f, 1.0f);
    const point3 target = tri.a + (tri.b - tri.a) * s + (tri.c - tri.a) * t;
    point3 o = target + rng.UnitVector() * rng.Uniform(0.1f, 60.0f);
    // A fifth of the rays axis-parallel (two zero components), from either side.
    if (iter % 5 == 0) {
      o = target;
      o[iter % 3] += rng.Uniform(-60.0f, 60.0f);
    }
    point3 d = (target - o) * rng.Uniform(0.1f, 10.0f);
    if (iter % 11 == 0) d = rng.UnitVector();  // mostly misses
    if (d.MagSquared() == 0.0f) continue;
    const float t0 = iter % 4 == 1 ? rng.Uniform(-5.0f, 5.0f) : 0.0f;
    const float t1 = iter % 3 == 2 ? rng.Uniform(0.0f, 2.0f) : kInf;
    const ray3 r(o, d, t0, t1);
    const std::optional<hit3> h = Query(r, tri);
    const TriReference ref = MollerTrumbore(r, tri);
    // Float's rounding of the vertices relative to the origin, against the triangle's size
    // across the ray (for the barycentrics) or the ray's length (for t), both growing as the ray
    // grazes the plane. Within a few of those errors of an edge or a range end, rounding decides.
    const D3 od = ToD(o);
    const double reach =
        std::max({Len(ToD(tri.a) - od), Len(ToD(tri.b) - od), Len(ToD(tri.c) - od)});
    const double area2 = Len(Cross(ToD(tri.b - tri.a), ToD(tri.c - tri.a)));
    const double eps = std::numeric_limits<float>::epsilon();
    const double baryTol = 8 * eps * reach / (std::sqrt(area2) * ref.cosine);
    const double tTol = 4 * eps * (std::fabs(ref.t) + reach / Len(ToD(d))) / ref.cosine;
    if (ref.cosine < 1e-3 || std::fabs(ref.edgeMargin) < 2 * baryTol ||
        ref.endMargin * (1.0 + std::fabs(ref.t)) < 2 * tTol) {
      ++skipped;
      continue;
    }
    ++checked;
    ASSERT_EQ(h.has_value(), ref.hit) << "iter " << iter << " margin " << ref.edgeMargin;
    if (!h) continue;
    ++hits;
    backHits += !FrontFace(*h, r);
    EXPECT_NEAR(h->t, ref.t, tTol) << "iter " << iter;
    EXPECT_NEAR(h->u, ref.u, baryTol) << "iter " << iter;
    EXPECT_NEAR(h->v, ref.v, baryTol) << "iter " << iter;
    // The side, from the sign of d . ((b - a) x (c - a)) in double.
    EXPECT_EQ(FrontFace(*h, r), Dot(ToD(d), Cross(ToD(tri.b - tri.a), ToD(tri.c - tri.a))) < 0)
        << "iter " << iter;
  }
  EXPECT_LT(skipped, 800);
  EXPECT_GT(checked, 19000);
  EXPECT_GT(hits, 4500);
  EXPECT_GT(backHits, 2200);
}

// --- watertightness -------------------------------------------------------------------------

struct Mesh {
  std::vector<point3> vertices;
  std::vector<std::array<int, 3>> faces;
  std::vector<std::pair<int, int>> Edges() const {
    std::map<std::pair<int, int>, int> seen;
    for (const auto& f : faces)
      for (int k = 0; k < 3; ++k) seen[std::minmax(f[k], f[(k + 1) % 3])]++;
    std::vector<std::pair<int, int>> edges;
    for (const auto& [e, count] : seen) edges.push_back(e);
    return edges;
  }
  triangle3 Triangle(size_t i) const {
    return {vertices[faces[i][0]], vertices[faces[i][1]], vertices[faces[i][2]]};
  }
};

// Index of p in m's vertices, added when new: shared vertices are the same bits everywhere.
int VertexIndex(Mesh& m, std::map<std::tuple<float, float, float>, int>& index, const point3& p) {
  const auto key = std::make_tuple(p.x, p.y, p.z);
  const auto it = index.find(key);
  if (it != index.end()) return it->second;
  m.vertices.push_back(p);
  return index[key] = static_cast<int>(m.vertices.size()) - 1;
}

// An icosahedron subdivided `levels` times onto the unit sphere, faces clockwise from outside.
Mesh Icosphere(int levels) {
  const float g = (1.0f + std::sqrt(5.0f)) / 2.0f;
  std::vector<point3> v = {{-1, g, 0}, {1, g, 0}, {-1, -g, 0}, {1, -g, 0},
                           {0, -1, g}, {0, 1, g}, {0, -1, -g}, {0, 1, -g},
                           {g, 0, -1}, {g, 0, 1}, {-g, 0, -1}, {-g, 0, 1}};
  std::vector<std::array<int, 3>> f = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                       {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                       {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                       {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  Mesh m;
  std::map<std::tuple<float, float, float>, int> index;
  std::vector<std::array<point3, 3>> tris;
  for (const auto& t : f)
    tris.push_back({v[t[0]].Normalized(), v[t[1]].Normalized(), v[t[2]].Normalized()});
  for (int l = 0; l < levels; ++l) {
    std::vector<std::array<point3, 3>> next;
    for (const auto& t : tris) {
      // Midpoints from the sorted pair, so both faces of an edge compute the same bits.
      const auto mid = [](point3 p, point3 q) {
        if (std::tie(q.x, q.y, q.z) < std::tie(p.x, p.y, p.z)) std::swap(p, q);
        return ((p + q) * 0.5f).Normalized();
      };
      const point3 ab = mid(t[0], t[1]), bc = mid(t[1], t[2]), ca = mid(t[2], t[0]);
      next.push_back({t[0], ab, ca});
      next.push_back({ab, t[1], bc});
      next.push_back({ca, bc, t[2]});
      next.push_back({ab, bc, ca});
    }
    tris = std::move(next);
  }
  for (const auto& t : tris)
    m.faces.push_back(
        {VertexIndex(m, index, t[0]), VertexIndex(m, index, t[1]), VertexIndex(m, index, t[2])});
  return m;
}

// The cube [-1, 1]^3 with each face cut into n x n squares of two triangles each.
Mesh TessellatedCube(int n) {
  Mesh m;
  std::map<std::tuple<float, float, float>, int> index;
  for (int axis = 0; axis < 3; ++axis)
    for (float side : {-1.0f, 1.0f})
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
          const auto at = [&](int a, int b) {
            point3 p;
            p[axis] = side;
            p[(axis + 1) % 3] = -1.0f + 2.0f * static_cast<float>(a) / static_cast<float>(n);
            p[(axis + 2) % 3] = -1.0f + 2.0f * static_cast<float>(b) / static_cast<float>(n);
            return VertexIndex(m, index, p);
          };
          const int p00 = at(i, j), p10 = at(i + 1, j), p01 = at(i, j + 1), p11 = at(i + 1, j + 1);
          // Alternate the diagonal so that some vertices have six triangles around them.
          if ((i + j) % 2) {
            m.faces.push_back({p00, p10, p11});
            m.faces.push_back({p00, p11, p01});
          } else {
            m.faces.push_back({p00, p10, p01});
            m.faces.push_back({p10, p11, p01});
          }
        }
  return m;
}

// The closest hit over the mesh as a tracer finds it (narrowing tMax), with IntersectP's any-hit
// loop required to agree.
std::optional<hit3> Trace(ray3 r, const Mesh& m) {
  const WatertightRay w(r);
  bool any = false;
  for (size_t i = 0; i < m.faces.size() && !any; ++i) any = IntersectP(r, w, m.Triangle(i));
  std::optional<hit3> best;
  for (size_t i = 0; i < m.faces.size(); ++i) {
    if (std::optional<hit3> h = Intersect(r, w, m.Triangle(i))) {
      h->primitive = static_cast<uint32_t>(i);
      best = h;
      r.tMax = h->t;
    }
  }
  EXPECT_EQ(any, best.has_value());
  return best;
}

// Points a ray should be aimed at: every vertex, and points on every edge (the midpoint, points
// near the ends, a random one).
std::vector<point3> VerticesAndEdgePoints(const Mesh& m, Rng& rng) {
  std::vector<point3> targets = m.vertices;
  for (const auto& [i, j] : m.Edges())
    for (float s : {0.5f, 1e-3f, 1.0f - 1e-3f, rng.Uniform(0, 1)})
      targets.push_back(Lerp(m.vertices[i], m.vertices[j], s));
  return targets;
}

void ExpectWatertight(Mesh m, Rng& rng, const char* name) {
  // A random similarity, so that the coordinates are arbitrary floats.
  const float scale = std::pow(10.0f, rng.Uniform(-1.0f, 2.0f));
  const matrix4 xf = matrix4::Scale(scale) * rng.Rigid();
  for (point3& p : m.vertices) p = p * xf;
  const point3 centre = point3::Zero * xf;
  const std::vector<point3> targets = VerticesAndEdgePoints(m, rng);
  int insideMisses = 0, outsideLeaks = 0, rays = 0;
  for (const point3& target : targets) {
    // From inside (the mesh holds the ball of radius 0.5 around its centre): every ray hits.
    for (int k = 0; k < 2; ++k) {
      const point3 o = centre + rng.UnitVector() * (0.5f * scale * rng.Uniform(0, 1));
      const ray3 r(o, (target - o) * rng.Uniform(0.5f, 2.0f));
      ++rays;
      if (!Trace(r, m)) ++insideMisses;
    }
    // From outside through the target towards an inside point q (so from beyond the target on
    // the line q -> target, outside by convexity): the closest hit is at the target. A gap
    // there would let the ray through to the far side.
    for (int k = 0; k < 2; ++k) {
      const point3 q = centre + rng.UnitVector() * (0.5f * scale * rng.Uniform(0, 1));
      const point3 o = target + (target - q) * rng.Uniform(0.1f, 3.0f);
      const ray3 r(o, (target - o) * rng.Uniform(0.5f, 2.0f));
      ++rays;
      const std::optional<hit3> h = Trace(r, m);
      if (!h || Distance(r.At(h->t), target) > 1e-4f * scale) ++outsideLeaks;
    }
  }
  EXPECT_EQ(insideMisses, 0) << name << ": rays from inside that missed, of " << rays;
  EXPECT_EQ(outsideLeaks, 0) << name << ": rays that slipped through at their target, of " << rays;
}

TEST(Triangle3, WatertightOnClosedMeshes) {
  Rng rng(43);
  const Mesh sphere = Icosphere(2), cube = TessellatedCube(4);
  ASSERT_EQ(sphere.faces.size(), 320u);
  ASSERT_EQ(sphere.vertices.size(), 162u);
  ASSERT_EQ(sphere.Edges().size(), 480u);
  ASSERT_EQ(cube.vertices.size(), 98u);
  for (int trial = 0; trial < 3; ++trial) {
    ExpectWatertight(sphere, rng, "icosphere");
    ExpectWatertight(cube, rng, "cube");
  }
}

TEST(Triangle3, WatertightThroughTheVertexOfAFan) {
  // k triangles around one vertex, flat or lifted into a cone (slopes below 0.6): every ray
  // through the shared vertex or a shared spoke, steeper than that, crosses the fan there once
  // and must hit one of the triangles there.
  Rng rng(44);
  int misses = 0, rays = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const int k = 3 + trial % 10;
    const float lift = trial % 2 ? rng.Uniform(-0.3f, 0.3f) : 0.0f;
    const matrix4 xf = rng.Rigid();
    Mesh fan;
    fan.vertices.push_back(point3(0, 0, lift) * xf);
    const float start = rng.Angle();
    for (int i = 0; i < k; ++i) {
      const float a = start + kTwoPi * (static_cast<float>(i) + rng.Uniform(-0.2f, 0.2f)) /
                                  static_cast<float>(k);
      fan.vertices.push_back(point3(std::cos(a), std::sin(a), 0) * rng.Uniform(0.5f, 2.0f) * xf);
    }
    for (int i = 0; i < k; ++i) fan.faces.push_back({0, 1 + i, 1 + (i + 1) % k});
    std::vector<point3> targets = {fan.vertices[0]};
    for (int i = 1; i <= k; ++i)
      for (float s : {1e-4f, 0.01f, 0.5f, rng.Uniform(0, 0.9f)})
        targets.push_back(Lerp(fan.vertices[0], fan.vertices[i], s));
    const point3 axis = TransformVector(point3(0, 0, 1), xf);
    for (const point3& target : targets) {
      for (int j = 0; j < 8; ++j) {
        // From either side, within 25 degrees of the fan's axis.
        point3 dir = rng.UnitVector();
        while (std::fabs(dir * axis) < 0.91f) dir = rng.UnitVector();
        const point3 o = target + dir * rng.Uniform(0.1f, 20.0f);
        const ray3 r(o, (target - o) * rng.Uniform(0.5f, 2.0f));
        ++rays;
        const std::optional<hit3> h = Trace(r, fan);
        if (!h || Distance(r.At(h->t), target) > 1e-4f) ++misses;
      }
    }
  }
  EXPECT_EQ(misses, 0) << "of " << rays;
}

// --- the double-precision fallback ----------------------------------------------------------

// Exact signed area (twice) of the origin with p -> q, from float coordinates that are multiples
// of 2^-25 below 4 in magnitude: integers, so no rounding at all.
int64_t ExactEdge(float px, float py, float qx, float qy) {
  const auto fixed = [](float f) { return static_cast<int64_t>(std::ldexp(f, 25)); };
  return fixed(qx) * fixed(py) - fixed(qy) * fixed(px);
}

TEST(Triangle3, DoubleFallbackDecidesTheSideOfAnEdge) {
  // Two triangles share the edge b - c, which passes within a rounding error of the ray, so that
  // float products of its edge function round to the same value. The exact sign decides: exactly
  // one of the two is hit when the ray is off the edge, both when it is on it.
  Rng rng(45);
  const point3 axes[] = {{0, 0, 1}, {0, 0, -1}, {1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}};
  int floatZero = 0, exactNonZero = 0, exactZero = 0, wrong = 0;
  for (int iter = 0; iter < 20000; ++iter) {
    const ray3 r(point3::Zero, axes[iter % 6]);
    const WatertightRay w(r);
    // In the ray's frame (the shear is the identity: sx = sy = 0, |sz| = 1), a point along the
    // ray at depth 1; built in world coordinates through the frame's axes.
    const auto world = [&](float x, float y) {
      point3 p;
      p[w.kx] = x;
      p[w.ky] = y;
      p[w.kz] = 1.0f / w.sz;
      return p;
    };
    const float bx = rng.Uniform(0.5f, 2.0f), by = rng.Uniform(0.5f, 2.0f) * (iter % 2 ? 1 : -1);
    // c nearly opposite b, nudged by a few float steps so that the line misses the origin by
    // less than a rounding error; every tenth exactly opposite (the ray on the edge).
    const bool onEdge = iter % 10 == 0;
    const float lambda = onEdge ? 1.0f : rng.Uniform(0.5f, 1.9f);
    float cx = -lambda * bx, cy = -lambda * by;
    for (int n = onEdge ? 0 : static_cast<int>(rng.Uniform(0, 4)); n > 0; --n)
      cx = std::nextafter(cx, kInf);
    for (int n = onEdge ? 0 : static_cast<int>(rng.Uniform(0, 4)); n > 0; --n)
      cy = std::nextafter(cy, -kInf);
    const float ax = -by, ay = bx;  // off the line on one side, d on the other
    const triangle3 t1(world(ax, ay), world(bx, by), world(cx, cy));
    const triangle3 t2(world(-ax, -ay), world(cx, cy), world(bx, by));
    const int64_t exact = ExactEdge(bx, by, cx, cy);  // U of t1 (b -> c); t2 has -exact
    floatZero += cx * by - cy * bx == 0.0f;
    exactNonZero += exact != 0 && cx * by - cy * bx == 0.0f;
    exactZero += exact == 0;
    const bool hit1 = Query(r, t1).has_value(), hit2 = Query(r, t2).has_value();
    // The other two edge functions of each are clearly positive (or negative, by the frame's
    // handedness): the shared one decides.
    const bool want1 = exact == 0 || (exact > 0) == (ExactEdge(cx, cy, ax, ay) > 0);
    const bool want2 = exact == 0 || (exact > 0) != (ExactEdge(cx, cy, ax, ay) > 0);
    wrong += hit1 != want1 || hit2 != want2;
    EXPECT_TRUE(hit1 || hit2) << "iter " << iter << ": the ray slipped between them";
  }
  EXPECT_EQ(wrong, 0);
  // The cases the fallback is for: an edge function 0 in float but not exactly.
  EXPECT_GT(exactNonZero, 1000);
  EXPECT_GE(exactZero, 2000);
  EXPECT_GT(floatZero, exactNonZero);
}

TEST(Triangle3, TinyTrianglesNeedTheDoubleFallback) {
  // Coordinates so small that every float product underflows to 0: the sign and det come from
  // double, and a ray through the triangle hits it with the right barycentrics.
  for (float s : {1e-23f, 1e-30f, 1e-38f}) {
    const triangle3 tri(point3(-s, -s, 2), point3(2 * s, -s, 2), point3(-s, 2 * s, 2));
    const ray3 r(point3::Zero, point3(0, 0, 1));
    const auto h = Query(r, tri);
    ASSERT_TRUE(h.has_value()) << s;
    EXPECT_EQ(h->t, 2.0f);
    EXPECT_NEAR(h->u, 1.0f / 3.0f, 1e-6f) << s;
    EXPECT_NEAR(h->v, 1.0f / 3.0f, 1e-6f) << s;
    // Beside it: a miss, also decided in double.
    const triangle3 beside(point3(s, s, 2), point3(4 * s, s, 2), point3(s, 4 * s, 2));
    EXPECT_FALSE(Query(r, beside).has_value()) << s;
  }
}

TEST(Triangle3, RangeEndsHoldTheRoundedQuotient) {
  // The range test compares the scaled distance before the division; the record's t, rounded
  // after it, is clamped into the range, so a tracer that sets tMax to a hit's t (or a step
  // below it) never gets a t beyond tMax.
  Rng rng(47);
  int hits = 0;
  for (int iter = 0; iter < 5000; ++iter) {
    const point3 centre = rng.Point(20.0f);
    const triangle3 tri(centre + rng.Point(3.0f), centre + rng.Point(3.0f),
                        centre + rng.Point(3.0f));
    const point3 target = Lerp(Lerp(tri.a, tri.b, rng.Uniform(0, 1)), tri.c, rng.Uniform(0, 0.5f));
    const point3 o = rng.Point(40.0f);
    const ray3 r(o, (target - o) * rng.Uniform(0.1f, 10.0f));
    const std::optional<hit3> first = Query(r, tri);
    if (!first) continue;
    ++hits;
    for (int step = -2; step <= 2; ++step) {
      float end = first->t;
      for (int k = 0; k < std::abs(step); ++k) end = std::nextafter(end, step < 0 ? -kInf : kInf);
      Query(ray3(r.origin, r.dir, r.tMin, end), tri);  // Query checks t <= tMax
      Query(ray3(r.origin, r.dir, end, r.tMax), tri);  // and t >= tMin
      Query(ray3(r.origin, r.dir, end, end), tri);
    }
  }
  EXPECT_GT(hits, 3000);
}

TEST(Triangle3, HugeCoordinatesAreRedoneInDouble) {
  // At 1e15 the scaled distance (a product of three coordinates) overflows float; double holds
  // it, and the hit is where it should be.
  for (float s : {1e13f, 1e15f, 1e18f}) {
    const triangle3 tri(point3(-s, -s, s), point3(-s, 2 * s, s), point3(2 * s, -s, s));
    const ray3 r(point3::Zero, point3(0, 0, 1));
    const auto h = Query(r, tri);
    ASSERT_TRUE(h.has_value()) << s;
    EXPECT_FLOAT_EQ(h->t, s);
    EXPECT_NEAR(h->u, 1.0f / 3.0f, 1e-6f) << s;
    EXPECT_NEAR(h->v, 1.0f / 3.0f, 1e-6f) << s;
    EXPECT_FALSE(Query(ray3(point3(3 * s, 0, 0), point3(0, 0, 1)), tri).has_value()) << s;
  }
}

// --- no NaN ---------------------------------------------------------------------------------

TEST(Triangle3, DegenerateInputGivesNoNaN) {
  // Query checks that every record is finite and in range; here only that nothing breaks.
  const float tiny = std::numeric_limits<float>::denorm_min(), big = 1e30f;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const std::vector<triangle3> tris = {
      kTri,
      triangle3(point3(0, 0, 0), point3(0, 0, 0), point3(0, 0, 0)),
      triangle3(point3(-big, -big, 5), point3(big, -big, 5), point3(0, big, 5)),
      triangle3(point3(-tiny, -tiny, 1), point3(tiny, 0, 1), point3(0, tiny, 1)),
      triangle3(point3(nan, 0, 5), point3(0, 1, 5), point3(1, 0, 5)),
      triangle3(point3(kInf, 0, 5), point3(0, 1, 5), point3(1, 0, 5)),
  };
  int hits = 0;
  for (const point3& o : {point3(0.25f, 0.25f, 0), point3::Zero, point3(0, 0, -big)})
    for (const point3& d :
         {point3::Zero, point3(0, 0, 1), point3(0, 0, tiny), point3(tiny, tiny, 1),
          point3(0, 0, big), point3(1e-20f, 0, 1e-20f), point3(0, 0, -1)})
      for (float t0 : {0.0f, -kInf})
        for (float t1 : {kInf, 1.0f})
          for (const triangle3& tri : tris) hits += Query(ray3(o, d, t0, t1), tri).has_value();
  EXPECT_GT(hits, 10);
}

// The nearest point in double: the plane's foot when it falls inside, else the nearest of the
// three edges' nearest points.
double ReferenceDistance(const triangle3& tri, const point3& pf) {
  using V = std::array<double, 3>;
  auto v = [](const point3& q) { return V{q.x, q.y, q.z}; };
  auto sub = [](V a, V b) { return V{a[0] - b[0], a[1] - b[1], a[2] - b[2]}; };
  auto dot = [](V a, V b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; };
  auto cross = [](V a, V b) {
    return V{a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
  };
  const V a = v(tri.a), b = v(tri.b), c = v(tri.c), p = v(pf);
  auto segment = [&](V s0, V s1) {
    const V e = sub(s1, s0);
    const double len2 = dot(e, e);
    const double t = len2 > 0 ? std::clamp(dot(sub(p, s0), e) / len2, 0.0, 1.0) : 0.0;
    const V q{s0[0] + e[0] * t, s0[1] + e[1] * t, s0[2] + e[2] * t};
    return std::sqrt(dot(sub(p, q), sub(p, q)));
  };
  double best = std::min({segment(a, b), segment(b, c), segment(c, a)});
  const V n = cross(sub(b, a), sub(c, a));
  const double n2 = dot(n, n);
  if (n2 > 0) {
    const double h = dot(sub(p, a), n) / n2;
    const V f{p[0] - n[0] * h, p[1] - n[1] * h, p[2] - n[2] * h};
    const bool inside = dot(cross(sub(b, a), sub(f, a)), n) >= 0 &&
                        dot(cross(sub(c, b), sub(f, b)), n) >= 0 &&
                        dot(cross(sub(a, c), sub(f, c)), n) >= 0;
    if (inside) best = std::min(best, std::abs(h) * std::sqrt(n2));
  }
  return best;
}

TEST(Triangle3, ClosestPointAgreesWithDoubleReference) {
  test::Rng rng(404);
  for (int iter = 0; iter < 20000; ++iter) {
    triangle3 tri(rng.Point(), rng.Point(), rng.Point());
    if (iter % 10 == 1) tri.c = tri.a + (tri.b - tri.a) * 0.25f;  // collinear
    if (iter % 10 == 2) tri.c = tri.b;                            // repeated vertex
    if (iter % 10 == 3) tri.b = tri.c = tri.a;                    // a point
    const point3 p =
        iter % 10 == 4 ? (tri.a + tri.b + tri.c) / 3.0f + tri.Normal() * 0.01f : rng.Point(20.0f);
    const point3 q = ClosestPoint(tri, p);
    ASSERT_TRUE(std::isfinite(q.x) && std::isfinite(q.y) && std::isfinite(q.z)) << iter;
    const double ref = ReferenceDistance(tri, p);
    ASSERT_NEAR((q - p).Mag(), ref, 1e-4 * (1.0 + ref)) << "iter " << iter;
    // q lies on the triangle: no farther from it than rounding.
    ASSERT_LT(ReferenceDistance(tri, q), 1e-4) << "iter " << iter;
  }
  // Far away (coordinates of 1e6): still finite and on the triangle's corner.
  const triangle3 big({1e6f, 0, 0}, {1e6f, 1, 0}, {1e6f, 0, 1});
  EXPECT_EQ(ClosestPoint(big, {-1e6f, -5, -5}), big.a);
}

}  // namespace
}  // namespace gimbal
