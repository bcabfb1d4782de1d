#include "selene/vehicle/drive.h"

#include <cmath>

#include <gtest/gtest.h>

#include "selene/runtime/check.h"

namespace selene::vehicle {
namespace {

DcMotorParams Series() {
  DcMotorParams m;
  m.winding = DcMotorWinding::kSeries;
  m.field_inductance = 0.00415;
  m.resistance_ohm = 1.1;
  m.damping = 1e-6;
  m.max_voltage = 36;
  m.max_current = 30;
  m.gear_ratio = 80;
  m.gear_efficiency = 0.8;
  return m;
}

// A series motor geared rigidly to a wheel: at the imposed speed, i = V /
// (R + L w) and the torque L i^2 through the gear (Fitzgerald and Kingsley's
// series machine); where the load balances it, the speed is
// DcMotorSteady's.
TEST(Drive, SeriesMotorAtFullVoltageBalancesItsSteadyState) {
  DriveParams p;
  p.motor = Series();
  p.speed_kp_V_s_rad = 100;  // saturates at 36 V for any shortfall
  const double load = 12.0;  // N m at the wheel
  const DcMotorSteadyState steady = DcMotorSteady(p.motor, 36, load);
  const double w = steady.speed / p.motor.gear_ratio;
  DriveState s;
  DriveOutput out;
  StepDrive(p, {2 * w, w, -load, 1e-3}, &s, &out);
  EXPECT_DOUBLE_EQ(out.motor.voltage, 36.0);
  const double i = 36 / (p.motor.resistance_ohm + p.motor.field_inductance * steady.speed);
  EXPECT_NEAR(out.motor.current, i, 1e-9);
  EXPECT_NEAR(out.joint_torque_N_m, load, 1e-6 * load);
  EXPECT_NEAR(out.motor.electrical_power,
              out.motor.copper_loss_power + out.motor.damping_loss_power + out.motor.gear_loss_power +
                  out.joint_torque_N_m * w,
              1e-9 * out.motor.electrical_power);
}

// The integral is clamped (anti-windup), and the feed-forward of a
// constant-field motor is its back EMF at the target.
TEST(Drive, PiWithFeedForwardAndAntiWindup) {
  DriveParams p;
  p.motor.back_emf_constant = 0.08;
  p.motor.torque_constant = 0.08;
  p.motor.resistance_ohm = 0.2;
  p.motor.gear_ratio = 80;
  p.motor.max_voltage = 48;
  p.motor.max_current = 240;
  DriveState s;
  DriveOutput out;
  StepDrive(p, {5.0, 5.0, 0, 1e-3}, &s, &out);  // on target: the feed-forward alone
  EXPECT_NEAR(out.motor.voltage, 0.08 * 5 * 80, 1e-9);
  for (int k = 0; k < 10000; ++k) StepDrive(p, {5.0, 0.0, 0, 1e-2}, &s, &out);
  EXPECT_DOUBLE_EQ(s.speed_integral_rad, p.integral_limit_rad);
  DriveParams bad = p;
  bad.speed_kp_V_s_rad = -1;
  EXPECT_THROW(ValidateDriveParams(bad), Error);
}

// A small motor behind a high gear damps its wheel far faster than a step:
// evaluated at the step's end speed the wheel settles where the explicit
// coupling would ring.
TEST(Drive, StiffGearmotorSettlesSemiImplicitly) {
  DriveParams p;
  p.motor.back_emf_constant = 0.06;
  p.motor.torque_constant = 0.06;
  p.motor.resistance_ohm = 2;
  p.motor.gear_ratio = 1000;
  p.motor.gear_efficiency = 0.6;
  p.motor.max_voltage = 28;
  p.motor.max_current = 2;
  p.wheel_inertia_kg_m2 = 0.07;
  const double dt = 4e-3;
  for (const bool implicit : {true, false}) {
    DriveParams q = p;
    if (!implicit) q.wheel_inertia_kg_m2 = 0;
    DriveState s;
    double w = 0, swing = 0;
    for (int k = 0; k < 2000; ++k) {
      DriveOutput out;
      StepDrive(q, {0.3, w, 0, dt}, &s, &out);
      const double w_new = w + dt * out.joint_torque_N_m / p.wheel_inertia_kg_m2;  // the wheel, alone
      if (k > 1500) swing = std::max(swing, std::abs(w_new - w));
      w = w_new;
    }
    if (implicit) {
      EXPECT_NEAR(w, 0.3, 0.01);
      EXPECT_LT(swing, 1e-3);
    } else {
      EXPECT_GT(swing, 0.1);  // the explicit coupling rings at the step rate
    }
  }
}

}  // namespace
}  // namespace selene::vehicle
