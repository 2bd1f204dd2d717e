// bench/collide: gimbal's collision queries against Bullet's on the same work, the results
// checked against each other.
//
// Broad phase: 10,000 spheres (radii 0.5 to 1.5) moving in a box 70 wide, about one neighbour
// each, bouncing off the walls; one step is every overlapping pair after the spheres have moved.
//   gimbal        BroadPhase::Update (the default method, the grid) and its pairs;
//   gimbal_sweep  the same with the sort-and-sweep method;
//   bullet        btDbvtBroadphase, its proxies created once: setAabb for every sphere's box,
//                 calculateOverlappingPairs, then the pair cache read and each pair given the same
//                 sphere test, so both sides end with the same pairs (Bullet's are of boxes).
//                 At its best here: with a velocity prediction of 1 (its tree's boxes stretched
//                 along the motion), the fastest of 0, 0.5, 1 and 2 on this machine;
//   bullet_default  the same with Bullet's default prediction, 0, which moves a leaf whenever
//                 its box leaves the tree's 0.05 margin, nearly every step here;
//   brute_force   BruteForcePairs, the O(n^2) loop.
// The frames are made before timing (the motion costs neither side) and played forwards and
// backwards, so that every step is a small move. The "loaded" cases run while a thread of this
// program spins on one core, as another program would keep it busy.
//
// To add a family of cases: a world made once (a function returning a static), a function
// timing one side on it, a RegisterX() adding "<case>/gimbal" and "<case>/<peer>", a check in
// Validate() and its ratios in main.
#include <benchmark/benchmark.h>
#include <btBulletCollisionCommon.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <memory>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "bench_util.hpp"
#include "gimbal/collide/broad_phase.hpp"

namespace {

using namespace gimbal;

// --- the broad phase's world --------------------------------------------------------------------

struct Spheres {
  std::vector<std::vector<bSphere3>> frames;
  size_t next = 0;  // played 0, 1, ..., last, last - 1, ..., 1, 0, 1, ...
  std::vector<int> playOrder;

  const std::vector<bSphere3>& Next() {
    const std::vector<bSphere3>& f = frames[size_t(playOrder[next])];
    next = (next + 1) % playOrder.size();
    return f;
  }
};

Spheres& BroadWorld() {
  static Spheres w = [] {
    const int count = bench::Smoke() ? 1000 : 10000, steps = bench::Smoke() ? 10 : 200;
    // The same density for the smoke run's fewer spheres: the box's volume scales with them.
    const float half = 35.0f * std::cbrt(float(count) / 10000.0f);
    std::mt19937 gen(1501);
    auto uniform = [&](float lo, float hi) {
      return std::uniform_real_distribution<float>(lo, hi)(gen);
    };
    std::vector<bSphere3> s(static_cast<size_t>(count));
    std::vector<point3> v(static_cast<size_t>(count));
    for (size_t i = 0; i < s.size(); ++i) {
      s[i] = bSphere3(point3(uniform(-half, half), uniform(-half, half), uniform(-half, half)),
                      uniform(0.5f, 1.5f));
      v[i] = point3(uniform(-0.2f, 0.2f), uniform(-0.2f, 0.2f), uniform(-0.2f, 0.2f));
    }
    Spheres k;
    for (int step = 0; step < steps; ++step) {
      for (size_t i = 0; i < s.size(); ++i) {
        s[i].loc += v[i];
        for (int a = 0; a < 3; ++a)
          if (std::fabs(s[i].loc[a]) > half) v[i][a] = -v[i][a];
      }
      k.frames.push_back(s);
    }
    for (int f = 0; f < steps; ++f) k.playOrder.push_back(f);
    for (int f = steps - 2; f > 0; --f) k.playOrder.push_back(f);
    return k;
  }();
  return w;
}

// Bullet's dynamic-tree broad phase with one proxy per sphere.
class BulletBroad {
 public:
  BulletBroad(const std::vector<bSphere3>& first, btScalar prediction)
      : dispatcher_(&config_), proxies_(first.size()) {
    broad_.setVelocityPrediction(prediction);
    for (size_t i = 0; i < first.size(); ++i) {
      btVector3 lo, hi;
      Box(first[i], lo, hi);
      proxies_[i] = broad_.createProxy(
          lo, hi, SPHERE_SHAPE_PROXYTYPE, reinterpret_cast<void*>(uintptr_t(i)),
          int(btBroadphaseProxy::DefaultFilter), int(btBroadphaseProxy::AllFilter), &dispatcher_);
    }
    broad_.calculateOverlappingPairs(&dispatcher_);
  }
  BulletBroad(const BulletBroad&) = delete;
  BulletBroad& operator=(const BulletBroad&) = delete;

