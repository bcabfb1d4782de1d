// Power assembly against closed forms (LSOS seed 000 section IV.C models).
#include "selene/vehicle/power.h"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "selene/runtime/check.h"

namespace selene::vehicle {
namespace {

constexpr double kPi = std::numbers::pi;

// A synthetic day: the Sun crosses the sky at a constant rate from horizon
// to horizon in the panel's plane of symmetry; a horizontal panel under
// Lambert's law gives E = P_max * T * 2 / pi over the day of length T.
TEST(SolarPanel, EnergyOverASyntheticDayMatchesTheCosineLaw) {
  SolarPanelParams p;
  p.max_power_w = 1500;
  ValidateSolarPanelParams(p);
  const double day_s = 14.77 * 86400;  // half a synodic month of sunlight
  const double dt = 60.0;
  double energy_Wh = 0;
  for (double t = 0.5 * dt; t < day_s; t += dt) {
    const double elevation = kPi * t / day_s;
    SolarPanelInput in;
    in.sun_dir_body = {std::cos(elevation), 0, std::sin(elevation)};
    SolarPanelOutput out;
    StepSolarPanel(p, in, &out);
    energy_Wh += out.power_w * dt / 3600;
  }
  const double closed = p.max_power_w * day_s * 2 / kPi / 3600;
  EXPECT_NEAR(energy_Wh / closed, 1.0, 0.005);
  EXPECT_NEAR(energy_Wh / closed, 1.0, 1e-6);  // midpoint rule, smooth integrand
}

TEST(SolarPanel, TrackingDistanceExponentAndShadow) {
  SolarPanelParams p;
  p.max_power_w = 1000;
  SolarPanelInput in;
  in.sun_dir_body = {1, 0, 0};  // on the horizon of a horizontal panel
  SolarPanelOutput out;
  StepSolarPanel(p, in, &out);
  EXPECT_DOUBLE_EQ(out.power_w, 0.0);
  EXPECT_NEAR(out.incidence_rad, kPi / 2, 1e-12);
  p.sun_tracking = true;
  StepSolarPanel(p, in, &out);
  EXPECT_DOUBLE_EQ(out.power_w, 1000.0);
  in.sun_distance_km = 1.02 * kAuKm;  // aphelion-like: inverse square
  StepSolarPanel(p, in, &out);
  EXPECT_NEAR(out.power_w, 1000.0 / (1.02 * 1.02), 1e-9);
  in.visible_fraction = 0.25;  // a quarter of the disc left (horizon or eclipse)
  StepSolarPanel(p, in, &out);
  EXPECT_NEAR(out.power_w, 250.0 / (1.02 * 1.02), 1e-9);
  p.sun_tracking = false;
  p.incidence_exponent = 2;
  in = {};
  in.sun_dir_body = {std::sin(kPi / 3), 0, std::cos(kPi / 3)};  // 60 deg incidence
  StepSolarPanel(p, in, &out);
  EXPECT_NEAR(out.power_w, 1000 * 0.25, 1e-9);
}

// Charging at constant power with efficiency eta: E(t) = E0 + eta P t up to
// the maximum level, then spilled; discharging draws P / eta.
TEST(Battery, ChargesDischargesAndClampsAsTheClosedFormSays) {
  BatteryParams p;
  p.capacity_kWh = 2.0;
  p.max_level = 0.9;
  p.charge_efficiency = 0.9;
  p.discharge_efficiency = 0.8;
  p.initial_soc = 0.5;
  ValidateBatteryParams(p);
  BatteryState s = InitialBatteryState(p);
  BatteryOutput out;
  // 400 W net for 1 h: +360 Wh -> 1360 Wh (below the 1800 Wh limit)
  for (int k = 0; k < 3600; ++k) StepBattery(p, {600.0, 200.0, 1.0}, &s, &out);
  EXPECT_NEAR(s.energy_Wh, 1360.0, 1e-6);
  EXPECT_NEAR(s.delivered_Wh, 200.0, 1e-6);
  // 2 more hours: +720 Wh would pass 1800: clamp, the rest spilled
  for (int k = 0; k < 7200; ++k) StepBattery(p, {600.0, 200.0, 1.0}, &s, &out);
  EXPECT_NEAR(s.energy_Wh, 1800.0, 1e-6);
  EXPECT_NEAR(out.soc, 0.9, 1e-9);
  EXPECT_NEAR(s.spilled_Wh, (720.0 - 440.0) / 0.9, 1e-3);
  // discharge 800 W at the load for 1 h: 1000 Wh from the cells
  for (int k = 0; k < 3600; ++k) StepBattery(p, {0.0, 800.0, 1.0}, &s, &out);
  EXPECT_NEAR(s.energy_Wh, 800.0, 1e-6);
  // until empty: 800 Wh of cells = 640 Wh at the load = 48 min at 800 W
  int seconds = 0;
  while (!out.empty && seconds < 10000) {
    StepBattery(p, {0.0, 800.0, 1.0}, &s, &out);
    ++seconds;
  }
  EXPECT_NEAR(seconds, 2880, 1);
  EXPECT_GE(s.energy_Wh, 0.0);
  // nothing was short while the cells could serve the load
  EXPECT_NEAR(s.unmet_Wh, 0.0, 1e-9);
  // one more second on empty cells: by conservation, the load asked for
  // 800 W x (seconds + 1) s since the 800 Wh level and got 800 Wh x 0.8 =
  // 640 Wh; the rest, 800 Wh / 3600 = 0.2222 Wh at 2880 s, is unmet at the
  // load (counted at the cells, /0.8, it would read 0.2778 Wh)
  StepBattery(p, {0.0, 800.0, 1.0}, &s, &out);
  const double unmet = 800.0 * (seconds + 1) / 3600.0 - 800.0 * 0.8;
  EXPECT_GT(s.unmet_Wh, 0.2);
  EXPECT_NEAR(s.unmet_Wh, unmet, 1e-9);
  EXPECT_NEAR(s.energy_Wh, 0.0, 1e-9);
}

TEST(Battery, BadParamsNameTheParameter) {
  BatteryParams p;
  p.max_level = 0.8;
  p.initial_soc = 0.9;
  try {
    ValidateBatteryParams(p);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "battery initial_soc 0.9 must lie in [0, max_level = 0.8]");
  }
}

// A scripted traverse: flat, uphill, downhill and a stop; energy by hand.
TEST(Consumer, ScriptedTraverseEnergyByHand) {
  ConsumerParams p;
  p.mass_kg = 2800;
  p.gravity_m_s2 = 1.625;
  p.rolling_resistance_fraction = 0.06;
  p.hotel_load_w = 350;
  ValidateConsumerParams(p);
  struct Leg {
    double duration_s, v_h, v_z;
  };
  const Leg legs[] = {{600, 2.0, 0.0}, {300, 1.5, 0.15}, {300, 2.5, -0.2}, {900, 0.0, 0.0}};
  double energy_Wh = 0;
  const double dt = 0.1;
  for (const Leg& leg : legs) {
    for (int k = 0; k < static_cast<int>(std::lround(leg.duration_s / dt)); ++k) {
      ConsumerOutput out;
      StepConsumer(p, {leg.v_h, leg.v_z}, &out);
      energy_Wh += out.power_w * dt / 3600;
    }
  }
  // by hand: W = m g = 4550 N
  //   flat:   0.06 * 4550 * 2.0 = 546 W + 350 = 896 W x 600 s = 149.333 Wh
  //   uphill: 0.06 * 4550 * 1.5 = 409.5 + 4550 * 0.15 = 682.5 + 350 = 1442 W x 300 s = 120.1667 Wh
  //   down:   0.06 * 4550 * 2.5 = 682.5 + 0 + 350 = 1032.5 W x 300 s = 86.0417 Wh
  //   stop:   350 W x 900 s = 87.5 Wh
  const double by_hand = 149.3333333 + 120.1666667 + 86.0416667 + 87.5;
  EXPECT_NEAR(energy_Wh / by_hand, 1.0, 0.001);
}

}  // namespace
}  // namespace selene::vehicle
