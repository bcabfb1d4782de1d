// A modelled joystick operator, for recording command traces (`selene
// pilot`): LSOS section V.A drove the LER in velocity mode "commanded using a
// manually controlled joystick ... to approximately follow the path taken by
// the actual vehicle". The operator watches the rover (its true pose), looks
// lookahead_m ahead along the route and steers toward that point (pure
// pursuit), slows down in turns, turns on the spot when facing away, moves
// the stick at a human rate (a new position every stick_period_s, an 8-bit
// axis), holds a little unsteadiness (seeded noise) and stops at points with
// a dwell (checks, photos). World frame: the terrain's, x east, y north.
#pragma once

#include <cstdint>
#include <random>
#include <utility>
#include <vector>

#include "selene/vehicle/traverse.h"

namespace selene::session {

struct PilotParams {
  std::vector<vehicle::Waypoint> route;  // the first point is where the rover starts; dwell: a stop there
  double cruise_m_s = 1.0;
  double max_yaw_rate_rad_s = 0.25;  // full stick
  double lookahead_m = 12.0;
  double capture_m = 3.0;
  double stick_period_s = 0.3;
  int stick_steps = 127;  // 8-bit signed axis
  double noise_v_m_s = 0.03, noise_w_rad_s = 0.01;
  uint64_t seed = 1;
};

class Pilot {
 public:
  explicit Pilot(PilotParams p);  // throws selene::Error for a route of fewer than 2 points
  // The stick at time t for a rover at (x, y) heading yaw (rad from +x).
  std::pair<double, double> Command(double t_s, double x, double y, double yaw);
  bool done() const { return next_ >= p_.route.size(); }

 private:
  double Normal();
  PilotParams p_;
  std::mt19937_64 rng_;
  size_t next_ = 1;
  double next_stick_s_ = 0, pause_until_s_ = -1;
  double v_ = 0, w_ = 0;
};

}  // namespace selene::session

#include <filesystem>

#include "session/run.h"

namespace selene::session {

// `selene pilot SCENARIO --route ROUTE.csv --trace TRACE.csv`: runs the
// scenario in batch with the pilot driving its multibody rover along the
// route (a waypoints file, x_m,y_m[,dwell_s]), and writes the commands it
// gave, one per tick, as a plan CSV (t_s,linear_m_s,yaw_rate_rad_s) that
// rover.command_file or `selene replay` play back. The run's report goes to
// run.out_dir. Returns RunScenario's exit code.
int RecordPilotTrace(RunOptions run, const std::filesystem::path& route, const std::filesystem::path& trace,
                     PilotParams params);

}  // namespace selene::session
