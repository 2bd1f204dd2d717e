// The broad phase: every overlapping pair among many moving spheres, without testing every pair.
//
// Two spheres overlap as bSphere3::Intersect has it (the same float test, touching counts), so
// the broad phase finds exactly the pairs its brute-force twin, BruteForcePairs, finds: the
// O(n^2) loop over all pairs, the reference the tests compare with. A sphere with a negative
// radius, or a centre or radius that is not finite, overlaps nothing.
//
//   BroadPhase broad;                        // keep it across steps: it reuses its memory
//   for (;;) {
//     Step(bodies);                          // the game moves its bodies
//     broad.Update(spheres);                 // spheres[i] bounds body i
//     for (auto [i, j] : broad.Pairs()) NarrowPhase(bodies[i], bodies[j]);
//   }
#pragma once

#include <compare>
#include <cstdint>
#include <span>
#include <vector>

#include "gimbal/math/bsphere3.hpp"

namespace gimbal {

// Two spheres by their indices in the span given to Update, i < j.
struct IndexPair {
  uint32_t i = 0;
  uint32_t j = 0;
  friend constexpr auto operator<=>(const IndexPair&, const IndexPair&) = default;
};

// The O(n^2) reference: every pair (i < j) of overlapping spheres, sorted.
std::vector<IndexPair> BruteForcePairs(std::span<const bSphere3> spheres);

enum class BroadPhaseMethod {
  // A uniform grid rebuilt every Update: each sphere goes to the cell of its centre, cells as wide
  // as the largest sphere's diameter, and is tested against the spheres of its own cell and of 13
  // of the 26 around it (the other 13 test it). The cells are an array over the centres' box when
  // that holds at most about four cells a sphere, else hashed into a table of twice the spheres'
  // count, so the time is linear in the spheres and pairs for any spread of centres. Spheres of
  // very different sizes make every cell as large as the largest, so many small ones share one.
  Grid,
  // Sort and sweep on one axis (the longest of the centres' box when the order is first built):
  // the spheres stay sorted by their interval's start across Updates, an insertion sort keeping
  // the order when they move a little (a full sort when they moved too far), and each sphere is
  // tested against those whose intervals start within its own.
  SortAndSweep,
};

const char* ToString(BroadPhaseMethod method);

class BroadPhase {
 public:
  // The default method is the faster on the benchmark (bench/collide_bench.cpp): Grid.
  explicit BroadPhase(BroadPhaseMethod method = BroadPhaseMethod::Grid) : method_(method) {}

  BroadPhaseMethod Method() const { return method_; }

  // Finds every overlapping pair among `spheres`; Pairs() then holds them. Sphere i is
  // spheres[i]; the count may change from one call to the next (fewer than 2^32 spheres).
  void Update(std::span<const bSphere3> spheres);
  // The pairs the last Update found, (i, j) with i < j, sorted by i then j; valid until the
  // next Update.
  std::span<const IndexPair> Pairs() const { return pairs_; }

 private:
  void UpdateGrid(std::span<const bSphere3> spheres);
  void UpdateSortAndSweep(std::span<const bSphere3> spheres);
  void SortPairs();

  BroadPhaseMethod method_;
  std::vector<IndexPair> pairs_;
  std::vector<IndexPair> scratchPairs_;
  // The spheres as the methods lay them out (structure of arrays), and their original indices.
  std::vector<float> x_, y_, z_, r_;
  std::vector<uint32_t> index_;
  // Grid: each sorted sphere's cell, the first sorted sphere of each hash bucket, each sphere's
  // bucket, and the counting sort's fill positions (also the pair sort's counts).
  std::vector<uint64_t> cell_;
  std::vector<uint32_t> bucketStart_;
  std::vector<uint32_t> bucketOf_;
  std::vector<uint32_t> fill_;
  // Sort and sweep: the order by interval start (original indices) kept across Updates, each
  // sphere's interval, the intervals in that order, and the axis.
  std::vector<uint32_t> order_;
  std::vector<float> lo_, hi_;
  std::vector<float> sortedLo_, sortedHi_;
  int axis_ = -1;
  size_t count_ = 0;
};

}  // namespace gimbal
