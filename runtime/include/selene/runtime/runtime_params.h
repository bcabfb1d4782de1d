// The runtime's part of a scenario: time, loop, real-time settings, seed,
// logging. Keys (see `selene scenario schema` for defaults and ranges):
//   name, description, seed
//   time.epoch_utc, time.step_s, time.duration_s
//   loop.mode, loop.real_time_factor, loop.spin_us, loop.nap_us, loop.rt_priority,
//   loop.cpu, loop.lock_memory, loop.rover_threads
//   log.level, log.status_period_s
#pragma once

#include <cstdint>
#include <string>

#include "selene/runtime/config.h"
#include "selene/runtime/fixed_rate_loop.h"
#include "selene/runtime/log.h"
#include "selene/runtime/realtime.h"

namespace selene {

struct RuntimeParams {
  std::string name;
  std::string description;
  uint64_t seed = 1;
  int64_t epoch_tai_ns = 0;
  int64_t step_ns = 0;
  double duration_s = 0.0;
  LoopMode mode = LoopMode::kRealTime;
  double real_time_factor = 1.0;
  int64_t spin_ns = 0;
  int rover_threads = 0;  // loop.rover_threads: 0, one a rover (at most the cores)
  int64_t nap_ns = 0;
  RealtimeSettings realtime;
  log::Level log_level = log::Level::kInfo;
  double status_period_s = 1.0;  // 0: no status lines
};

void AddRuntimeSchema(Schema* schema);
// Reads a validated config; throws selene::Error for cross-key problems
// (e.g. a step that is not a whole number of ns), naming the keys.
RuntimeParams RuntimeParamsFromConfig(const Config& config);

}  // namespace selene
