#include "selene/vehicle/dc_motor.h"

#include <cmath>

#include <gtest/gtest.h>

#include "selene/runtime/check.h"

namespace selene::vehicle {
namespace {

DcMotorParams Motor() {
  DcMotorParams p;
  p.resistance_ohm = 0.8;
  p.torque_constant = 0.06;
  p.back_emf_constant = 0.06;
  p.damping = 2e-5;
  p.rotor_inertia = 2e-4;
  p.max_voltage = 48;
  p.max_current = 30;
  p.gear_ratio = 120;
  p.gear_efficiency = 0.85;
  return p;
}

// Steady speed and current under a known load against the closed form:
//   w = (Kt V / R - tau_l / (N eta)) / (Kt Ke / R + b),  i = (V - Ke w) / R
TEST(DcMotor, SteadyStateMatchesTheClosedForm) {
  const DcMotorParams p = Motor();
  ValidateDcMotorParams(p);
  for (const double load : {0.0, 50.0, 150.0}) {
    DcMotorState s;
    DcMotorOutput out;
    for (int k = 0; k < 20000; ++k) StepDcMotor(p, {24.0, load}, 1e-3, &s, &out);
    const DcMotorSteadyState ref = DcMotorSteady(p, 24.0, load);
    // closed form by hand for load 150 N m: tau = 150 / 102 = 1.4706 N m;
    // w = (1.8 - 1.4706) / (0.0045 + 0.00002) = 72.88 rad/s
    if (load == 150.0) {
      EXPECT_NEAR(ref.speed, (0.06 * 24 / 0.8 - 150 / (120 * 0.85)) / (0.06 * 0.06 / 0.8 + 2e-5), 1e-9);
    }
    EXPECT_NEAR(s.speed / ref.speed, 1.0, 0.01) << load;
    EXPECT_NEAR(s.current / ref.current, 1.0, 0.01) << load;
    EXPECT_NEAR(out.output_speed, ref.speed / p.gear_ratio, 1e-3 * ref.speed);
  }
}

// Electrical energy in = work out + copper, damping and gear losses +
// kinetic energy of the rotor, within 1 % over a run with changing inputs.
TEST(DcMotor, EnergyBookkeepingCloses) {
  const DcMotorParams p = Motor();
  DcMotorState s;
  DcMotorOutput out;
  for (int k = 0; k < 30000; ++k) {
    const double t = k * 1e-3;
    StepDcMotor(p, {24.0 + 12.0 * std::sin(t), 80.0 + 40.0 * std::sin(0.7 * t)}, 1e-3, &s, &out);
  }
  const double out_sum = s.output_work_J + s.copper_loss_J + s.damping_loss_J + s.gear_loss_J + s.kinetic_energy_J;
  EXPECT_GT(s.electrical_energy_J, 0);
  EXPECT_NEAR(out_sum / s.electrical_energy_J, 1.0, 0.01);
}

TEST(DcMotor, CurrentAndVoltageLimits) {
  DcMotorParams p = Motor();
  p.max_current = 5;
  DcMotorState s;
  DcMotorOutput out;
  StepDcMotor(p, {100.0, 0.0}, 1e-3, &s, &out);  // stalled start at an over-limit voltage
  EXPECT_DOUBLE_EQ(out.voltage, 48.0);
  EXPECT_DOUBLE_EQ(out.current, 5.0);
}

TEST(DcMotor, BadParamsNameTheField) {
  DcMotorParams p = Motor();
  p.resistance_ohm = -1;
  try {
    ValidateDcMotorParams(p);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "motor resistance_ohm = -1 must be positive");
  }
}

// A series-wound motor (torque L i^2, EMF L i w) spun up freely against a
// constant load settles where DcMotorSteady's series closed form puts it,
// and its energy ledger closes.
TEST(DcMotor, SeriesWindingSettlesAtItsSteadyState) {
  DcMotorParams p;
  p.winding = DcMotorWinding::kSeries;
  p.field_inductance = 0.00415;
  p.resistance_ohm = 1.1;
  p.damping = 1e-6;
  p.rotor_inertia = 5e-5;
  p.max_voltage = 36;
  p.max_current = 30;
  p.gear_ratio = 80;
  p.gear_efficiency = 0.8;
  ValidateDcMotorParams(p);
  const double load = 12.0;
  DcMotorState s;
  DcMotorOutput out;
  for (int k = 0; k < 200000; ++k) StepDcMotor(p, {36, load}, 1e-5, &s, &out);
  const DcMotorSteadyState steady = DcMotorSteady(p, 36, load);
  EXPECT_NEAR(s.speed / steady.speed, 1.0, 1e-3);
  EXPECT_NEAR(out.current / steady.current, 1.0, 1e-3);
  // L i^2 balances the reflected load
  EXPECT_NEAR(p.field_inductance * steady.current * steady.current - p.damping * steady.speed,
              load / (p.gear_ratio * p.gear_efficiency), 1e-9);
  const double ledger = s.copper_loss_J + s.damping_loss_J + s.gear_loss_J + s.output_work_J + s.kinetic_energy_J;
  EXPECT_NEAR(ledger / s.electrical_energy_J, 1.0, 2e-3);
  p.field_inductance = 0;
  EXPECT_THROW(ValidateDcMotorParams(p), Error);
}

}  // namespace
}  // namespace selene::vehicle
