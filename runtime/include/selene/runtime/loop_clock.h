// The wall clock seen by the fixed-rate loop. Only the runtime reads a wall
// clock; everything else is driven by integer ticks.
#pragma once

#include <cstdint>

namespace selene {

class LoopClock {
 public:
  virtual ~LoopClock() = default;
  // Current time in ns on a monotonic scale.
  virtual int64_t NowNs() = 0;
  // Returns at or after deadline_ns (absolute, same scale as NowNs).
  virtual void SleepUntilNs(int64_t deadline_ns) = 0;
};

// CLOCK_MONOTONIC with clock_nanosleep(TIMER_ABSTIME). With spin_ns > 0 it
// sleeps until spin_ns before the deadline and busy-waits the rest, which
// trades one core's idle time for lower wake-up jitter. With
// max_sleep_ns > 0 it sleeps in naps of at most that length: on a virtual
// machine a long sleep lets the hypervisor deschedule the virtual CPU, and
// waking it can take milliseconds, while short naps stay within the
// host's halt-polling window.
class MonotonicClock final : public LoopClock {
 public:
  explicit MonotonicClock(int64_t spin_ns = 0, int64_t max_sleep_ns = 0)
      : spin_ns_(spin_ns), max_sleep_ns_(max_sleep_ns) {}
  int64_t NowNs() override;
  void SleepUntilNs(int64_t deadline_ns) override;

 private:
  int64_t spin_ns_;
  int64_t max_sleep_ns_;
};

// A clock for tests and replays: time moves only when told to. Sleeping
// jumps to the deadline plus a configurable wake-up latency.
class FakeClock final : public LoopClock {
 public:
  explicit FakeClock(int64_t start_ns = 0) : now_ns_(start_ns) {}
  int64_t NowNs() override { return now_ns_; }
  void SleepUntilNs(int64_t deadline_ns) override {
    if (deadline_ns > now_ns_) now_ns_ = deadline_ns;
    now_ns_ += wake_latency_ns_;
    ++sleeps_;
  }
  void Advance(int64_t ns) { now_ns_ += ns; }
  void set_wake_latency_ns(int64_t ns) { wake_latency_ns_ = ns; }
  int64_t sleeps() const { return sleeps_; }

 private:
  int64_t now_ns_;
  int64_t wake_latency_ns_ = 0;
  int64_t sleeps_ = 0;
};

}  // namespace selene
