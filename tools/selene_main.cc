// selene: the command line and composition root.
#include <csignal>
#include <cstdio>
#include <iostream>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "cli/bench_command.h"
#include "cli/run_command.h"
#include "cli/scenario_schema.h"
#include "selene/runtime/check.h"
#include "selene/runtime/config.h"
#include "selene/runtime/log.h"
#include "selene/runtime/runtime_params.h"

namespace {

std::atomic<bool> g_stop{false};
extern "C" void OnSignal(int) { g_stop.store(true); }

}  // namespace

int main(int argc, char** argv) {
  using namespace selene;
  CLI::App app{"Selene: real-time teleoperation simulator for lunar surface vehicles"};
  app.set_version_flag("--version", std::string("selene ") + SELENE_VERSION);
  app.require_subcommand(1);
  std::string log_level = "info";
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error or off")->capture_default_str();

  // run
  cli::RunOptions run;
  bool batch = false, realtime = false;
  double duration = -1;
  int64_t seed = -1;
  std::string out_dir = "selene-out";
  auto* run_cmd = app.add_subcommand("run", "run a scenario and write OUT/report.json");
  run_cmd->add_option("scenario", run.scenario, "scenario file (YAML)")->required();
  auto* batch_flag = run_cmd->add_flag("--batch", batch, "run without sleeping, as fast as possible");
  run_cmd->add_flag("--realtime", realtime, "pace the loop by the wall clock")->excludes(batch_flag);
  run_cmd->add_option("--duration", duration, "simulated seconds (overrides time.duration_s)");
  run_cmd->add_option("--out", out_dir, "output directory for report.json")->capture_default_str();
  run_cmd->add_option("--seed", seed, "random seed (overrides seed)");
  run_cmd->add_option("--set", run.overrides, "override a scenario key: --set key=value (repeatable)");

  // bench loop
  auto* bench_cmd = app.add_subcommand("bench", "benchmarks");
  bench_cmd->require_subcommand(1);
  cli::BenchLoopOptions bench;
  bool bench_json = false;
  auto* bench_loop = bench_cmd->add_subcommand("loop", "fixed-rate loop jitter on the wall clock");
  bench_loop->add_option("--rate", bench.rate_hz, "loop rate in Hz")->capture_default_str();
  bench_loop->add_option("--duration", bench.duration_s, "seconds to run")->capture_default_str();
  bench_loop->add_option("--spin-us", bench.spin_us, "busy-wait before each deadline (us)")->capture_default_str();
  bench_loop->add_option("--nap-us", bench.nap_us, "longest single sleep (us, 0: one per cycle)")->capture_default_str();
  bench_loop->add_option("--work-us", bench.work_us, "busy work inside each step (us)")->capture_default_str();
  bench_loop->add_option("--priority", bench.realtime.fifo_priority, "SCHED_FIFO priority (0: none)");
  bench_loop->add_option("--cpu", bench.realtime.cpu, "pin to this CPU (-1: none)");
  bench_loop->add_flag("--lock-memory", bench.realtime.lock_memory, "mlockall before running");
  bench_loop->add_flag("--json", bench_json, "print the figures as JSON");

  // scenario schema / check
  auto* scen_cmd = app.add_subcommand("scenario", "scenario files");
  scen_cmd->require_subcommand(1);
  auto* schema_cmd = scen_cmd->add_subcommand("schema", "list every scenario key with default, unit and range");
  std::string check_file;
  std::vector<std::string> check_sets;
  auto* check_cmd = scen_cmd->add_subcommand("check", "validate a scenario file without running it");
  check_cmd->add_option("scenario", check_file, "scenario file (YAML)")->required();
  check_cmd->add_option("--set", check_sets, "override a scenario key: --set key=value");

  CLI11_PARSE(app, argc, argv);

  try {
    log::SetLevel(log::ParseLevel(log_level));
    if (*run_cmd) {
      if (batch) run.batch = true;
      if (realtime) run.batch = false;
      if (duration >= 0 || run_cmd->count("--duration")) run.duration_s = duration;
      if (run_cmd->count("--seed")) run.seed = seed;
      run.out_dir = out_dir;
      run.stop = &g_stop;
      std::signal(SIGINT, OnSignal);
      std::signal(SIGTERM, OnSignal);
      return cli::RunScenario(run);
    }
    if (*bench_loop) {
      const auto j = cli::BenchLoop(bench);
      if (bench_json) {
        std::cout << j.dump(2) << "\n";
      } else {
        const auto& jit = j["jitter_us"];
        const auto& stp = j["step_time_us"];
        std::cout << fmt::format(
            "loop {} Hz for {} s: {} ticks, {} deadline misses ({} overruns)\n"
            "  jitter     p50 {:.1f} us  p99 {:.1f} us  p99.9 {:.1f} us  max {:.1f} us\n"
            "  step time  p50 {:.1f} us  p99 {:.1f} us  p99.9 {:.1f} us  max {:.1f} us\n",
            j["rate_hz"].get<double>(), j["duration_s"].get<double>(), j["ticks"].get<int64_t>(),
            j["deadline_misses"].get<int64_t>(), j["overruns"].get<int64_t>(), jit["p50"].get<double>(),
            jit["p99"].get<double>(), jit["p999"].get<double>(), jit["max"].get<double>(), stp["p50"].get<double>(),
            stp["p99"].get<double>(), stp["p999"].get<double>(), stp["max"].get<double>());
      }
      return 0;
    }
    if (*schema_cmd) {
      std::cout << DescribeSchema(cli::ScenarioSchema());
      return 0;
    }
    if (*check_cmd) {
      const Config c = LoadConfig(cli::ScenarioSchema(), check_file, check_sets);
      RuntimeParamsFromConfig(c);
      std::cout << check_file << ": ok\n";
      return 0;
    }
  } catch (const Error& e) {
    std::fprintf(stderr, "selene: error: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "selene: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
