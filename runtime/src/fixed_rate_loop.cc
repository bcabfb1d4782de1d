#include "selene/runtime/fixed_rate_loop.h"

#include <cmath>

#include <fmt/format.h>

#include "selene/runtime/check.h"
#include "selene/runtime/log.h"

namespace selene {

FixedRateLoop::FixedRateLoop(const LoopConfig& config, LoopClock* clock) : config_(config), clock_(clock) {
  SELENE_DEMAND(clock != nullptr);
  SELENE_THROW_UNLESS(config.period_ns > 0, "loop period must be positive, got {} ns", config.period_ns);
  SELENE_THROW_UNLESS(std::isfinite(config.real_time_factor) && config.real_time_factor > 0.0,
                      "real-time factor must be positive, got {}", config.real_time_factor);
  wall_period_ns_ = std::max<int64_t>(
      1, std::llround(static_cast<double>(config.period_ns) / config.real_time_factor));
}

void FixedRateLoop::AfterStep(int64_t tick, int64_t end_ns) {
  ++stats_.ticks;
  if (config_.mode != LoopMode::kRealTime) return;
  next_deadline_ns_ += wall_period_ns_;
  if (end_ns <= next_deadline_ns_) return;
  // Overrun: every deadline that has already passed is skipped, so the next
  // tick is due at the first deadline still in the future.
  const int64_t late = end_ns - next_deadline_ns_;  // > 0
  const int64_t skipped = (late - 1) / wall_period_ns_ + 1;
  next_deadline_ns_ += skipped * wall_period_ns_;
  stats_.missed_cycles += skipped;
  ++stats_.overruns;
  // The first few overruns are logged, then one line that says why they
  // happen and where they are counted; a shared machine misses deadlines
  // now and then, and a warning per second would bury the rest of the log.
  constexpr int kLogged = 3;
  if (logged_overruns_ > kLogged) return;
  ++logged_overruns_;
  if (logged_overruns_ <= kLogged) {
    log::Warn("loop overrun at tick {}: step ended {} past its deadline, {} cycle(s) skipped", tick,
              late < 1000 ? fmt::format("{} ns", late) : fmt::format("{:.1f} us", static_cast<double>(late) * 1e-3),
              skipped);
  } else {
    log::Warn("loop overruns go on (tick {}); they are counted, not logged, in the report's deadline_misses and "
              "overruns. On a shared machine (a VM, a busy desktop) the OS does not always wake the loop in time: "
              "loop.rt_priority, loop.cpu and loop.spin_us help where permitted",
              tick);
  }
}

}  // namespace selene
