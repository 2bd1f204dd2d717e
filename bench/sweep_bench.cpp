// bench/sweep: swept spheres through ctf_inyard, gimbal's BrushTracer against Bullet's
// btCollisionWorld::convexSweepTest of a btSphereShape on a btBvhTriangleMeshShape.
//
// Same geometry on both sides: the level's solid brushes (the world model's, contents SOLID or
// PLAYERCLIP) turned to triangles (each brush face's polygon as a fan; BrushTracer::Triangles
// with CollideWorld::Brushes) for Bullet, the brushes themselves for gimbal. The sweeps start
// out of solid near the level's spawn points, go in random directions for 64 to 512 units,
// radius 16 (a player's size); "rays" is the same with radius 0 against Bullet's rayTest.
// Validation: on every sweep both agree on hit or free, and on the contact within 0.05 units
// along the sweep, on at least 99% of the sweeps (Bullet's convex cast converges to a
// tolerance and skips triangles it starts touching; gimbal is exact); the agreement is printed.
#include <benchmark/benchmark.h>
#include <btBulletCollisionCommon.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "bench_util.hpp"
#include "gimbal/collide/brush_trace.hpp"
#include "gimbal/io/quake3.hpp"

namespace {

using namespace gimbal;

const std::string kPak = GIMBAL_DATA_DIR "/usr/share/games/openarena/baseoa/pak1-maps.pk3";
constexpr float kRadius = 16.0f;
constexpr double kTolerance = 0.05;  // units along the sweep

struct SweepCase {
  point3 from, to;
};

struct Bullet {
  btDefaultCollisionConfiguration config;
  btCollisionDispatcher dispatcher{&config};
  btDbvtBroadphase broadphase;
  btCollisionWorld world{&dispatcher, &broadphase, &config};
  btTriangleMesh mesh{true, false};  // 32-bit indices
  std::unique_ptr<btBvhTriangleMeshShape> shape;
  btCollisionObject object;
  btSphereShape sphere{kRadius};

  explicit Bullet(const std::vector<std::array<point3, 3>>& triangles) {
    for (const auto& t : triangles)
      mesh.addTriangle(btVector3(t[0].x, t[0].y, t[0].z), btVector3(t[1].x, t[1].y, t[1].z),
                       btVector3(t[2].x, t[2].y, t[2].z), false);
    shape = std::make_unique<btBvhTriangleMeshShape>(&mesh, true);
    object.setCollisionShape(shape.get());
    world.addCollisionObject(&object);
    world.updateAabbs();
  }
  ~Bullet() { world.removeCollisionObject(&object); }

