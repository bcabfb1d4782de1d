#include "selene/runtime/runtime_params.h"

#include <cmath>

#include "selene/runtime/check.h"
#include "selene/runtime/sim_time.h"

namespace selene {

void AddRuntimeSchema(Schema* s) {
  s->AddString("name", "unnamed", "scenario name, used in reports");
  s->AddString("description", "", "free text");
  s->AddInt("seed", 1, 0, INT64_MAX, "", "seed of every random stream in the run");
  s->AddUtcTime("time.epoch_utc", "2026-01-01T00:00:00Z", "UTC instant of tick 0 (ISO 8601)");
  s->AddDouble("time.step_s", 0.01, 1e-5, 1.0, "s", "fixed simulation step (the loop period)");
  s->AddDouble("time.duration_s", 60.0, 0.0, 1e9, "s", "simulated time to run");
  s->AddEnum("loop.mode", "realtime", {"realtime", "batch"},
             "realtime: paced by the wall clock; batch: as fast as possible");
  s->AddDouble("loop.real_time_factor", 1.0, 0.01, 1000.0, "",
               "simulated seconds per wall second in realtime mode (1 = real time)");
  s->AddDouble("loop.spin_us", 150.0, 0.0, 5000.0, "us",
               "busy-wait this long before each deadline instead of sleeping");
  s->AddDouble("loop.nap_us", 0.0, 0.0, 1e6, "us",
               "longest single sleep while waiting (0: one sleep per cycle); short naps keep a virtual "
               "CPU from being descheduled");
  s->AddInt("loop.rt_priority", 0, 0, 99, "", "SCHED_FIFO priority of the loop thread (0: do not ask)");
  s->AddInt("loop.cpu", -1, -1, 1023, "", "pin the loop thread to this CPU (-1: do not pin)");
  s->AddBool("loop.lock_memory", false, "mlockall the process before the loop starts");
  s->AddInt("loop.rover_threads", 0, 0, 64, "",
            "threads that step a run's rovers (a scenario's assets), each rover on one of them; 0: one a rover, at "
            "most the cores; 1: all on the loop's thread. Any number gives the same bits");
  s->AddEnum("log.level", "info", {"trace", "debug", "info", "warn", "error", "off"}, "log level");
  s->AddDouble("log.status_period_s", 1.0, 0.0, 3600.0, "s",
               "wall time between status lines in realtime mode (0: none)");
}

RuntimeParams RuntimeParamsFromConfig(const Config& c) {
  RuntimeParams p;
  p.name = c.GetString("name");
  p.description = c.GetString("description");
  p.seed = static_cast<uint64_t>(c.GetInt("seed"));
  p.epoch_tai_ns = c.GetUtcTaiNs("time.epoch_utc");
  const double step_s = c.GetDouble("time.step_s");
  try {
    p.step_ns = StepNsFromSeconds(step_s);
  } catch (const Error& e) {
    throw Error(fmt::format("{}: key 'time.step_s' ({}): {}", c.source(), c.Origin("time.step_s"), e.what()));
  }
  p.duration_s = c.GetDouble("time.duration_s");
  p.mode = c.GetString("loop.mode") == "batch" ? LoopMode::kBatch : LoopMode::kRealTime;
  p.real_time_factor = c.GetDouble("loop.real_time_factor");
  p.spin_ns = std::llround(c.GetDouble("loop.spin_us") * 1e3);
  p.rover_threads = static_cast<int>(c.GetInt("loop.rover_threads"));
  p.nap_ns = std::llround(c.GetDouble("loop.nap_us") * 1e3);
  p.realtime.fifo_priority = static_cast<int>(c.GetInt("loop.rt_priority"));
  p.realtime.cpu = static_cast<int>(c.GetInt("loop.cpu"));
  p.realtime.lock_memory = c.GetBool("loop.lock_memory");
  p.log_level = log::ParseLevel(c.GetString("log.level"));
  p.status_period_s = c.GetDouble("log.status_period_s");
  return p;
}

}  // namespace selene
