#include "gimbal/core/check.hpp"

#include <cstdio>
#include <cstdlib>

namespace gimbal::detail {

void CheckFailed(const char* condition, const char* file, int line) {
  std::fprintf(stderr, "gimbal: check failed: %s (%s:%d)\n", condition, file, line);
  std::abort();
}

}  // namespace gimbal::detail
