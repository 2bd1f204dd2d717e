// The broad phase's two methods and their brute-force twin. Both methods only narrow the pairs
// down to candidates; every candidate then gets bSphere3::Intersect's own float test, written out
// on the methods' arrays in the same operations and order, so the pairs found are exactly the
// brute force's. The candidates must therefore include every pair that test passes, float
// rounding and all, which the padding below makes sure of.
#include "gimbal/collide/broad_phase.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "gimbal/core/check.hpp"

namespace gimbal {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

bool Valid(const bSphere3& s) {
  return IsFinite(s.loc) && std::isfinite(s.radius) && s.radius >= 0.0f;
}

// bSphere3::Intersect on the coordinates: DistanceSquared(a, b) <= (ra + rb)^2, the same
// roundings in the same order.
inline bool Overlap(float ax, float ay, float az, float ar, float bx, float by, float bz,
                    float br) {
  const float dx = ax - bx, dy = ay - by, dz = az - bz;
  const float r = ar + br;
  return dx * dx + dy * dy + dz * dz <= r * r;
}

// When that float test passes, the true distance between the centres along any axis is at most
// (ra + rb) (1 + 4e-7) plus about 4e-23 (where squares underflow). The candidates are found with
// intervals and cells widened by more than this.
constexpr float kRelativePad = 1e-6f;
constexpr float kAbsolutePad = 1e-20f;

IndexPair Ordered(uint32_t a, uint32_t b) { return a < b ? IndexPair{a, b} : IndexPair{b, a}; }

// Hash of a grid cell's packed coordinates into `bits` bits (Fibonacci hashing).
inline uint32_t Bucket(uint64_t cell, int bits) {
  return uint32_t((cell * 0x9E3779B97F4A7C15ull) >> (64 - bits));
}

// The 13 neighbours a cell tests (the other 13 test it), as offsets of the packed coordinates:
// (1, 0, 0), (-1..1, 1, 0) and (-1..1, -1..1, 1), 21 bits per axis.
constexpr int kAxisBits = 21;
uint64_t PackOffset(int dx, int dy, int dz) {
  return uint64_t(int64_t(dx)) + (uint64_t(int64_t(dy)) << kAxisBits) +
         (uint64_t(int64_t(dz)) << (2 * kAxisBits));
}

}  // namespace

const char* ToString(BroadPhaseMethod method) {
  switch (method) {
    case BroadPhaseMethod::Grid:
      return "grid";
    case BroadPhaseMethod::SortAndSweep:
      return "sort and sweep";
  }
  return "?";
}

std::vector<IndexPair> BruteForcePairs(std::span<const bSphere3> spheres) {
  GIMBAL_CHECK(spheres.size() < size_t(std::numeric_limits<uint32_t>::max()));
  const uint32_t n = uint32_t(spheres.size());
  std::vector<char> valid(n);
  for (uint32_t i = 0; i < n; ++i) valid[i] = Valid(spheres[i]);
  std::vector<IndexPair> pairs;
  for (uint32_t i = 0; i < n; ++i) {
    if (!valid[i]) continue;
    for (uint32_t j = i + 1; j < n; ++j)
      if (valid[j] && bSphere3::Intersect(spheres[i], spheres[j])) pairs.push_back({i, j});
  }
  return pairs;
}

void BroadPhase::Update(std::span<const bSphere3> spheres) {
  GIMBAL_CHECK(spheres.size() < size_t(std::numeric_limits<uint32_t>::max()));
  pairs_.clear();
  if (method_ == BroadPhaseMethod::Grid) {
    UpdateGrid(spheres);
  } else {
    UpdateSortAndSweep(spheres);
  }
  SortPairs();
}

// --- the grid ----------------------------------------------------------------------------------

