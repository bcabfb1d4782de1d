// Vehicle files (vehicle/models/*.yaml): the data of a rover, checked once
// at load. A vehicle names its templates -- C++ subsystem models found
// through a registry -- and gives their parameters (Chrono::Vehicle's
// "templates in C++, vehicles as data").
//
// Body frame: x forward, y left, z up; the origin on the ground under the
// chassis centre at nominal ride height. The six wheels stand in three
// axles (front, middle, rear) at x = +wheelbase/2, 0, -wheelbase/2 and
// y = +-track/2. Suspension (seed 000 section III): a planar four-bar in the
// y-z plane per wheel -- the chassis between the two pivots, the lower
// link, the upright and the upper link, pin joints along x -- with a
// spring-damper from the upper link to an adjustable chassis mount.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "selene/runtime/config.h"
#include "selene/vehicle/dc_motor.h"

namespace selene::vehicle {

// Known subsystem templates by kind ("suspension", "steering", "drive",
// "chassis"); Require throws selene::Error with a suggestion.
class TemplateRegistry {
 public:
  static TemplateRegistry& Instance();
  void Register(const std::string& kind, const std::string& name);
  bool Has(const std::string& kind, const std::string& name) const;
  std::vector<std::string> Names(const std::string& kind) const;

 private:
  std::vector<std::pair<std::string, std::string>> entries_;
};

struct FourBar {
  double ground_m = 0, lower_m = 0, upright_m = 0, upper_m = 0;
};

struct VehicleDescription {
  std::string name;
  std::string chassis_template, suspension_template, steering_template, drive_template;
  double chassis_mass_kg = 0, cabin_mass_kg = 0;
  double inertia_xx = 0, inertia_yy = 0, inertia_zz = 0;  // chassis with cabin, kg m^2
  double cg_height_m = 0;
  // the body's collision box (chassis with cabin): size, and the ground
  // clearance of its underside at nominal ride height
  double body_length_m = 0, body_width_m = 0, body_height_m = 0, belly_clearance_m = 0;
  double wheelbase_m = 0, track_m = 0;
  double wheel_radius_m = 0, wheel_width_m = 0, wheel_mass_kg = 0;
  FourBar four_bar;
  double spring_stiffness_N_m = 0, damping_N_s_m = 0, spring_mount_fraction = 0;
  double ride_height_min_m = 0, ride_height_max_m = 0, ride_height_nominal_m = 0;
  double max_steer_rad = 0, max_steer_rate_rad_s = 0;
  DcMotorParams drive_motor, steer_motor;
  double max_speed_m_s = 0, max_yaw_rate_rad_s = 0, max_accel_m_s2 = 0, max_jerk_m_s3 = 0;
  double max_slope_rad = 0;  // steepest terrain slope to drive on (limits.max_slope_deg)

  double total_mass_kg() const { return chassis_mass_kg + cabin_mass_kg + 6 * wheel_mass_kg; }
};

const Schema& VehicleSchema();
// Reads and checks a vehicle file: schema errors name file, line and key;
// cross-checks (a four-bar that cannot close, ride heights out of order,
// unknown templates) name the keys involved.
VehicleDescription LoadVehicle(const std::filesystem::path& file);
// The LER's file, vehicle/models/ler.yaml of the data folder
// (selene::DataFile): the vehicle when a scenario or command names none.
std::filesystem::path DefaultVehicleFile();

}  // namespace selene::vehicle