  // One step: the boxes moved, the pairs updated, then read and given the sphere test.
  void Step(const std::vector<bSphere3>& spheres) {
    for (size_t i = 0; i < spheres.size(); ++i) {
      btVector3 lo, hi;
      Box(spheres[i], lo, hi);
      broad_.setAabb(proxies_[i], lo, hi, &dispatcher_);
    }
    broad_.calculateOverlappingPairs(&dispatcher_);
    btOverlappingPairCache* cache = broad_.getOverlappingPairCache();
    const int n = cache->getNumOverlappingPairs();
    const btBroadphasePair* p = cache->getOverlappingPairArrayPtr();
    pairs_.clear();
    for (int k = 0; k < n; ++k) {
      const auto a = uint32_t(reinterpret_cast<uintptr_t>(p[k].m_pProxy0->m_clientObject));
      const auto b = uint32_t(reinterpret_cast<uintptr_t>(p[k].m_pProxy1->m_clientObject));
      if (bSphere3::Intersect(spheres[a], spheres[b]))
        pairs_.push_back(a < b ? IndexPair{a, b} : IndexPair{b, a});
    }
  }
  const std::vector<IndexPair>& Pairs() const { return pairs_; }

 private:
  static void Box(const bSphere3& s, btVector3& lo, btVector3& hi) {
    lo = btVector3(s.loc.x - s.radius, s.loc.y - s.radius, s.loc.z - s.radius);
    hi = btVector3(s.loc.x + s.radius, s.loc.y + s.radius, s.loc.z + s.radius);
  }