void BroadPhase::UpdateGrid(std::span<const bSphere3> spheres) {
  const size_t n = spheres.size();
  // The valid spheres' centre box and largest radius.
  size_t valid = 0;
  float rmax = 0.0f;
  point3 lo{kInf, kInf, kInf}, hi = -lo;
  for (const bSphere3& s : spheres) {
    if (!Valid(s)) continue;
    ++valid;
    rmax = std::max(rmax, s.radius);
    lo = Min(lo, s.loc);
    hi = Max(hi, s.loc);
  }
  if (valid < 2) return;
  // Cells at least as wide as any two overlapping spheres' centres are apart along an axis, so
  // such centres lie in the same or neighbouring cells; and few enough per axis (2^20) that the
  // packed coordinates (21 bits each, offset by 1 so that the neighbours below stay >= 0) cannot
  // overflow.
  const double extent = std::max({double(hi.x) - lo.x, double(hi.y) - lo.y, double(hi.z) - lo.z});
  double h = 2.0 * double(rmax) * (1.0 + 10.0 * double(kRelativePad)) + 2.0 * double(kAbsolutePad);
  h = std::max(h, extent * (1.0 / double(1 << 20)));
  const double invH = h > 0.0 && std::isfinite(1.0 / h) ? 1.0 / h : 0.0;
  // A centre's cell along one axis, from 1: v >= origin, so the truncation is the floor (and
  // needs no call to floor, which baseline x86-64 has no instruction for).
  auto coord = [&](float v, float origin) { return uint64_t((double(v) - origin) * invH) + 1; };
  // Dense when the cells of the centres' box (with a border of empty cells around it, so that
  // every neighbour exists) are not many more than the spheres: cell (ix, iy, iz) is bucket
  // ix + nx (iy + ny iz), no two cells share one, and three cells in a row are three buckets in a
  // row. Otherwise hashed into twice as many buckets as spheres, cells told apart by their
  // packed coordinates.
  const double nx = std::floor((double(hi.x) - lo.x) * invH) + 3,
               ny = std::floor((double(hi.y) - lo.y) * invH) + 3,
               nz = std::floor((double(hi.z) - lo.z) * invH) + 3;
  const bool dense = nx * ny * nz <= std::min(4.0 * double(valid) + 1024.0, 2147483648.0);
  int bits = 1;
  while ((size_t(1) << bits) < 2 * valid) ++bits;
  const size_t sx = size_t(nx), sxy = size_t(nx) * size_t(ny);
  const size_t buckets = dense ? size_t(nx * ny * nz) : size_t(1) << bits;
  auto packed = [&](const point3& p) {
    return coord(p.x, lo.x) | (coord(p.y, lo.y) << kAxisBits) |
           (coord(p.z, lo.z) << (2 * kAxisBits));
  };
  auto bucketOf = [&](const point3& p) {
    if (dense) return uint32_t(coord(p.x, lo.x) + sx * coord(p.y, lo.y) + sxy * coord(p.z, lo.z));
    return Bucket(packed(p), bits);
  };

  // Counting sort of the spheres by bucket: each bucket's spheres are then contiguous.
  bucketStart_.assign(buckets + 1, 0);
  bucketOf_.resize(n);
  for (size_t i = 0; i < n; ++i) {
    if (!Valid(spheres[i])) continue;
    const uint32_t b = bucketOf(spheres[i].loc);
    bucketOf_[i] = b;
    ++bucketStart_[b + 1];
  }
  for (size_t b = 0; b < buckets; ++b) bucketStart_[b + 1] += bucketStart_[b];
  x_.resize(valid), y_.resize(valid), z_.resize(valid), r_.resize(valid), index_.resize(valid);
  if (!dense) cell_.resize(valid);
  fill_.assign(bucketStart_.begin(), bucketStart_.end() - 1);
  for (size_t i = 0; i < n; ++i) {
    const bSphere3& s = spheres[i];
    if (!Valid(s)) continue;
    const uint32_t p = fill_[bucketOf_[i]]++;
    x_[p] = s.loc.x, y_[p] = s.loc.y, z_[p] = s.loc.z, r_[p] = s.radius;
    index_[p] = uint32_t(i);
    if (!dense) cell_[p] = packed(s.loc);
  }
  const uint32_t* start = bucketStart_.data();
  // Sphere p against the sorted spheres [q0, q1).
  auto against = [&](uint32_t p, uint32_t q0, uint32_t q1) {
    const float px = x_[p], py = y_[p], pz = z_[p], pr = r_[p];
    for (uint32_t q = q0; q < q1; ++q)
      if (Overlap(px, py, pz, pr, x_[q], y_[q], z_[q], r_[q]))
        pairs_.push_back(Ordered(index_[p], index_[q]));
  };

  if (dense) {
    // Per cell: its own spheres among themselves, then the forward neighbour in its row and
    // four rows of three cells, each one contiguous range of the sorted spheres.
    const size_t rows[4] = {sx, sxy - sx, sxy, sxy + sx};  // (dy, dz) = (1,0) (-1,1) (0,1) (1,1)
    for (size_t c = sxy + sx + 1; c + sxy + sx + 2 <= buckets; ++c) {
      const uint32_t s0 = start[c], s1 = start[c + 1];
      if (s0 == s1) continue;
      // The five neighbour ranges, then one loop over them and the cell's own later spheres.
      uint32_t from[6], to[6];
      from[1] = s1, to[1] = start[c + 2];
      for (int k = 0; k < 4; ++k)
        from[k + 2] = start[c + rows[k] - 1], to[k + 2] = start[c + rows[k] + 2];
      for (uint32_t p = s0; p < s1; ++p) {
        from[0] = p + 1, to[0] = s1;
        for (int k = 0; k < 6; ++k) against(p, from[k], to[k]);
      }
    }
    return;
  }

  uint64_t offsets[13];
  int k = 0;
  offsets[k++] = PackOffset(1, 0, 0);
  for (int dx = -1; dx <= 1; ++dx) offsets[k++] = PackOffset(dx, 1, 0);
  for (int dy = -1; dy <= 1; ++dy)
    for (int dx = -1; dx <= 1; ++dx) offsets[k++] = PackOffset(dx, dy, 1);
  for (size_t b = 0; b < buckets; ++b) {
    for (uint32_t p = start[b]; p < start[b + 1]; ++p) {
      const float px = x_[p], py = y_[p], pz = z_[p], pr = r_[p];
      const uint64_t cell = cell_[p];
      // The rest of its own cell: later entries of its bucket with the same cell.
      for (uint32_t q = p + 1; q < start[b + 1]; ++q)
        if (cell_[q] == cell && Overlap(px, py, pz, pr, x_[q], y_[q], z_[q], r_[q]))
          pairs_.push_back(Ordered(index_[p], index_[q]));
      for (const uint64_t off : offsets) {
        const uint64_t other = cell + off;
        const uint32_t ob = Bucket(other, bits);
        for (uint32_t q = start[ob]; q < start[ob + 1]; ++q)
          if (cell_[q] == other && Overlap(px, py, pz, pr, x_[q], y_[q], z_[q], r_[q]))
            pairs_.push_back(Ordered(index_[p], index_[q]));
      }
    }
  }
}

