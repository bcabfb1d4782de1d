// The electrical power the drive motors draw for a quasi-static rover, to
// set beside the LSOS consumer formula (seed 000 section IV.C) until the
// multibody rover computes it from its own joint torques.
//
// The n wheels share the load equally: each pushes
//   F = (f m g cos(theta) + m g sin(theta)) / n
// along the ground (f the rolling resistance fraction, theta the grade),
// so its axle torque is F r at wheel speed v / r. Through the gearbox
// (ratio N, efficiency eta) and the DC motor (V = R i + Ke w,
// Kt i = tau_m + b w; a series winding L i^2 = tau_m + b w, V = i (R + L w))
// that asks for a voltage and current; the electrical
// power is V i. Braking (F < 0) recovers nothing, as in LSOS: the motors
// then draw only what their own damping needs.
#pragma once

#include "selene/vehicle/dc_motor.h"

namespace selene::vehicle {

struct DrivePowerInput {
  double speed_m_s = 0;        // along the ground
  double grade_rad = 0;        // + uphill
  double mass_kg = 0, gravity_m_s2 = 0, rolling_resistance_fraction = 0;
  double wheel_radius_m = 0.4;
  int wheels = 6;              // driven wheels sharing the load
};

struct DrivePowerOutput {
  double electrical_w = 0;     // all the motors, >= 0
  double mechanical_w = 0;     // at the wheels, traction work rate (>= 0)
  double motor_voltage = 0, motor_current = 0;  // one motor
  bool over_limit = false;     // the motor cannot deliver it (voltage or current limit)
};

void DrivePower(const DcMotorParams& motor, const DrivePowerInput& in, DrivePowerOutput* out);

}  // namespace selene::vehicle
