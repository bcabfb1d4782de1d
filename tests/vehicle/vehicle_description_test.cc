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

std::string Ler() {
  std::ifstream in(kModels / "ler.yaml");
  return std::string((std::istreambuf_iterator<char>(in)), {});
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
  for (const char* f : {"ler.yaml", "upr.yaml"}) {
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
            "v.yaml:9: key 'templates.suspension': unknown suspension template 'macpherson'; known: double_wishbone");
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

}  // namespace
}  // namespace selene::vehicle
