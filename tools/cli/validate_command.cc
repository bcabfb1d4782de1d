#include "cli/validate_command.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <vector>

#include <fmt/format.h>

#include "selene/io/command_validation.h"
#include "selene/io/dds.h"
#include "selene/io/mcap.h"
#include "report/json_file.h"
#include "report/validation_report.h"
#include "session/run.h"
#include "selene/runtime/check.h"

namespace selene::cli {

int ValidateCommand(const std::filesystem::path& log, const std::filesystem::path& rules_file,
                    const std::filesystem::path& out_dir, const std::filesystem::path& scenario) {
  const std::filesystem::path rules_path =
      rules_file.empty() ? io::DefaultCanRulesFile() : rules_file;
  if (log.extension() == ".csv") {
    SELENE_THROW_UNLESS(!scenario.empty(), "{}: a plan needs --scenario (a scenario with rover.command: external)",
                        log.string());
    session::RunOptions run;
    run.scenario = scenario;
    run.replay_file = log;
    run.plan_rules = rules_path;
    // a plan is sent at its own rate: without --rules its timing is judged
    // by that, the rest by io/can/rules.yaml
    run.plan_own_period = rules_file.empty();
    run.plan_validation_file = "validation.json";  // the one source selene validate checks
    run.batch = true;
    run.out_dir = out_dir;
    const int rc = session::RunScenario(run);
    if (rc != 0) return rc;
    std::ifstream in(out_dir / "report.json");
    const nlohmann::json report = nlohmann::json::parse(in);
    bool hazard = false;
    std::string list;
    for (const auto& [k, v] : report["hazards"].items()) {
      if (v.is_boolean() && v.get<bool>()) {
        hazard = true;
        list += " " + k;
      }
    }
    const nlohmann::json& hz = report["hazards"];
    std::printf("hazards:%s; least tip-over margin %.1f deg, longest stall %.1f s, steepest slope %.1f deg at %.2f s "
                "(limit %.1f deg)\n",
                hazard ? list.c_str() : " none", hz["tip_margin_min_deg"].get<double>(),
                hz["stall_longest_s"].get<double>(), hz["slope_max_deg"].get<double>(), hz["slope_max_at_s"].get<double>(),
                hz["slope_limit_deg"].get<double>());
    if (hz["slope_limit_exceeded"].get<bool>())
      std::printf("  slope limit exceeded from %.2f s, %.2f s in all; steepest %.1f deg at %.2f s (%.1f deg along the "
                  "heading, %.1f across) > %.1f deg\n",
                  hz["slope_exceeded_at_s"].get<double>(), hz["slope_over_limit_s"].get<double>(),
                  hz["slope_max_deg"].get<double>(), hz["slope_max_at_s"].get<double>(),
                  hz["slope_max_along_deg"].get<double>(), hz["slope_max_across_deg"].get<double>(),
                  hz["slope_limit_deg"].get<double>());
    std::printf("wrote %s and the run's report.json, report.md and plots beside it\n",
                (out_dir / "validation.json").string().c_str());
    return hazard || report["plan_validation"]["violations"].get<uint64_t>() > 0 ? 3 : 0;
  }
  io::ValidationRules rules = io::LoadValidationRules(rules_path);
  const bool mcap = log.extension() == ".mcap";
  if (mcap && rules_file.empty()) {
    // a recording of DDS commands: its sender's rate, not CMD_VEL's on CAN
    std::vector<double> times;
    for (const io::RecordedTwist& t : io::ReadMcapTwists(log))
      if (t.error.empty()) times.push_back(t.publish_time_s);
    if (const double period = io::NominalPeriod(times); period > 0) rules.cmd_period_s = period;
    std::printf("period rule: %.2f +- %.2f ms (the recording's own rate: its median interval; --rules FILE judges by "
                "FILE's)\n", rules.cmd_period_s * 1e3, rules.period_jitter_s * 1e3);
  }
  const io::ValidationReport r = mcap ? io::ValidateMcapCommands(log, rules) : io::ValidateCandumpLog(log, rules);
  nlohmann::json j = report::ValidationJson(r);
  j["log"] = log.string();
  j["period_rule"] = {{"period_s", rules.cmd_period_s},
                      {"jitter_s", rules.period_jitter_s},
                      {"from", mcap && rules_file.empty() ? "the recording's median interval" : rules_path.string()}};
  std::filesystem::create_directories(out_dir);
  report::WriteJsonFile(out_dir / "validation.json", j);
  std::fputs(report::ValidationSummary(r, log.string()).c_str(), stdout);
  std::printf("wrote %s\n", (out_dir / "validation.json").string().c_str());
  return r.violations == 0 ? 0 : 3;
}

nlohmann::json BenchCan(int frames, int repeats) {
  SELENE_THROW_UNLESS(frames >= 1000 && frames <= 100'000'000, "--frames {}: expected 1000..1e8", frames);
  SELENE_THROW_UNLESS(repeats >= 1 && repeats <= 99, "--repeats {}: expected 1..99", repeats);
  // a realistic stream: CMD_VEL at 50 Hz with heartbeats, the simulator's
  // own telemetry and now and then an unknown id, prepared before timing
  std::vector<io::CanFrame> stream;
  stream.reserve(static_cast<size_t>(frames));
  int counter = 0;
  for (int k = 0; static_cast<int>(stream.size()) < frames; ++k) {
    const double t = 1000.0 + k * 0.002;
    io::CanFrame f;
    if (k == 1) {
      f = io::EncodeArm(io::ArmRequest::kArm, 0);
    } else if (k % 50 == 0) {
      f = io::EncodeHeartbeat(5);
    } else if (k % 10 == 0) {
      io::CmdVel c;
      c.mode = 1;
      c.counter = counter++;
      c.linear_velocity = 0.5 + 0.3 * std::sin(k * 1e-4);
      f = io::EncodeCmdVel(c);
    } else if (k % 97 == 0) {
      f.id = 0x3FF;
      f.dlc = 8;
    } else {
      f.id = io::kCanMotion;
      f.dlc = 8;
    }
    f.timestamp_s = t;
    stream.push_back(f);
  }
  std::vector<double> rates;
  uint64_t violations = 0;
  for (int r = 0; r < repeats; ++r) {
    io::CommandValidator v(io::ValidationRules{}, 1000);
    const auto t0 = std::chrono::steady_clock::now();
    for (const io::CanFrame& f : stream) v.OnFrame(f, f.timestamp_s);
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    rates.push_back(frames / wall);
    violations = v.total();
  }
  std::sort(rates.begin(), rates.end());
  return {{"frames", frames},
          {"repeats", repeats},
          {"frames_per_s_median", rates[rates.size() / 2]},
          {"ns_per_frame_median", 1e9 / rates[rates.size() / 2]},
          {"violations_seen", violations}};
}

}  // namespace selene::cli