// --- sort and sweep ----------------------------------------------------------------------------

void BroadPhase::UpdateSortAndSweep(std::span<const bSphere3> spheres) {
  const size_t n = spheres.size();
  if (n != count_ || axis_ < 0) {
    // A new order: along the longest side of the valid centres' box.
    point3 lo{kInf, kInf, kInf}, hi = -lo;
    for (const bSphere3& s : spheres) {
      if (!Valid(s)) continue;
      lo = Min(lo, s.loc);
      hi = Max(hi, s.loc);
    }
    const double ex = double(hi.x) - lo.x, ey = double(hi.y) - lo.y, ez = double(hi.z) - lo.z;
    axis_ = ex >= ey && ex >= ez ? 0 : (ey >= ez ? 1 : 2);
    order_.resize(n);
    for (size_t i = 0; i < n; ++i) order_[i] = uint32_t(i);
    count_ = n;
  }
  // Each sphere's interval on the axis, widened; an invalid sphere's is empty (+inf, -inf) and
  // sorts last.
  lo_.resize(n), hi_.resize(n);
  for (size_t i = 0; i < n; ++i) {
    const bSphere3& s = spheres[i];
    if (!Valid(s)) {
      lo_[i] = kInf, hi_[i] = -kInf;
      continue;
    }
    const float c = s.loc[axis_];
    const float pad = (std::fabs(c) + s.radius) * kRelativePad + kAbsolutePad;
    lo_[i] = c - s.radius - pad;
    hi_[i] = c + s.radius + pad;
  }
  // Insertion sort of the kept order by interval start: linear when the spheres moved little.
  // Past a budget of moves (they moved far, or this is a new order) a full sort finishes it.
  std::vector<float>& key = sortedLo_;
  key.resize(n);
  for (size_t k = 0; k < n; ++k) key[k] = lo_[order_[k]];
  size_t moves = 0;
  const size_t budget = 8 * n + 64;
  bool sorted = true;
  for (size_t k = 1; k < n; ++k) {
    const float v = key[k];
    const uint32_t id = order_[k];
    size_t m = k;
    while (m > 0 && key[m - 1] > v) {
      key[m] = key[m - 1];
      order_[m] = order_[m - 1];
      --m;
    }
    key[m] = v;
    order_[m] = id;
    moves += k - m;
    if (moves > budget) {
      sorted = false;
      break;
    }
  }
  if (!sorted) {
    std::sort(order_.begin(), order_.end(), [&](uint32_t a, uint32_t b) {
      return lo_[a] < lo_[b] || (lo_[a] == lo_[b] && a < b);
    });
    for (size_t k = 0; k < n; ++k) key[k] = lo_[order_[k]];
  }
  // The sweep, on the spheres laid out in that order.
  const std::vector<float>& start = key;
  std::vector<float>& ends = sortedHi_;
  std::vector<float>& radius = r_;
  ends.resize(n), x_.resize(n), y_.resize(n), z_.resize(n), radius.resize(n);
  for (size_t k = 0; k < n; ++k) {
    const bSphere3& s = spheres[order_[k]];
    x_[k] = s.loc.x, y_[k] = s.loc.y, z_[k] = s.loc.z, radius[k] = s.radius;
    ends[k] = hi_[order_[k]];
  }
  for (size_t k = 0; k < n; ++k) {
    const float end = ends[k];
    const float px = x_[k], py = y_[k], pz = z_[k], pr = radius[k];
    for (size_t m = k + 1; m < n && start[m] <= end; ++m)
      if (Overlap(px, py, pz, pr, x_[m], y_[m], z_[m], radius[m]))
        pairs_.push_back(Ordered(order_[k], order_[m]));
  }
}

