#include "selene/runtime/log.h"

#include <gtest/gtest.h>

#include "selene/runtime/check.h"

namespace selene::log {
namespace {

TEST(Throttle, OncePerPeriodAndCountsWhatItDropped) {
  Throttle t(1.0);
  uint64_t dropped = 77;
  EXPECT_TRUE(t.Allow(0, &dropped));
  EXPECT_EQ(dropped, 0u);
  EXPECT_FALSE(t.Allow(100'000'000, &dropped));
  EXPECT_FALSE(t.Allow(999'999'999, &dropped));
  EXPECT_TRUE(t.Allow(1'000'000'000, &dropped));
  EXPECT_EQ(dropped, 2u);
  EXPECT_FALSE(t.Allow(1'500'000'000, &dropped));
}

TEST(Log, Levels) {
  EXPECT_EQ(ParseLevel("warn"), Level::kWarn);
  EXPECT_THROW(ParseLevel("loud"), selene::Error);
  const Level before = GetLevel();
  SetLevel(Level::kError);
  EXPECT_FALSE(Enabled(Level::kWarn));
  EXPECT_TRUE(Enabled(Level::kError));
  SetLevel(before);
}

TEST(Check, ThrowUnlessFormatsTheMessage) {
  try {
    SELENE_THROW_UNLESS(1 + 1 == 3, "key '{}' got {}", "a.b", 42);
    FAIL();
  } catch (const selene::Error& e) {
    EXPECT_STREQ(e.what(), "key 'a.b' got 42");
  }
}

TEST(CheckDeathTest, DemandAbortsWithTheCondition) {
  EXPECT_DEATH(SELENE_DEMAND(2 < 1), "SELENE_DEMAND\\(2 < 1\\) failed");
}

}  // namespace
}  // namespace selene::log
