// The BVH against the brute-force loop: closest and any hit of random rays on the bunny and a
// Quake III level, bit for bit, through every SIMD path; rays with zero direction components
// and rays aimed exactly at vertices; the build the same for any thread count; piles of equal
// triangles.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "gimbal/core/thread_pool.hpp"
#include "gimbal/io/load_scene.hpp"
#include "gimbal/rt/accel.hpp"
#include "gimbal/scene/primitives.hpp"
#include "rt/bvh.hpp"

#include "test_rays.hpp"
namespace gimbal {
namespace {

using test::kSanitized;

// Brute force costs about 3 ms a ray on the bunny (closest and any hit): the suite runs 300
// rays a scene (40 under the sanitizers), GIMBAL_TEST_RAYS=100000 the full count (half
// an hour of one core on each scene).
int Rays() { return test::TestRays(300, 40); }

const std::string kData = GIMBAL_DATA_DIR;
const std::string kBunny = kData + "/usr/share/glmark2/models/bunny.obj";
const std::string kMaps = kData + "/usr/share/games/openarena/baseoa/pak1-maps.pk3";

// The SIMD levels this CPU runs, scalar first.
std::vector<SimdLevel> Levels() {
  std::vector<SimdLevel> levels;
  for (SimdLevel l : {SimdLevel::Scalar, SimdLevel::SSE2, SimdLevel::AVX2})
    if (IsSupported(l)) levels.push_back(l);
  return levels;
}

// Random segments and rays through the scene's box, rays from outside aimed exactly at
// vertices (where several triangles tie), and rays along the axes through vertices (zero
// direction components, origins on the boxes' planes).
std::vector<ray3> MakeRays(const Scene& scene, int n, uint32_t seed) {
  std::mt19937 rng(seed);
  const aabb3 box = scene.Bounds();
  const point3 ext = box.max - box.min;
  const point3 lo = box.min - ext * 0.25f, hi = box.max + ext * 0.25f;
  auto u = [&](float a, float b) { return std::uniform_real_distribution<float>(a, b)(rng); };
  auto inBox = [&] { return point3(u(lo.x, hi.x), u(lo.y, hi.y), u(lo.z, hi.z)); };
  std::vector<point3> verts;
  for (const Instance& inst : scene.instances)
    for (const point3& p : scene.meshes[size_t(inst.mesh)].positions)
      verts.push_back(p * inst.world);
  std::vector<ray3> rays;
  const float inf = std::numeric_limits<float>::infinity();
  for (int i = 0; i < n; ++i) {
    const point3 a = inBox();
    const point3 v = verts[std::uniform_int_distribution<size_t>(0, verts.size() - 1)(rng)];
    switch (i % 5) {
      case 0:
        rays.emplace_back(a, inBox() - a, 0.0f, 1.0f);
        break;
      case 1:
        rays.emplace_back(a, inBox() - a, 0.0f, inf);
        break;
      case 2:
        rays.emplace_back(a, v - a, 0.0f, inf);
        break;
      case 3: {
        // Along one axis through a vertex, from outside the box.
        const int axis = i % 3;
        point3 o = v, d(0, 0, 0);
        const float sign = (i / 3) % 2 ? 1.0f : -1.0f;
        o[axis] = sign > 0 ? lo[axis] : hi[axis];
        d[axis] = sign;
        rays.emplace_back(o, d, 0.0f, inf);
        break;
      }
      default:
        rays.emplace_back(v - (v - a) * 0.5f, v - a, 0.0f, 2.0f);  // from halfway, past the vertex
        break;
    }
  }
  return rays;
}

void ExpectSame(const std::optional<hit3>& want, const std::optional<hit3>& got, size_t i) {
  ASSERT_EQ(want.has_value(), got.has_value()) << "ray " << i;
  if (!want) return;
  ASSERT_EQ(want->t, got->t) << "ray " << i;
  ASSERT_EQ(want->u, got->u) << "ray " << i;
  ASSERT_EQ(want->v, got->v) << "ray " << i;
  ASSERT_EQ(want->primitive, got->primitive) << "ray " << i;
  ASSERT_EQ(want->instance, got->instance) << "ray " << i;
  ASSERT_EQ(want->normal.x, got->normal.x) << "ray " << i;
  ASSERT_EQ(want->normal.y, got->normal.y) << "ray " << i;
  ASSERT_EQ(want->normal.z, got->normal.z) << "ray " << i;
}

// Every SIMD path of the BVH against brute force, closest and any hit.
void CheckScene(const Scene& scene, int n, uint32_t seed) {
  const auto brute = BuildAccel(scene, AccelKind::Brute);
  std::vector<std::unique_ptr<Accel>> bvhs;
  for (SimdLevel l : Levels()) bvhs.push_back(BuildAccel(scene, AccelKind::Bvh, {0, l}));
  const std::vector<ray3> rays = MakeRays(scene, n, seed);
  int hits = 0;
  for (size_t i = 0; i < rays.size(); ++i) {
    const std::optional<hit3> want = brute->Intersect(rays[i]);
    const bool wantAny = brute->IntersectP(rays[i]);
    ASSERT_EQ(want.has_value(), wantAny) << "ray " << i;
    hits += want ? 1 : 0;
    for (size_t k = 0; k < bvhs.size(); ++k) {
      SCOPED_TRACE(ToString(Levels()[k]));
      ExpectSame(want, bvhs[k]->Intersect(rays[i]), i);
      ASSERT_EQ(wantAny, bvhs[k]->IntersectP(rays[i])) << "ray " << i;
    }
  }
  std::printf("%zu rays, %d hits\n", rays.size(), hits);
  EXPECT_GT(hits, n / 4);
}

TEST(Bvh, EqualsBruteForceOnTheBunny) {
  if (!std::filesystem::exists(kBunny)) GTEST_SKIP() << "run scripts/fetch-data";
  CheckScene(LoadScene(kBunny), Rays(), 1);
}

TEST(Bvh, EqualsBruteForceOnALevel) {
  if (!std::filesystem::exists(kMaps)) GTEST_SKIP() << "run scripts/fetch-data";
  CheckScene(LoadScene(kMaps + ":maps/ctf_inyard.bsp"), Rays(), 2);
}

TEST(Bvh, BuildIsTheSameForAnyThreadCount) {
  Scene scene;
  if (std::filesystem::exists(kBunny)) {
    scene = LoadScene(kBunny);
  } else {
    scene.meshes.push_back(Sphere(1.0f, 200, 100));
    scene.instances.push_back({0, matrix4::Identity});
  }
  const std::vector<triangle3> tris = scene.WorldTriangles();
  ThreadPool pool1(1);
  const detail::Bvh4 one = detail::BuildBvh4(tris, pool1);
  ASSERT_GT(one.nodes.size(), 100u);
  for (int threads : {2, 3}) {
    ThreadPool pool(threads);
    const detail::Bvh4 other = detail::BuildBvh4(tris, pool);
    EXPECT_EQ(one.root, other.root);
    EXPECT_EQ(one.leaves, other.leaves);
    EXPECT_EQ(one.maxDepth, other.maxDepth);
    ASSERT_EQ(one.nodes.size(), other.nodes.size());
    ASSERT_EQ(one.blocks.size(), other.blocks.size());
    EXPECT_EQ(0, std::memcmp(one.nodes.data(), other.nodes.data(),
                             one.nodes.size() * sizeof(detail::BvhNode4)))
        << threads;
    EXPECT_EQ(0, std::memcmp(one.blocks.data(), other.blocks.data(),
                             one.blocks.size() * sizeof(detail::TriBlock4)))
        << threads;
  }
  // Every triangle with area is in exactly one leaf lane.
  std::vector<int> seen(tris.size(), 0);
  for (const detail::TriBlock4& b : one.blocks)
    for (uint32_t id : b.id)
      if (id != hit3::kNoId) ++seen[id];
  for (size_t i = 0; i < tris.size(); ++i) ASSERT_EQ(seen[i], 1) << i;
}

TEST(Bvh, StatsDescribeTheTree) {
  Scene scene;
  scene.meshes.push_back(Torus(1.5f, 0.4f, 64, 24));
  scene.instances.push_back({0, matrix4::Identity});
  const auto accel = BuildAccel(scene, AccelKind::Bvh);
  const AccelStats& s = accel->Stats();
  EXPECT_EQ(s.kind, AccelKind::Bvh);
  EXPECT_EQ(s.triangles, scene.TriangleCount());
  EXPECT_GT(s.nodes, 0u);
  // At most eight triangles a leaf, so at least an eighth as many leaves as triangles.
  EXPECT_GE(s.leaves * 8, s.triangles);
  EXPECT_LE(s.leaves, s.triangles);
  EXPECT_GT(s.maxDepth, 2u);
  EXPECT_LT(s.maxDepth, 40u);
  EXPECT_GE(s.bytes, s.nodes * sizeof(detail::BvhNode4));
  EXPECT_GE(s.buildMs, 0.0);
}

// Many copies of one triangle (every centre equal: the median split) and a fan of slivers: the
// lowest id of a tie wins, as in the brute-force loop.
TEST(Bvh, EqualTrianglesTieToTheLowestId) {
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  for (int i = 0; i < 5000; ++i) m.indices.insert(m.indices.end(), {0u, 1u, 2u});
  for (int i = 0; i < 500; ++i) {
    const float a = float(i) * 1e-3f;
    m.positions.push_back({std::cos(a), std::sin(a), 0.5f});
    m.positions.push_back({std::cos(a + 1e-3f), std::sin(a + 1e-3f), 0.5f});
    const uint32_t k = uint32_t(m.positions.size());
    m.positions.push_back({0, 0, 0.5f});
    m.indices.insert(m.indices.end(), {k - 3, k - 2, k - 1});
  }
  Scene scene;
  scene.meshes.push_back(m);
  scene.instances.push_back({0, matrix4::Identity});
  const auto brute = BuildAccel(scene, AccelKind::Brute);
  for (SimdLevel l : Levels()) {
    SCOPED_TRACE(ToString(l));
    const auto bvh = BuildAccel(scene, AccelKind::Bvh, {2, l});
    const std::optional<hit3> h = bvh->Intersect(ray3(point3(0.2f, 0.2f, -1), point3(0, 0, 1)));
    ASSERT_TRUE(h);
    EXPECT_EQ(h->primitive, 0u);
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> uf(-1.0f, 1.0f);
    for (int i = 0; i < 300; ++i) {
      const ray3 r(point3(uf(rng), uf(rng), -2.0f), point3(uf(rng) * 0.1f, uf(rng) * 0.1f, 1.0f));
      ExpectSame(brute->Intersect(r), bvh->Intersect(r), size_t(i));
      ASSERT_EQ(brute->IntersectP(r), bvh->IntersectP(r));
    }
  }
}

}  // namespace
}  // namespace gimbal

