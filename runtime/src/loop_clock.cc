#include "selene/runtime/loop_clock.h"

#include <algorithm>
#include <cerrno>
#include <ctime>

namespace selene {
namespace {
timespec ToTimespec(int64_t ns) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(ns / 1'000'000'000);
  ts.tv_nsec = static_cast<long>(ns % 1'000'000'000);
  return ts;
}
}  // namespace

int64_t MonotonicClock::NowNs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

void MonotonicClock::SleepUntilNs(int64_t deadline_ns) {
  // Sleep on an absolute deadline so that time spent in the step and in
  // wake-up latency never accumulates as drift.
  const int64_t sleep_until = deadline_ns - spin_ns_;
  for (int64_t now = NowNs(); now < sleep_until; now = NowNs()) {
    const int64_t wake = max_sleep_ns_ > 0 ? std::min(sleep_until, now + max_sleep_ns_) : sleep_until;
    const timespec ts = ToTimespec(wake);
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    }
  }
  // The last stretch: spin, since the scheduler's wake-up is the main source
  // of jitter at these scales.
  while (NowNs() < deadline_ns) {
  }
}

}  // namespace selene
