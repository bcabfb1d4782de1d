#include "bench/bench_command.h"

#include <cmath>
#include <thread>

#include "report/loop_summary.h"
#include "selene/runtime/check.h"
#include "selene/runtime/fixed_rate_loop.h"
#include "selene/runtime/log.h"

namespace selene::bench {

nlohmann::json BenchLoop(const BenchLoopOptions& o) {
  SELENE_THROW_UNLESS(std::isfinite(o.rate_hz) && o.rate_hz > 0 && o.rate_hz <= 100'000,
                      "--rate {}: expected 0 < rate <= 100000 Hz", o.rate_hz);
  SELENE_THROW_UNLESS(std::isfinite(o.duration_s) && o.duration_s > 0 && o.duration_s <= 86400,
                      "--duration {}: expected 0 < duration <= 86400 s", o.duration_s);
  SELENE_THROW_UNLESS(o.spin_us >= 0 && o.spin_us <= 5000, "--spin-us {}: expected 0..5000", o.spin_us);
  SELENE_THROW_UNLESS(o.nap_us >= 0 && o.nap_us <= 1e6, "--nap-us {}: expected 0..1000000", o.nap_us);
  SELENE_THROW_UNLESS(o.work_us >= 0 && o.work_us * o.rate_hz < 1e6, "--work-us {}: expected 0 <= work < period",
                      o.work_us);
  const auto period_ns = static_cast<int64_t>(std::llround(1e9 / o.rate_hz));
  const auto ticks = static_cast<int64_t>(std::llround(o.duration_s * o.rate_hz));
  const auto work_ns = static_cast<int64_t>(std::llround(o.work_us * 1e3));

  MonotonicClock clock(static_cast<int64_t>(std::llround(o.spin_us * 1e3)),
                       static_cast<int64_t>(std::llround(o.nap_us * 1e3)));
  FixedRateLoop loop({.period_ns = period_ns, .mode = LoopMode::kRealTime}, &clock);
  RealtimeOutcome rt;
  // The loop runs on its own thread, as in `selene run`.
  std::thread t([&] {
    rt = ApplyRealtimeSettings(o.realtime);
    loop.Run(0, ticks, [&](int64_t) {
      if (work_ns > 0) {
        const int64_t until = clock.NowNs() + work_ns;
        while (clock.NowNs() < until) {
        }
      }
    });
  });
  t.join();

  const LoopStats& s = loop.stats();
  const double wall_s = static_cast<double>(s.wall_ns()) * 1e-9;
  return {
      {"rate_hz", o.rate_hz},
      {"duration_s", o.duration_s},
      {"spin_us", o.spin_us},
      {"nap_us", o.nap_us},
      {"work_us", o.work_us},
      {"ticks", s.ticks},
      {"wall_time_s", wall_s},
      {"deadline_misses", s.missed_cycles},
      {"overruns", s.overruns},
      {"jitter_us", report::HistogramJsonUs(s.lateness_ns)},
      {"period_error_us", report::HistogramJsonUs(s.period_error_ns)},
      {"step_time_us", report::HistogramJsonUs(s.step_ns)},
      {"realtime", {{"fifo", rt.fifo}, {"pinned", rt.pinned}, {"memory_locked", rt.memory_locked}}},
  };
}

}  // namespace selene::bench
