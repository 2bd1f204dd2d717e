// Run-time CPU dispatch: level names, detection, and the GIMBAL_SIMD override.
#include "gimbal/core/cpu.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <optional>
#include <set>
#include <sstream>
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

// The CPU's own word for what it has: the flags Linux lists in /proc/cpuinfo.
std::optional<SimdLevel> LevelFromCpuinfo() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("flags", 0) != 0) continue;
    std::istringstream words(line.substr(line.find(':') + 1));
    std::set<std::string> flags;
    for (std::string w; words >> w;) flags.insert(w);
    if (!flags.count("sse2")) return SimdLevel::Scalar;
    if (!flags.count("avx2") || !flags.count("fma")) return SimdLevel::SSE2;
    if (flags.count("avx512f") && flags.count("avx512vl")) return SimdLevel::AVX512;
    return SimdLevel::AVX2;
  }
  return std::nullopt;
}

TEST(Cpu, DetectedLevelIsWhatTheCpuReports) {
  const auto reported = LevelFromCpuinfo();
  if (!reported) GTEST_SKIP() << "no /proc/cpuinfo flags to compare with";
  EXPECT_EQ(ToString(DetectSimdLevel()), std::string(ToString(*reported)));
  EXPECT_EQ(DetectSimdLevel(), DetectSimdLevel());  // stable
}

TEST(Cpu, ActiveLevelIsTheDetectedOneWithoutAnOverride) {
  if (std::getenv("GIMBAL_SIMD") != nullptr) GTEST_SKIP() << "GIMBAL_SIMD is set";
  EXPECT_EQ(ActiveSimdLevel(), DetectSimdLevel());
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
