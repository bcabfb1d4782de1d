#include "selene/runtime/runtime_params.h"

#include <gtest/gtest.h>

#include "selene/runtime/check.h"
#include "selene/runtime/sim_time.h"

namespace selene {
namespace {

TEST(RuntimeParams, DefaultsAreAWorkingRealTimeScenario) {
  Schema s;
  AddRuntimeSchema(&s);
  const RuntimeParams p = RuntimeParamsFromConfig(LoadConfigFromString(s, "", "x.yaml"));
  EXPECT_EQ(p.step_ns, 10'000'000);
  EXPECT_EQ(p.mode, LoopMode::kRealTime);
  EXPECT_EQ(p.epoch_tai_ns, ParseUtcIso8601("2026-01-01T00:00:00Z"));
  EXPECT_EQ(p.spin_ns, 150'000);
  EXPECT_EQ(p.realtime.fifo_priority, 0);
  EXPECT_EQ(p.realtime.cpu, -1);
}

TEST(RuntimeParams, ReadsEveryKey) {
  Schema s;
  AddRuntimeSchema(&s);
  const RuntimeParams p = RuntimeParamsFromConfig(LoadConfigFromString(s,
      "name: n\nseed: 9\ntime: {epoch_utc: '2030-06-01T12:00:00Z', step_s: 0.001, duration_s: 3}\n"
      "loop: {mode: batch, real_time_factor: 4, spin_us: 0, nap_us: 200, rt_priority: 80, cpu: 1, lock_memory: true}\n"
      "log: {level: warn, status_period_s: 0}\n",
      "x.yaml"));
  EXPECT_EQ(p.name, "n");
  EXPECT_EQ(p.seed, 9u);
  EXPECT_EQ(p.epoch_tai_ns, ParseUtcIso8601("2030-06-01T12:00:00Z"));
  EXPECT_EQ(p.step_ns, 1'000'000);
  EXPECT_DOUBLE_EQ(p.duration_s, 3.0);
  EXPECT_EQ(p.mode, LoopMode::kBatch);
  EXPECT_DOUBLE_EQ(p.real_time_factor, 4.0);
  EXPECT_EQ(p.spin_ns, 0);
  EXPECT_EQ(p.nap_ns, 200'000);
  EXPECT_EQ(p.realtime.fifo_priority, 80);
  EXPECT_EQ(p.realtime.cpu, 1);
  EXPECT_TRUE(p.realtime.lock_memory);
  EXPECT_EQ(p.log_level, log::Level::kWarn);
  EXPECT_DOUBLE_EQ(p.status_period_s, 0.0);
}

TEST(RuntimeParams, StepThatIsNotWholeNanosecondsNamesTheKey) {
  Schema s;
  AddRuntimeSchema(&s);
  try {
    RuntimeParamsFromConfig(LoadConfigFromString(s, "time:\n  step_s: 0.0000100005\n", "x.yaml"));
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()),
              "x.yaml: key 'time.step_s' (x.yaml:2): step 1.00005e-05 s is not a whole number of nanoseconds");
  }
}

}  // namespace
}  // namespace selene
