// Steering templates: the wheels' steer angles from a command, and the
// servo torques that turn the steered wheels' steer joints there. Body
// frame: x forward, y left, z up; angles about body z, + to the left.
//
// corner_revolute: each steered wheel on its own revolute joint and motor,
//   steered to its own commanded angle (the LER, seed 000 section III:
//   independent all-wheel steering, crab and point turns).
// double_ackermann: front and rear wheels each steered through an
//   Ackermann linkage, the rear mirroring the front (the Apollo LRV, LRV
//   Operations Handbook, LS006-002-2H, 1971, sec. 1.6.4): one turn
//   curvature kappa for the vehicle, each wheel at
//   atan2(x kappa, 1 - y kappa), so that every wheel rolls about one
//   centre on the body y axis. kappa is the mean of what the commanded
//   angles ask of each steered wheel (tan d / (x + y tan d)); no point
//   turns.
// skid: no wheel steered; the rover turns by driving its sides at
//   different speeds.
#pragma once

#include "selene/vehicle/wheel_set.h"

namespace selene::vehicle {

enum class SteeringKind { kCornerRevolute, kDoubleAckermann, kSkid };

struct SteeringParams {
  SteeringKind kind = SteeringKind::kCornerRevolute;
  int wheels = 0;
  PerWheel<bool> steered{};
  PerWheel<double> wheel_x{}, wheel_y{};  // m, body frame
  double max_angle_rad = 0;
  double servo_stiffness_N_m_rad = 2e4;  // the steer motor's servo, a stiff PD
  double servo_damping_N_m_s_rad = 5e2;
};

struct SteeringInput {
  PerWheel<double> command{};            // rad, per wheel
  PerWheel<double> angle{}, rate{};      // the steer joints, rad and rad/s (steered wheels)
};

struct SteeringOutput {
  PerWheel<double> target{};  // rad: where each steered wheel is turned to (0 for the others)
  PerWheel<double> torque{};  // N m on each steered wheel's joint
};

void StepSteering(const SteeringParams& p, const SteeringInput& in, SteeringOutput* out);

}  // namespace selene::vehicle
