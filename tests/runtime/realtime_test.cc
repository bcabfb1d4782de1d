#include "selene/runtime/realtime.h"

#include <thread>

#include <gtest/gtest.h>

namespace selene {
namespace {

TEST(Realtime, NothingAskedNothingDone) {
  const RealtimeOutcome o = ApplyRealtimeSettings({});
  EXPECT_FALSE(o.fifo);
  EXPECT_FALSE(o.pinned);
  EXPECT_FALSE(o.memory_locked);
  EXPECT_TRUE(o.warnings.empty());
}

// A CPU the machine does not have is refused with a warning, not a failure.
TEST(Realtime, RefusedSettingsAreWarningsNotFailures) {
  RealtimeOutcome o;
  std::thread t([&] { o = ApplyRealtimeSettings({.fifo_priority = 0, .cpu = 1000, .lock_memory = false}); });
  t.join();
  EXPECT_FALSE(o.pinned);
  ASSERT_EQ(o.warnings.size(), 1u);
  EXPECT_EQ(o.warnings[0].rfind("cannot pin the loop to CPU 1000", 0), 0u) << o.warnings[0];
}

TEST(Realtime, PinningToCpuZeroWorksOrWarns) {
  RealtimeOutcome o;
  std::thread t([&] { o = ApplyRealtimeSettings({.fifo_priority = 0, .cpu = 0, .lock_memory = false}); });
  t.join();
  EXPECT_EQ(o.pinned, o.warnings.empty());
}

}  // namespace
}  // namespace selene
