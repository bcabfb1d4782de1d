// The mission step (vehicle/mission_step.h) and its pieces against closed
// forms: a kinematic traverse on flat ground and the consumer's energy drawn
// from the battery, the end conditions, a copied state stepped again, the
// hazards of a tilted rover, and the sky at a site.
#include "selene/vehicle/mission_step.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include <gtest/gtest.h>

#include "selene/runtime/check.h"
#include "selene/vehicle/soil_contact.h"
#include "support.h"

#include "selene/runtime/ephemeris.h"
#include "selene/runtime/sim_time.h"

namespace selene::vehicle {
namespace {

constexpr double kDeg = std::numbers::pi / 180;

// Flat ground (no terrain cache), one point 1 km east, 1 m/s; the consumer
// and battery of the power assembly, no panel.
MissionParams FlatTraverse() {
  MissionParams p;
  p.traverse = true;
  p.traverse_params.waypoints = {{1000, 0, 0}};
  p.traverse_params.speed_m_s = 1.0;
  p.power = true;
  p.panel.max_power_w = 0;
  p.consumer.mass_kg = 1000;
  p.consumer.gravity_m_s2 = 1.625;
  p.consumer.rolling_resistance_fraction = 0.05;
  p.consumer.hotel_load_w = 100;
  p.battery.capacity_kWh = 10;
  p.battery.discharge_efficiency = 0.95;
  p.battery.initial_soc = 1.0;
  return p;
}

SimClock TenthSecond() { return SimClock(100'000'000, ParseUtcIso8601("2026-03-27T13:00:00Z")); }

void StepTicks(const MissionModel& m, int64_t from, int64_t to, MissionWorld* w, MissionState* s) {
  for (int64_t tick = from; tick < to; ++tick) {
    MissionOutput out;
    StepMission(m, {tick, {}}, w, s, &out);
  }
}

// 60 s at 1 m/s: 60 m driven; the consumer draws rolling resistance times
// weight times speed plus the hotel load, and the battery gives it at its
// discharge efficiency; one series row per simulated second.
TEST(MissionStep, FlatTraverseDrivesAtItsSpeedAndDrawsTheConsumersEnergy) {
  MissionWorld w;
  MissionState s;
  const MissionModel m = OpenMission(FlatTraverse(), TenthSecond(), 600, &w, &s);
  EXPECT_EQ(w.terrain, nullptr);
  EXPECT_EQ(w.rover, nullptr);
  EXPECT_EQ(m.sample_period_ticks, 10);
  EXPECT_EQ(m.sky_period_ticks, 100);
  StepTicks(m, 0, 600, &w, &s);
  EXPECT_NEAR(s.traverse.distance_m, 60.0, 1e-9);
  EXPECT_NEAR(s.traverse.x, 60.0, 1e-9);
  const double load_w = 0.05 * 1000 * 1.625 * 1.0 + 100;
  const double consumed_Wh = load_w * 60 / 3600;
  EXPECT_NEAR(s.power.consumed_Wh, consumed_Wh, 1e-9);
  EXPECT_NEAR(s.power.generated_Wh, 0.0, 1e-12);
  EXPECT_NEAR(s.power.soc, 1.0 - consumed_Wh / 0.95 / 10'000, 1e-12);
  EXPECT_FALSE(s.power.empty_at_s.has_value());
  EXPECT_EQ(s.ticks_run, 600);
  EXPECT_EQ(s.sky.samples, 6);  // every 10 s
  ASSERT_EQ(s.series.size(), 60u);
  for (size_t k = 0; k < 60; k += 7) {
    // sampled at the end of tick 10 k: 10 k + 1 ticks driven
    EXPECT_NEAR(s.series.t_h[k], static_cast<double>(k) / 3600, 1e-12);
    EXPECT_NEAR(s.series.distance_m[k], 0.1 * static_cast<double>(10 * k + 1), 1e-4);
    EXPECT_NEAR(s.series.speed_m_s[k], 1.0, 1e-6);
    EXPECT_EQ(s.series.los[k], -1);  // comms off
  }
  EXPECT_EQ(s.end, MissionEnd::kNone);
}

// thermal.enabled: a parked rover whose battery (its links cut) starts below
// its heater's threshold. Over an hour the 100 W heater stays on, so the
// consumer draws hotel load + heater, 200 Wh, from the battery, and the
// battery warms by (100 W + its discharge loss 200 W (1/0.95 - 1)) * 1 h / C
// (the loss of each tick heats the next); once the battery is empty the
// heater gets no power.
TEST(MissionStep, HeatersDrawFromTheBatteryThroughTheConsumer) {
  MissionParams p = FlatTraverse();
  p.traverse = false;
  p.thermal = true;
  p.thermal_params.spin.lunations = 20;
  ThermalNodeParams& bat = p.thermal_params.rover.nodes[kBatteryNode];
  bat.initial_K = 260;
  bat.heater_power_W = 100;
  p.thermal_params.rover.nodes[kAvionicsNode].heater_power_W = 0;
  for (int j = 0; j < kThermalNodes; ++j)
    p.thermal_params.rover.conductance_W_K[std::min(j, 0)][std::max(j, 0)] = 0;  // the battery's links
  {
    MissionWorld w;
    MissionState s;
    const MissionModel m = OpenMission(p, TenthSecond(), 36000, &w, &s);
    StepTicks(m, 0, 36000, &w, &s);
    EXPECT_NEAR(s.thermal.rover.heater_energy_J / 3600, 100.0, 1e-9);
    EXPECT_NEAR(s.power.consumed_Wh, 200.0, 1e-9);
    EXPECT_NEAR(s.power.soc, 1.0 - 200.0 / 0.95 / 10'000, 1e-9);
    const double t = s.thermal.rover.T_K[kBatteryNode];
    EXPECT_NEAR(t, 260.0 + (100.0 * 3600 + 200.0 * (1 / 0.95 - 1) * 3599.9) / bat.capacity_J_K, 1e-6);
    EXPECT_NEAR(s.series.battery_K.back(), t, 0.01);
    EXPECT_EQ(s.series.heater_W.back(), 100.0f);
    EXPECT_GT(s.thermal_now.ground.surface_temperature_K, 0.0);
    EXPECT_FALSE(s.battery_cold_at_s.has_value());
  }
  p.battery.capacity_kWh = 0.05;  // 50 Wh: empty after ~14 min of 200 W
  MissionWorld w;
  MissionState s;
  const MissionModel m = OpenMission(p, TenthSecond(), 36000, &w, &s);
  StepTicks(m, 0, 36000, &w, &s);
  ASSERT_TRUE(s.power.empty_at_s.has_value());
  EXPECT_NEAR(*s.power.empty_at_s, 50 * 0.95 / 200 * 3600, 1.0);
  EXPECT_EQ(s.thermal_now.rover.heater_power_W, 0.0);
  EXPECT_NEAR(s.thermal.rover.heater_energy_J, 100 * (*s.power.empty_at_s), 100 * 0.2);
}

// traverse.stop_after_m ends the mission on the tick the distance is
// driven; traverse.end_when_complete when the last point is reached.
TEST(MissionStep, EndsAfterTheDistanceOrWhenTheTraverseIsComplete) {
  MissionParams p = FlatTraverse();
  p.stop_after_m = 25;
  MissionWorld w;
  MissionState s;
  const MissionModel m = OpenMission(p, TenthSecond(), 600, &w, &s);
  int64_t ended = -1;
  for (int64_t tick = 0; tick < 600 && ended < 0; ++tick) {
    MissionOutput out;
    StepMission(m, {tick, {}}, &w, &s, &out);
    if (s.end != MissionEnd::kNone) ended = tick;
  }
  EXPECT_NEAR(static_cast<double>(ended), 249, 1);  // 250 ticks of 0.1 m, give or take rounding
  EXPECT_EQ(s.end, MissionEnd::kStopAfterDistance);
  EXPECT_EQ(MissionEndName(s.end), "stop_after_m");

  p = FlatTraverse();
  p.traverse_params.waypoints = {{10, 0, 0}};
  p.traverse_params.capture_radius_m = 1;
  p.end_when_complete = true;
  MissionWorld w2;
  MissionState s2;
  const MissionModel m2 = OpenMission(p, TenthSecond(), 600, &w2, &s2);
  StepTicks(m2, 0, 100, &w2, &s2);  // 9 m: within the capture radius at the last tick
  EXPECT_EQ(s2.end, MissionEnd::kTraverseComplete);
  EXPECT_EQ(MissionEndName(s2.end), "traverse_complete");
  EXPECT_EQ(s2.traverse.reached, 1);
  EXPECT_EQ(MissionEndName(MissionEnd::kNone), "");
}

// The state is plain data: a copy stepped on gives the same bits as the
// original stepped on (flat ground: the world holds no objects).
TEST(MissionStep, ACopiedStateSteppedAgainGivesTheSameBits) {
  MissionWorld w;
  MissionState s;
  const MissionModel m = OpenMission(FlatTraverse(), TenthSecond(), 2000, &w, &s);
  StepTicks(m, 0, 700, &w, &s);
  MissionState copy = s;
  StepTicks(m, 700, 1500, &w, &s);
  StepTicks(m, 700, 1500, &w, &copy);
  EXPECT_EQ(copy.traverse.x, s.traverse.x);
  EXPECT_EQ(copy.traverse.distance_m, s.traverse.distance_m);
  EXPECT_EQ(copy.power.consumed_Wh, s.power.consumed_Wh);
  EXPECT_EQ(copy.power.battery.energy_Wh, s.power.battery.energy_Wh);
  EXPECT_EQ(copy.sky.samples, s.sky.samples);
  EXPECT_EQ(copy.series.size(), 150u);
  EXPECT_EQ(copy.series.distance_m, s.series.distance_m);
  EXPECT_EQ(copy.series.soc, s.series.soc);
}

// A rover with a 2 m track, a 3 m wheelbase and its centre of mass 1 m up
// tips at atan(1) in roll and atan(1.5) in pitch; on a plane rising 10 deg
// to the east the grade is all along the heading driving east, all across
// it driving north (the left side, west, lower: negative).
// soil.multipass: the LER driving 10 s east on flat lunar soil leaves its
// ruts in the world's layer, under its left and right wheels and not
// between them; without the key there is no layer.
TEST(MissionStep, MultipassRoverLeavesItsRutsInTheWorldsLayer) {
  MissionParams p = FlatTraverse();
  p.power = false;
  p.multibody = true;
  p.rover_vehicle_file = selene_test::SourceDir() + "/vehicle/models/ler.yaml";
  p.soil_classes = terrain::LoadSoilClasses(ReferenceSoilSets());
  p.soil_class = "lunar_classic";
  {
    MissionWorld w;
    MissionState s;
    OpenMission(p, TenthSecond(), 100, &w, &s);
    EXPECT_EQ(w.deformation, nullptr);
  }
  p.soil_multipass = true;
  MissionWorld w;
  MissionState s;
  const MissionModel m = OpenMission(p, TenthSecond(), 100, &w, &s);
  ASSERT_NE(w.deformation, nullptr);
  StepTicks(m, 0, 100, &w, &s);
  const Eigen::Vector3d at = w.rover->state().position;
  EXPECT_GT(at.x(), 3.0);
  const double half_track = 0.5 * LoadVehicle(p.rover_vehicle_file).track_m, behind = at.x() - 2.5;
  const float left = w.deformation->At(behind, at.y() + half_track).rut_depth_m;
  const float right = w.deformation->At(behind, at.y() - half_track).rut_depth_m;
  std::printf("ruts 2.5 m behind the centre: left %.1f mm, right %.1f mm\n", 1e3 * left, 1e3 * right);
  EXPECT_GT(left, 0.02f);
  EXPECT_GT(right, 0.02f);
  EXPECT_EQ(w.deformation->At(behind, at.y()).rut_depth_m, 0.0f);
  // 1 cm cells in 1 MB cannot hold the rover's ruts at once: refused, naming the keys
  p.soil_multipass_cell_m = 0.01;
  p.soil_multipass_budget_mb = 1;
  MissionWorld small;
  MissionState small_state;
  try {
    OpenMission(p, TenthSecond(), 100, &small, &small_state);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("'soil.multipass_budget_mb'"), std::string::npos) << e.what();
  }
}

TEST(Hazards, TipMarginStallAndSlopeAgainstClosedForms) {
  VehicleDescription v;
  v.track_m = 2;
  v.wheelbase_m = 3;
  v.cg_height_m = 1;
  v.max_slope_rad = 5 * kDeg;
  const HazardParams p = HazardParamsFor(v);
  EXPECT_NEAR(p.roll_tip_rad, std::numbers::pi / 4, 1e-12);
  EXPECT_NEAR(p.pitch_tip_rad, std::atan(1.5), 1e-12);
  const double a = 10 * kDeg;
  const Eigen::Vector3d n(-std::sin(a), 0, std::cos(a));
  RoverState st;
  st.wheels = 6;
  st.roll = 0.2;
  st.pitch = 0.1;
  st.velocity = {0.1, 0, 0};  // under a fifth of 1 m/s: a stall
  st.slip = {0.1, -0.1, 0.2, 0, 0, 0};
  st.sinkage = {0.01, 0.03, 0.02, 0, 0, 0};
  HazardState s;
  HazardInput in{&st, 1.0, 0.1, 0.0, n};
  for (int k = 0; k < 3; ++k) {
    in.t_s = 0.1 * (k + 1);
    StepHazards(p, in, &s);
  }
  EXPECT_NEAR(s.tip_margin_min_deg, 45 - 0.2 / kDeg, 1e-9);
  EXPECT_NEAR(s.stall_longest_s, 0.3, 1e-12);
  EXPECT_NEAR(s.slope_max_rad, a, 1e-12);
  EXPECT_NEAR(s.slope_max_along_rad, a, 1e-12);
  EXPECT_NEAR(s.slope_max_across_rad, 0, 1e-12);
  EXPECT_NEAR(s.slope_max_at_s, 0.1, 1e-12);
  ASSERT_TRUE(s.slope_over_from_s.has_value());
  EXPECT_NEAR(*s.slope_over_from_s, 0.1, 1e-12);
  EXPECT_NEAR(s.slope_over_s, 0.3, 1e-12);
  EXPECT_NEAR(s.sinkage_max_m, 0.03, 1e-15);
  EXPECT_NEAR(s.slip_now, 0.4 / 6, 1e-15);
  EXPECT_EQ(s.slip_samples, 3);
  // moving again ends the stall; heading north on a steeper plane
  st.velocity = {0, 1.0, 0};
  st.yaw = std::numbers::pi / 2;
  const double b = 12 * kDeg;
  in.ground_normal = Eigen::Vector3d(-std::sin(b), 0, std::cos(b));
  in.t_s = 0.4;
  StepHazards(p, in, &s);
  EXPECT_EQ(s.stall_run_s, 0);
  EXPECT_NEAR(s.stall_longest_s, 0.3, 1e-12);
  EXPECT_NEAR(s.slope_max_along_rad, 0, 1e-12);
  EXPECT_NEAR(s.slope_max_across_rad, -b, 1e-12);
  EXPECT_NEAR(s.slope_max_at_s, 0.4, 1e-12);
  // off the terrain the slope is not judged
  in.ground_normal.reset();
  StepHazards(p, in, &s);
  EXPECT_NEAR(s.slope_over_s, 0.4, 1e-12);
}

// At a site without terrain the Sun lights the panel whenever it is above
// the horizon, at the elevation the ephemeris gives, save in the total lunar
// eclipse of 3 March 2026 (totality 11:04 .. 12:03 UTC, NASA's eclipse
// catalogue): at 12:00 the Earth hides the Sun from the near side.
TEST(Sky, AtASiteWithoutTerrainTheSunIsVisibleAboveTheHorizonOutsideEclipses) {
  SkyParams p;
  p.site_lat_deg = -20;
  p.site_lon_deg = 30;
  SkyState s;
  int lit = 0;
  for (int h = 0; h < 24 * 30; h += 12) {
    const int64_t t = ParseUtcIso8601("2026-03-01T00:00:00Z") + int64_t{h} * 3600 * 1'000'000'000;
    SkyInput in;
    in.tai_ns = t;
    StepSky(p, in, &s);
    const Horizontal sun = SiteHorizontal(ComputeMoonEphemeris(t).sun_km, -20, 30, 0);
    EXPECT_NEAR(std::asin(s.sun_enu[2]) / kDeg, sun.elevation_deg, 1e-6) << h;
    const bool eclipse = h == 2 * 24 + 12;
    EXPECT_EQ(s.sun_visible > 0, sun.elevation_deg > 0 && !eclipse) << h;
    if (s.sun_visible > 0) {
      EXPECT_NEAR(s.sun_visible, 1.0, 1e-12) << h;
    }
    if (eclipse) {
      EXPECT_GT(sun.elevation_deg, 0);  // the Sun is up at the site
    }
    lit += s.sun_visible > 0;
  }
  EXPECT_EQ(s.samples, 60);
  EXPECT_EQ(s.sun_visible_samples, lit);
  EXPECT_GT(lit, 20);  // about half a synodic month of sunlight
  EXPECT_LT(lit, 40);
}

}  // namespace
}  // namespace selene::vehicle
