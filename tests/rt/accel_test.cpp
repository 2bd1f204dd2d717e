// Every accelerator against the brute-force loop: closest and any hit of random rays, bit for
// bit, on closed primitives, instanced meshes and degenerate input.
#include "gimbal/rt/accel.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "gimbal/bsp/bsp_tree.hpp"
#include "gimbal/io/load_scene.hpp"
#include "gimbal/math/matrix4.hpp"
#include "gimbal/scene/primitives.hpp"

#include "test_rays.hpp"
namespace gimbal {
namespace {

// The back ends tested against brute force.
const std::vector<AccelKind> kBackEnds = {AccelKind::Bsp, AccelKind::Bvh, AccelKind::KdTree,
                                          AccelKind::Auto};

using test::kSanitized;

Scene Primitives() {
  Scene s;
  s.meshes.push_back(Sphere(1.0f, 24, 12));
  s.meshes.push_back(Torus(1.5f, 0.4f, 32, 12));
  s.meshes.push_back(Box(point3(0.5f, 2.0f, 0.75f)));
  s.instances.push_back({0, matrix4::Identity});
  s.instances.push_back({1, matrix4::Translation(point3(3.0f, 0.5f, 0.0f))});
  s.instances.push_back({2, matrix4::YRot(0.4f) * matrix4::Translation(point3(-3.0f, 0.0f, 1.0f))});
  s.instances.push_back({0, matrix4::Scale(point3(0.5f, 2.0f, 0.5f)) *
                                matrix4::Translation(point3(0.0f, 3.0f, 2.0f))});
  return s;
}

// Rays between random points of a box around the scene, some as segments (tMax = 1), some from
// inside the meshes.
std::vector<ray3> RandomRays(const aabb3& box, int n, uint32_t seed) {
  std::mt19937 rng(seed);
  const point3 lo = box.min - point3(1, 1, 1), hi = box.max + point3(1, 1, 1);
  std::uniform_real_distribution<float> ux(lo.x, hi.x), uy(lo.y, hi.y), uz(lo.z, hi.z);
  std::vector<ray3> rays;
  for (int i = 0; i < n; ++i) {
    const point3 a(ux(rng), uy(rng), uz(rng)), b(ux(rng), uy(rng), uz(rng));
    rays.emplace_back(a, b - a, 0.0f, i % 3 == 0 ? 1.0f : std::numeric_limits<float>::infinity());
  }
  return rays;
}

// Bit for bit on instances placed by the identity; on the others a back end may test in the
// mesh's space (accel.hpp), which moves t, u and v by rounding.
void ExpectSameHits(const Scene& scene, const Accel& reference, const Accel& accel,
                    std::span<const ray3> rays) {
  int hits = 0;
  for (size_t i = 0; i < rays.size(); ++i) {
    const std::optional<hit3> want = reference.Intersect(rays[i]);
    const std::optional<hit3> got = accel.Intersect(rays[i]);
    ASSERT_EQ(want.has_value(), got.has_value()) << ToString(accel.Stats().kind) << " ray " << i;
    ASSERT_EQ(reference.IntersectP(rays[i]), accel.IntersectP(rays[i])) << "ray " << i;
    if (!want) continue;
    ++hits;
    ASSERT_LT(want->instance, scene.instances.size());
    if (scene.instances[want->instance].world == matrix4::Identity) {
      ASSERT_EQ(want->t, got->t) << "ray " << i;
      ASSERT_EQ(want->u, got->u) << "ray " << i;
      ASSERT_EQ(want->v, got->v) << "ray " << i;
    } else {
      // As a distance, within a few float steps of the coordinates.
      const float len = rays[i].dir.Mag();
      ASSERT_NEAR(want->t * len, got->t * len,
                  1e-5f * (1.0f + rays[i].origin.Mag() + want->t * len))
          << "ray " << i;
      ASSERT_NEAR(want->u, got->u, 1e-4f) << "ray " << i;
      ASSERT_NEAR(want->v, got->v, 1e-4f) << "ray " << i;
    }
    ASSERT_EQ(want->primitive, got->primitive) << "ray " << i;
    ASSERT_EQ(want->instance, got->instance) << "ray " << i;
    ASSERT_NEAR(want->normal.x, got->normal.x, 1e-4f * (1.0f + std::abs(want->normal.x)));
    ASSERT_NEAR(want->normal.y, got->normal.y, 1e-4f * (1.0f + std::abs(want->normal.y)));
    ASSERT_NEAR(want->normal.z, got->normal.z, 1e-4f * (1.0f + std::abs(want->normal.z)));
  }
  EXPECT_GT(hits, int(rays.size()) / 5);  // the rays do reach the scene
  // The many-ray forms answer as the one-ray queries.
  std::vector<hit3> many(rays.size());
  std::vector<uint8_t> occluded(rays.size());
  accel.Intersect(rays, many);
  accel.IntersectP(rays, occluded);
  for (size_t i = 0; i < rays.size(); ++i) {
    const std::optional<hit3> one = accel.Intersect(rays[i]);
    ASSERT_EQ(one ? one->t : std::numeric_limits<float>::infinity(), many[i].t) << "ray " << i;
    ASSERT_EQ(one ? one->primitive : hit3::kNoId, many[i].primitive) << "ray " << i;
    ASSERT_EQ(accel.IntersectP(rays[i]) ? 1 : 0, occluded[i]) << "ray " << i;
  }
}

TEST(Accel, NamesRoundTrip) {
  for (AccelKind k :
       {AccelKind::Auto, AccelKind::Brute, AccelKind::Bsp, AccelKind::Bvh, AccelKind::KdTree})
    EXPECT_EQ(ParseAccelKind(ToString(k)), k);
  EXPECT_FALSE(ParseAccelKind("octree"));
}

TEST(Accel, BackEndsEqualBruteForceOnPrimitives) {
  const Scene scene = Primitives();
  const auto brute = BuildAccel(scene, AccelKind::Brute);
  EXPECT_EQ(brute->Stats().triangles, scene.TriangleCount());
  const std::vector<ray3> rays = RandomRays(scene.Bounds(), 3000, 7);
  for (AccelKind kind : kBackEnds) {
    SCOPED_TRACE(ToString(kind));
    const auto accel = BuildAccel(scene, kind);
    EXPECT_EQ(accel->Stats().triangles, scene.TriangleCount());
    ExpectSameHits(scene, *brute, *accel, rays);
  }
}

TEST(Accel, HitIdsNameTheInstanceAndTheMeshTriangle) {
  const Scene scene = Primitives();
  const auto brute = BuildAccel(scene, AccelKind::Brute);
  // Straight down onto the torus (instance 1) at its outer rim.
  const ray3 r(point3(3.0f + 1.5f, 5.0f, 0.0f), point3(0, -1, 0));
  const std::optional<hit3> h = brute->Intersect(r);
  ASSERT_TRUE(h);
  EXPECT_EQ(h->instance, 1u);
  ASSERT_LT(h->primitive, scene.meshes[1].TriangleCount());
  EXPECT_NEAR(h->t, 5.0f - 0.5f - 0.4f, 0.02f);
  EXPECT_GT(h->normal.y, 0.0f);  // the top face, seen from above
  const uint32_t* idx = scene.meshes[1].indices.data() + 3 * h->primitive;
  const matrix4& w = scene.instances[1].world;
  const triangle3 tri(scene.meshes[1].positions[idx[0]] * w, scene.meshes[1].positions[idx[1]] * w,
                      scene.meshes[1].positions[idx[2]] * w);
  EXPECT_TRUE(Intersect(r, tri));
}

TEST(Accel, DegenerateInputHitsNothingAndDoesNotCrash) {
  Scene scene;
  for (AccelKind kind :
       {AccelKind::Brute, AccelKind::Bsp, AccelKind::Bvh, AccelKind::KdTree, AccelKind::Auto}) {
    const auto empty = BuildAccel(scene, kind);  // no triangles at all
    EXPECT_FALSE(empty->Intersect(ray3(point3(0, 0, 0), point3(0, 0, 1))));
  }
  Mesh m;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  m.positions = {{0, 0, 0},     {1, 0, 0}, {0, 1, 0}, {nan, 0, 0}, {2, 2, 0},
                 {1e38f, 0, 0}, {0, 0, 1}, {1, 0, 1}, {0, 1, 1}};
  m.indices = {0, 1, 3,   // a NaN vertex
               0, 1, 4,   // fine, at z = 0
               0, 0, 2,   // repeated vertex
               0, 1, 99,  // index out of range
               6, 8, 7};  // fine, at z = 1
  scene.meshes.push_back(m);
  scene.instances.push_back({0, matrix4::Identity});
  scene.instances.push_back({5, matrix4::Identity});  // no such mesh
  for (AccelKind kind :
       {AccelKind::Brute, AccelKind::Bsp, AccelKind::Bvh, AccelKind::KdTree, AccelKind::Auto}) {
    SCOPED_TRACE(ToString(kind));
    const auto accel = BuildAccel(scene, kind);
    const std::optional<hit3> h = accel->Intersect(ray3(point3(0.2f, 0.2f, -1), point3(0, 0, 1)));
    ASSERT_TRUE(h);
    EXPECT_EQ(h->primitive, 1u);
    EXPECT_EQ(h->instance, 0u);
    EXPECT_FLOAT_EQ(h->t, 1.0f);
    const std::optional<hit3> h2 =
        accel->Intersect(ray3(point3(0.2f, 0.2f, 0.5f), point3(0, 0, 1)));
    ASSERT_TRUE(h2);
    EXPECT_EQ(h2->primitive, 4u);
    EXPECT_FALSE(accel->Intersect(ray3(point3(0.2f, 0.2f, -1), point3(0, 0, 0))));
    EXPECT_FALSE(accel->IntersectP(ray3(point3(0.2f, 0.2f, -1), point3(nan, 0, 1))));
    EXPECT_FALSE(accel->Intersect(ray3(point3(0.1f, 0.05f, -1), point3(0, 0, 1), 0.0f, 0.5f)));
  }
}

// Watertightness: rays from points inside a closed mesh, aimed exactly at its vertices, at its
// edges' midpoints and at random points of its triangles, every one of them hits, and any hit
// agrees. The suite runs 10,000 rays a mesh and back end (1,000 under the sanitizers);
// GIMBAL_TEST_WATERTIGHT_RAYS=1000000 runs the million.
int WatertightRays() {
  if (const char* env = std::getenv("GIMBAL_TEST_WATERTIGHT_RAYS"))
    return std::max(1, std::atoi(env));
  return kSanitized ? 1000 : 10000;
}

struct ClosedMesh {
  std::string name;
  Scene scene;
  std::vector<point3> inside;  // points well inside, in world space
};

void ExpectNoRayEscapes(const ClosedMesh& closed, int n, uint32_t seed) {
  const Mesh& mesh = closed.scene.meshes[0];
  const matrix4& world = closed.scene.instances[0].world;
  std::mt19937 rng(seed);
  std::uniform_int_distribution<size_t> pickTri(0, mesh.TriangleCount() - 1);
  std::uniform_int_distribution<size_t> pickIn(0, closed.inside.size() - 1);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  std::vector<ray3> rays;
  rays.reserve(size_t(n));
  for (int i = 0; i < n; ++i) {
    const size_t t = pickTri(rng);
    const point3 a = mesh.positions[mesh.indices[3 * t]] * world;
    const point3 b = mesh.positions[mesh.indices[3 * t + 1]] * world;
    const point3 c = mesh.positions[mesh.indices[3 * t + 2]] * world;
    point3 target;
    switch (i % 4) {
      case 0:
        target = a;  // a vertex, exactly
        break;
      case 1:
        target = (a + b) * 0.5f;  // an edge's midpoint
        break;
      case 2:
        target = (b + c) * 0.5f;
        break;
      default: {
        const float u = unit(rng), v = unit(rng) * (1.0f - u);
        target = a + (b - a) * u + (c - a) * v;
        break;
      }
    }
    const point3 o = closed.inside[pickIn(rng)];
    rays.emplace_back(o, target - o);
  }
  for (AccelKind kind : kBackEnds) {
    SCOPED_TRACE(closed.name + " " + ToString(kind));
    const auto accel = BuildAccel(closed.scene, kind);
    int escaped = 0;
    for (size_t i = 0; i < rays.size(); ++i) {
      const std::optional<hit3> h = accel->Intersect(rays[i]);
      const bool any = accel->IntersectP(rays[i]);
      if (!h || !any) {
        if (++escaped <= 5)
          ADD_FAILURE() << "ray " << i << " from (" << rays[i].origin.x << ", " << rays[i].origin.y
                        << ", " << rays[i].origin.z << ") along (" << rays[i].dir.x << ", "
                        << rays[i].dir.y << ", " << rays[i].dir.z << ") escapes (closest "
                        << bool(h) << ", any " << any << ")";
        continue;
      }
      ASSERT_GT(h->t, 0.0f) << "ray " << i;
      ASSERT_TRUE(std::isfinite(h->t)) << "ray " << i;
    }
    EXPECT_EQ(escaped, 0);
  }
}

TEST(Accel, NoRayEscapesAClosedMesh) {
  const int n = WatertightRays();
  std::mt19937 rng(21);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::vector<ClosedMesh> meshes;
  {
    ClosedMesh m{"sphere", {}, {}};
    m.scene.meshes.push_back(Sphere(1.0f, 24, 12));
    m.scene.instances.push_back({0, matrix4::Identity});
    while (m.inside.size() < 64) {
      const point3 p(u(rng), u(rng), u(rng));
      if (p.Mag() < 0.8f) m.inside.push_back(p);
    }
    meshes.push_back(std::move(m));
  }
  {
    // Placed by a matrix other than the identity: the BVH's two-level path.
    ClosedMesh m{"torus", {}, {}};
    m.scene.meshes.push_back(Torus(1.5f, 0.4f, 32, 12));
    const matrix4 world = matrix4::Scale(point3(1.0f, 0.7f, 1.3f)) * matrix4::XRot(0.6f) *
                          matrix4::Translation(point3(2.0f, -1.0f, 3.0f));
    m.scene.instances.push_back({0, world});
    for (int i = 0; i < 64; ++i) {
      // Within 0.25 of the tube's centre line (its polygons come within 0.38 of it).
      const float a = float(i) * 0.7f;
      const point3 off = point3(u(rng), u(rng), u(rng)) * 0.14f;
      m.inside.push_back((point3(1.5f * std::cos(a), 0.0f, 1.5f * std::sin(a)) + off) * world);
    }
    meshes.push_back(std::move(m));
  }
  const std::string bunny = std::string(GIMBAL_DATA_DIR) + "/usr/share/glmark2/models/bunny.obj";
  if (std::filesystem::exists(bunny)) {
    // The bunny is closed (every edge is shared by two triangles, opposite ways). Points well
    // inside: solid by its polygon BSP, and so are six points around each.
    ClosedMesh m{"bunny", LoadScene(bunny), {}};
    const BspTree bsp = BspTree::Build(m.scene);
    const aabb3 box = m.scene.Bounds();
    const point3 ext = box.max - box.min;
    const float step = 0.02f * std::max({ext.x, ext.y, ext.z});
    std::uniform_real_distribution<float> unit(0.0f, 1.0f);
    while (m.inside.size() < 64) {
      const point3 p = box.min + point3(ext.x * unit(rng), ext.y * unit(rng), ext.z * unit(rng));
      bool solid = bsp.IsSolid(p);
      for (int k = 0; k < 6 && solid; ++k) {
        point3 q = p;
        q[k / 2] += k % 2 ? step : -step;
        solid = bsp.IsSolid(q);
      }
      if (solid) m.inside.push_back(p);
    }
    meshes.push_back(std::move(m));
  }
  for (size_t i = 0; i < meshes.size(); ++i) ExpectNoRayEscapes(meshes[i], n, uint32_t(i + 1));
}

}  // namespace
}  // namespace gimbal
