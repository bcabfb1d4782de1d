// Real-time settings for the calling thread: SCHED_FIFO priority, CPU
// affinity, locked memory. Each is applied only when asked for and when
// permitted; a refusal is a logged warning, not a failure, because the
// simulator still runs (with more jitter) as an ordinary user.
#pragma once

#include <string>
#include <vector>

namespace selene {

struct RealtimeSettings {
  int fifo_priority = 0;    // 1..99 asks for SCHED_FIFO; 0 leaves the policy alone
  int cpu = -1;             // >= 0 pins the thread to that CPU
  bool lock_memory = false; // mlockall(MCL_CURRENT | MCL_FUTURE)
};

struct RealtimeOutcome {
  bool fifo = false;
  bool pinned = false;
  bool memory_locked = false;
  std::vector<std::string> warnings;  // one line per refused setting
};

// Applies the settings to the calling thread and logs a warning for each
// one the system refused.
RealtimeOutcome ApplyRealtimeSettings(const RealtimeSettings& settings);

}  // namespace selene
