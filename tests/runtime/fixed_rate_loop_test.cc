#include "selene/runtime/fixed_rate_loop.h"

#include <vector>

#include <gtest/gtest.h>

#include "selene/runtime/check.h"

namespace selene {
namespace {

constexpr int64_t kMs = 1'000'000;

TEST(FixedRateLoop, RealTimeHitsEveryDeadline) {
  FakeClock clock(5 * kMs);
  FixedRateLoop loop({.period_ns = kMs, .mode = LoopMode::kRealTime}, &clock);
  std::vector<int64_t> begins;
  const int64_t n = loop.Run(0, 100, [&](int64_t) {
    begins.push_back(clock.NowNs());
    clock.Advance(300'000);  // a 0.3 ms step
  });
  EXPECT_EQ(n, 100);
  ASSERT_EQ(begins.size(), 100u);
  for (size_t k = 0; k < begins.size(); ++k) EXPECT_EQ(begins[k], 5 * kMs + static_cast<int64_t>(k) * kMs);
  const LoopStats& s = loop.stats();
  EXPECT_EQ(s.ticks, 100);
  EXPECT_EQ(s.missed_cycles, 0);
  EXPECT_EQ(s.overruns, 0);
  EXPECT_EQ(s.lateness_ns.max(), 0);
  EXPECT_EQ(s.step_ns.Quantile(0.5), 300'000);  // bucket edge clamped to the exact max
  EXPECT_LE(s.step_ns.max(), 300'000);
  EXPECT_EQ(s.wall_ns(), 99 * kMs + 300'000);
}

TEST(FixedRateLoop, LatenessIsRecordedAsJitter) {
  FakeClock clock;
  clock.set_wake_latency_ns(50'000);
  FixedRateLoop loop({.period_ns = kMs}, &clock);
  loop.Run(0, 20, [](int64_t) {});
  EXPECT_EQ(loop.stats().lateness_ns.max(), 50'000);
  EXPECT_EQ(loop.stats().lateness_ns.min(), 50'000);
  EXPECT_EQ(loop.stats().missed_cycles, 0);
}

TEST(FixedRateLoop, OverrunSkipsMissedCyclesAndCountsThem) {
  FakeClock clock;
  FixedRateLoop loop({.period_ns = kMs}, &clock);
  std::vector<int64_t> begins;
  loop.Run(0, 15, [&](int64_t tick) {
    begins.push_back(clock.NowNs());
    clock.Advance(tick == 10 ? 3'500'000 : 100'000);
  });
  // Tick 10 starts at 10 ms and ends at 13.5 ms: the deadlines at 11, 12 and
  // 13 ms have passed and are skipped; tick 11 starts at 14 ms, on the grid.
  ASSERT_EQ(begins.size(), 15u);
  EXPECT_EQ(begins[10], 10 * kMs);
  EXPECT_EQ(begins[11], 14 * kMs);
  EXPECT_EQ(begins[14], 17 * kMs);
  EXPECT_EQ(loop.stats().missed_cycles, 3);
  EXPECT_EQ(loop.stats().overruns, 1);
  EXPECT_EQ(loop.stats().ticks, 15);
  EXPECT_EQ(loop.stats().lateness_ns.max(), 0);  // no tick ran late: they were skipped
}

// The first three overruns are logged (a sub-microsecond one in ns, not as
// "0.0 us"), then one line that explains them; the rest are only counted.
TEST(FixedRateLoop, OverrunsAreLoggedAFewTimesThenSummarised) {
  FakeClock clock;
  FixedRateLoop loop({.period_ns = kMs}, &clock);
  testing::internal::CaptureStderr();
  loop.Run(0, 50, [&](int64_t tick) { clock.Advance(tick == 0 ? kMs + 40 : 1'500'000); });
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_EQ(loop.stats().overruns, 50);
  size_t lines = 0;
  for (size_t at = err.find("loop overrun at tick"); at != std::string::npos; at = err.find("loop overrun at tick", at + 1))
    ++lines;
  EXPECT_EQ(lines, 3u) << err;
  EXPECT_NE(err.find("step ended 40 ns past its deadline"), std::string::npos) << err;
  EXPECT_NE(err.find("step ended 500.0 us past its deadline"), std::string::npos) << err;
  size_t summaries = 0;
  for (size_t at = err.find("loop overruns go on"); at != std::string::npos; at = err.find("loop overruns go on", at + 1))
    ++summaries;
  EXPECT_EQ(summaries, 1u) << err;
  EXPECT_NE(err.find("counted, not logged, in the report's deadline_misses"), std::string::npos) << err;
}

TEST(FixedRateLoop, PeriodErrorMeasuresWakeToWakeIntervals) {
  FakeClock clock;
  FixedRateLoop loop({.period_ns = kMs}, &clock);
  loop.Run(0, 10, [&](int64_t tick) {
    // tick 4 wakes 30 us late: the periods into and out of it are off by 30 us
    if (tick == 3) clock.set_wake_latency_ns(30'000);
    if (tick == 4) clock.set_wake_latency_ns(0);
  });
  const LatencyHistogram& p = loop.stats().period_error_ns;
  EXPECT_EQ(p.count(), 9);
  EXPECT_EQ(p.max(), 30'000);
  EXPECT_EQ(p.Quantile(0.5), 0);
  EXPECT_EQ(p.Quantile(0.99), 30'000);
  // exactly two periods were off
  LatencyHistogram expect;
  for (int k = 0; k < 7; ++k) expect.Record(0);
  expect.Record(30'000);
  expect.Record(30'000);
  EXPECT_EQ(p.Quantile(7.0 / 9.0), expect.Quantile(7.0 / 9.0));
  EXPECT_EQ(p.Quantile(8.0 / 9.0), 30'000);
}

TEST(FixedRateLoop, OverrunByLessThanAPeriodSkipsOne) {
  FakeClock clock;
  FixedRateLoop loop({.period_ns = kMs}, &clock);
  loop.Run(0, 3, [&](int64_t tick) { clock.Advance(tick == 0 ? 1'000'001 : 1); });
  EXPECT_EQ(loop.stats().missed_cycles, 1);
  EXPECT_EQ(loop.stats().overruns, 1);
}

// A step that ends exactly on a later deadline has missed only the
// deadlines before it; the one it ends on is met.
TEST(FixedRateLoop, OverrunEndingOnADeadlineSkipsOnlyThePassedOnes) {
  FakeClock clock;
  FixedRateLoop loop({.period_ns = kMs}, &clock);
  std::vector<int64_t> begins;
  loop.Run(0, 3, [&](int64_t tick) {
    begins.push_back(clock.NowNs());
    if (tick == 0) clock.Advance(2 * kMs);  // ends exactly at the deadline of tick 2
  });
  // the 1 ms deadline passed; the 2 ms one is met exactly (not late)
  EXPECT_EQ(loop.stats().missed_cycles, 1);
  EXPECT_EQ(begins[1], 2 * kMs);
}

TEST(FixedRateLoop, RealTimeFactorScalesTheWallPeriod) {
  FakeClock clock;
  FixedRateLoop loop({.period_ns = 10 * kMs, .mode = LoopMode::kRealTime, .real_time_factor = 4.0}, &clock);
  EXPECT_EQ(loop.wall_period_ns(), 2'500'000);
  loop.Run(0, 41, [](int64_t) {});
  // 41 ticks = 0.41 s simulated; the last one starts 40 wall periods in.
  EXPECT_EQ(loop.stats().wall_ns(), 40 * 2'500'000);
  const double sim_s = 41 * 0.010, wall_s = 40 * 0.0025;
  EXPECT_NEAR(sim_s / wall_s, 4.1, 1e-12);  // -> 4 as the run grows
  FixedRateLoop slow({.period_ns = 10 * kMs, .real_time_factor = 0.5}, &clock);
  EXPECT_EQ(slow.wall_period_ns(), 20 * kMs);
}

TEST(FixedRateLoop, BatchModeNeverSleeps) {
  FakeClock clock;
  FixedRateLoop loop({.period_ns = 10 * kMs, .mode = LoopMode::kBatch}, &clock);
  std::vector<int64_t> ticks;
  loop.Run(7, 50, [&](int64_t tick) {
    ticks.push_back(tick);
    clock.Advance(20 * kMs);  // slower than real time: never a miss in batch
  });
  EXPECT_EQ(clock.sleeps(), 0);
  ASSERT_EQ(ticks.size(), 50u);
  EXPECT_EQ(ticks.front(), 7);
  EXPECT_EQ(ticks.back(), 56);
  EXPECT_EQ(loop.stats().missed_cycles, 0);
  EXPECT_EQ(loop.stats().lateness_ns.count(), 0);
  EXPECT_EQ(loop.stats().step_ns.count(), 50);
  EXPECT_EQ(loop.stats().wall_ns(), 50 * 20 * kMs);
}

TEST(FixedRateLoop, StopFlagEndsTheRunBeforeTheNextTick) {
  FakeClock clock;
  FixedRateLoop loop({.period_ns = kMs}, &clock);
  std::atomic<bool> stop{false};
  const int64_t n = loop.Run(0, 1000, [&](int64_t tick) {
    if (tick == 4) stop = true;
  }, &stop);
  EXPECT_EQ(n, 5);
  EXPECT_EQ(loop.stats().ticks, 5);
}

TEST(FixedRateLoop, RunCanContinue) {
  FakeClock clock;
  FixedRateLoop loop({.period_ns = kMs}, &clock);
  loop.Run(0, 10, [](int64_t) {});
  std::vector<int64_t> ticks;
  loop.Run(10, 5, [&](int64_t t) { ticks.push_back(t); });
  EXPECT_EQ(loop.stats().ticks, 15);
  EXPECT_EQ(ticks.front(), 10);
}

TEST(FixedRateLoop, RejectsBadConfig) {
  FakeClock clock;
  EXPECT_THROW(FixedRateLoop({.period_ns = 0}, &clock), Error);
  EXPECT_THROW(FixedRateLoop({.period_ns = kMs, .real_time_factor = 0.0}, &clock), Error);
  EXPECT_THROW(FixedRateLoop({.period_ns = kMs, .real_time_factor = -1.0}, &clock), Error);
}

// One real run on the monotonic clock: checks only that deadlines are met on
// average (no timing bounds: the machines are noisy).
TEST(FixedRateLoop, MonotonicClockPacesTheLoop) {
  MonotonicClock clock(100'000);
  FixedRateLoop loop({.period_ns = kMs}, &clock);
  loop.Run(0, 50, [](int64_t) {});
  EXPECT_GE(loop.stats().wall_ns(), 49 * kMs);
  EXPECT_EQ(loop.stats().lateness_ns.count(), 50);
}

}  // namespace
}  // namespace selene
