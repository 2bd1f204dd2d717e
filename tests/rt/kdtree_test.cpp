// The SAH kd-tree against brute force (closest and any hit, bit for bit) on the bunny, a Quake III
// level, axis-aligned and degenerate input, with rays aimed at vertices and edges, along split
// planes and parallel to the axes; and the tree's properties: every triangle in every leaf whose
// inside it reaches (a separating-axis oracle), the depth bound, the node layout, the same tree for
// any thread count.
#include "rt/kdtree.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "gimbal/io/mesh_file.hpp"
#include "gimbal/io/quake3.hpp"
#include "gimbal/math/matrix4.hpp"
#include "gimbal/rt/accel.hpp"
#include "gimbal/scene/primitives.hpp"

#include "test_rays.hpp"
namespace gimbal {
namespace {

using detail::KdNode;
using detail::KdTree;

using test::kSanitized;
// Brute force costs about 3 ms a ray on the bunny (two queries a ray here): the suite checks
// 1,500 rays on the level and 600 on the bunny (a tenth under the sanitizers), and
// GIMBAL_TEST_RAYS=100000 the full count on both.
int Rays() { return test::TestRays(1500, 150); }
int BunnyRays() { return test::TestRaysSet() ? Rays() : Rays() * 2 / 5; }

const std::string kData = GIMBAL_DATA_DIR;
const std::string kBunny = kData + "/usr/share/glmark2/models/bunny.obj";
const std::string kMaps = kData + "/usr/share/games/openarena/baseoa/pak1-maps.pk3";

constexpr float kInf = std::numeric_limits<float>::infinity();

Scene OneMesh(const Mesh& m) {
  Scene s;
  s.meshes.push_back(m);
  s.instances.push_back({0, matrix4::Identity});
  return s;
}

// Rays of several kinds over `tris` within `box`: between random points (some as segments),
// aimed exactly at vertices and at points of edges, starting on split planes of `tree`, and
// parallel to the axes (two zero direction components) or to a plane (one).
std::vector<ray3> MixedRays(std::span<const triangle3> tris, const aabb3& box, const KdTree& tree,
                            int n, uint32_t seed) {
  std::mt19937 rng(seed);
  const point3 ext = box.Extent();
  const float pad = 0.05f * std::max({ext.x, ext.y, ext.z});  // flat scenes get a third dimension
  const point3 lo = box.min - ext * 0.1f - point3(pad, pad, pad);
  const point3 hi = box.max + ext * 0.1f + point3(pad, pad, pad);
  std::uniform_real_distribution<float> ux(lo.x, hi.x), uy(lo.y, hi.y), uz(lo.z, hi.z);
  std::uniform_real_distribution<float> u01(0.0f, 1.0f);
  std::vector<float> splits[3];
  for (const KdNode& node : tree.Nodes())
    if (!node.IsLeaf()) splits[node.Axis()].push_back(node.split);
  auto randomPoint = [&] { return point3(ux(rng), uy(rng), uz(rng)); };
  auto pick = [&](size_t size) { return size_t(rng() % std::max<size_t>(1, size)); };
  std::vector<ray3> rays;
  for (int i = 0; i < n; ++i) {
    point3 a = randomPoint(), b = randomPoint();
    const triangle3& t = tris[pick(tris.size())];
    const float tMax = i % 3 == 0 ? 1.0f : kInf;
    switch (i % 6) {
      case 0:
      case 1:
        break;
      case 2:  // at a vertex
        b = (i / 6) % 2 ? t.a : t.b;
        break;
      case 3: {  // at a point of an edge
        const float s = u01(rng);
        b = t.b * s + t.c * (1.0f - s);
        break;
      }
      case 4: {  // from a split plane, at a vertex
        const int axis = int(rng() % 3);
        if (!splits[axis].empty()) a[axis] = splits[axis][pick(splits[axis].size())];
        b = t.c;
        break;
      }
      case 5: {  // parallel to one or two axes, through a vertex or from a split plane
        const int axis = int(rng() % 3);
        b = a;
        b[axis] = t.a[axis] + (i / 6 % 2 ? 0.0f : ext[axis]);
        a[(axis + 1) % 3] = b[(axis + 1) % 3] = t.a[(axis + 1) % 3];
        if (i / 6 % 3 == 0) {
          const int other = (axis + 2) % 3;
          if (!splits[other].empty())
            a[other] = b[other] = splits[other][pick(splits[other].size())];
        } else if (i / 6 % 3 == 1) {
          b[(axis + 2) % 3] = t.a[(axis + 2) % 3];  // a plane's worth of tilt
        }
        break;
      }
    }
    rays.emplace_back(a, b - a, 0.0f, tMax);
  }
  return rays;
}

// Closest and any hit of every ray, bit for bit. Returns the hits found.
int ExpectSameHits(const Accel& brute, const Accel& kd, std::span<const ray3> rays) {
  int hits = 0;
  for (size_t i = 0; i < rays.size(); ++i) {
    const std::optional<hit3> want = brute.Intersect(rays[i]);
    const std::optional<hit3> got = kd.Intersect(rays[i]);
    EXPECT_EQ(want.has_value(), got.has_value()) << "ray " << i;
    EXPECT_EQ(brute.IntersectP(rays[i]), kd.IntersectP(rays[i])) << "ray " << i;
    if (!want || !got) continue;
    ++hits;
    EXPECT_EQ(want->t, got->t) << "ray " << i;
    EXPECT_EQ(want->u, got->u) << "ray " << i;
    EXPECT_EQ(want->v, got->v) << "ray " << i;
    EXPECT_EQ(want->primitive, got->primitive) << "ray " << i;
    EXPECT_EQ(want->instance, got->instance) << "ray " << i;
    if (::testing::Test::HasFailure()) break;
  }
  return hits;
}

// Whether the closed triangle and the closed box share a point: the separating axis theorem in
// double (the box's three axes, the triangle's normal, the nine edge cross products). Written
// apart from the build's clipping, as the oracle of which leaves must hold a triangle.
// `shrink`: the box's part of its size taken off each side first (in double).
bool Touches(const triangle3& t, const aabb3& box, double shrink) {
  double c[3] = {}, h[3] = {}, v[3][3] = {};
  for (int k = 0; k < 3; ++k) {
    c[k] = 0.5 * (double(box.min[k]) + double(box.max[k]));
    h[k] = 0.5 * (double(box.max[k]) - double(box.min[k])) * (1.0 - 2.0 * shrink);
    v[0][k] = double(t.a[k]) - c[k];
    v[1][k] = double(t.b[k]) - c[k];
    v[2][k] = double(t.c[k]) - c[k];
  }
  auto separated = [&](const double axis[3]) {
    double lo = kInf, hi = -kInf;
    for (const auto& p : v) {
      const double d = p[0] * axis[0] + p[1] * axis[1] + p[2] * axis[2];
      lo = std::min(lo, d);
      hi = std::max(hi, d);
    }
    const double r = h[0] * std::abs(axis[0]) + h[1] * std::abs(axis[1]) + h[2] * std::abs(axis[2]);
    // A relative margin keeps rounding in the oracle from calling a touch a gap.
    return lo > r + 1e-13 * (r + std::abs(lo)) || hi < -r - 1e-13 * (r + std::abs(hi));
  };
  double e[3][3];
  for (int k = 0; k < 3; ++k) {
    e[0][k] = v[1][k] - v[0][k];
    e[1][k] = v[2][k] - v[1][k];
    e[2][k] = v[0][k] - v[2][k];
  }
  for (int k = 0; k < 3; ++k) {
    const double axis[3] = {k == 0 ? 1.0 : 0.0, k == 1 ? 1.0 : 0.0, k == 2 ? 1.0 : 0.0};
    if (separated(axis)) return false;
  }
  const double n[3] = {e[0][1] * e[1][2] - e[0][2] * e[1][1], e[0][2] * e[1][0] - e[0][0] * e[1][2],
                       e[0][0] * e[1][1] - e[0][1] * e[1][0]};
  if (separated(n)) return false;
  for (int k = 0; k < 3; ++k) {
    const double unit[3] = {k == 0 ? 1.0 : 0.0, k == 1 ? 1.0 : 0.0, k == 2 ? 1.0 : 0.0};
    for (const auto& ed : e) {
      const double axis[3] = {unit[1] * ed[2] - unit[2] * ed[1], unit[2] * ed[0] - unit[0] * ed[2],
                              unit[0] * ed[1] - unit[1] * ed[0]};
      if (axis[0] == 0.0 && axis[1] == 0.0 && axis[2] == 0.0) continue;
      if (separated(axis)) return false;
    }
  }
  return true;
}

bool Hittable(const triangle3& t) {
  const auto finite = [](const point3& p) {
    return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
  };
  if (!finite(t.a) || !finite(t.b) || !finite(t.c)) return false;
  const double ux = double(t.b.x) - t.a.x, uy = double(t.b.y) - t.a.y, uz = double(t.b.z) - t.a.z;
  const double vx = double(t.c.x) - t.a.x, vy = double(t.c.y) - t.a.y, vz = double(t.c.z) - t.a.z;
  return uy * vz - uz * vy != 0.0 || uz * vx - ux * vz != 0.0 || ux * vy - uy * vx != 0.0;
}

// The node layout, the depth bound, and every hittable triangle in every leaf whose inside it
// reaches (no other triangle in any). `oracle`: run the all-pairs check (small meshes).
void CheckTree(const KdTree& tree, bool oracle) {
  const std::span<const KdNode> nodes = tree.Nodes();
  const std::span<const uint32_t> ids = tree.LeafIndices();
  const std::span<const triangle3> tris = tree.Triangles();
  ASSERT_FALSE(nodes.empty());
  EXPECT_LE(tree.MaxDepth(), tree.DepthBound());
  EXPECT_LE(tree.DepthBound(),
            size_t(8.0 + 1.3 * std::log2(double(std::max<size_t>(tris.size(), 1)))));
  struct Item {
    uint32_t node;
    aabb3 box;
    size_t depth;
  };
  std::vector<Item> stack = {{0, tree.Bounds(), 0}};
  std::vector<uint8_t> placed(tris.size(), 0);
  size_t leaves = 0, visited = 0, maxDepth = 0;
  while (!stack.empty()) {
    const Item it = stack.back();
    stack.pop_back();
    ++visited;
    maxDepth = std::max(maxDepth, it.depth);
    ASSERT_LT(it.node, nodes.size());
    const KdNode& n = nodes[it.node];
    if (n.IsLeaf()) {
      ++leaves;
      ASSERT_LE(size_t(n.first) + n.Count(), ids.size());
      std::vector<uint32_t> here(ids.begin() + n.first, ids.begin() + n.first + n.Count());
      EXPECT_TRUE(std::is_sorted(here.begin(), here.end()));
      for (uint32_t id : here) {
        ASSERT_LT(id, tris.size());
        EXPECT_TRUE(Hittable(tris[id])) << "triangle " << id;
        // A listed triangle's box meets the leaf's (the clipped boxes are supersets, no more).
        aabb3 tb = aabb3().Expand(tris[id].a).Expand(tris[id].b).Expand(tris[id].c);
        EXPECT_TRUE(tb.Overlaps(it.box)) << "triangle " << id;
        placed[id] = 1;
      }
      if (oracle) {
        // A triangle that only touches a leaf's boundary may be listed in the leaf beside it
        // alone (a split plane's triangles go to one side); one that reaches into its inside,
        // here into the box shrunk by a hundred-thousandth of its size, must be in it.
        for (uint32_t t = 0; t < tris.size(); ++t) {
          if (!Hittable(tris[t]) || !Touches(tris[t], it.box, 1e-5)) continue;
          EXPECT_TRUE(std::binary_search(here.begin(), here.end(), t))
              << "triangle " << t << " touches leaf " << it.node << " but is not in it: box ("
              << it.box.min.x << " " << it.box.min.y << " " << it.box.min.z << ") (" << it.box.max.x
              << " " << it.box.max.y << " " << it.box.max.z << ") tri (" << tris[t].a.x << " "
              << tris[t].a.y << " " << tris[t].a.z << ") (" << tris[t].b.x << " " << tris[t].b.y
              << " " << tris[t].b.z << ") (" << tris[t].c.x << " " << tris[t].c.y << " "
              << tris[t].c.z << ")";
          if (::testing::Test::HasFailure()) return;
        }
      }
      continue;
    }
    const int a = n.Axis();
    EXPECT_GT(n.split, it.box.min[a]);
    EXPECT_LT(n.split, it.box.max[a]);
    EXPECT_GT(n.Above(), it.node + 1);
    aabb3 below = it.box, above = it.box;
    below.max[a] = n.split;
    above.min[a] = n.split;
    stack.push_back({it.node + 1, below, it.depth + 1});
    stack.push_back({n.Above(), above, it.depth + 1});
  }
  EXPECT_EQ(visited, nodes.size());  // a tree: each node reached once
  EXPECT_EQ(leaves, tree.Leaves());
  EXPECT_EQ(maxDepth, tree.MaxDepth());
  for (uint32_t t = 0; t < tris.size(); ++t)
    EXPECT_EQ(placed[t] != 0, Hittable(tris[t])) << "triangle " << t;
}

// `rayBox`: where the rays run (the scene's bounds when empty).
void CheckScene(const Scene& scene, int rays, uint32_t seed, bool oracle, const char* name,
                const aabb3& rayBox = {}) {
  const std::vector<triangle3> tris = scene.WorldTriangles();
  const KdTree tree = KdTree::Build(tris);
  CheckTree(tree, oracle);
  const auto brute = BuildAccel(scene, AccelKind::Brute);
  const auto kd = BuildAccel(scene, AccelKind::KdTree);
  const AccelStats& s = kd->Stats();
  EXPECT_EQ(s.kind, AccelKind::KdTree);
  EXPECT_EQ(s.nodes, tree.Nodes().size());
  EXPECT_EQ(s.leaves, tree.Leaves());
  EXPECT_EQ(s.maxDepth, tree.MaxDepth());
  EXPECT_EQ(s.bytes, tree.Bytes());
  const std::vector<ray3> r =
      MixedRays(tris, rayBox.IsEmpty() ? scene.Bounds() : rayBox, tree, rays, seed);
  const int hits = ExpectSameHits(*brute, *kd, r);
  std::printf(
      "  %s: %zu triangles, %zu nodes, %zu leaves, depth %zu (bound %zu), %zu KB, %.1f ms;"
      " %d rays, %d hits\n",
      name, s.triangles, s.nodes, s.leaves, s.maxDepth, tree.DepthBound(), s.bytes / 1024,
      s.buildMs, rays, hits);
  EXPECT_GT(hits, rays / 5);
}

TEST(KdTree, BunnyRaysEqualBruteForce) {
  if (!std::filesystem::exists(kBunny)) GTEST_SKIP() << "run scripts/fetch-data";
  CheckScene(LoadMeshFile(kBunny), BunnyRays(), 21, false, "bunny");
}

TEST(KdTree, LevelRaysEqualBruteForce) {
  if (!std::filesystem::exists(kMaps)) GTEST_SKIP() << "run scripts/fetch-data";
  Quake3Options o;
  o.loadTextures = false;
  o.patchLevel = 4;
  CheckScene(LoadQuake3(kMaps + ":maps/ctf_inyard.bsp", o), Rays(), 22, false, "ctf_inyard");
}

TEST(KdTree, EveryTriangleInEveryLeafItTouches) {
  Scene s;
  s.meshes.push_back(Sphere(1.0f, 24, 12));
  s.meshes.push_back(Torus(1.5f, 0.4f, 24, 10));
  s.meshes.push_back(Teapot(1.0f, 4));
  s.instances.push_back({0, matrix4::Identity});
  s.instances.push_back({1, matrix4::XRot(0.3f) * matrix4::Translation(point3(2.5f, 0.2f, 0.0f))});
  s.instances.push_back({2, matrix4::Translation(point3(-2.5f, 0.0f, 0.5f))});
  CheckScene(s, kSanitized ? 300 : 3000, 23, true, "primitives");
}

// Axis-aligned input: every face lies on a split candidate, so the planar events decide. A grid
// of unit boxes sharing faces (a level's walls) and one box.
TEST(KdTree, AxisAlignedBoxesEqualBruteForce) {
  Scene s;
  s.meshes.push_back(Box(point3(0.5f, 0.5f, 0.5f)));
  for (int x = 0; x < 6; ++x)
    for (int y = 0; y < 3; ++y)
      for (int z = 0; z < 5; ++z)
        if ((x + 2 * y + z) % 3 != 0)
          s.instances.push_back({0, matrix4::Translation(point3(float(x), float(y), float(z)))});
  CheckScene(s, kSanitized ? 500 : 5000, 24, true, "boxes");
  CheckScene(OneMesh(Box(point3(1.0f, 2.0f, 0.5f))), kSanitized ? 300 : 2000, 25, true, "box");
  // A floor and walls of one plane each, as thin quads on the same planes.
  CheckScene(OneMesh(Plane(10.0f, 10.0f, 16, 16)), kSanitized ? 300 : 2000, 26, true, "plane");
}

// Long slivers across the scene among small triangles: a ray meets a sliver in one leaf at a
// point beyond it, and a small triangle in a later leaf may lie nearer; the walk must not stop
// at the first leaf with a hit. Duplicates of slivers make ties between leaves.
TEST(KdTree, HitsBeyondTheLeafEqualBruteForce) {
  std::mt19937 rng(31);
  std::uniform_real_distribution<float> u(-4.0f, 4.0f), small(-0.2f, 0.2f);
  Mesh m;
  auto add = [&](const point3& a, const point3& b, const point3& c) {
    for (const point3& p : {a, b, c}) {
      m.indices.push_back(uint32_t(m.positions.size()));
      m.positions.push_back(p);
    }
  };
  for (int i = 0; i < 150; ++i) {
    const point3 a(u(rng), u(rng), u(rng)), b(u(rng), u(rng), u(rng));
    const point3 c = a + point3(small(rng), small(rng), small(rng));
    add(a, b, c);
    if (i % 10 == 0) add(a, b, c);  // a duplicate, with the higher index
  }
  for (int i = 0; i < 600; ++i) {
    const point3 a(u(rng), u(rng), u(rng));
    add(a, a + point3(small(rng), small(rng), small(rng)),
        a + point3(small(rng), small(rng), small(rng)));
  }
  CheckScene(OneMesh(m), kSanitized ? 500 : 5000, 32, true, "slivers");
}

TEST(KdTree, DegenerateInputEqualsBruteForce) {
  Mesh m = Sphere(1.0f, 16, 8);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const uint32_t base = uint32_t(m.positions.size());
  m.positions.push_back({nan, 0, 0});
  m.positions.push_back({kInf, 1, 0});
  m.positions.push_back({0.5f, 0.5f, 0.5f});
  m.positions.push_back({1e30f, 1e30f, 0});
  m.positions.push_back({-1e30f, 1e30f, 1});
  // A NaN vertex, an infinite one, a repeated vertex, collinear points, a huge triangle, and
  // 200 copies of one triangle (ties: the lowest index wins; the depth bound holds).
  for (uint32_t i : {base, 0u, 1u, base + 1, 2u, 3u, base + 2, base + 2, 4u, 0u, 0u, 0u})
    m.indices.push_back(i);
  m.positions.push_back({-2, -2, -2});
  m.positions.push_back({2, 2, 2});
  m.positions.push_back({0, 0, 0});
  for (uint32_t i : {base + 5, base + 6, base + 7}) m.indices.push_back(i);  // collinear
  for (uint32_t i : {base + 3, base + 4, base + 2}) m.indices.push_back(i);  // huge
  for (int c = 0; c < 200; ++c)
    for (uint32_t i : {5u, 6u, 30u}) m.indices.push_back(i);
  const Scene scene = OneMesh(m);
  CheckScene(scene, kSanitized ? 300 : 3000, 27, true, "degenerate",
             aabb3(point3(-1, -1, -1), point3(1, 1, 1)));
  // Only degenerate triangles: nothing is hit.
  Mesh bad;
  bad.positions = {{0, 0, 0}, {1, 1, 1}, {2, 2, 2}, {nan, 0, 0}};
  bad.indices = {0, 1, 2, 0, 3, 1, 1, 1, 1};
  const auto kd = BuildAccel(OneMesh(bad), AccelKind::KdTree);
  EXPECT_FALSE(kd->Intersect(ray3(point3(1, 1, -1), point3(0, 0, 1))));
  EXPECT_FALSE(kd->IntersectP(ray3(point3(1, 1, -1), point3(0, 0, 1))));
}

// Rays that are no rays: zero, NaN or infinite directions, origins or ranges, a reversed range,
// negative ranges; answered as brute force answers them.
TEST(KdTree, OddRaysEqualBruteForce) {
  const Scene scene = OneMesh(Sphere(1.0f, 16, 8));
  const auto brute = BuildAccel(scene, AccelKind::Brute);
  const auto kd = BuildAccel(scene, AccelKind::KdTree);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const std::vector<ray3> rays = {
      {{0, 0, -3}, {0, 0, 0}},
      {{0, 0, -3}, {nan, 0, 1}},
      {{0, 0, -3}, {0, kInf, 1}},
      {{nan, 0, -3}, {0, 0, 1}},
      {{0, -kInf, -3}, {0, 0, 1}},
      {{0, 0, -3}, {0, 0, 1}, nan, kInf},
      {{0, 0, -3}, {0, 0, 1}, 0.0f, nan},
      {{0, 0, -3}, {0, 0, 1}, 5.0f, 1.0f},
      {{0, 0, 3}, {0, 0, 1}, -kInf, kInf},
      {{0, 0, 3}, {0, 0, 1}, -10.0f, -3.0f},
      {{0, 0, 0}, {0, 0, 1e-30f}},
      {{0, 0, 0}, {1e30f, 1e-30f, 0}},
      {{0.3f, 0.1f, 0}, {1e-40f, 0, 1e-40f}},
  };
  for (size_t i = 0; i < rays.size(); ++i) {
    const std::optional<hit3> want = brute->Intersect(rays[i]), got = kd->Intersect(rays[i]);
    ASSERT_EQ(want.has_value(), got.has_value()) << "ray " << i;
    EXPECT_EQ(brute->IntersectP(rays[i]), kd->IntersectP(rays[i])) << "ray " << i;
    if (want) {
      EXPECT_EQ(want->t, got->t) << "ray " << i;
      EXPECT_EQ(want->primitive, got->primitive) << "ray " << i;
    }
  }
}

// The build's tasks run on any number of threads and give the same nodes and lists.
TEST(KdTree, SameTreeForAnyThreadCount) {
  Scene s;
  s.meshes.push_back(Teapot(1.0f, 12));
  s.instances.push_back({0, matrix4::Identity});
  s.instances.push_back({0, matrix4::Translation(point3(2.0f, 0.5f, 0.0f))});
  const std::vector<triangle3> tris = s.WorldTriangles();
  detail::KdBuildOptions one, three;
  one.threads = 1;
  three.threads = 3;
  const KdTree a = KdTree::Build(tris, one), b = KdTree::Build(tris, three);
  ASSERT_EQ(a.Nodes().size(), b.Nodes().size());
  ASSERT_EQ(a.LeafIndices().size(), b.LeafIndices().size());
  EXPECT_GT(a.MaxDepth(), 6u);  // deep enough to have built subtrees as tasks
  for (size_t i = 0; i < a.Nodes().size(); ++i) {
    ASSERT_EQ(a.Nodes()[i].bits, b.Nodes()[i].bits) << "node " << i;
    ASSERT_EQ(a.Nodes()[i].first, b.Nodes()[i].first) << "node " << i;
  }
  EXPECT_TRUE(std::equal(a.LeafIndices().begin(), a.LeafIndices().end(), b.LeafIndices().begin()));
}

}  // namespace
}  // namespace gimbal
