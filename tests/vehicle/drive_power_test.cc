#include "selene/vehicle/drive_power.h"

#include <cmath>

#include <gtest/gtest.h>

namespace selene::vehicle {
namespace {

DcMotorParams DriveMotor() {
  DcMotorParams m;
  m.resistance_ohm = 0.3;
  m.torque_constant = m.back_emf_constant = 0.08;
  m.damping = 2e-5;
  m.gear_ratio = 80;
  m.gear_efficiency = 0.9;
  m.max_voltage = 48;
  m.max_current = 60;
  return m;
}

TEST(DrivePower, MatchesTheMotorEquationsAndNeverRecoversBraking) {
  const DcMotorParams m = DriveMotor();
  DrivePowerOutput flat, up, down, steep;
  DrivePower(m, {1.0, 0.0, 3000, 1.625, 0.05, 0.45}, &flat);
  // by hand: F = 40.625 N per wheel, tau_m = 0.2539 N m, w_m = 177.78 rad/s
  const double w_m = 80 / 0.45, tau = 40.625 * 0.45 / 72, i = (tau + 2e-5 * w_m) / 0.08;
  EXPECT_NEAR(flat.motor_current, i, 1e-9);
  EXPECT_NEAR(flat.motor_voltage, 0.3 * i + 0.08 * w_m, 1e-9);
  EXPECT_NEAR(flat.electrical_w, 6 * flat.motor_voltage * i, 1e-9);
  EXPECT_NEAR(flat.mechanical_w, 243.75, 1e-9);
  EXPECT_GT(flat.electrical_w, flat.mechanical_w);  // losses
  DrivePower(m, {1.0, 0.1, 3000, 1.625, 0.05, 0.45}, &up);
  EXPECT_GT(up.electrical_w, flat.electrical_w);
  DrivePower(m, {1.0, -0.2, 3000, 1.625, 0.05, 0.45}, &down);
  EXPECT_DOUBLE_EQ(down.mechanical_w, 0.0);
  EXPECT_NEAR(down.electrical_w, 6 * (2e-5 * w_m / 0.08) * (0.3 * 2e-5 * w_m / 0.08 + 0.08 * w_m), 1e-9);
  DrivePower(m, {1.0, 0.6, 3000, 9.81, 0.05, 0.45}, &steep);  // Earth, a 34 deg grade
  EXPECT_TRUE(steep.over_limit);
  EXPECT_FALSE(flat.over_limit);
}

}  // namespace
}  // namespace selene::vehicle
