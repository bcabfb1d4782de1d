// `selene run SCENARIO ...`: loads a scenario, runs the fixed-rate loop with
// the models the scenario configures, and writes OUT/report.json.
#pragma once

#include "session/drive_session.h"
#include "selene/io/dds.h"
#include "selene/render/render_params.h"
#include "selene/vehicle/mission_params.h"

#include <atomic>
#include <cstdint>
#include <functional>
#include <utility>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace selene::session {

struct RunOptions {
  std::filesystem::path scenario;
  std::optional<bool> batch;           // --batch / --realtime; unset: the scenario's loop.mode
  std::optional<double> duration_s;    // --duration
  std::optional<int64_t> seed;         // --seed
  std::vector<std::string> overrides;  // --set key=value, in order
  std::filesystem::path out_dir = "selene-out";
  // `selene replay`: the velocity commands of this recording (its
  // geometry_msgs/Twist channel) drive the rover at their recorded times,
  // counted from the first, instead of a live command input
  std::filesystem::path replay_file;  // .mcap, or a plan: CSV of t_s,linear_m_s,yaw_rate_rad_s
  // with a replay: check its commands against these validation rules too
  // (OUT/plan_validation_file) and report the hazards the run met
  std::filesystem::path plan_rules;
  // judge the plan's timing by its own rate (the median interval between its
  // commands) instead of the rules' cmd_period_s, which is CAN's CMD_VEL
  bool plan_own_period = false;
  std::filesystem::path plan_validation_file = "plan_validation.json";
  const std::atomic<bool>* stop = nullptr;  // set by SIGINT/SIGTERM
  // `selene drive`: the operator console and the Earth-Moon link drive the rover
  std::optional<DriveOptions> drive;
  // `selene pilot`: the multibody rover's (v, w) command each tick from the
  // simulated time and its state (instead of rover.command_file or io)
  std::function<std::pair<double, double>(double, const vehicle::RoverState&)> pilot;
};

// Returns the process exit code (0, or 130 when stopped early). Throws
// selene::Error on bad input, before anything runs.
int RunScenario(const RunOptions& options);

// One progress-bar line (starting with a carriage return): done fraction,
// simulated time, achieved real-time factor and time left.
std::string ProgressLine(double fraction, double sim_s, double wall_s);

// The rover's frames for /tf and /tf_static (the multibody rover's wheel
// hubs and the mast camera; none for a kinematic rover).
io::RosFrames RosFramesOf(const vehicle::MissionParams& mp, const render::RenderParams& rnp);

// The overrides a RunOptions stands for: --set ones first, then the flags.
std::vector<std::string> EffectiveOverrides(const RunOptions& options);

}  // namespace selene::session