namespace gimbal {
namespace {

// The closest hit over every instance, each tested in its mesh's space with the ray taken there
// by its inverse (InverseGeneral, point3 * matrix4, TransformVector), every triangle of the mesh
// in index order: ties to the lower (instance, primitive).
std::optional<hit3> ObjectSpaceBrute(const Scene& scene, const ray3& r) {
  std::optional<hit3> best;
  for (size_t i = 0; i < scene.instances.size(); ++i) {
    const Instance& inst = scene.instances[i];
    const std::optional<matrix4> inv = matrix4::InverseGeneral(inst.world);
    if (!inv) continue;
    const ray3 o(r.origin * *inv, TransformVector(r.dir, *inv), r.tMin, r.tMax);
    const WatertightRay w(o);
    const Mesh& m = scene.meshes[size_t(inst.mesh)];
    for (size_t t = 0; t < m.TriangleCount(); ++t) {
      const triangle3 tri(m.positions[m.indices[3 * t]], m.positions[m.indices[3 * t + 1]],
                          m.positions[m.indices[3 * t + 2]]);
      std::optional<hit3> h = Intersect(o, w, tri);
      if (h && (!best || h->t < best->t)) {
        h->instance = uint32_t(i);
        h->primitive = uint32_t(t);
        best = h;
      }
    }
  }
  return best;
}

// A field of instances of two meshes (rotated, scaled unevenly, mirrored, and some by the
// identity): each mesh is built once. Hits equal those of each instance tested in its own space
// bit for bit (t, u, v, ids) through every SIMD path; against brute force over the world
// triangles they equal it exactly on the identity's instances and within rounding elsewhere,
// with the world normal.
TEST(Bvh, InstancesShareTheirMeshAndMatchBruteForce) {
  Scene scene;
  scene.meshes.push_back(Sphere(1.0f, 32, 16));
  scene.meshes.push_back(Torus(1.5f, 0.4f, 48, 16));
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (int i = 0; i < 60; ++i) {
    matrix4 world = matrix4::Identity;
    if (i % 7 != 0) {
      const point3 scale(1.0f + 0.5f * u(rng), 1.0f + 0.5f * u(rng),
                         (i % 5 == 0 ? -1.0f : 1.0f) * (1.0f + 0.5f * u(rng)));
      world = matrix4::Scale(scale) * matrix4::YRot(3.0f * u(rng)) * matrix4::XRot(3.0f * u(rng)) *
              matrix4::Translation(point3(12.0f * u(rng), 12.0f * u(rng), 12.0f * u(rng)));
    }
    scene.instances.push_back({i % 2, world});
  }
  const auto brute = BuildAccel(scene, AccelKind::Brute);
  std::vector<std::unique_ptr<Accel>> paths;
  for (SimdLevel l : Levels()) paths.push_back(BuildAccel(scene, AccelKind::Bvh, {2, l}));
  // Two meshes' trees and a small one over the instances, far fewer nodes than the triangles.
  EXPECT_EQ(paths[0]->Stats().triangles, scene.TriangleCount());
  EXPECT_LT(paths[0]->Stats().nodes * 20, scene.TriangleCount());
  const std::vector<ray3> rays = MakeRays(scene, kSanitized ? 40 : 400, 5);
  int hits = 0, exact = 0, differ = 0;
  for (size_t i = 0; i < rays.size(); ++i) {
    const std::optional<hit3> want = ObjectSpaceBrute(scene, rays[i]);
    for (size_t k = 0; k < paths.size(); ++k) {
      SCOPED_TRACE(ToString(Levels()[k]));
      const std::optional<hit3> got = paths[k]->Intersect(rays[i]);
      ASSERT_EQ(want.has_value(), got.has_value()) << "ray " << i;
      ASSERT_EQ(want.has_value(), paths[k]->IntersectP(rays[i])) << "ray " << i;
      if (!want) continue;
      ASSERT_EQ(want->t, got->t) << "ray " << i;
      ASSERT_EQ(want->u, got->u) << "ray " << i;
      ASSERT_EQ(want->v, got->v) << "ray " << i;
      ASSERT_EQ(want->primitive, got->primitive) << "ray " << i;
      ASSERT_EQ(want->instance, got->instance) << "ray " << i;
    }
    const std::optional<hit3> world = brute->Intersect(rays[i]);
    const std::optional<hit3> got = paths[0]->Intersect(rays[i]);
    if (!world && !got) continue;
    if (!world || !got || world->instance != got->instance || world->primitive != got->primitive) {
      // Rays aimed at a vertex (MakeRays' kinds 2 to 4) meet it exactly in world space; in the
      // mesh's space rounding may pick another of its triangles, or pass beside a vertex on the
      // outline. Random rays agree but for a rare graze.
      if (i % 5 < 2) ++differ;
      continue;
    }
    ++hits;
    if (scene.instances[world->instance].world == matrix4::Identity) {
      ++exact;
      ExpectSame(world, got, i);
      continue;
    }
    const float len = rays[i].dir.Mag();
    EXPECT_NEAR(world->t * len, got->t * len,
                1e-5f * (1.0f + rays[i].origin.Mag() + world->t * len))
        << "ray " << i;
    EXPECT_NEAR(world->u, got->u, 1e-2f) << "ray " << i;
    EXPECT_NEAR(world->v, got->v, 1e-2f) << "ray " << i;
    EXPECT_LT((world->normal - got->normal).Mag(), 1e-4f * world->normal.Mag()) << "ray " << i;
  }
  EXPECT_GT(hits, int(rays.size()) / 4);
  EXPECT_GT(exact, int(rays.size()) / 100);
  EXPECT_LE(differ, int(rays.size()) / 100);
}

// Triangles at x = 1.5^i: the binned heuristic peels them off a few at a time (the far ones
// leave bin 0 one bin width at a time), a deep tree that must stay within the traversal's stack
// and find what brute force finds.
TEST(Bvh, GeometricSpacingStaysShallow) {
  Mesh m;
  for (int i = 0; i < 200; ++i) {
    const float x = std::pow(1.5f, float(i));
    const uint32_t k = uint32_t(m.positions.size());
    m.positions.push_back({x, 0, 0});
    m.positions.push_back({x, 1, 0});
    m.positions.push_back({x, 0, 1});
    m.indices.insert(m.indices.end(), {k, k + 1, k + 2});
  }
  Scene scene;
  scene.meshes.push_back(m);
  scene.instances.push_back({0, matrix4::Identity});
  const auto bvh = BuildAccel(scene, AccelKind::Bvh);
  EXPECT_GT(bvh->Stats().maxDepth, 8u);  // a balanced tree would have 4 levels
  EXPECT_LE(bvh->Stats().maxDepth, detail::kMaxWideDepth);
  const auto brute = BuildAccel(scene, AccelKind::Brute);
  for (int i = 0; i < 200; i += 7) {
    const ray3 r(point3(std::pow(1.5f, float(i)) * 0.9f, 0.2f, 0.2f), point3(1, 0, 0));
    ExpectSame(brute->Intersect(r), bvh->Intersect(r), size_t(i));
    const ray3 back(point3(std::pow(1.5f, float(i)) * 1.1f, 0.2f, 0.2f), point3(-1, 0, 0));
    ExpectSame(brute->Intersect(back), bvh->Intersect(back), size_t(i));
  }
}

// Instances that cannot be inverted or hold NaN are left out; the rest still answer.
TEST(Bvh, SingularInstancesAreLeftOut) {
  Scene scene;
  scene.meshes.push_back(Box(point3(1, 1, 1)));
  const float nan = std::numeric_limits<float>::quiet_NaN();
  matrix4 bad = matrix4::Translation(point3(0, 0, 5));
  bad._11 = nan;
  scene.instances.push_back({0, matrix4::Scale(point3(0, 1, 1))});
  scene.instances.push_back({0, bad});
  scene.instances.push_back({0, matrix4::Translation(point3(0, 0, 10))});
  scene.instances.push_back({7, matrix4::Translation(point3(0, 0, 20))});  // no such mesh
  const auto bvh = BuildAccel(scene, AccelKind::Bvh);
  const std::optional<hit3> h = bvh->Intersect(ray3(point3(0.1f, 0.2f, -5), point3(0, 0, 1)));
  ASSERT_TRUE(h);
  EXPECT_EQ(h->instance, 2u);
  EXPECT_FLOAT_EQ(h->t, 14.0f);
  EXPECT_LT(h->normal.z, 0.0f);  // the face towards the ray
  EXPECT_TRUE(bvh->IntersectP(ray3(point3(0.1f, 0.2f, -5), point3(0, 0, 1))));
  EXPECT_FALSE(bvh->IntersectP(ray3(point3(5, 5, -5), point3(0, 0, 1))));
}

}  // namespace
}  // namespace gimbal
