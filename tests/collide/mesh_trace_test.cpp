// Swept spheres through a mesh's polygon BSP against brute force in double over every triangle,
// written here without the tracer's method: the distance from the moving centre to a triangle is
// convex in t, so its first reach of the radius is found by a ternary search for the minimum and a
// bisection before it. And slide moves in a closed room, checked by brute-force segments.
#include "gimbal/collide/mesh_trace.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "gimbal/bsp/bsp_tree.hpp"
#include "gimbal/io/load_scene.hpp"
#include "gimbal/scene/primitives.hpp"

namespace gimbal {
namespace {

#if defined(__SANITIZE_ADDRESS__)
constexpr int kScale = 4;  // the sanitized build runs a quarter of the cases
#else
constexpr int kScale = 1;
#endif

struct V {
  double x = 0, y = 0, z = 0;
};
V operator+(V a, V b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
V operator-(V a, V b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
V operator*(double s, V a) { return {s * a.x, s * a.y, s * a.z}; }
double Dot(V a, V b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
V Cross(V a, V b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }
double Len(V a) { return std::sqrt(Dot(a, a)); }
V FromP(const point3& p) { return {p.x, p.y, p.z}; }

struct Tri {
  V a, b, c, lo, hi;
  V centre;  // a ball holding the triangle
  double reach = 0;
};

// The point of triangle abc nearest p, by its barycentric regions.
V Nearest(const Tri& t, V p) {
  const V ab = t.b - t.a, ac = t.c - t.a, ap = p - t.a;
  const double d1 = Dot(ab, ap), d2 = Dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return t.a;
  const V bp = p - t.b;
  const double d3 = Dot(ab, bp), d4 = Dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return t.b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return t.a + (d1 / (d1 - d3)) * ab;
  const V cp = p - t.c;
  const double d5 = Dot(ab, cp), d6 = Dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return t.c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return t.a + (d2 / (d2 - d6)) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0)
    return t.b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (t.c - t.b);
  const double den = 1.0 / (va + vb + vc);
  return t.a + (vb * den) * ab + (vc * den) * ac;
}

struct World {
  std::vector<Tri> tris;
  V lo{1e30, 1e30, 1e30}, hi{-1e30, -1e30, -1e30};
  explicit World(const BspTree& tree) {
    for (const triangle3& t : tree.Triangles()) {
      Tri r{FromP(t.a), FromP(t.b), FromP(t.c), {}, {}, {}, 0.0};
      r.lo = {std::min({r.a.x, r.b.x, r.c.x}), std::min({r.a.y, r.b.y, r.c.y}),
              std::min({r.a.z, r.b.z, r.c.z})};
      r.hi = {std::max({r.a.x, r.b.x, r.c.x}), std::max({r.a.y, r.b.y, r.c.y}),
              std::max({r.a.z, r.b.z, r.c.z})};
      r.centre = (1.0 / 3) * (r.a + r.b + r.c);
      r.reach = std::max({Len(r.a - r.centre), Len(r.b - r.centre), Len(r.c - r.centre)});
      lo = {std::min(lo.x, r.lo.x), std::min(lo.y, r.lo.y), std::min(lo.z, r.lo.z)};
      hi = {std::max(hi.x, r.hi.x), std::max(hi.y, r.hi.y), std::max(hi.z, r.hi.z)};
      tris.push_back(r);
    }
  }
  double Distance(V p) const {
    double best = 1e300;
    for (const Tri& t : tris) best = std::min(best, Len(p - Nearest(t, p)));
    return best;
  }
  // Triangles whose box comes within r of the segment's box and whose ball within r of it.
  template <class F>
  void Near(V a, V d, double r, F&& f) const {
    const V b = a + d;
    const double dd = Dot(d, d);
    for (const Tri& t : tris) {
      const double s = dd > 0 ? std::clamp(Dot(t.centre - a, d) / dd, 0.0, 1.0) : 0.0;
      if (Len(a + s * d - t.centre) > t.reach + r + 1e-9) continue;
      if (t.lo.x > std::max(a.x, b.x) + r || t.hi.x < std::min(a.x, b.x) - r ||
          t.lo.y > std::max(a.y, b.y) + r || t.hi.y < std::min(a.y, b.y) - r ||
          t.lo.z > std::max(a.z, b.z) + r || t.hi.z < std::min(a.z, b.z) - r)
        continue;
      f(t);
    }
  }
  // The first t in [0, 1] where the centre a + t d comes within r of the surface, and the least
  // distance over the segment (for telling grazes); t = inf when it never does.
  struct First {
    double t = std::numeric_limits<double>::infinity();
    double minDist = 1e300;
  };
  First Sweep(V a, V d, double r) const {
    First out;
    Near(a, d, r, [&](const Tri& t) {
      auto f = [&](double s) { return Len(a + s * d - Nearest(t, a + s * d)); };
      double s0 = 0, s1 = 1;
      for (int i = 0; i < 70; ++i) {  // convex: ternary search for the minimum
        const double m1 = s0 + (s1 - s0) / 3, m2 = s1 - (s1 - s0) / 3;
        if (f(m1) <= f(m2))
          s1 = m2;
        else
          s0 = m1;
      }
      const double tm = 0.5 * (s0 + s1), fm = std::min(f(tm), f(0.0));
      out.minDist = std::min(out.minDist, fm);
      if (f(0.0) <= r) {
        out.t = 0;
        return;
      }
      if (fm > r) return;
      double l = 0, h = f(tm) <= r ? tm : 0.0;  // decreasing on [0, tm]
      for (int i = 0; i < 60; ++i) {
        const double m = 0.5 * (l + h);
        (f(m) > r ? l : h) = m;
      }
      out.t = std::min(out.t, h);
    });
    return out;
  }
  // Whether the segment a -> a + d crosses a triangle (strictly inside both).
  bool Crosses(V a, V d) const {
    bool hit = false;
    Near(a, d, 0.0, [&](const Tri& t) {
      const V n = Cross(t.b - t.a, t.c - t.a);
      const double s0 = Dot(n, a - t.a), s1 = Dot(n, a + d - t.a);
      if (!((s0 > 0 && s1 < 0) || (s0 < 0 && s1 > 0))) return;
      const V p = a + (s0 / (s0 - s1)) * d;
      if (Dot(Cross(t.b - t.a, p - t.a), n) > 0 && Dot(Cross(t.c - t.b, p - t.b), n) > 0 &&
          Dot(Cross(t.a - t.c, p - t.c), n) > 0)
        hit = true;
    });
    return hit;
  }
};

std::vector<triangle3> Triangles(const Mesh& m, bool flip = false, point3 offset = {}) {
  std::vector<triangle3> out;
  for (size_t i = 0; i + 2 < m.indices.size(); i += 3) {
    const point3 a = m.positions[m.indices[i]] + offset, b = m.positions[m.indices[i + 1]] + offset,
                 c = m.positions[m.indices[i + 2]] + offset;
    out.push_back(flip ? triangle3{a, c, b} : triangle3{a, b, c});
  }
  return out;
}

// Random sweeps through the mesh's box, compared with brute force; returns the hits.
int CompareSweeps(const char* name, const BspTree& treeIn, int count, uint32_t seed) {
  const World w(treeIn);
  const MeshTracer tracer{BspTree(treeIn)};
  EXPECT_TRUE(tracer.Closed()) << name;
  const V size = w.hi - w.lo, mid = 0.5 * (w.lo + w.hi);
  const double extent = std::max({size.x, size.y, size.z});
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto randomPoint = [&] {
    return point3(float(mid.x + u(rng) * size.x), float(mid.y + u(rng) * size.y),
                  float(mid.z + u(rng) * size.z));
  };
  const double tol = 1e-4 * extent;
  int hits = 0, solids = 0, compared = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < count; ++i) {
    const point3 from = randomPoint();
    point3 to = randomPoint();
    if (i % 7 == 3) to = from + (to - from) * 0.05f;  // short moves
    const float r = i % 5 == 0 ? 0.0f : float(0.15 * extent * std::fabs(u(rng)));
    const SweepHit h = tracer.Sweep(from, to, r);
    const V a = FromP(from), d = FromP(to) - a;
    const double d0 = w.Distance(a);
    const bool inside = treeIn.IsSolid(from);
    if (inside && d0 > kSweepSkin + 1e-4) {
      EXPECT_TRUE(h.startSolid) << name << " sweep " << i << ": the centre starts inside";
      ++solids;
      continue;
    }
    if (!inside && d0 < r - kSweepSkin - tol) {
      EXPECT_TRUE(h.startSolid) << name << " sweep " << i << ": starts overlapping";
      EXPECT_EQ(h.fraction, 0.0f);
      ++solids;
      continue;
    }
    if (inside || d0 < r + tol) continue;  // within the skin: either answer is right
    ++compared;
    EXPECT_FALSE(h.startSolid) << name << " sweep " << i;
    const World::First ref = w.Sweep(a, d, r);
    const double len = Len(d);
    if (ref.t > 1.0) {
      // A miss, unless the path grazes the surface (within the tolerance).
      if (h.hit) {
        EXPECT_LT(ref.minDist, r + tol)
            << name << " sweep " << i << " hit at " << h.touchFraction << ", brute force misses";
      }
      if (!h.hit) {
        EXPECT_EQ(h.fraction, 1.0f);
        EXPECT_EQ(h.point, to);
      }
      continue;
    }
    ++hits;
    if (!h.hit) {
      EXPECT_GT(ref.minDist, r - tol)
          << name << " sweep " << i << " missed, brute force hits at " << ref.t;
      continue;
    }
    EXPECT_NEAR(h.touchFraction * len, ref.t * len, tol) << name << " sweep " << i << " r " << r;
    // The normal: from the surface point nearest the centre at the touch, towards the centre.
    const V c = a + ref.t * d;
    V q;
    double best = 1e300;
    for (const Tri& t : w.tris) {
      const V p = Nearest(t, c);
      if (Len(c - p) < best) best = Len(c - p), q = p;
    }
    if (r > 0) {
      const V n = (1.0 / Len(c - q)) * (c - q);
      EXPECT_GT(Dot(n, FromP(h.normal)), 0.999) << name << " sweep " << i;
    }
    EXPECT_LE(h.fraction, h.touchFraction);
    // Backed off: not into the surface, at most a quarter unit short along the sweep.
    const double stopped = w.Distance(FromP(h.point));
    EXPECT_GE(stopped, r - tol) << name << " sweep " << i;
    EXPECT_LE((h.touchFraction - h.fraction) * len, 2 * kSweepBackoff + 1e-6);
  }
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  std::printf(
      "%s: %zu triangles, %d sweeps: %d compared, %d hits, %d start solid (%.0f ms with "
      "brute force)\n",
      name, w.tris.size(), count, compared, hits, solids, ms);
  EXPECT_GT(hits, count / 20) << name;
  EXPECT_GT(solids, 0) << name;
  return hits;
}

TEST(MeshTracer, SweepsMatchBruteForceOnClosedPrimitives) {
  CompareSweeps("sphere", BspTree::Build(Triangles(Sphere(1.0f, 24, 12))), 3000 / kScale, 1);
  CompareSweeps("torus", BspTree::Build(Triangles(Torus(2.0f, 0.6f, 32, 12))), 3000 / kScale, 2);
  CompareSweeps("box", BspTree::Build(Triangles(Box({1.0f, 0.5f, 0.75f}))), 3000 / kScale, 3);
}

TEST(MeshTracer, SweepsMatchBruteForceOnTheBunny) {
  const std::string path = GIMBAL_DATA_DIR "/usr/share/glmark2/models/bunny.obj";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " is not in the data cache";
  const BspTree tree = BspTree::Build(LoadScene(path));
  if (!tree.Stats().closed) {
    std::printf("bunny.obj is not closed (%zu triangles): skipped\n", tree.Stats().polygonsIn);
    GTEST_SKIP() << "bunny.obj is not a closed mesh";
  }
  CompareSweeps("bunny", tree, 200 / kScale, 4);
}

TEST(MeshTracer, OpenMeshesStopSweepsFromEitherSide) {
  const MeshTracer t(BspTree::Build(Triangles(Plane(4.0f, 4.0f, 2, 2))));
  EXPECT_FALSE(t.Closed());
  SweepHit h = t.Sweep({0.5f, 2, 0.5f}, {0.5f, -2, 0.5f}, 0.5f);
  EXPECT_TRUE(h.hit);
  EXPECT_NEAR(h.touchFraction, 0.375, 1e-6);
  EXPECT_EQ(h.normal, point3(0, 1, 0));
  h = t.Sweep({0.5f, -2, 0.5f}, {0.5f, 2, 0.5f}, 0.5f);
  EXPECT_NEAR(h.touchFraction, 0.375, 1e-6);
  EXPECT_EQ(h.normal, point3(0, -1, 0));
  EXPECT_FALSE(h.startSolid);
  // Below it is no solid: only an overlap starts solid.
  EXPECT_FALSE(t.Sweep({0.5f, -1, 0.5f}, {0.5f, -1, 1.5f}, 0.5f).hit);
  EXPECT_TRUE(t.Sweep({0.5f, -0.25f, 0.5f}, {0.5f, -1, 1.5f}, 0.5f).startSolid);
}

TEST(MeshTracer, TouchingMayLeaveButNotEnter) {
  const MeshTracer t(BspTree::Build(Triangles(Box({1, 1, 1}))));
  // Touching the top within the skin: sliding along or leaving is free, going in stops at 0.
  const point3 p(0, 1.5f - kSweepSkin / 2, 0);
  EXPECT_FALSE(t.Sweep(p, p + point3(0.5f, 0, 0), 0.5f).hit);
  EXPECT_FALSE(t.Sweep(p, p + point3(0, 1, 0), 0.5f).hit);
  const SweepHit h = t.Sweep(p, p - point3(0, 1, 0), 0.5f);
  EXPECT_TRUE(h.hit && !h.startSolid);
  EXPECT_EQ(h.fraction, 0.0f);
  EXPECT_GT(h.normal.y, 0.99999f);
  // Deep inside: start solid, the way out through the nearest face.
  const SweepHit s = t.Sweep({0.8f, 0, 0}, {0, 0, 0}, 0.0f);
  EXPECT_TRUE(s.startSolid);
  EXPECT_GT(s.normal.x, 0.99999f);
}

// Slide moves in a closed room (a box seen from inside, its winding flipped) holding a torus
// and a box: they end outside solid and no segment of their path crosses the surface.
TEST(MeshTracer, SlidesInAClosedRoomStayOutAndCrossNothing) {
  std::vector<triangle3> tris = Triangles(Box({6, 4, 6}), true);
  for (const triangle3& t : Triangles(Torus(2.5f, 0.7f, 24, 10), false, {-2, 0, 0}))
    tris.push_back(t);
  for (const triangle3& t : Triangles(Box({1, 1.5f, 1}), false, {3, -1, 2})) tris.push_back(t);
  const BspTree tree = BspTree::Build(tris);
  ASSERT_TRUE(tree.Stats().closed);
  EXPECT_TRUE(tree.IsSolid({0, 10, 0}));  // outside the room
  EXPECT_FALSE(tree.IsSolid({0, 3, 0}));
  const World w(tree);
  const MeshTracer tracer{BspTree(tree)};
  std::mt19937 rng(9);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  const int count = 300 / kScale;
  int moves = 0, steps = 0, bumps = 0;
  for (int i = 0; moves < count && i < 100 * count; ++i) {
    const float r = i % 5 == 0 ? 0.0f : 0.05f + 0.6f * std::fabs(u(rng));
    point3 p(5.5f * u(rng), 3.5f * u(rng), 5.5f * u(rng));
    if (tree.IsSolid(p) || w.Distance(FromP(p)) < r + 0.05) continue;
    point3 v = point3(u(rng), u(rng), u(rng)) * (40.0f * std::fabs(u(rng)));
    if (i % 4 == 1) v.y = -std::fabs(v.y) - 10.0f;  // falling onto the floor, then along it
    if (i % 8 == 3) v *= 20.0f;                     // up to 800 a second: 13 a step
    ++moves;
    for (int step = 0; step < 60; ++step) {
      const SlideStep s = SlideMove(tracer, p, v, r, 1.0f / 60.0f);
      ASSERT_FALSE(s.startSolid) << "move " << moves << " step " << step;
      ++steps;
      bumps += int(s.hits.size());
      std::vector<point3> path = {p};
      path.insert(path.end(), s.hits.begin(), s.hits.end());
      path.push_back(s.end);
      for (size_t k = 0; k + 1 < path.size(); ++k) {
        const V a = FromP(path[k]), d = FromP(path[k + 1]) - a;
        ASSERT_FALSE(w.Crosses(a, d)) << "move " << moves << " step " << step;
        const double shrunk = r - 2 * kSweepSkin;
        if (shrunk > 0) {
          ASSERT_GT(w.Sweep(a, d, shrunk).t, 1.0) << "move " << moves << " step " << step;
        }
      }
      ASSERT_FALSE(tree.IsSolid(s.end)) << "move " << moves << " step " << step;
      ASSERT_GE(w.Distance(FromP(s.end)) - r, -kSweepSkin) << "move " << moves;
      p = s.end;
      v = s.velocity;
    }
  }
  std::printf("room slides: %d moves, %d steps, %d bumps\n", moves, steps, bumps);
  EXPECT_EQ(moves, count);
  EXPECT_GT(bumps, moves);
}

}  // namespace
}  // namespace gimbal
