// The BSP module's random numbers: splitmix64, small, fast and the same sequence on every
// platform (std's distributions are not), so that the same input, options and seed build the
// same tree.
#pragma once

#include <cstddef>
#include <cstdint>

namespace gimbal::detail {

struct SplitMix {
  uint64_t state;
  uint64_t Next() {
    uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  size_t Below(size_t n) { return size_t(Next() % n); }
};

}  // namespace gimbal::detail
