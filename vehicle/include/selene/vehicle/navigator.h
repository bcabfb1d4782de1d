// Navigator (seed 000 section III): drive to the current navigation point;
// within the capture radius (3 m by default) it counts as reached, the
// rover dwells there for the point's science stop, then the next point
// becomes current. Produces velocity-mode commands (v, w): speed limited,
// slowed for heading error (turning in place beyond slow_heading) and near
// the point. Pose in the terrain frame: x east, y north, heading from +x
// towards +y (rad).
#pragma once

#include <vector>

#include "selene/vehicle/traverse.h"

namespace selene::vehicle {

struct NavigatorParams {
  std::vector<Waypoint> points;
  double capture_radius = 3.0;    // m
  double max_speed = 2.0;         // m/s
  double max_yaw_rate = 0.5;      // rad/s
  double heading_gain = 1.0;      // 1/s: yaw rate per rad of heading error
  double slow_heading = 1.0;      // rad: beyond this error, turn in place
  double approach_gain = 0.5;     // 1/s: speed <= gain x distance to the point
};

struct Pose2 {
  double x = 0, y = 0, heading = 0;
};

struct NavigatorState {
  size_t next = 0;
  double dwell_left = 0;
  bool dwelling = false;
  int reached = 0;
  bool done = false;
};

struct NavigatorOutput {
  double v = 0, w = 0;
  double distance_to_point = 0;
  double heading_error = 0;
};

void ValidateNavigatorParams(const NavigatorParams& p);  // throws selene::Error
void StepNavigator(const NavigatorParams& p, const Pose2& pose, double dt, NavigatorState* s, NavigatorOutput* out);

}  // namespace selene::vehicle
