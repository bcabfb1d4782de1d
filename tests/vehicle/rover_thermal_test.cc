// The lumped-node rover model against closed forms: a flat plate's
// radiative equilibrium under a given Sun angle (with and without the
// ground's infrared and reflected light), a conductive link's steady state,
// a thermostat's duty cycle, and heater energy drawn through the battery.
#include "selene/vehicle/rover_thermal.h"

#include <cmath>
#include <cstdio>
#include <numbers>

#include <gtest/gtest.h>

#include "selene/runtime/check.h"
#include "selene/vehicle/power.h"

namespace selene::vehicle {
namespace rover_thermal_test {  // named: the sanitizer presets compile test files together

constexpr double kPi = std::numbers::pi;
constexpr double kSigma = 5.670374419e-8;
constexpr double kDeg = kPi / 180;

// Every node isolated, without faces, heaters or dissipation: only the
// structure gets the one face under test.
RoverThermalParams Plate(Vec3 normal, double absorptivity, double emissivity) {
  RoverThermalParams p;
  for (auto& n : p.nodes) n = ThermalNodeParams{};
  p.nodes[kStructureNode].capacity_J_K = 2000;  // 1 m^2 of 1 mm aluminium ~ 2.4 kJ/K
  p.nodes[kStructureNode].faces[0].normal_body = normal;
  p.nodes[kStructureNode].faces[0].area_m2 = 1.0;
  p.nodes[kStructureNode].faces[0].absorptivity = absorptivity;
  p.nodes[kStructureNode].faces[0].emissivity = emissivity;
  p.nodes[kStructureNode].initial_K = 200;
  ValidateRoverThermalParams(p);
  return p;
}

double RunToSteady(const RoverThermalParams& p, const RoverThermalInput& base, RoverThermalState* s) {
  RoverThermalOutput out;
  RoverThermalInput in = base;
  in.dt_s = 10;
  for (int k = 0; k < 20000; ++k) StepRoverThermal(p, in, s, &out);  // ~55 h: many time constants
  return out.T_K[kStructureNode];
}

// An insulated plate facing up under the Sun at elevation e (incidence
// 90 - e): T = (a S cos(i) / (eps sigma))^(1/4); a face looking up sees no
// ground, so the ground's temperature must not matter.
TEST(RoverThermal, FlatPlateReachesRadiativeEquilibrium) {
  for (double elev_deg : {90.0, 30.0, 5.0}) {
    const RoverThermalParams p = Plate({0, 0, 1}, 0.6, 0.8);
    RoverThermalState s = InitialRoverThermalState(p);
    RoverThermalInput in;
    in.sun_dir_body = {std::cos(elev_deg * kDeg), 0, std::sin(elev_deg * kDeg)};
    in.solar_W_m2 = 1361;
    in.sun_visible = 1;
    in.ground_temperature_K = 390;
    const double t = RunToSteady(p, in, &s);
    const double closed = std::pow(0.6 * 1361 * std::sin(elev_deg * kDeg) / (0.8 * kSigma), 0.25);
    std::printf("plate up, Sun at %.0f deg: %.3f K, closed form %.3f K\n", elev_deg, t, closed);
    EXPECT_NEAR(t, closed, 1e-3 * closed) << elev_deg;
  }
}

// A vertical plate facing the Sun's azimuth sees half ground, half sky:
// eps sigma T^4 = a S cos(e) + a F R_g + eps F eps_g sigma T_g^4, F = 1/2.
TEST(RoverThermal, VerticalPlateAddsTheGroundsInfraredAndReflection) {
  const RoverThermalParams p = Plate({1, 0, 0}, 0.3, 0.85);
  RoverThermalState s = InitialRoverThermalState(p);
  RoverThermalInput in;
  const double e = 20 * kDeg, tg = 330, reflected = 0.15 * 1361 * std::sin(e);
  in.sun_dir_body = {std::cos(e), 0, std::sin(e)};
  in.solar_W_m2 = 1361;
  in.sun_visible = 1;
  in.ground_temperature_K = tg;
  in.ground_reflected_W_m2 = reflected;
  const double t = RunToSteady(p, in, &s);
  const double closed = std::pow(
      (0.3 * 1361 * std::cos(e) + 0.3 * 0.5 * reflected + 0.85 * 0.5 * 0.95 * kSigma * std::pow(tg, 4)) / (0.85 * kSigma),
      0.25);
  std::printf("vertical plate: %.3f K, closed form %.3f K\n", t, closed);
  EXPECT_NEAR(t, closed, 1e-3 * closed);
  // in the shade, only the ground: T = (F eps_g)^(1/4) T_g
  in.sun_visible = 0;
  in.ground_reflected_W_m2 = 0;
  const double shade = RunToSteady(p, in, &s);
  EXPECT_NEAR(shade, std::pow(0.5 * 0.95, 0.25) * tg, 1e-3 * tg);
}

// A dissipating node linked to a radiating plate: at steady state
// P = G (T_a - T_r) = eps sigma A T_r^4 (the plate in the dark).
TEST(RoverThermal, ConductiveLinkCarriesTheDissipation) {
  RoverThermalParams p = Plate({0, 0, 1}, 0.1, 0.8);
  p.nodes[kAvionicsNode].dissipation_W = 150;
  p.nodes[kAvionicsNode].capacity_J_K = 3e4;
  p.conductance_W_K[kAvionicsNode][kStructureNode] = 4;
  ValidateRoverThermalParams(p);
  RoverThermalState s = InitialRoverThermalState(p);
  RoverThermalInput in;
  in.sun_visible = 0;
  const double tr = RunToSteady(p, in, &s);
  EXPECT_NEAR(tr, std::pow(150 / (0.8 * kSigma), 0.25), 0.01);
  EXPECT_NEAR(s.T_K[kAvionicsNode], tr + 150 / 4.0, 0.01);
}

// A battery node losing heat through G to a cold, massive environment: the
// thermostat holds it inside its band and, averaged over whole cycles, the
// heater supplies G (T_mean - T_env); the energy it draws, fed to the power
// model as load, is what the battery delivers.
TEST(RoverThermal, HeaterHoldsTheBandAndItsEnergyComesFromTheBattery) {
  RoverThermalParams p = Plate({0, 0, 1}, 0.0, 0.0);
  p.nodes[kStructureNode].capacity_J_K = 1e13;  // the environment, held at 150 K
  p.nodes[kStructureNode].initial_K = 150;
  ThermalNodeParams& bat = p.nodes[kBatteryNode];
  bat.capacity_J_K = 1.3e5;
  bat.initial_K = 275;
  bat.heater_power_W = 100;
  bat.heater_on_below_K = 268.15;
  bat.heater_off_above_K = 273.15;
  bat.min_K = 253.15;
  p.conductance_W_K[kBatteryNode][kStructureNode] = 0.4;
  ValidateRoverThermalParams(p);
  RoverThermalState s = InitialRoverThermalState(p);
  BatteryParams bp;
  bp.capacity_kWh = 20;
  bp.initial_soc = 1.0;
  bp.discharge_efficiency = 1.0;
  BatteryState bs = InitialBatteryState(bp);
  const double dt = 10;
  // accumulated from the first switch-on after a day to the last one: whole cycles
  double heater_J = 0, t_int = 0, t_min = 1e9, t_max = 0, n_int = 0;
  double heater_J_at = 0, t_int_at = 0, n_at = 0, heater_J_first = -1, t_int_first = 0, n_first = 0;
  int switches = 0;
  bool was_on = false;
  for (int k = 0; k < 6 * 8640; ++k) {  // six days
    RoverThermalInput in;
    in.dt_s = dt;
    in.heater_power_available = !bs.empty;
    RoverThermalOutput out;
    StepRoverThermal(p, in, &s, &out);
    BatteryInput bi;
    bi.consumed_w = out.heater_power_W;
    bi.dt_s = dt;
    BatteryOutput bo;
    StepBattery(bp, bi, &bs, &bo);
    const bool past_day = k * dt > 86400;
    if (past_day && s.heater_on[kBatteryNode] && !was_on) {  // a cycle starts with this step
      if (heater_J_first < 0) {
        heater_J_first = heater_J;
        t_int_first = t_int;
        n_first = n_int;
      }
      heater_J_at = heater_J;
      t_int_at = t_int;
      n_at = n_int;
    }
    heater_J += out.heater_power_W * dt;
    t_int += out.T_K[kBatteryNode];
    n_int += 1;
    if (past_day) {
      t_min = std::min(t_min, out.T_K[kBatteryNode]);
      t_max = std::max(t_max, out.T_K[kBatteryNode]);
      if (s.heater_on[kBatteryNode] != was_on) ++switches;
    }
    was_on = s.heater_on[kBatteryNode];
  }
  EXPECT_GT(switches, 10);  // it cycles
  EXPECT_GT(t_min, 268.15 - 0.2);
  EXPECT_LT(t_max, 273.15 + 0.2);
  ASSERT_GT(n_at, n_first);
  const double mean_w = (heater_J_at - heater_J_first) / ((n_at - n_first) * dt);
  const double t_mean = (t_int_at - t_int_first) / (n_at - n_first);
  std::printf("heater over whole cycles: mean %.3f W, G (T_mean - T_env) %.3f W, band %.2f..%.2f K\n", mean_w,
              0.4 * (t_mean - 150), t_min, t_max);
  EXPECT_NEAR(mean_w, 0.4 * (t_mean - 150), 0.005 * mean_w);
  // every joule of heat came out of the battery (discharge efficiency 1)
  EXPECT_NEAR(bs.delivered_Wh * 3600, s.heater_energy_J, 1e-6 * s.heater_energy_J);
  EXPECT_GT(s.heater_energy_J, 0);
  EXPECT_EQ(s.below_min_s[kBatteryNode], 0.0);
}

// Without power the heater stays off and the battery falls past its limit,
// which the state counts.
TEST(RoverThermal, UnpoweredHeaterLetsTheBatteryFreeze) {
  RoverThermalParams p = DefaultRoverThermalParams();
  ValidateRoverThermalParams(p);
  RoverThermalState s = InitialRoverThermalState(p);
  RoverThermalOutput out;
  for (auto& n : p.nodes) n.dissipation_W = 0;  // everything off, lunar night
  for (int k = 0; k < 14 * 24 * 60; ++k) {
    RoverThermalInput in;
    in.dt_s = 60;
    in.sun_visible = 0;
    in.ground_temperature_K = 100;
    in.heater_power_available = false;
    StepRoverThermal(p, in, &s, &out);
  }
  EXPECT_EQ(out.heater_power_W, 0.0);
  EXPECT_TRUE(out.below_min[kBatteryNode]);
  EXPECT_GT(s.below_min_s[kBatteryNode], 0.0);
  EXPECT_LT(s.min_seen_K[kBatteryNode], p.nodes[kBatteryNode].min_K);
  EXPECT_EQ(s.nonfinite_steps, 0);
}

// Earthshine at full Earth from the mean distance: the Lambert sphere's
// p S (R/d)^2 with p = 2/3 * 0.30, and sigma 255^4 (R/d)^2.
TEST(RoverThermal, EarthshineIsSmall) {
  const Earthshine e = ComputeEarthshine(384400, 0.0, 1361);
  const double r2 = std::pow(6371.0 / 384400, 2);
  EXPECT_NEAR(e.reflected_W_m2, 1361 * 0.2 * r2, 1e-9);
  EXPECT_NEAR(e.infrared_W_m2, kSigma * std::pow(255.0, 4) * r2, 1e-9);
  EXPECT_LT(e.reflected_W_m2 + e.infrared_W_m2, 0.2);
  EXPECT_NEAR(ComputeEarthshine(384400, kPi, 1361).reflected_W_m2, 0.0, 1e-12);  // new Earth
}

TEST(RoverThermal, BadParamsNameTheNode) {
  RoverThermalParams p = DefaultRoverThermalParams();
  p.nodes[kAvionicsNode].heater_off_above_K = 100;
  try {
    ValidateRoverThermalParams(p);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("avionics"), std::string::npos) << e.what();
  }
}

}  // namespace rover_thermal_test
}  // namespace selene::vehicle
