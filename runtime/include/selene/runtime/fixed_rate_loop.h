// The fixed-rate loop that drives the simulation.
//
// Real-time mode: tick k is due at start + k * wall_period on the loop clock
// (absolute deadlines, so there is no drift). wall_period is the simulation
// step divided by the real-time factor: factor 1 is real time, 4 runs four
// simulated seconds per wall second. When a step finishes after the next
// deadline, the cycles whose deadlines have passed are skipped (not run late
// in a burst) and counted as misses; simulated time keeps its fixed step, so
// the achieved real-time factor drops instead.
//
// Batch mode: no sleeping; ticks run back to back as fast as the steps go.
//
// Statistics (fixed memory): wake-up lateness past each deadline ("jitter"),
// the error of each wake-to-wake period, and step execution time, as
// histograms; misses and overrun events. A period spanning skipped cycles
// is measured against the number of periods it spans.
#pragma once

#include <atomic>
#include <cstdint>

#include "selene/runtime/latency_histogram.h"
#include "selene/runtime/log.h"
#include "selene/runtime/loop_clock.h"

namespace selene {

enum class LoopMode { kRealTime, kBatch };

struct LoopConfig {
  int64_t period_ns = 10'000'000;  // simulation step
  LoopMode mode = LoopMode::kRealTime;
  double real_time_factor = 1.0;   // real-time mode only; > 0
};

struct LoopStats {
  int64_t ticks = 0;            // steps run
  int64_t missed_cycles = 0;    // deadlines skipped after overruns
  int64_t overruns = 0;         // steps that ended past the next deadline
  int64_t start_ns = 0;         // loop clock at the first tick
  int64_t end_ns = 0;           // loop clock after the last step
  LatencyHistogram lateness_ns; // wake-up past the deadline (real-time only)
  LatencyHistogram period_error_ns;  // |wake-to-wake interval - wall period| (real-time only)
  LatencyHistogram step_ns;     // step execution time

  int64_t wall_ns() const { return end_ns - start_ns; }
};

class FixedRateLoop {
 public:
  // Throws selene::Error on a non-positive period or factor.
  FixedRateLoop(const LoopConfig& config, LoopClock* clock);

  // The wall-clock period of one tick (period / real-time factor).
  int64_t wall_period_ns() const { return wall_period_ns_; }
  const LoopConfig& config() const { return config_; }
  const LoopStats& stats() const { return stats_; }

  // Runs step(tick) for tick = first_tick, first_tick + 1, ... until
  // max_ticks steps have run or *stop becomes true (checked before each
  // tick; may be null). Returns the number of steps run by this call.
  template <typename StepFn>
  int64_t Run(int64_t first_tick, int64_t max_ticks, StepFn&& step, const std::atomic<bool>* stop = nullptr);

 private:
  // Bookkeeping after a step that ended at end_ns; advances next_deadline_.
  void AfterStep(int64_t tick, int64_t end_ns);

  LoopConfig config_;
  LoopClock* clock_;
  int64_t wall_period_ns_;
  int64_t next_deadline_ns_ = 0;
  int64_t last_wake_ns_ = -1;       // previous tick's wake-up (real-time)
  int64_t last_deadline_ns_ = 0;    // and its deadline
  LoopStats stats_;
  int logged_overruns_ = 0;  // overrun warnings written so far (the first few only)
};

template <typename StepFn>
int64_t FixedRateLoop::Run(int64_t first_tick, int64_t max_ticks, StepFn&& step, const std::atomic<bool>* stop) {
  const bool realtime = config_.mode == LoopMode::kRealTime;
  const int64_t now = clock_->NowNs();
  if (stats_.ticks == 0) stats_.start_ns = now;
  next_deadline_ns_ = now;
  last_wake_ns_ = -1;
  int64_t done = 0;
  // the statistics stay whole even if a step throws (steps should not)
  struct EndGuard {
    FixedRateLoop* loop;
    ~EndGuard() { loop->stats_.end_ns = loop->clock_->NowNs(); }
  } guard{this};
  for (; done < max_ticks; ++done) {
    if (stop != nullptr && stop->load(std::memory_order_relaxed)) break;
    int64_t begin = 0;
    if (realtime) {
      clock_->SleepUntilNs(next_deadline_ns_);
      begin = clock_->NowNs();
      stats_.lateness_ns.Record(begin - next_deadline_ns_);
      if (last_wake_ns_ >= 0) {
        const int64_t nominal = next_deadline_ns_ - last_deadline_ns_;
        const int64_t err = (begin - last_wake_ns_) - nominal;
        stats_.period_error_ns.Record(err < 0 ? -err : err);
      }
      last_wake_ns_ = begin;
      last_deadline_ns_ = next_deadline_ns_;
    } else {
      begin = clock_->NowNs();
    }
    step(first_tick + done);
    const int64_t end = clock_->NowNs();
    stats_.step_ns.Record(end - begin);
    AfterStep(first_tick + done, end);
  }
  return done;
}

}  // namespace selene
