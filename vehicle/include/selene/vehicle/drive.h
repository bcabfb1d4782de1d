// Drive template dc_motor_gearbox: each driven wheel turned by its DC motor
// (dc_motor.h, any winding) through a gearbox, rigidly: the wheel's speed is
// the motor's over the gear ratio, and the rotor's inertia is part of the
// wheel's (N^2 J). A speed loop sets the motor's voltage: a feed-forward of
// the back EMF at the target speed (constant-field windings; a series
// motor has no no-load speed to aim at) plus a PI on the wheel's speed
// error, its integral clamped (anti-windup). Gains in the vehicle file
// (drive.speed_kp_V_s_rad, drive.speed_ki_V_rad).
//
// The motor is quasi-static at the wheel's speed, explicitly, where that is
// stable: its torque falls with speed at a rate c (N m s/rad at the wheel;
// the back EMF and the loop's proportional gain), and a step of dt on a wheel of spin inertia I rings where
// c dt / I nears 2. Beyond kDriveExplicitLimit (a highly geared small
// motor: the seed-001 rover's c dt / I is about 60) the motor is evaluated
// (and the loop's voltage taken) at the speed the wheel would end the step
// with under it and the ground's torque, w1 = w + dt (tau(w1) + tau_ground) / I (backward Euler, solved
// by bisection), which leaves steady states as they are.
#pragma once

#include "selene/vehicle/dc_motor.h"

namespace selene::vehicle {

inline constexpr double kDriveExplicitLimit = 0.5;

struct DriveParams {
  DcMotorParams motor;
  double wheel_inertia_kg_m2 = 0;  // spin inertia at the output, rotor included; 0: always explicit
  double speed_kp_V_s_rad = 2.0;  // V per rad/s of wheel speed error
  double speed_ki_V_rad = 20.0;   // V per rad of integrated error
  double integral_limit_rad = 5.0;
};

struct DriveState {
  double speed_integral_rad = 0;  // the PI's integral of the wheel speed error
  DcMotorState motor;             // its energy ledger; speed and angle follow the wheel
};

struct DriveInput {
  double target_speed_rad_s = 0;  // wheel
  double wheel_speed_rad_s = 0;   // the wheel's joint speed now
  double ground_torque_N_m = 0;   // the ground's on the wheel about its axle this step, + forward
  double dt_s = 0;
};

struct DriveOutput {
  double joint_torque_N_m = 0;  // on the wheel's spin joint, + forward
  DcMotorOutput motor;          // voltage, current, powers
};

void ValidateDriveParams(const DriveParams& p);  // throws selene::Error naming the field
void StepDrive(const DriveParams& p, const DriveInput& in, DriveState* s, DriveOutput* out);

}  // namespace selene::vehicle