  // The fraction of the first contact, or 1 when free.
  double Sweep(const SweepCase& s) {
    const btVector3 a(s.from.x, s.from.y, s.from.z), b(s.to.x, s.to.y, s.to.z);
    btTransform ta, tb;
    ta.setIdentity();
    tb.setIdentity();
    ta.setOrigin(a);
    tb.setOrigin(b);
    btCollisionWorld::ClosestConvexResultCallback cb(a, b);
    world.convexSweepTest(&sphere, ta, tb, cb);
    return cb.hasHit() ? cb.m_closestHitFraction : 1.0;
  }
  double Ray(const SweepCase& s) {
    const btVector3 a(s.from.x, s.from.y, s.from.z), b(s.to.x, s.to.y, s.to.z);
    btCollisionWorld::ClosestRayResultCallback cb(a, b);
    world.rayTest(a, b, cb);
    return cb.hasHit() ? cb.m_closestHitFraction : 1.0;
  }
};

struct Setup {
  std::unique_ptr<BrushTracer> tracer;
  std::unique_ptr<Bullet> bullet;
  std::vector<SweepCase> sweeps, rays;
  size_t triangles = 0;
};

Setup& Get() {
  static Setup s = [] {
    Setup k;
    Quake3Options o;
    o.loadTextures = false;
    const Scene scene = LoadQuake3(kPak + ":maps/ctf_inyard.bsp", o);
    k.tracer = std::make_unique<BrushTracer>(scene, CollideWorld::Brushes);
    const auto tris = k.tracer->Triangles();
    k.triangles = tris.size();
    k.bullet = std::make_unique<Bullet>(tris);
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    const size_t n = bench::Smoke() ? 200 : 4000;
    for (size_t i = 0; k.sweeps.size() < n; ++i) {
      const Camera& c = scene.cameras[i % scene.cameras.size()];
      const point3 from = c.eye + point3(u(rng), u(rng), u(rng)) * 256.0f;
      point3 dir(u(rng), u(rng), u(rng));
      if (dir.MagSquared() > 1 || dir.MagSquared() < 1e-3f) continue;
      const point3 to = from + dir.Normalized() * (64.0f + 448.0f * std::fabs(u(rng)));
      // Out of solid by a margin: Bullet sees surfaces, not volumes.
      if (k.tracer->Sweep(from, from, kRadius + 1.0f).hit) continue;
      k.sweeps.push_back({from, to});
    }
    k.rays = k.sweeps;
    return k;
  }();
  return s;
}

void GimbalSweeps(benchmark::State& state, float radius) {
  Setup& s = Get();
  const std::vector<SweepCase>& cases = radius > 0 ? s.sweeps : s.rays;
  for (auto _ : state)
    for (const SweepCase& c : cases)
      benchmark::DoNotOptimize(s.tracer->Sweep(c.from, c.to, radius));
  state.counters["sweeps/s"] = benchmark::Counter(static_cast<double>(cases.size()),
                                                  benchmark::Counter::kIsIterationInvariantRate);
}

void BulletSweeps(benchmark::State& state, bool rays) {
  Setup& s = Get();
  const std::vector<SweepCase>& cases = rays ? s.rays : s.sweeps;
  for (auto _ : state)
    for (const SweepCase& c : cases)
      benchmark::DoNotOptimize(rays ? s.bullet->Ray(c) : s.bullet->Sweep(c));
  state.counters["sweeps/s"] = benchmark::Counter(static_cast<double>(cases.size()),
                                                  benchmark::Counter::kIsIterationInvariantRate);
}

bool Validate() {
  if (!std::filesystem::exists(kPak)) {
    std::fprintf(stderr, "bench/sweep: test data missing: run scripts/fetch-data\n");
    return false;
  }
  Setup& s = Get();
  std::printf("ctf_inyard: %zu solid brushes as %zu triangles; %zu sweeps, radius %g and 0\n",
              s.tracer->Stats().solidBrushes, s.triangles, s.sweeps.size(),
              static_cast<double>(kRadius));
  bool ok = true;
  for (const bool rays : {false, true}) {
    size_t agree = 0, hits = 0, free = 0;
    double worst = 0;
    for (const SweepCase& c : rays ? s.rays : s.sweeps) {
      const SweepHit g = s.tracer->Sweep(c.from, c.to, rays ? 0.0f : kRadius);
      const double b = rays ? s.bullet->Ray(c) : s.bullet->Sweep(c);
      const double len = Distance(c.from, c.to);
      const double gt = g.hit ? g.touchFraction : 1.0;
      const double diff = std::fabs(gt - b) * len;
      if (g.hit == (b < 1.0) && diff <= kTolerance) {
        ++agree;
        (g.hit ? hits : free) += 1;
        worst = std::max(worst, diff);
      }
    }
    const size_t n = s.sweeps.size();
    std::printf(
        "%s: gimbal and Bullet agree on %zu of %zu (%.2f%%: %zu contacts within %.2f "
        "units, largest difference %.4f; %zu free)\n",
        rays ? "rays  " : "sweeps", agree, n,
        100.0 * static_cast<double>(agree) / static_cast<double>(n), hits, kTolerance, worst, free);
    ok = ok && agree * 100 >= n * 99;
  }
  return ok;
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::RegisterBenchmark("sweep/gimbal", GimbalSweeps, kRadius)
      ->Unit(benchmark::kMillisecond)
      ->UseRealTime();
  benchmark::RegisterBenchmark("sweep/bullet", BulletSweeps, false)
      ->Unit(benchmark::kMillisecond)
      ->UseRealTime();
  benchmark::RegisterBenchmark("ray/gimbal", GimbalSweeps, 0.0f)
      ->Unit(benchmark::kMillisecond)
      ->UseRealTime();
  benchmark::RegisterBenchmark("ray/bullet", BulletSweeps, true)
      ->Unit(benchmark::kMillisecond)
      ->UseRealTime();
  return gimbal::bench::RunAndReport(
      argc, argv, Validate,
      {{"ctf_inyard sphere sweeps (r 16): gimbal / Bullet convexSweepTest", "sweep/gimbal",
        "sweep/bullet", 1.0},
       {"ctf_inyard rays: gimbal / Bullet rayTest", "ray/gimbal", "ray/bullet", 0.0}});
}