// --- the pairs in order --------------------------------------------------------------------------

void BroadPhase::SortPairs() {
  const size_t count = pairs_.size();
  if (count < 256) {
    std::sort(pairs_.begin(), pairs_.end());
    return;
  }
  // LSD radix sort on (i << bits) | j, 11 bits a pass.
  uint32_t maxIndex = 0;
  for (const IndexPair& p : pairs_) maxIndex = std::max(maxIndex, p.j);
  int bits = 1;
  while (bits < 32 && (uint64_t(1) << bits) <= maxIndex) ++bits;
  const int total = 2 * bits;
  auto keyOf = [bits](const IndexPair& p) { return (uint64_t(p.i) << bits) | p.j; };
  scratchPairs_.resize(count);
  constexpr int kDigit = 11;
  std::vector<uint32_t>& counts = fill_;  // reused
  for (int shift = 0; shift < total; shift += kDigit) {
    counts.assign(size_t(1) << kDigit, 0);
    for (const IndexPair& p : pairs_) ++counts[(keyOf(p) >> shift) & ((1u << kDigit) - 1)];
    uint32_t sum = 0;
    for (uint32_t& c : counts) {
      const uint32_t v = c;
      c = sum;
      sum += v;
    }
    for (const IndexPair& p : pairs_)
      scratchPairs_[counts[(keyOf(p) >> shift) & ((1u << kDigit) - 1)]++] = p;
    pairs_.swap(scratchPairs_);
  }
}

}  // namespace gimbal
