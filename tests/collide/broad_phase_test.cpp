// The broad phase against its brute-force twin: exactly the same pairs, for both methods, on
// 10,000 moving spheres over 100 steps, and on awkward sets: clusters far apart, coincident
// centres, points (radius 0), one huge sphere, invalid spheres, spheres that jump, counts that
// change between updates.
#include "gimbal/collide/broad_phase.hpp"

#include <gtest/gtest.h>
#include <immintrin.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "math/test_util.hpp"

namespace gimbal {
namespace {

using test::Rng;

constexpr BroadPhaseMethod kMethods[] = {BroadPhaseMethod::Grid, BroadPhaseMethod::SortAndSweep};

// Pairs written out for a failure message: the first few that one side has and the other not.
std::string Diff(std::span<const IndexPair> got, const std::vector<IndexPair>& want) {
  std::vector<IndexPair> extra, missing;
  std::set_difference(got.begin(), got.end(), want.begin(), want.end(), std::back_inserter(extra));
  std::set_difference(want.begin(), want.end(), got.begin(), got.end(),
                      std::back_inserter(missing));
  std::string s =
      std::to_string(extra.size()) + " extra, " + std::to_string(missing.size()) + " missing:";
  for (size_t k = 0; k < std::min<size_t>(missing.size(), 5); ++k)
    s += " (" + std::to_string(missing[k].i) + "," + std::to_string(missing[k].j) + ")";
  return s;
}

// The brute force again, four pairs at a time with SSE2 (eight with AVX2 where the CPU has it),
// so that 100 steps of 10,000 spheres (5e9 pair tests) take seconds: the same float test as
// bSphere3::Intersect, lane by lane in the same operations and order (SSE2 and AVX2 without FMA
// round as scalar code does), so its pairs are bit for bit the reference's; the tests below
// check that too. Its loops run without the sanitizers' instrumentation (they only read arrays
// sized here, through raw pointers, padded to eight), which would make them five times slower;
// what the sanitizer build checks is the library.
#if defined(__GNUC__)
#define GIMBAL_TEST_UNINSTRUMENTED __attribute__((no_sanitize("address", "undefined")))
#else
#define GIMBAL_TEST_UNINSTRUMENTED
#endif

struct Columns {
  const float *x, *y, *z, *r;
  size_t n;
};

// Row i against j = from, from + 1, ... < n, one at a time.
GIMBAL_TEST_UNINSTRUMENTED void RowScalar(const Columns& c, size_t i, size_t from, size_t to,
                                          std::vector<IndexPair>& pairs) {
  for (size_t j = from; j < to; ++j) {
    const float dx = c.x[i] - c.x[j], dy = c.y[i] - c.y[j], dz = c.z[i] - c.z[j];
    const float rr = c.r[i] + c.r[j];
    if (dx * dx + dy * dy + dz * dz <= rr * rr) pairs.push_back({uint32_t(i), uint32_t(j)});
  }
}

void EmitMask(unsigned mask, size_t i, size_t j, size_t n, std::vector<IndexPair>& pairs) {
  for (; mask != 0; mask &= mask - 1) {
    const size_t k = j + size_t(__builtin_ctz(mask));
    if (k < n) pairs.push_back({uint32_t(i), uint32_t(k)});
  }
}

GIMBAL_TEST_UNINSTRUMENTED void PairsSse2(const Columns& c, std::vector<IndexPair>& pairs) {
  for (size_t i = 0; i < c.n; ++i) {
    const size_t j0 = std::min(c.n, (i + 4) / 4 * 4);
    RowScalar(c, i, i + 1, j0, pairs);
    const __m128 vx = _mm_set1_ps(c.x[i]), vy = _mm_set1_ps(c.y[i]), vz = _mm_set1_ps(c.z[i]),
                 vr = _mm_set1_ps(c.r[i]);
    for (size_t j = j0; j < c.n; j += 4) {
      const __m128 dx = _mm_sub_ps(vx, _mm_loadu_ps(c.x + j));
      const __m128 dy = _mm_sub_ps(vy, _mm_loadu_ps(c.y + j));
      const __m128 dz = _mm_sub_ps(vz, _mm_loadu_ps(c.z + j));
      const __m128 rr = _mm_add_ps(vr, _mm_loadu_ps(c.r + j));
      const __m128 d2 =
          _mm_add_ps(_mm_add_ps(_mm_mul_ps(dx, dx), _mm_mul_ps(dy, dy)), _mm_mul_ps(dz, dz));
      const unsigned mask = unsigned(_mm_movemask_ps(_mm_cmple_ps(d2, _mm_mul_ps(rr, rr))));
      if (mask != 0) EmitMask(mask, i, j, c.n, pairs);
    }
  }
}

#if defined(__GNUC__) && defined(__x86_64__)
#define GIMBAL_TEST_HAS_AVX2 1
__attribute__((target("avx2"))) GIMBAL_TEST_UNINSTRUMENTED void PairsAvx2(
    const Columns& c, std::vector<IndexPair>& pairs) {
  for (size_t i = 0; i < c.n; ++i) {
    const size_t j0 = std::min(c.n, (i + 8) / 8 * 8);
    RowScalar(c, i, i + 1, j0, pairs);
    const __m256 vx = _mm256_set1_ps(c.x[i]), vy = _mm256_set1_ps(c.y[i]),
                 vz = _mm256_set1_ps(c.z[i]), vr = _mm256_set1_ps(c.r[i]);
    for (size_t j = j0; j < c.n; j += 8) {
      const __m256 dx = _mm256_sub_ps(vx, _mm256_loadu_ps(c.x + j));
      const __m256 dy = _mm256_sub_ps(vy, _mm256_loadu_ps(c.y + j));
      const __m256 dz = _mm256_sub_ps(vz, _mm256_loadu_ps(c.z + j));
      const __m256 rr = _mm256_add_ps(vr, _mm256_loadu_ps(c.r + j));
      const __m256 d2 = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(dx, dx), _mm256_mul_ps(dy, dy)),
                                      _mm256_mul_ps(dz, dz));
      const __m256 hit = _mm256_cmp_ps(d2, _mm256_mul_ps(rr, rr), _CMP_LE_OQ);
      const unsigned mask = unsigned(_mm256_movemask_ps(hit));
      if (mask != 0) EmitMask(mask, i, j, c.n, pairs);
    }
  }
}
#endif

