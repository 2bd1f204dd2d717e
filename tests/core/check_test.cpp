#include "gimbal/core/check.hpp"

#include <gtest/gtest.h>

#include <cstring>

#include "gimbal/core/version.hpp"

namespace gimbal {
namespace {

TEST(Check, PassingConditionDoesNothing) { GIMBAL_CHECK(1 + 1 == 2); }

TEST(CheckDeathTest, FailingConditionAbortsWithTheCondition) {
  EXPECT_DEATH(GIMBAL_CHECK(2 + 2 == 5), "check failed: 2 \\+ 2 == 5");
}

TEST(Version, LibraryMatchesHeader) { EXPECT_STREQ(Version(), GIMBAL_VERSION_STRING); }

}  // namespace
}  // namespace gimbal
