// Vehicle files (vehicle/models/*.yaml): the data of a rover, checked once
// at load. A vehicle names its templates -- C++ subsystem models found
// through a registry -- and gives their parameters (Chrono::Vehicle's
// "templates in C++, vehicles as data"). Each template reads and checks its
// own keys (a registered loader) and refuses the keys of the others it
// contradicts: a rocker-bogie with a spring rate, a steering template with
// no steered wheel.
//
// Body frame: x forward, y left, z up; the origin on the ground under the
// chassis centre at nominal ride height. The wheels stand in 2 to 4 axles
// (geometry.axles) spread evenly from x = +wheelbase/2 (front) to
// -wheelbase/2 (rear), at y = +-track/2; wheel k is on axle k / 2, on the
// left when k is even (wheel_set.h).
//
// Suspension templates (suspension.h): double_wishbone, seed 000 section
// III: a planar four-bar in the y-z plane per wheel -- the chassis between
// the two pivots, the lower link, the upright and the upper link, pin
// joints along x -- with a spring-damper from the upper link to an
// adjustable chassis mount. rocker_bogie: three axles; the rockers and
// bogies pivoted as suspension.rocker_* and suspension.bogie_* place them,
// the rockers joined through the differential of differential.*.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "selene/runtime/config.h"
#include "selene/vehicle/dc_motor.h"
#include "selene/vehicle/drive.h"
#include "selene/vehicle/steering.h"
#include "selene/vehicle/wheel_set.h"

namespace selene::vehicle {

struct VehicleDescription;

// Subsystem templates by kind ("suspension", "steering", "drive",
// "chassis"), each with the code that reads and checks its keys of a
// vehicle file into the description. Require-style lookups throw
// selene::Error listing the known names.
class TemplateRegistry {
 public:
  // Reads the template's keys from the file's configuration into the
  // description; `where(key)` names the file (or its origin) and the key
  // for an error message. Throws selene::Error.
  using Loader = void (*)(const Config& c, const std::function<std::string(const char*)>& where,
                          VehicleDescription* v);
  static TemplateRegistry& Instance();
  void Register(const std::string& kind, const std::string& name, Loader load = nullptr);
  bool Has(const std::string& kind, const std::string& name) const;
  std::vector<std::string> Names(const std::string& kind) const;
  Loader LoaderOf(const std::string& kind, const std::string& name) const;  // null if none

 private:
  struct Entry {
    std::string kind, name;
    Loader load = nullptr;
  };
  std::vector<Entry> entries_;
};

struct FourBar {
  double ground_m = 0, lower_m = 0, upright_m = 0, upper_m = 0;
};

enum class SuspensionKind { kDoubleWishbone, kRockerBogie };

// Where a wheel sits, body frame (its centre's x and y; the contact point
// below it at nominal ride height).
struct WheelMount {
  double x_m = 0, y_m = 0;
  int axle = 0;  // 0 the front
  bool left = true;
  bool steered = false;
};

// The rocker-bogie's pivots (heights above the wheel centres' plane, x
// along the body) and its differential: a bar pivoted on the body,
// pivot_distance_m from the rocker axis, bar_half_length_m to its ends,
// each linked by link_m to a lever_m lever on its rocker. A differential
// whose four bars cannot close is refused at load.
struct RockerBogieGeometry {
  double rocker_pivot_x_m = 0, rocker_pivot_height_m = 0;
  double bogie_pivot_x_m = 0, bogie_pivot_height_m = 0;
  double rocker_mass_kg = 0, bogie_mass_kg = 0;  // each
  double rocker_travel_rad = 0, bogie_travel_rad = 0;
  double lever_m = 0, link_m = 0, bar_half_length_m = 0, pivot_distance_m = 0;
};

struct VehicleDescription {
  std::string name;
  std::string chassis_template, suspension_template, steering_template, drive_template;
  SuspensionKind suspension = SuspensionKind::kDoubleWishbone;
  SteeringKind steering = SteeringKind::kCornerRevolute;
  double chassis_mass_kg = 0, cabin_mass_kg = 0;
  double inertia_xx = 0, inertia_yy = 0, inertia_zz = 0;  // chassis with cabin, kg m^2
  double cg_height_m = 0;
  // the body's collision box (chassis with cabin): size, and the ground
  // clearance of its underside at nominal ride height
  double body_length_m = 0, body_width_m = 0, body_height_m = 0, belly_clearance_m = 0;
  int axles = 3;
  std::vector<WheelMount> wheels;  // 2 per axle, numbered as wheel_set.h says
  double wheelbase_m = 0, track_m = 0;
  double wheel_radius_m = 0, wheel_width_m = 0, wheel_mass_kg = 0;
  // double_wishbone
  FourBar four_bar;
  double spring_stiffness_N_m = 0, damping_N_s_m = 0, spring_mount_fraction = 0;
  // the ride heights (the rocker-bogie's is fixed: all three the nominal)
  double ride_height_min_m = 0, ride_height_max_m = 0, ride_height_nominal_m = 0;
  // rocker_bogie
  RockerBogieGeometry rocker_bogie;
  double max_steer_rad = 0, max_steer_rate_rad_s = 0;
  DcMotorParams drive_motor, steer_motor;
  DriveParams drive;  // its motor is drive_motor
  double max_speed_m_s = 0, max_yaw_rate_rad_s = 0, max_accel_m_s2 = 0, max_jerk_m_s3 = 0;
  double max_slope_rad = 0;  // steepest terrain slope to drive on (limits.max_slope_deg)

  int wheel_count() const { return static_cast<int>(wheels.size()); }
  int steered_count() const;
  double suspension_mass_kg() const {
    return suspension == SuspensionKind::kRockerBogie ? 2 * (rocker_bogie.rocker_mass_kg + rocker_bogie.bogie_mass_kg)
                                                      : 0.0;
  }
  double total_mass_kg() const {
    return chassis_mass_kg + cabin_mass_kg + wheel_count() * wheel_mass_kg + suspension_mass_kg();
  }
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
