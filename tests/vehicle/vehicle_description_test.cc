#include "selene/vehicle/vehicle_description.h"

#include <filesystem>
#include <fstream>
#include <numbers>
#include <regex>

#include <gtest/gtest.h>

#include "selene/runtime/check.h"
#include "support.h"

namespace selene::vehicle {
namespace {

namespace fs = std::filesystem;
const fs::path kModels = fs::path(selene_test::SourceDir()) / "vehicle/models";

std::string ErrorOf(const std::string& yaml) {
  const fs::path dir = selene_test::TempDir("vehicle_file");
  const fs::path p = dir / "v.yaml";
  std::ofstream(p) << yaml;
  try {
    LoadVehicle(p);
  } catch (const Error& e) {
    std::string m = e.what();
    return m.substr(m.find("v.yaml"));
  }
  return "no error";
}

std::string Model(const char* file) {
  std::ifstream in(kModels / file);
  return std::string((std::istreambuf_iterator<char>(in)), {});
}

std::string Ler() { return Model("ler.yaml"); }

// `text` with its one occurrence of `from` replaced by `to`.
std::string Replaced(std::string text, const std::string& from, const std::string& to) {
  const size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  EXPECT_EQ(text.find(from, at + 1), std::string::npos) << from;
  return at == std::string::npos ? text : text.replace(at, from.size(), to);
}

TEST(VehicleFiles, LerAndUprLoad) {
  const VehicleDescription ler = LoadVehicle(kModels / "ler.yaml");
  const VehicleDescription upr = LoadVehicle(kModels / "upr.yaml");
  EXPECT_EQ(ler.name, "ler");
  EXPECT_NEAR(ler.total_mass_kg(), 3000.0, 1.0);  // the public LER figure
  EXPECT_NEAR(ler.max_speed_m_s * 3.6, 10.0, 0.01);
  EXPECT_EQ(upr.cabin_mass_kg, 0.0);
  // the UPR is the LER without its cabin
  EXPECT_DOUBLE_EQ(ler.total_mass_kg() - upr.total_mass_kg(), ler.cabin_mass_kg);
  EXPECT_DOUBLE_EQ(ler.wheelbase_m, upr.wheelbase_m);
  EXPECT_EQ(ler.suspension_template, "double_wishbone");
  EXPECT_NEAR(ler.max_slope_rad, 20 * std::numbers::pi / 180, 1e-12);
  EXPECT_NEAR(upr.max_slope_rad, 20 * std::numbers::pi / 180, 1e-12);
}

// Every number in a shipped vehicle file says whether it is sourced or assumed.
TEST(VehicleFiles, EveryNumberIsMarkedSourcedOrAssumed) {
  for (const char* f : {"ler.yaml", "upr.yaml", "lrv.yaml", "seed001_rocker_bogie.yaml"}) {
    std::ifstream in(kModels / f);
    std::string line;
    const std::regex number(R"(^\s+\w+:\s+-?[0-9.]+(e-?[0-9]+)?\b)");
    for (int n = 1; std::getline(in, line); ++n) {
      if (std::regex_search(line, number)) {
        EXPECT_TRUE(line.find("[sourced") != std::string::npos || line.find("[assumed]") != std::string::npos)
            << f << ":" << n << ": " << line;
      }
    }
  }
}

TEST(VehicleFiles, BadFilesGiveClearErrors) {
  const std::string ler = Ler();
  EXPECT_EQ(ErrorOf(std::regex_replace(ler, std::regex("name: ler\n"), "")),
            "v.yaml: key 'name' is missing; a vehicle file must name its vehicle");
  EXPECT_EQ(ErrorOf(std::regex_replace(ler, std::regex("  mass_kg: 1300 "), "  mass_kg: -5 ")),
            "v.yaml:13:3: key 'chassis.mass_kg': value -5 is out of range: expected 1 <= chassis.mass_kg <= 100000 kg");
  EXPECT_EQ(ErrorOf(std::regex_replace(ler, std::regex("  lower_link_m: 0.70 "), "  lower_link_m: 1.50 ")),
            "v.yaml: the suspension four-bar cannot close: its longest link (1.5 m) is not shorter than the other "
            "three together (1.35 m) (keys suspension.ground_link_m, lower_link_m, upright_m, upper_link_m)");
  EXPECT_EQ(ErrorOf(std::regex_replace(ler, std::regex("suspension: double_wishbone"), "suspension: macpherson")),
            "v.yaml:9: key 'templates.suspension': unknown suspension template 'macpherson'; known: double_wishbone, rocker_bogie");
  EXPECT_EQ(ErrorOf(std::regex_replace(ler, std::regex("  wheel_radius_m:"), "  wheel_radius:")),
            "v.yaml:27:3: unknown key 'geometry.wheel_radius'; did you mean 'geometry.wheel_radius_m'?");
  EXPECT_EQ(ErrorOf(std::regex_replace(ler, std::regex("  width_m: 2.2 "), "  width_m: 2.8 ")),
            "v.yaml:19: key 'chassis.width_m': a collision box 2.8 m wide does not fit between wheels 0.3 m wide on a 2.8 m track");
  EXPECT_EQ(ErrorOf(std::regex_replace(ler, std::regex("  belly_clearance_m: 0.5 "), "  belly_clearance_m: 1.4 ")),
            "v.yaml:21: key 'chassis.belly_clearance_m': the centre of mass (1.3 m up) must lie inside the collision box (1.4 .. 3.9 m up)");
  // the slope limit: a number of degrees in range, and below the layout's
  // static tip-over angle (the LER's: atan(1.4 / 1.3) = 47.1 deg sideways)
  EXPECT_EQ(ErrorOf(std::regex_replace(ler, std::regex("  max_slope_deg: 20 "), "  max_slope_deg: -5 ")),
            "v.yaml:70:3: key 'limits.max_slope_deg': value -5 is out of range: expected 1 <= limits.max_slope_deg <= 60 deg");
  EXPECT_EQ(ErrorOf(std::regex_replace(ler, std::regex("  max_slope_deg: 20 "), "  max_slope_deg: steep ")),
            "v.yaml:70:3: key 'limits.max_slope_deg': expected a number (deg), got 'steep'");
  EXPECT_EQ(ErrorOf(std::regex_replace(ler, std::regex("  max_slope_deg: 20 "), "  max_slope_deg: 50 ")),
            "v.yaml:70: key 'limits.max_slope_deg': 50 deg is not below the static tip-over angle of the wheel layout, "
            "47.1 deg (sideways: atan of half the track over the centre of mass height)");
  // a short wheelbase tips lengthwise first: atan(1.0 / 1.3) = 37.6 deg
  EXPECT_EQ(ErrorOf(std::regex_replace(std::regex_replace(ler, std::regex("  wheelbase_m: 3.4 "), "  wheelbase_m: 2.0 "),
                                       std::regex("  max_slope_deg: 20 "), "  max_slope_deg: 40 ")),
            "v.yaml:70: key 'limits.max_slope_deg': 40 deg is not below the static tip-over angle of the wheel layout, "
            "37.6 deg (lengthwise: atan of half the wheelbase over the centre of mass height)");
}

TEST(VehicleFiles, LrvAndRockerBogieLoad) {
  const VehicleDescription lrv = LoadVehicle(kModels / "lrv.yaml");
  EXPECT_EQ(lrv.wheel_count(), 4);
  EXPECT_NEAR(lrv.total_mass_kg(), 700.0, 1.0);  // loaded [sourced]
  EXPECT_NEAR(lrv.total_mass_kg() - lrv.cabin_mass_kg, 210.0, 1.0);  // empty [sourced]
  EXPECT_EQ(lrv.steering, SteeringKind::kDoubleAckermann);
  EXPECT_EQ(lrv.steered_count(), 4);
  EXPECT_EQ(lrv.drive_motor.winding, DcMotorWinding::kSeries);
  EXPECT_DOUBLE_EQ(lrv.wheels[0].x_m, 0.5 * 2.29);
  EXPECT_DOUBLE_EQ(lrv.wheels[3].x_m, -0.5 * 2.29);
  EXPECT_DOUBLE_EQ(lrv.wheels[3].y_m, -0.5 * 1.83);
  // the rated point the motor was fitted to: 0.25 hp at 10,000 rpm from 36 V
  const double w = 10000 * 2 * std::numbers::pi / 60;
  const DcMotorParams& m = lrv.drive_motor;
  const double i = 36 / (m.resistance_ohm + m.field_inductance * w);
  EXPECT_NEAR(m.field_inductance * i * i * w, 0.25 * 745.7, 5.0);

  const VehicleDescription rb = LoadVehicle(kModels / "seed001_rocker_bogie.yaml");
  EXPECT_EQ(rb.wheel_count(), 6);
  EXPECT_EQ(rb.suspension, SuspensionKind::kRockerBogie);
  EXPECT_NEAR(rb.total_mass_kg(), 140.0, 0.5);  // Yutu-2 [sourced]
  // the four corner wheels steer, the middle pair does not
  for (int k = 0; k < 6; ++k) EXPECT_EQ(rb.wheels[k].steered, k < 2 || k >= 4) << k;
}

TEST(VehicleFiles, TemplateKeysMissingOrContradictingNameTheKey) {
  const std::string rb = Model("seed001_rocker_bogie.yaml");
  // a rocker-bogie has no springs
  EXPECT_EQ(ErrorOf(Replaced(rb, "  bogie_travel_deg: 45 ", "  spring_stiffness_N_m: 5000\n  bogie_travel_deg: 45 ")),
            "v.yaml:46: key 'suspension.spring_stiffness_N_m': a rocker_bogie suspension has no springs, dampers, "
            "four-bars or ride height to command (its rockers, bogies and differential are passive links)");
  // its pivots must be given
  EXPECT_EQ(ErrorOf(Replaced(rb, "  bogie_pivot_x_m: -0.25       # [assumed]\n", "")),
            "v.yaml: key 'suspension.bogie_pivot_x_m': the key is missing; a rocker_bogie suspension needs its pivots "
            "and its differential");
  // a differential whose bars cannot close
  EXPECT_EQ(ErrorOf(Replaced(rb, "  link_m: 0.15 ", "  link_m: 0.95 ")),
            "v.yaml:49: key 'differential.link_m': the differential cannot close: its longest bar (0.95 m) is not "
            "shorter than the other three together (0.8 m) (keys differential.pivot_distance_m, lever_m, link_m, "
            "bar_half_length_m)");
  // the bogie's pivot outside its wheels
  EXPECT_EQ(ErrorOf(Replaced(rb, "  bogie_pivot_x_m: -0.25 ", "  bogie_pivot_x_m: 0.25 ")),
            "v.yaml:41: key 'suspension.bogie_pivot_x_m': the bogie pivot at x = 0.25 m must lie between the rear "
            "(-0.5 m) and middle (0 m) axles");
  // a rocker-bogie of two axles
  EXPECT_EQ(ErrorOf(Replaced(rb, "  axles: 3 ", "  axles: 2 ")),
            "v.yaml:29: key 'geometry.axles': a rocker_bogie has three axles (the rocker's front wheel, the bogie's "
            "two), not 2");
  // a steering template that steers no wheel
  EXPECT_EQ(ErrorOf(Replaced(rb, "  steered_axles: front, rear ", "  steered_axles: none ")),
            "v.yaml:53: key 'steering.steered_axles': templates.steering: corner_revolute steers no wheel with "
            "steered_axles 'none' (templates.steering: skid steers none)");
  EXPECT_EQ(ErrorOf(Replaced(rb, "  steered_axles: front, rear ", "  steered_axles: front, back ")),
            "v.yaml:53: key 'steering.steered_axles': no axle 'back' on a 3-axle vehicle; known: all, none, front, "
            "middle, rear");
  // skid steering with steered axles
  EXPECT_EQ(ErrorOf(Replaced(rb, "  steering: corner_revolute ", "  steering: skid ")),
            "v.yaml:53: key 'steering.steered_axles': templates.steering: skid steers no wheel; name corner_revolute "
            "or double_ackermann to steer 'front, rear'");
  // a double wishbone given a rocker's pivot
  EXPECT_EQ(ErrorOf(Replaced(Ler(), "  ride_height_nominal_m: 0.55 ", "  rocker_pivot_x_m: 0.3\n  ride_height_nominal_m: 0.55 ")),
            "v.yaml:40: key 'suspension.rocker_pivot_x_m': a double_wishbone suspension has no rockers, bogies or "
            "differential (templates.suspension: rocker_bogie has)");
  // a series-wound motor's torque is no constant
  const std::string lrv = Model("lrv.yaml");
  EXPECT_EQ(ErrorOf(Replaced(lrv, "  resistance_ohm: 1.1 ", "  torque_constant_N_m_A: 0.05\n  resistance_ohm: 1.1 ")),
            "v.yaml:60: key 'drive_motor.torque_constant_N_m_A': a series-wound motor's torque and EMF follow its "
            "current (field_inductance_H), not constants");
  EXPECT_EQ(ErrorOf(Replaced(lrv, "  field_inductance_H: 0.00415 ", "  # none ")),
            "v.yaml: key 'drive_motor.field_inductance_H': the key is missing; a series-wound motor needs its field "
            "inductance");
  // an Ackermann linkage past a quarter turn
  EXPECT_EQ(ErrorOf(Replaced(lrv, "  max_angle_deg: 27.7 ", "  max_angle_deg: 95 ")),
            "v.yaml:49: key 'steering.max_angle_deg': an Ackermann linkage steers below 90 deg each way, not 95 deg");
}

}  // namespace
}  // namespace selene::vehicle