  btDefaultCollisionConfiguration config_;
  btCollisionDispatcher dispatcher_;
  btDbvtBroadphase broad_;
  std::vector<btBroadphaseProxy*> proxies_;
  std::vector<IndexPair> pairs_;
};

enum class Side { Grid, SortAndSweep, Bullet, BulletDefault, BruteForce };

constexpr btScalar kBulletPrediction = 1.0f;

// Steps of the broad phase through one side; `loaded`: while a BusyCore spins.
void BroadStep(benchmark::State& state, Side side, bool loaded) {
  Spheres& w = BroadWorld();
  w.next = 0;
  std::unique_ptr<bench::BusyCore> busy;
  if (loaded) busy = std::make_unique<bench::BusyCore>();
  size_t pairs = 0, steps = 0;
  if (side == Side::Bullet || side == Side::BulletDefault) {
    BulletBroad bullet(w.Next(), side == Side::Bullet ? kBulletPrediction : 0.0f);
    for (auto _ : state) {
      bullet.Step(w.Next());
      pairs += bullet.Pairs().size();
      ++steps;
    }
  } else if (side == Side::BruteForce) {
    for (auto _ : state) {
      const std::vector<IndexPair> p = BruteForcePairs(w.Next());
      pairs += p.size();
      ++steps;
    }
  } else {
    BroadPhase broad(side == Side::Grid ? BroadPhaseMethod::Grid : BroadPhaseMethod::SortAndSweep);
    broad.Update(w.Next());
    for (auto _ : state) {
      broad.Update(w.Next());
      pairs += broad.Pairs().size();
      ++steps;
    }
  }
  state.counters["pairs"] = double(pairs) / double(std::max<size_t>(steps, 1));
  state.counters["spheres"] = double(w.frames.front().size());
}

void RegisterBroadPhase() {
  auto add = [](const std::string& name, Side side, bool loaded) {
    benchmark::RegisterBenchmark(name.c_str(), BroadStep, side, loaded)
        ->Unit(benchmark::kMicrosecond)
        ->UseRealTime();
  };
  for (const bool loaded : {false, true}) {
    const std::string prefix = loaded ? "loaded_" : "";
    add(prefix + "broad_phase/gimbal", Side::Grid, loaded);
    add(prefix + "broad_phase/gimbal_sweep", Side::SortAndSweep, loaded);
    add(prefix + "broad_phase/bullet", Side::Bullet, loaded);
  }
  add("broad_phase/bullet_default", Side::BulletDefault, false);
  add("broad_phase/brute_force", Side::BruteForce, false);
}

// Every frame, played as the benchmark plays them: both gimbal methods, Bullet's pairs (with
// both predictions) and (on a few frames) the brute force give the same pairs.
bool ValidateBroadPhase() {
  Spheres& w = BroadWorld();
  w.next = 0;
  BroadPhase grid(BroadPhaseMethod::Grid), sweep(BroadPhaseMethod::SortAndSweep);
  std::unique_ptr<BulletBroad> bullet, bulletDefault;
  bool ok = true;
  size_t pairs = 0;
  const size_t steps = w.playOrder.size();
  for (size_t step = 0; step < steps; ++step) {
    const std::vector<bSphere3>& f = w.Next();
    if (!bullet) {
      bullet = std::make_unique<BulletBroad>(f, kBulletPrediction);
      bulletDefault = std::make_unique<BulletBroad>(f, 0.0f);
      continue;
    }
    grid.Update(f);
    sweep.Update(f);
    bullet->Step(f);
    bulletDefault->Step(f);
    std::vector<IndexPair> fromBullet = bullet->Pairs(), fromDefault = bulletDefault->Pairs();
    std::sort(fromBullet.begin(), fromBullet.end());
    std::sort(fromDefault.begin(), fromDefault.end());
    const auto same = [](std::span<const IndexPair> a, const std::vector<IndexPair>& b) {
      return std::equal(a.begin(), a.end(), b.begin(), b.end());
    };
    bool stepOk = same(grid.Pairs(), fromBullet) && same(sweep.Pairs(), fromBullet) &&
                  fromDefault == fromBullet;
    if (step % 50 == 1) stepOk = stepOk && same(grid.Pairs(), BruteForcePairs(f));
    if (!stepOk) {
      std::printf("broad phase, step %zu: grid %zu, sort and sweep %zu, bullet %zu pairs\n", step,
                  grid.Pairs().size(), sweep.Pairs().size(), fromBullet.size());
      ok = false;
      break;
    }
    pairs += fromBullet.size();
  }
  w.next = 0;
  std::printf(
      "broad phase: %zu spheres, %zu steps, %.0f pairs a step: gimbal (both methods) "
      "and Bullet %s\n",
      w.frames.front().size(), steps - 1, double(pairs) / double(steps - 1),
      ok ? "agree" : "DISAGREE");
  return ok;
}

bool Validate() { return ValidateBroadPhase(); }

}  // namespace

int main(int argc, char** argv) {
  RegisterBroadPhase();
  return gimbal::bench::RunAndReport(
      argc, argv, Validate,
      {{"broad phase, 10,000 spheres, a step: gimbal / Bullet btDbvtBroadphase",
        "broad_phase/gimbal", "broad_phase/bullet", 1.0},
       {"broad phase, one core busy: gimbal / Bullet", "loaded_broad_phase/gimbal",
        "loaded_broad_phase/bullet", 1.0},
       {"broad phase: gimbal / Bullet with its default prediction", "broad_phase/gimbal",
        "broad_phase/bullet_default", 0.0},
       {"broad phase: Bullet, prediction 1 / default", "broad_phase/bullet",
        "broad_phase/bullet_default", 0.0},
       {"broad phase: gimbal sort and sweep / Bullet", "broad_phase/gimbal_sweep",
        "broad_phase/bullet", 0.0},
       {"broad phase: gimbal grid / sort and sweep", "broad_phase/gimbal",
        "broad_phase/gimbal_sweep", 0.0},
       {"broad phase, one core busy: gimbal grid / sort and sweep", "loaded_broad_phase/gimbal",
        "loaded_broad_phase/gimbal_sweep", 0.0},
       {"broad phase: gimbal / brute force (BruteForcePairs)", "broad_phase/gimbal",
        "broad_phase/brute_force", 0.0},
       {"broad phase, gimbal: one core busy / quiet", "loaded_broad_phase/gimbal",
        "broad_phase/gimbal", 0.0},
       {"broad phase, Bullet: one core busy / quiet", "loaded_broad_phase/bullet",
        "broad_phase/bullet", 0.0}});
}
