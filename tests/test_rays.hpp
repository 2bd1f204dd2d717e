// What the tests that check accelerators against brute force share: whether this is a
// sanitizer build, and how many rays to check (GIMBAL_TEST_RAYS overrides each test's default).
#pragma once

#include <algorithm>
#include <cstdlib>

namespace gimbal::test {

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
inline constexpr bool kSanitized = true;
#else
inline constexpr bool kSanitized = false;
#endif

// `normal` rays, or `sanitized` under the sanitizers; GIMBAL_TEST_RAYS=N runs N.
inline int TestRays(int normal, int sanitized) {
  if (const char* env = std::getenv("GIMBAL_TEST_RAYS")) return std::max(1, std::atoi(env));
  return kSanitized ? sanitized : normal;
}
// Whether GIMBAL_TEST_RAYS set the count (then every scene runs it in full).
inline bool TestRaysSet() { return std::getenv("GIMBAL_TEST_RAYS") != nullptr; }

}  // namespace gimbal::test
