// Run-time CPU dispatch: level names, detection, and the GIMBAL_SIMD override.
#include "gimbal/core/cpu.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <optional>
#include <string>

namespace gimbal {
namespace {

constexpr SimdLevel kAll[] = {SimdLevel::Scalar, SimdLevel::SSE2, SimdLevel::AVX2,
                              SimdLevel::AVX512};

TEST(Cpu, NamesRoundTrip) {
  EXPECT_STREQ(ToString(SimdLevel::Scalar), "scalar");
  EXPECT_STREQ(ToString(SimdLevel::SSE2), "sse2");
  EXPECT_STREQ(ToString(SimdLevel::AVX2), "avx2");
  EXPECT_STREQ(ToString(SimdLevel::AVX512), "avx512");
  for (SimdLevel level : kAll) {
    const auto parsed = ParseSimdLevel(ToString(level));
    ASSERT_TRUE(parsed.has_value()) << ToString(level);
    EXPECT_EQ(*parsed, level);
  }
  EXPECT_FALSE(ParseSimdLevel("").has_value());
  EXPECT_FALSE(ParseSimdLevel("avx512f").has_value());
  EXPECT_FALSE(ParseSimdLevel("sse").has_value());
  EXPECT_FALSE(ParseSimdLevel("scalar ").has_value());
}

TEST(Cpu, DetectedLevelIsSupported) {
  const SimdLevel best = DetectSimdLevel();
  EXPECT_TRUE(IsSupported(best));
  EXPECT_TRUE(IsSupported(SimdLevel::Scalar));
  // Support is downward closed: everything up to the detected level, nothing above.
  for (SimdLevel level : kAll) EXPECT_EQ(IsSupported(level), level <= best) << ToString(level);
#if defined(__x86_64__)
  EXPECT_GE(best, SimdLevel::SSE2);  // the x86-64 baseline
#endif
  EXPECT_EQ(DetectSimdLevel(), best);  // stable
}

TEST(Cpu, ActiveLevelIsAtMostDetected) {
  const SimdLevel active = ActiveSimdLevel();
  EXPECT_LE(active, DetectSimdLevel());
  EXPECT_TRUE(IsSupported(active));
  // Without an override it is the detected level; with one it is lowered, never raised.
  const char* env = std::getenv("GIMBAL_SIMD");
  const auto wanted = env ? ParseSimdLevel(env) : std::nullopt;
  const SimdLevel expected = wanted && *wanted < DetectSimdLevel() ? *wanted : DetectSimdLevel();
  EXPECT_EQ(active, expected);
  EXPECT_EQ(ActiveSimdLevel(), active);
}

// ActiveSimdLevel reads GIMBAL_SIMD once, so each override runs in a fresh process.
int ActiveWith(const char* value) {
  setenv("GIMBAL_SIMD", value, 1);
  return static_cast<int>(ActiveSimdLevel());
}

TEST(CpuDeathTest, EnvironmentLowersButNeverRaises) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  const int best = static_cast<int>(DetectSimdLevel());
  EXPECT_EXIT(std::exit(ActiveWith("scalar")), ::testing::ExitedWithCode(0), "");
  EXPECT_EXIT(std::exit(ActiveWith("sse2")), ::testing::ExitedWithCode(std::min(1, best)), "");
  EXPECT_EXIT(std::exit(ActiveWith("avx2")), ::testing::ExitedWithCode(std::min(2, best)), "");
  EXPECT_EXIT(std::exit(ActiveWith("avx512")), ::testing::ExitedWithCode(best), "");
  EXPECT_EXIT(std::exit(ActiveWith("bogus")), ::testing::ExitedWithCode(best), "");
}

}  // namespace
}  // namespace gimbal