// `wide`: AVX2 where the CPU has it, else SSE2.
std::vector<IndexPair> BruteForceLanes(std::span<const bSphere3> spheres, bool wide = true) {
  const size_t n = spheres.size(), padded = (n + 7) / 8 * 8;
  // An invalid sphere gets a NaN x, which fails every comparison, as BruteForcePairs skips it.
  std::vector<float> x(padded, std::numeric_limits<float>::quiet_NaN()), y(padded), z(padded),
      r(padded);
  for (size_t i = 0; i < n; ++i) {
    const bSphere3& s = spheres[i];
    const bool valid = IsFinite(s.loc) && std::isfinite(s.radius) && s.radius >= 0.0f;
    if (valid) x[i] = s.loc.x;
    y[i] = s.loc.y, z[i] = s.loc.z, r[i] = s.radius;
  }
  std::vector<IndexPair> pairs;
  pairs.reserve(n);
  const Columns c{x.data(), y.data(), z.data(), r.data(), n};
#ifdef GIMBAL_TEST_HAS_AVX2
  if (wide && __builtin_cpu_supports("avx2")) {
    PairsAvx2(c, pairs);
    return pairs;
  }
#endif
  (void)wide;
  PairsSse2(c, pairs);
  return pairs;
}

void ExpectSame(BroadPhase& broad, std::span<const bSphere3> spheres, const char* what) {
  broad.Update(spheres);
  const std::vector<IndexPair> want = BruteForcePairs(spheres);
  ASSERT_EQ(want, BruteForceLanes(spheres)) << what;
  ASSERT_EQ(want, BruteForceLanes(spheres, false)) << what;  // the SSE2 form too
  const std::span<const IndexPair> got = broad.Pairs();
  ASSERT_TRUE(std::equal(got.begin(), got.end(), want.begin(), want.end()))
      << what << ", " << ToString(broad.Method()) << ": " << Diff(got, want);
}

TEST(CollideBroadPhase, BruteForceIsTheDefinition) {
  // The reference itself, on a hand-made set: touching counts, invalid spheres never pair.
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const std::vector<bSphere3> s = {
      {point3(0, 0, 0), 1.0f},   {point3(2, 0, 0), 1.0f},  // touching: a pair
      {point3(0, 0, 0), 0.5f},                             // inside sphere 0, touches none else
      {point3(10, 0, 0), 1.0f},                            // alone
      {point3(nan, 0, 0), 1.0f}, {point3(0, 0, 0), -1.0f}, {point3(0, 0, 0), nan}};
  const std::vector<IndexPair> want = {{0, 1}, {0, 2}};
  EXPECT_EQ(BruteForcePairs(s), want);
  for (BroadPhaseMethod m : kMethods) {
    BroadPhase broad(m);
    broad.Update(s);
    EXPECT_TRUE(std::equal(broad.Pairs().begin(), broad.Pairs().end(), want.begin(), want.end()))
        << ToString(m);
  }
}

