// The BVH against the brute-force loop: closest and any hit of random rays on the bunny and a
// Quake III level, bit for bit, through every SIMD path; rays with zero direction components
// and rays aimed exactly at vertices; the build the same for any thread count; piles of equal
// triangles.
#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "gimbal/io/load_scene.hpp"
#include "gimbal/rt/accel.hpp"
#include "gimbal/scene/primitives.hpp"
#include "rt/bvh.hpp"

namespace gimbal {
namespace {

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
constexpr bool kSanitized = true;
#else
constexpr bool kSanitized = false;
#endif

// Brute force costs about 3 ms a ray on the bunny (closest and any hit): the suite runs 500
// rays a scene (60 under the sanitizers), GIMBAL_TEST_RAYS=100000 the full count (half
// an hour of one core on each scene).
int Rays() {
  if (const char* env = std::getenv("GIMBAL_TEST_RAYS")) return std::max(1, std::atoi(env));
  return kSanitized ? 60 : 500;
}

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
  const detail::Bvh4 one = detail::BuildBvh4(tris, 1);
  ASSERT_GT(one.nodes.size(), 100u);
  for (int threads : {2, 3}) {
    const detail::Bvh4 other = detail::BuildBvh4(tris, threads);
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
