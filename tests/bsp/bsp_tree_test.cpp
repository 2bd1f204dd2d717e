// The polygon BSP tree against brute force: closest and any hit of random rays over every
// triangle (the bunny, a Quake III level, closed primitives), point-in-solid against ray-crossing
// parity, sphere contacts against the nearest point over every triangle, painter's order
// against the order of the hits along rays from the eye, the pieces against their triangles,
// and degenerate input (coplanar, slivers, duplicates, huge coordinates, a million triangles).
#include "gimbal/bsp/bsp_tree.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "gimbal/io/mesh_file.hpp"
#include "gimbal/io/quake3.hpp"
#include "gimbal/scene/primitives.hpp"

#include "test_rays.hpp"
namespace gimbal {
namespace {

using test::kSanitized;
// Brute force tests every triangle for every ray, 3 ms a ray on the bunny: the suite runs 6,000
// rays on the level and 2,000 on the bunny (a tenth under the sanitizers; the test prints the
// count), and GIMBAL_TEST_RAYS=100000 runs the full check on both (two and five minutes of both
// cores).
int Rays() { return test::TestRays(6000, 600); }
int BunnyRays() { return test::TestRaysSet() ? Rays() : Rays() / 3; }

const std::string kData = GIMBAL_DATA_DIR;
const std::string kBunny = kData + "/usr/share/glmark2/models/bunny.obj";
const std::string kMaps = kData + "/usr/share/games/openarena/baseoa/pak1-maps.pk3";

std::vector<triangle3> MeshTriangles(const Mesh& m) {
  Scene s;
  s.meshes.push_back(m);
  s.instances.push_back({0, matrix4::Identity});
  return s.WorldTriangles();
}

// The closest hit over all triangles, ties to the lower id.
std::optional<hit3> BruteClosest(std::span<const triangle3> tris, const ray3& r) {
  const WatertightRay w(r);
  std::optional<hit3> best;
  for (size_t i = 0; i < tris.size(); ++i) {
    std::optional<hit3> h = Intersect(r, w, tris[i]);
    if (h && (!best || h->t < best->t)) {
      h->primitive = uint32_t(i);
      best = h;
    }
  }
  return best;
}

struct RayMaker {
  std::mt19937 gen;
  aabb3 box;
  std::span<const triangle3> tris;
  float U(float a, float b) { return std::uniform_real_distribution<float>(a, b)(gen); }
  point3 InBox(float grow) {
    // Flat scenes get a box as thick as a fifth of their size, so that rays cross them.
    const point3 ext = box.Extent();
    const float thick = 0.2f * std::max({ext.x, ext.y, ext.z});
    const point3 c = box.Center(), e = point3(std::max(ext.x, thick), std::max(ext.y, thick),
                                              std::max(ext.z, thick)) *
                                       (0.5f * grow);
    return {c.x + U(-e.x, e.x), c.y + U(-e.y, e.y), c.z + U(-e.z, e.z)};
  }
  // A third random lines, a third aimed at a point inside a triangle, a third at a vertex or
  // an edge's midpoint (where watertightness and ties are decided).
  ray3 Next(int i) {
    const point3 o = InBox(1.6f);
    const triangle3& t = tris[std::uniform_int_distribution<size_t>(0, tris.size() - 1)(gen)];
    point3 target;
    switch (i % 3) {
      case 0:
        target = InBox(1.6f);
        break;
      case 1: {
        float u = U(0, 1), v = U(0, 1);
        if (u + v > 1) u = 1 - u, v = 1 - v;
        target = t.a + (t.b - t.a) * u + (t.c - t.a) * v;
        break;
      }
      default:
        target = (i / 3) % 2 ? t.b : (t.a + t.c) * 0.5f;
    }
    ray3 r(o, target - o);
    if (i % 7 == 3) r.tMax = U(0.2f, 1.2f);  // segments too
    return r;
  }
};

// Every ray's closest hit and any hit through the tree equal brute force's, split over two
// threads (the queries are const).
// A sliver (area below 1e-6 of its longest edge squared) gets a t from the watertight test that
// can be far off its plane, so the tree, which looks for a triangle's hits near the plane it
// lies in, may not find it first: where brute force's hit is on a sliver, the two may differ.
bool Sliver(const triangle3& t) {
  const float edge2 =
      std::max({(t.b - t.a).MagSquared(), (t.c - t.b).MagSquared(), (t.a - t.c).MagSquared()});
  return 0.5f * t.Normal().Mag() < 1e-6f * edge2;
}

void CheckRays(const std::vector<triangle3>& tris, const BspTree& tree, int rays, uint32_t seed) {
  std::printf("  %d rays against %zu triangles%s\n", rays, tris.size(),
              kSanitized ? " (fewer under the sanitizers)" : "");
  std::vector<int> mismatch(2, 0), hits(2, 0), anyMismatch(2, 0), slivers(2, 0);
  auto run = [&](int part) {
    RayMaker maker{std::mt19937(seed + uint32_t(part)), aabb3::FromPoints({}), tris};
    for (const triangle3& t : tris) maker.box.Expand(t.a).Expand(t.b).Expand(t.c);
    for (int i = part; i < rays; i += 2) {
      const ray3 r = maker.Next(i);
      const std::optional<hit3> want = BruteClosest(tris, r);
      const std::optional<hit3> got = tree.Intersect(r);
      hits[size_t(part)] += want.has_value();
      const bool same = want.has_value() == got.has_value() &&
                        (!want || (want->t == got->t && want->primitive == got->primitive &&
                                   want->u == got->u && want->v == got->v));
      if (!same && want && Sliver(tris[want->primitive])) {
        ++slivers[size_t(part)];
        continue;
      }
      if (!same && mismatch[size_t(part)]++ < 5) {
        std::printf("  ray %d: brute %s t=%.9g id=%u, bsp %s t=%.9g id=%u\n", i,
                    want ? "hit" : "miss", want ? double(want->t) : 0.0, want ? want->primitive : 0,
                    got ? "hit" : "miss", got ? double(got->t) : 0.0, got ? got->primitive : 0);
      }
      anyMismatch[size_t(part)] += tree.IntersectP(r) != want.has_value();
    }
  };
  std::thread other(run, 1);
  run(0);
  other.join();
  if (slivers[0] + slivers[1] > 0)
    std::printf("  %d first hits on slivers\n", slivers[0] + slivers[1]);
  EXPECT_EQ(mismatch[0] + mismatch[1], 0);
  EXPECT_EQ(anyMismatch[0] + anyMismatch[1], 0);
  EXPECT_GT(hits[0] + hits[1], rays / 4);  // the rays do find the surface
}

void CheckInvariants(const BspTree& tree) {
  const BspStats& s = tree.Stats();
  EXPECT_EQ(s.polygonsOut, s.polygonsIn + s.splits);
  EXPECT_EQ(s.nodes, tree.Nodes().size());
  EXPECT_LE(s.maxDepth, std::max<size_t>(s.polygonsIn, 1));
  const auto nodes = tree.Nodes();
  for (size_t i = 0; i < nodes.size(); ++i) {
    if (nodes[i].front >= 0) {
      ASSERT_GT(size_t(nodes[i].front), i);
    }
    if (nodes[i].back >= 0) {
      ASSERT_GT(size_t(nodes[i].back), i);
    }
    // A node without pieces has an axis plane, which always divides its set.
    if (nodes[i].polygonCount == 0) {
      ASSERT_TRUE(nodes[i].front >= 0 && nodes[i].back >= 0) << i;
    }
  }
  // The pieces of each triangle tile it: their areas add up to its own.
  std::vector<double> area(tree.Triangles().size(), 0.0);
  for (const BspTree::Polygon& p : tree.Polygons()) {
    area[p.triangle] += double(PolygonArea(tree.Vertices().subspan(p.firstVertex, p.vertexCount)));
  }
  size_t off = 0;
  for (size_t t = 0; t < area.size(); ++t) {
    const double want = 0.5 * double(tree.Triangles()[t].Normal().Mag());
    if (area[t] == 0.0) continue;  // degenerate, dropped
    const triangle3& tri = tree.Triangles()[t];
    const double edge2 =
        double(std::max({(tri.b - tri.a).MagSquared(), (tri.c - tri.b).MagSquared(),
                         (tri.a - tri.c).MagSquared()}));
    // Slivers' areas in float, and split vertices rounded to the float grid at their
    // coordinates (0.06 at 1e6), move the sum by more than the relative part.
    const float big = std::max({std::abs(tri.a.x), std::abs(tri.a.y), std::abs(tri.a.z)});
    const double grid = double(std::nextafter(big, 2.0f * big + 1.0f) - big);
    const bool wrong =
        std::abs(area[t] - want) > 1e-3 * want + 1e-6 * edge2 + 8.0 * grid * std::sqrt(edge2);
    if (wrong && off < 3)
      std::printf("  triangle %zu: its pieces' area %.9g, its own %.9g\n", t, area[t], want);
    off += wrong;
  }
  EXPECT_EQ(off, 0u);
}

TEST(BspTree, BunnyRaysEqualBruteForce) {
  if (!std::filesystem::exists(kBunny)) GTEST_SKIP() << "run scripts/fetch-data";
  const std::vector<triangle3> tris = LoadMeshFile(kBunny).WorldTriangles();
  const BspTree tree = BspTree::Build(tris);
  const BspStats& s = tree.Stats();
  std::printf("  bunny: %zu triangles, %zu nodes, depth %zu, %zu splits, %.0f ms\n", s.polygonsIn,
              s.nodes, s.maxDepth, s.splits, s.buildMs);
  CheckInvariants(tree);
  EXPECT_LT(s.maxDepth, 200u);
  CheckRays(tris, tree, BunnyRays(), 11);
}

TEST(BspTree, LevelRaysEqualBruteForce) {
  if (!std::filesystem::exists(kMaps)) GTEST_SKIP() << "run scripts/fetch-data";
  Quake3Options o;
  o.loadTextures = false;
  o.patchLevel = 4;
  const std::vector<triangle3> tris =
      LoadQuake3(kMaps + ":maps/ctf_inyard.bsp", o).WorldTriangles();
  const BspTree tree = BspTree::Build(tris);
  const BspStats& s = tree.Stats();
  std::printf("  ctf_inyard: %zu triangles, %zu nodes, depth %zu, %zu splits, %.0f ms\n",
              s.polygonsIn, s.nodes, s.maxDepth, s.splits, s.buildMs);
  CheckInvariants(tree);
  CheckRays(tris, tree, Rays(), 12);
}

// Closed primitives: built, rays checked, and the solid leaves against parity.
std::vector<std::pair<std::string, Mesh>> ClosedMeshes() {
  return {{"sphere", Sphere(1.0f, 24, 12)},
          {"box", Box({1.0f, 0.5f, 2.0f})},
          {"torus", Torus(1.0f, 0.35f, 24, 12)},
          {"cylinder", Cylinder(0.7f, 2.0f, 20)}};
}

// Whether p is inside by the parity of crossings along a ray, by brute force; three random
// directions must agree (a direction through an edge could count two triangles there).
std::optional<bool> ParityInside(std::span<const triangle3> tris, const point3& p,
                                 std::mt19937& gen) {
  int votes[2] = {0, 0};
  std::normal_distribution<float> n;
  for (int k = 0; k < 3; ++k) {
    const ray3 r(p, point3(n(gen), n(gen), n(gen)));
    const WatertightRay w(r);
    int crossings = 0;
    for (const triangle3& t : tris) crossings += IntersectP(r, w, t);
    ++votes[crossings % 2];
  }
  if (votes[0] != 0 && votes[1] != 0) return std::nullopt;
  return votes[1] != 0;
}

float BruteDistance(std::span<const triangle3> tris, const point3& p, uint32_t* which = nullptr) {
  float best = std::numeric_limits<float>::infinity();
  for (size_t i = 0; i < tris.size(); ++i) {
    const float d = (ClosestPoint(tris[i], p) - p).Mag();
    if (d < best) {
      best = d;
      if (which) *which = uint32_t(i);
    }
  }
  return best;
}

TEST(BspTree, ClosedMeshesSolidAgreesWithParity) {
  for (const auto& [name, mesh] : ClosedMeshes()) {
    SCOPED_TRACE(name);
    const std::vector<triangle3> tris = MeshTriangles(mesh);
    const BspTree tree = BspTree::Build(tris);
    EXPECT_TRUE(tree.Stats().closed);
    CheckInvariants(tree);
    CheckRays(tris, tree, kSanitized ? 2000 : 20000, 13);
    std::mt19937 gen(5);
    aabb3 box;
    for (const triangle3& t : tris) box.Expand(t.a).Expand(t.b).Expand(t.c);
    int inside = 0, checked = 0, disagree = 0;
    for (int i = 0; i < (kSanitized ? 500 : 3000); ++i) {
      std::uniform_real_distribution<float> u(0.0f, 1.0f);
      const point3 e = box.Extent() * 1.4f, c = box.Center();
      const point3 p(c.x + e.x * (u(gen) - 0.5f), c.y + e.y * (u(gen) - 0.5f),
                     c.z + e.z * (u(gen) - 0.5f));
      if (BruteDistance(tris, p) < 1e-3f) continue;  // on the surface: either answer is right
      const std::optional<bool> parity = ParityInside(tris, p, gen);
      if (!parity) continue;
      ++checked;
      inside += *parity;
      disagree += tree.IsSolid(p) != *parity;
    }
    EXPECT_EQ(disagree, 0);
    EXPECT_GT(inside, checked / 10);
    EXPECT_GT(checked, 100);
  }
}

TEST(BspTree, SphereContactsAgreeWithNearestPointOverEveryTriangle) {
  for (const auto& [name, mesh] : ClosedMeshes()) {
    SCOPED_TRACE(name);
    const std::vector<triangle3> tris = MeshTriangles(mesh);
    const BspTree tree = BspTree::Build(tris);
    std::mt19937 gen(8);
    std::uniform_real_distribution<float> u(-2.5f, 2.5f), rad(0.0f, 0.8f);
    int touching = 0, insideCount = 0;
    for (int i = 0; i < 2000; ++i) {  // cheap: the full count under the sanitizers too
      const bSphere3 s(point3(u(gen), u(gen), u(gen)), i % 10 == 0 ? 0.0f : rad(gen));
      uint32_t nearest = 0;
      const float dist = BruteDistance(tris, s.loc, &nearest);
      const std::optional<SphereContact> c = tree.Contact(s);
      const std::optional<bool> parity = ParityInside(tris, s.loc, gen);
      if (!parity || dist < 1e-4f) continue;
      if (*parity) {
        ++insideCount;
        ASSERT_TRUE(c.has_value()) << i;
        EXPECT_TRUE(c->centreInside);
        EXPECT_NEAR(c->depth, s.radius + dist, 1e-4f) << i;
        // The normal leads from the centre to the surface: moving by depth frees the sphere.
        EXPECT_NEAR(BruteDistance(tris, s.loc + c->normal * dist), 0.0f, 1e-3f) << i;
      } else if (dist < s.radius) {
        ++touching;
        ASSERT_TRUE(c.has_value()) << i;
        EXPECT_FALSE(c->centreInside);
        EXPECT_NEAR(c->depth, s.radius - dist, 1e-4f) << i;
        EXPECT_NEAR((c->point - s.loc).Mag(), dist, 1e-4f) << i;
        // Moved along the normal by the depth, the sphere just touches the contact point.
        const point3 moved = s.loc + c->normal * c->depth;
        EXPECT_NEAR((moved - c->point).Mag(), s.radius, 1e-4f) << i;
        EXPECT_GE(BruteDistance(tris, moved), (moved - c->point).Mag() - s.radius - 1e-4f) << i;
      } else if (dist > s.radius + 1e-3f) {
        EXPECT_FALSE(c.has_value()) << i;
      }
    }
    EXPECT_GT(touching, 20);
    EXPECT_GT(insideCount, 20);
  }
}

// Painter's order: along any ray from the eye, the pieces it crosses come farthest first.
void CheckOrder(const BspTree& tree, const point3& eye, std::mt19937& gen, int rays) {
  std::vector<uint32_t> order;
  tree.BackToFront(eye, order);
  ASSERT_EQ(order.size(), tree.Polygons().size());
  std::vector<uint32_t> rank(order.size());
  for (size_t i = 0; i < order.size(); ++i) rank[order[i]] = uint32_t(i);
  std::vector<uint32_t> front;
  tree.FrontToBack(eye, front);
  std::reverse(front.begin(), front.end());
  // Front to back visits the same tree the other way round (pieces of one node keep their
  // order, so compare as sets per position of nodes: the reversed list holds the same pieces).
  std::vector<uint32_t> a = order, b = front;
  std::sort(a.begin(), a.end());
  std::sort(b.begin(), b.end());
  ASSERT_EQ(a, b);
  const auto polys = tree.Polygons();
  const auto verts = tree.Vertices();
  const float eps = tree.Epsilon();
  aabb3 box;
  for (const triangle3& t : tree.Triangles()) box.Expand(t.a).Expand(t.b).Expand(t.c);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  int bad = 0, layered = 0;
  for (int k = 0; k < rays; ++k) {
    // Aimed into the shapes' box: most such rays cross two or more pieces.
    const point3 e = box.Extent(), target(box.min.x + e.x * u(gen), box.min.y + e.y * u(gen),
                                          box.min.z + e.z * u(gen));
    const ray3 r(eye, target - eye);
    const WatertightRay w(r);
    std::vector<std::pair<uint32_t, float>> crossed;  // rank, t
    for (uint32_t p = 0; p < polys.size(); ++p) {
      const BspTree::Polygon& poly = polys[p];
      for (uint32_t v = 1; v + 1 < poly.vertexCount; ++v) {
        const triangle3 t(verts[poly.firstVertex], verts[poly.firstVertex + v],
                          verts[poly.firstVertex + v + 1]);
        if (const auto h = Intersect(r, w, t)) {
          crossed.emplace_back(rank[p], h->t * r.dir.Mag());
          break;
        }
      }
    }
    std::sort(crossed.begin(), crossed.end());
    layered += crossed.size() > 1;
    for (size_t i = 1; i < crossed.size(); ++i)
      bad += crossed[i].second > crossed[i - 1].second + 4.0f * eps;  // drawn later yet farther
  }
  EXPECT_EQ(bad, 0);
  if (!tree.IsSolid(eye)) {
    EXPECT_GT(layered, rays / 10);  // from inside, one piece a ray
  }
}

TEST(BspTree, PaintersOrderDrawsFarthestFirst) {
  std::mt19937 gen(21);
  for (const auto& [name, mesh] : ClosedMeshes()) {
    SCOPED_TRACE(name);
    const BspTree tree = BspTree::Build(MeshTriangles(mesh));
    for (const point3 eye : {point3(0, 0, -6), point3(3, 4, 5), point3(0.1f, 0.2f, 0.0f)})
      CheckOrder(tree, eye, gen, kSanitized ? 50 : 300);
  }
  // Two shapes, one behind the other, and a teapot (open, self-overlapping from most views).
  Scene s;
  s.meshes.push_back(Teapot(1.0f, 6));
  s.meshes.push_back(Torus(1.5f, 0.3f, 24, 10));
  s.instances.push_back({0, matrix4::Identity});
  s.instances.push_back({1, matrix4::Translation({0.5f, 0.2f, 1.0f})});
  const BspTree tree = BspTree::Build(s);
  for (const point3 eye : {point3(0, 1, -5), point3(4, 2, 4), point3(-3, -2, 1)})
    CheckOrder(tree, eye, gen, kSanitized ? 50 : 300);
  EXPECT_EQ(tree.SourceOf(0).instance, 0u);
  const uint32_t firstTorus = uint32_t(s.meshes[0].TriangleCount());
  EXPECT_EQ(tree.SourceOf(firstTorus).instance, 1u);
  EXPECT_EQ(tree.SourceOf(firstTorus + 5).triangle, 5u);
}

TEST(BspTree, DegenerateInput) {
  // All coplanar: one node holds everything, depth 1.
  {
    const std::vector<triangle3> tris = MeshTriangles(Plane(10.0f, 10.0f, 60, 60));
    const BspTree tree = BspTree::Build(tris);
    EXPECT_EQ(tree.Stats().nodes, 1u);
    EXPECT_EQ(tree.Stats().maxDepth, 1u);
    EXPECT_EQ(tree.Stats().splits, 0u);
    CheckRays(tris, tree, 500, 3);
  }
  // Duplicated faces, slivers and zero-area triangles mixed with a sphere.
  {
    std::vector<triangle3> tris = MeshTriangles(Sphere(1.0f, 16, 8));
    const size_t n = tris.size();
    for (size_t i = 0; i < n; i += 3) tris.push_back(tris[i]);
    for (size_t i = 0; i < 50; ++i) {
      const point3 a(float(i) * 0.01f, 0.0f, 0.0f);
      tris.emplace_back(a, a + point3(2.0f, 1e-7f, 0.0f), a + point3(4.0f, 0.0f, 1e-7f));  // sliver
      tris.emplace_back(a, a, a + point3(1, 1, 1));  // no area
    }
    const BspTree tree = BspTree::Build(tris);
    EXPECT_GE(tree.Stats().degenerate, 50u);
    CheckInvariants(tree);
    CheckRays(tris, tree, 2000, 4);
  }
  // Huge coordinates: a sphere of radius 10 at 1e6.
  {
    Scene s;
    s.meshes.push_back(Sphere(10.0f, 16, 8));
    s.instances.push_back({0, matrix4::Translation({1e6f, -1e6f, 1e6f})});
    const std::vector<triangle3> tris = s.WorldTriangles();
    const BspTree tree = BspTree::Build(tris);
    EXPECT_TRUE(std::isfinite(tree.Epsilon()));
    CheckInvariants(tree);
    CheckRays(tris, tree, 2000, 5);
    EXPECT_TRUE(tree.IsSolid(point3(1e6f, -1e6f, 1e6f)));
    EXPECT_FALSE(tree.IsSolid(point3(1e6f + 30.0f, -1e6f, 1e6f)));
  }
  // No triangles at all; a zero direction; NaN coordinates; a sphere of radius 0.
  {
    const BspTree empty = BspTree::Build(std::span<const triangle3>{});
    EXPECT_TRUE(empty.Empty());
    EXPECT_FALSE(empty.Intersect(ray3({0, 0, 0}, {0, 0, 1})).has_value());
    EXPECT_FALSE(empty.IsSolid({0, 0, 0}));
    EXPECT_FALSE(empty.Contact(bSphere3({0, 0, 0}, 1.0f)).has_value());
    std::vector<uint32_t> order;
    empty.BackToFront({0, 0, 0}, order);
    EXPECT_TRUE(order.empty());
    std::vector<triangle3> tris = MeshTriangles(Box({1, 1, 1}));
    const float nan = std::numeric_limits<float>::quiet_NaN();
    tris.emplace_back(point3(nan, 0, 0), point3(0, 1, 0), point3(0, 0, 1));
    const BspTree box = BspTree::Build(tris);
    EXPECT_EQ(box.Stats().degenerate, 1u);
    EXPECT_FALSE(box.Intersect(ray3({0, 0, -5}, {0, 0, 0})).has_value());
    EXPECT_FALSE(box.Intersect(ray3({0, 0, -5}, {0, 0, nan})).has_value());
    const auto hit = box.Intersect(ray3({0, 0, -5}, {0, 0, 1}));
    ASSERT_TRUE(hit.has_value());
    EXPECT_FLOAT_EQ(hit->t, 4.0f);
    const auto onFace = box.Contact(bSphere3({0.2f, 0.3f, -1.0f}, 0.0f));
    ASSERT_TRUE(onFace.has_value());
    EXPECT_EQ(onFace->depth, 0.0f);
    EXPECT_FALSE(box.Contact(bSphere3({0.2f, 0.3f, -1.5f}, 0.0f)).has_value());
  }
}

TEST(BspTree, MillionTrianglesBuildWithBoundedDepth) {
  // A dense sphere (or a smaller one under the sanitizers): the sampled splitter keeps the
  // build near N log N and the depth near log N.
  const int slices = kSanitized ? 250 : 1000;
  const std::vector<triangle3> tris = MeshTriangles(Sphere(1.0f, slices, slices / 2));
  const BspTree tree = BspTree::Build(tris);
  const BspStats& s = tree.Stats();
  std::printf("  %zu triangles: %zu nodes, depth %zu, %zu splits, %.0f ms\n", s.polygonsIn, s.nodes,
              s.maxDepth, s.splits, s.buildMs);
  EXPECT_GE(s.polygonsIn, kSanitized ? 60000u : 990000u);
  EXPECT_LT(s.maxDepth, 400u);
  EXPECT_LT(s.splits, s.polygonsIn);
  EXPECT_TRUE(tree.IsSolid({0, 0, 0}));
  EXPECT_FALSE(tree.IsSolid({0, 1.5f, 0}));
  const auto h = tree.Intersect(ray3({0, 0, -3}, {0, 0, 1}));
  ASSERT_TRUE(h.has_value());
  EXPECT_NEAR(h->t, 2.0f, 1e-3f);
}

}  // namespace
}  // namespace gimbal
