#include "gimbal/core/check.hpp"

#include <gtest/gtest.h>

#include <cstring>

#include "gimbal/core/version.hpp"

namespace gimbal {
namespace {

TEST(Check, ConditionIsEvaluatedOnceAndDebugChecksOnlyInDebug) {
  int checks = 0, debugChecks = 0;
  GIMBAL_CHECK(++checks == 1);
  GIMBAL_DCHECK(++debugChecks == 1);
  EXPECT_EQ(checks, 1);  // always on, its condition evaluated exactly once
#ifdef NDEBUG
  EXPECT_EQ(debugChecks, 0);  // compiled out
#else
  EXPECT_EQ(debugChecks, 1);
#endif
}

TEST(CheckDeathTest, FailingConditionAbortsWithTheCondition) {
  EXPECT_DEATH(GIMBAL_CHECK(2 + 2 == 5), "check failed: 2 \\+ 2 == 5");
}

TEST(Version, LibraryMatchesHeader) { EXPECT_STREQ(Version(), GIMBAL_VERSION_STRING); }

}  // namespace
}  // namespace gimbal
