// Velocity mode: a commanded chassis linear speed v (body x, forward) and
// yaw rate w become a steer angle and a speed for each wheel about one
// instantaneous centre of rotation (ICR).
//
// Body frame: x forward, y left, z up (ISO 8855), origin at the chassis
// reference point the command refers to. The ICR lies on the body y axis at
// y = v / w; each wheel is steered so that its rolling direction is
// perpendicular to the line from the ICR to its contact point, and turns at
// w times that distance -- so no wheel fights another. |v| below
// point_turn_speed with w != 0 is a point turn about the origin. A wheel
// whose ideal angle lies beyond its steer limit takes the opposite heading
// and turns backwards; beyond that, the command is scaled back until every
// wheel fits. Steer angles move at most max_steer_rate per second; while a
// wheel is still steering, its speed is cut by the cosine of its error, so
// the drive does not push a wheel sideways. Commands pass through
// acceleration and jerk limits first.
//
// A wheel without a steer joint (skid steering, a fixed middle axle) stays
// straight and turns at the forward part of its contact point's velocity,
// v - w y: about the ICR the rest is the sideways scrub of skid steering.
// A vehicle steered through linkages (max_curvature > 0) makes no point
// turns: the yaw rate is held to |v| times its tightest curvature.
#pragma once

#include <array>

#include "selene/vehicle/wheel_set.h"

namespace selene::vehicle {

struct VelocityControllerParams {
  int wheels = 6;
  PerWheel<double> wheel_x{};  // contact points in the body frame, m
  PerWheel<double> wheel_y{};
  PerWheel<bool> unsteered{};  // wheels without a steer joint
  double max_curvature = 0;    // 1/m: the tightest turn of a linkage-steered vehicle; 0: any, point turns too
  double wheel_radius = 0.5;              // m
  double max_steer = 1.75;                // rad, each way (beyond 90 deg: can point sideways)
  double max_steer_rate = 1.0;            // rad/s
  double max_speed = 2.8;                 // m/s (about 10 km/h)
  double max_yaw_rate = 0.5;              // rad/s
  double max_accel = 0.5;                 // m/s^2
  double max_yaw_accel = 0.5;             // rad/s^2
  double max_jerk = 2.0;                  // m/s^3 (and rad/s^3 for yaw)
  double point_turn_speed = 0.02;         // m/s
};

struct VelocityControllerState {
  double v = 0, w = 0;      // limited command being followed
  double a = 0, alpha = 0;  // its rates of change
  PerWheel<double> steer{};  // rad, actual (rate-limited)
};

struct VelocityCommand {
  double v = 0, w = 0;  // m/s, rad/s
};

struct VelocityControllerOutput {
  PerWheel<double> steer{};         // commanded this step, rad
  PerWheel<double> wheel_speed{};   // rad/s about the wheel axle (+ forward)
  PerWheel<double> steer_target{};  // ideal angles
  double v = 0, w = 0;                        // the limited command
};

void ValidateVelocityControllerParams(const VelocityControllerParams& p);  // throws selene::Error
void StepVelocityController(const VelocityControllerParams& p, const VelocityCommand& cmd, double dt,
                            VelocityControllerState* s, VelocityControllerOutput* out);

// Ideal steer angle and ground speed of one wheel about the ICR of (v, w),
// without limits (exposed for tests).
void IdealWheel(const VelocityControllerParams& p, int wheel, double v, double w, double* steer, double* speed);

}  // namespace selene::vehicle