// 10,000 spheres (radii 0.5 to 1.5) in a box 70 wide, about one neighbour each, moving up to 0.2
// a step along each axis and bouncing off the walls: 100 steps, every step compared with brute
// force (the many-lane one), both methods; on the first and the last step the many-lane brute
// force is compared with the library's BruteForcePairs as well (about 0.1 s a step here, 1 s
// under the sanitizers).
TEST(CollideBroadPhase, TenThousandMovingSpheresOverHundredSteps) {
  constexpr int kCount = 10000, kSteps = 100;
  constexpr float kHalf = 35.0f;
  Rng rng(1401);
  std::vector<bSphere3> spheres(kCount);
  std::vector<point3> velocity(kCount);
  for (int i = 0; i < kCount; ++i) {
    spheres[i] = bSphere3(rng.Point(kHalf), rng.Uniform(0.5f, 1.5f));
    velocity[i] = rng.Point(0.2f);
  }
  BroadPhase grid(BroadPhaseMethod::Grid), sweep(BroadPhaseMethod::SortAndSweep);
  size_t pairs = 0;
  for (int step = 0; step < kSteps; ++step) {
    for (int i = 0; i < kCount; ++i) {
      point3& p = spheres[i].loc;
      p += velocity[i];
      for (int a = 0; a < 3; ++a)
        if (std::fabs(p[a]) > kHalf) velocity[i][a] = -velocity[i][a];
    }
    grid.Update(spheres);
    sweep.Update(spheres);
    const std::vector<IndexPair> want = BruteForceLanes(spheres);
    if (step == 0 || step == kSteps - 1) {
      ASSERT_EQ(want, BruteForcePairs(spheres)) << "step " << step;
    }
    const auto same = [&](const BroadPhase& b) {
      return std::equal(b.Pairs().begin(), b.Pairs().end(), want.begin(), want.end());
    };
    ASSERT_TRUE(same(grid)) << "step " << step << ": " << Diff(grid.Pairs(), want);
    ASSERT_TRUE(same(sweep)) << "step " << step << ": " << Diff(sweep.Pairs(), want);
    pairs += want.size();
  }
  // The set is a real test: thousands of pairs a step.
  EXPECT_GT(pairs / kSteps, 2000u);
}

TEST(CollideBroadPhase, AwkwardSets) {
  Rng rng(1402);
  for (BroadPhaseMethod m : kMethods) {
    BroadPhase broad(m);
    // Empty, one, two.
    ExpectSame(broad, {}, "empty");
    std::vector<bSphere3> s = {bSphere3(point3(1, 1, 1), 1.0f)};
    ExpectSame(broad, s, "one");
    s.push_back(bSphere3(point3(1, 2.5f, 1), 0.5f));
    ExpectSame(broad, s, "two touching");
    // Two clusters a million apart: the grid's cells must not grow to the distance between them.
    s.clear();
    for (int i = 0; i < 3000; ++i)
      s.push_back(bSphere3((i % 2 ? point3(1e6f, 0, -1e6f) : point3(0, 0, 0)) + rng.Point(20.0f),
                           rng.Uniform(0.2f, 1.0f)));
    ExpectSame(broad, s, "clusters");
    // Coincident centres and points (radius 0), on a lattice so that many touch exactly.
    s.clear();
    for (int i = 0; i < 2000; ++i)
      s.push_back(bSphere3(point3(float(i % 10), float(i / 10 % 10), float(i / 100)),
                           i % 3 == 0 ? 0.0f : 0.5f));
    ExpectSame(broad, s, "lattice");
    // One huge sphere among small ones, and invalid spheres mixed in.
    s.clear();
    for (int i = 0; i < 2000; ++i) s.push_back(bSphere3(rng.Point(50.0f), rng.Uniform(0.0f, 1.0f)));
    s[17] = bSphere3(point3(0, 0, 0), 30.0f);
    s[5].radius = -1.0f;
    s[99].loc.x = std::numeric_limits<float>::quiet_NaN();
    s[300].loc.y = std::numeric_limits<float>::infinity();
    s[301].radius = std::numeric_limits<float>::infinity();
    ExpectSame(broad, s, "huge and invalid");
    // Spheres that jump far between updates (the sort and sweep's full sort), then counts that
    // change.
    for (int round = 0; round < 3; ++round) {
      for (bSphere3& b : s) b.loc = rng.Point(50.0f);
      ExpectSame(broad, s, "jumped");
    }
    s.resize(1500);
    ExpectSame(broad, s, "fewer");
    for (int i = 0; i < 700; ++i) s.push_back(bSphere3(rng.Point(50.0f), rng.Uniform(0.0f, 2.0f)));
    ExpectSame(broad, s, "more");
    // Tiny spheres at tiny coordinates, where squared distances underflow to 0.
    s.clear();
    for (int i = 0; i < 500; ++i) s.push_back(bSphere3(rng.Point(1e-22f), 0.0f));
    ExpectSame(broad, s, "underflow");
  }
}

}  // namespace
}  // namespace gimbal
