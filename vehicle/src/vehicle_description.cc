#include "selene/vehicle/vehicle_description.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "selene/runtime/check.h"
#include "selene/runtime/data_dir.h"

namespace selene::vehicle {

TemplateRegistry& TemplateRegistry::Instance() {
  static TemplateRegistry r = [] {
    TemplateRegistry t;
    t.Register("chassis", "rigid_chassis");
    t.Register("chassis", "rigid_chassis_with_cabin");
    t.Register("suspension", "double_wishbone");
    t.Register("steering", "revolute_steer");
    t.Register("drive", "dc_motor_gearbox");
    return t;
  }();
  return r;
}

void TemplateRegistry::Register(const std::string& kind, const std::string& name) {
  if (!Has(kind, name)) entries_.emplace_back(kind, name);
}

bool TemplateRegistry::Has(const std::string& kind, const std::string& name) const {
  return std::find(entries_.begin(), entries_.end(), std::pair{kind, name}) != entries_.end();
}

std::vector<std::string> TemplateRegistry::Names(const std::string& kind) const {
  std::vector<std::string> out;
  for (const auto& [k, n] : entries_)
    if (k == kind) out.push_back(n);
  return out;
}

const Schema& VehicleSchema() {
  static const Schema schema = [] {
    Schema s;
    s.AddString("name", "", "vehicle name");
    s.AddString("description", "", "free text");
    s.AddString("templates.chassis", "rigid_chassis", "chassis template");
    s.AddString("templates.suspension", "double_wishbone", "suspension template");
    s.AddString("templates.steering", "revolute_steer", "steering template");
    s.AddString("templates.drive", "dc_motor_gearbox", "drive template");
    s.AddDouble("chassis.mass_kg", 1000, 1, 1e5, "kg", "chassis mass (without cabin and wheels)");
    s.AddDouble("chassis.inertia_xx_kg_m2", 500, 0.01, 1e7, "kg m^2", "roll inertia, chassis with cabin");
    s.AddDouble("chassis.inertia_yy_kg_m2", 1000, 0.01, 1e7, "kg m^2", "pitch inertia, chassis with cabin");
    s.AddDouble("chassis.inertia_zz_kg_m2", 1200, 0.01, 1e7, "kg m^2", "yaw inertia, chassis with cabin");
    s.AddDouble("chassis.cg_height_m", 1.0, 0.05, 10, "m", "centre of mass above the ground at nominal ride height");
    s.AddDouble("chassis.length_m", 4.0, 0.2, 30, "m", "collision box of the body (chassis with cabin), along x");
    s.AddDouble("chassis.width_m", 2.0, 0.2, 20, "m", "collision box width; fits between the wheels");
    s.AddDouble("chassis.height_m", 1.5, 0.1, 20, "m", "collision box height");
    s.AddDouble("chassis.belly_clearance_m", 0.5, 0.01, 5, "m",
                "ground to the underside of the collision box at nominal ride height");
    s.AddDouble("cabin.mass_kg", 0, 0, 1e5, "kg", "cabin rigidly attached to the chassis (LER); 0 for none");
    s.AddDouble("geometry.wheelbase_m", 3.0, 0.2, 20, "m", "front axle to rear axle");
    s.AddDouble("geometry.track_m", 2.0, 0.2, 10, "m", "left wheel centre to right");
    s.AddDouble("geometry.wheel_radius_m", 0.4, 0.05, 2, "m", "wheel radius");
    s.AddDouble("geometry.wheel_width_m", 0.25, 0.02, 2, "m", "wheel width");
    s.AddDouble("geometry.wheel_mass_kg", 30, 0.1, 1000, "kg", "one wheel with its hub and drive");
    s.AddDouble("suspension.ground_link_m", 0.30, 0.01, 5, "m", "distance between the two chassis pivots");
    s.AddDouble("suspension.lower_link_m", 0.60, 0.01, 5, "m", "lower link");
    s.AddDouble("suspension.upright_m", 0.35, 0.01, 5, "m", "upright between the link ends");
    s.AddDouble("suspension.upper_link_m", 0.55, 0.01, 5, "m", "upper link");
    s.AddDouble("suspension.spring_stiffness_N_m", 40000, 1, 1e8, "N/m", "spring stiffness");
    s.AddDouble("suspension.damping_N_s_m", 4000, 0, 1e8, "N s/m", "damper coefficient");
    s.AddDouble("suspension.spring_mount_fraction", 0.6, 0.05, 1.0, "",
                "spring attachment along the upper link (adjustable: changes the effective stiffness)");
    s.AddDouble("suspension.ride_height_min_m", 0.3, 0.0, 5, "m", "lowest commanded ride height");
    s.AddDouble("suspension.ride_height_max_m", 0.8, 0.0, 5, "m", "highest commanded ride height");
    s.AddDouble("suspension.ride_height_nominal_m", 0.5, 0.0, 5, "m", "ride height at rest");
    s.AddDouble("steering.max_angle_deg", 100, 1, 180, "deg", "steer limit each way");
    s.AddDouble("steering.max_rate_deg_s", 60, 0.1, 3600, "deg/s", "steer rate limit");
    for (const char* m : {"drive_motor", "steer_motor"}) {
      const std::string k = m;
      s.AddDouble(k + ".resistance_ohm", 0.5, 1e-4, 1e3, "ohm", "armature resistance");
      s.AddDouble(k + ".torque_constant_N_m_A", 0.05, 1e-5, 100, "N m/A", "torque constant Kt");
      s.AddDouble(k + ".back_emf_constant_V_s", 0.05, 1e-5, 100, "V s/rad", "back-EMF constant Ke");
      s.AddDouble(k + ".damping_N_m_s", 1e-5, 0, 10, "N m s/rad", "viscous damping b");
      s.AddDouble(k + ".rotor_inertia_kg_m2", 1e-4, 1e-8, 10, "kg m^2", "rotor inertia");
      s.AddDouble(k + ".max_voltage_V", 48, 0.1, 1000, "V", "supply limit");
      s.AddDouble(k + ".max_current_A", 20, 0.01, 1000, "A", "current limit");
      s.AddDouble(k + ".gear_ratio", 100, 1, 1e5, "", "motor turns per output turn");
      s.AddDouble(k + ".gear_efficiency", 0.9, 0.01, 1.0, "", "gearbox efficiency");
    }
    s.AddDouble("limits.max_speed_m_s", 2.78, 0.01, 30, "m/s", "top speed");
    s.AddDouble("limits.max_yaw_rate_rad_s", 0.5, 0.01, 10, "rad/s", "yaw rate limit");
    s.AddDouble("limits.max_accel_m_s2", 0.5, 0.01, 20, "m/s^2", "acceleration limit");
    s.AddDouble("limits.max_jerk_m_s3", 2.0, 0.01, 100, "m/s^3", "jerk limit");
    s.AddDouble("limits.max_slope_deg", 20, 1, 60, "deg",
                "steepest terrain slope to drive on (the slope hazard); below the static tip-over angles");
    return s;
  }();
  return schema;
}

namespace {
DcMotorParams Motor(const Config& c, const std::string& k) {
  DcMotorParams m;
  m.resistance_ohm = c.GetDouble(k + ".resistance_ohm");
  m.torque_constant = c.GetDouble(k + ".torque_constant_N_m_A");
  m.back_emf_constant = c.GetDouble(k + ".back_emf_constant_V_s");
  m.damping = c.GetDouble(k + ".damping_N_m_s");
  m.rotor_inertia = c.GetDouble(k + ".rotor_inertia_kg_m2");
  m.max_voltage = c.GetDouble(k + ".max_voltage_V");
  m.max_current = c.GetDouble(k + ".max_current_A");
  m.gear_ratio = c.GetDouble(k + ".gear_ratio");
  m.gear_efficiency = c.GetDouble(k + ".gear_efficiency");
  return m;
}
}  // namespace

std::filesystem::path DefaultVehicleFile() { return DataFile("vehicle/models/ler.yaml"); }

VehicleDescription LoadVehicle(const std::filesystem::path& file) {
  const Config c = LoadConfig(VehicleSchema(), file);
  const std::string src = c.source();
  const auto where = [&](const char* key) {
    const std::string& origin = c.Origin(key);
    return fmt::format("{}: key '{}'", origin == "default" ? src : origin, key);
  };
  VehicleDescription v;
  v.name = c.GetString("name");
  SELENE_THROW_UNLESS(!v.name.empty(), "{}: key 'name' is missing; a vehicle file must name its vehicle", src);
  const auto require = [&](const char* key, const char* kind) {
    const std::string& name = c.GetString(key);
    if (TemplateRegistry::Instance().Has(kind, name)) return name;
    std::string options;
    for (const auto& n : TemplateRegistry::Instance().Names(kind)) options += (options.empty() ? "" : ", ") + n;
    throw Error(fmt::format("{}: unknown {} template '{}'; known: {}", where(key), kind, name, options));
  };
  v.chassis_template = require("templates.chassis", "chassis");
  v.suspension_template = require("templates.suspension", "suspension");
  v.steering_template = require("templates.steering", "steering");
  v.drive_template = require("templates.drive", "drive");
  v.chassis_mass_kg = c.GetDouble("chassis.mass_kg");
  v.cabin_mass_kg = c.GetDouble("cabin.mass_kg");
  SELENE_THROW_UNLESS(v.chassis_template == "rigid_chassis_with_cabin" || v.cabin_mass_kg == 0,
                      "{}: a cabin of {} kg needs templates.chassis: rigid_chassis_with_cabin", where("cabin.mass_kg"),
                      v.cabin_mass_kg);
  v.inertia_xx = c.GetDouble("chassis.inertia_xx_kg_m2");
  v.inertia_yy = c.GetDouble("chassis.inertia_yy_kg_m2");
  v.inertia_zz = c.GetDouble("chassis.inertia_zz_kg_m2");
  // a rigid body's principal moments obey the triangle inequality
  SELENE_THROW_UNLESS(v.inertia_xx + v.inertia_yy >= v.inertia_zz && v.inertia_yy + v.inertia_zz >= v.inertia_xx &&
                          v.inertia_zz + v.inertia_xx >= v.inertia_yy,
                      "{}: inertias {}, {}, {} kg m^2 violate the triangle inequality of a rigid body", src,
                      v.inertia_xx, v.inertia_yy, v.inertia_zz);
  v.cg_height_m = c.GetDouble("chassis.cg_height_m");
  v.body_length_m = c.GetDouble("chassis.length_m");
  v.body_width_m = c.GetDouble("chassis.width_m");
  v.body_height_m = c.GetDouble("chassis.height_m");
  v.belly_clearance_m = c.GetDouble("chassis.belly_clearance_m");
  SELENE_THROW_UNLESS(v.belly_clearance_m < v.cg_height_m && v.cg_height_m < v.belly_clearance_m + v.body_height_m,
                      "{}: the centre of mass ({} m up) must lie inside the collision box ({} .. {} m up)",
                      where("chassis.belly_clearance_m"), v.cg_height_m, v.belly_clearance_m,
                      v.belly_clearance_m + v.body_height_m);
  v.wheelbase_m = c.GetDouble("geometry.wheelbase_m");
  v.track_m = c.GetDouble("geometry.track_m");
  v.wheel_radius_m = c.GetDouble("geometry.wheel_radius_m");
  v.wheel_width_m = c.GetDouble("geometry.wheel_width_m");
  v.wheel_mass_kg = c.GetDouble("geometry.wheel_mass_kg");
  SELENE_THROW_UNLESS(v.wheel_width_m < v.track_m, "{}: wheels {} m wide do not fit a {} m track",
                      where("geometry.wheel_width_m"), v.wheel_width_m, v.track_m);
  SELENE_THROW_UNLESS(v.body_width_m <= v.track_m - v.wheel_width_m,
                      "{}: a collision box {} m wide does not fit between wheels {} m wide on a {} m track",
                      where("chassis.width_m"), v.body_width_m, v.wheel_width_m, v.track_m);
  v.four_bar = {c.GetDouble("suspension.ground_link_m"), c.GetDouble("suspension.lower_link_m"),
                c.GetDouble("suspension.upright_m"), c.GetDouble("suspension.upper_link_m")};
  {
    // A four-bar closes only if its longest link is shorter than the
    // other three together.
    const double l[4] = {v.four_bar.ground_m, v.four_bar.lower_m, v.four_bar.upright_m, v.four_bar.upper_m};
    const double longest = *std::max_element(l, l + 4), sum = l[0] + l[1] + l[2] + l[3];
    SELENE_THROW_UNLESS(longest < sum - longest,
                        "{}: the suspension four-bar cannot close: its longest link ({} m) is not shorter than the "
                        "other three together ({} m) (keys suspension.ground_link_m, lower_link_m, upright_m, "
                        "upper_link_m)",
                        src, longest, sum - longest);
  }
  v.spring_stiffness_N_m = c.GetDouble("suspension.spring_stiffness_N_m");
  v.damping_N_s_m = c.GetDouble("suspension.damping_N_s_m");
  v.spring_mount_fraction = c.GetDouble("suspension.spring_mount_fraction");
  v.ride_height_min_m = c.GetDouble("suspension.ride_height_min_m");
  v.ride_height_max_m = c.GetDouble("suspension.ride_height_max_m");
  v.ride_height_nominal_m = c.GetDouble("suspension.ride_height_nominal_m");
  SELENE_THROW_UNLESS(v.ride_height_min_m <= v.ride_height_nominal_m && v.ride_height_nominal_m <= v.ride_height_max_m,
                      "{}: ride heights must satisfy min {} <= nominal {} <= max {} m", src, v.ride_height_min_m,
                      v.ride_height_nominal_m, v.ride_height_max_m);
  v.max_steer_rad = c.GetDouble("steering.max_angle_deg") * std::numbers::pi / 180;
  v.max_steer_rate_rad_s = c.GetDouble("steering.max_rate_deg_s") * std::numbers::pi / 180;
  v.drive_motor = Motor(c, "drive_motor");
  v.steer_motor = Motor(c, "steer_motor");
  ValidateDcMotorParams(v.drive_motor);
  ValidateDcMotorParams(v.steer_motor);
  v.max_speed_m_s = c.GetDouble("limits.max_speed_m_s");
  v.max_yaw_rate_rad_s = c.GetDouble("limits.max_yaw_rate_rad_s");
  v.max_accel_m_s2 = c.GetDouble("limits.max_accel_m_s2");
  v.max_jerk_m_s3 = c.GetDouble("limits.max_jerk_m_s3");
  {
    // a slope the rover may drive on must leave it a margin to tip over,
    // sideways and lengthwise, on its static wheel layout
    const double deg = 180 / std::numbers::pi;
    v.max_slope_rad = c.GetDouble("limits.max_slope_deg") / deg;
    const double roll_tip = std::atan2(0.5 * v.track_m, v.cg_height_m);
    const double pitch_tip = std::atan2(0.5 * v.wheelbase_m, v.cg_height_m);
    SELENE_THROW_UNLESS(v.max_slope_rad < std::min(roll_tip, pitch_tip),
                        "{}: {} deg is not below the static tip-over angle of the wheel layout, {:.1f} deg ({}: "
                        "atan of half the {} over the centre of mass height)",
                        where("limits.max_slope_deg"), v.max_slope_rad * deg, std::min(roll_tip, pitch_tip) * deg,
                        roll_tip <= pitch_tip ? "sideways" : "lengthwise", roll_tip <= pitch_tip ? "track" : "wheelbase");
  }
  return v;
}

}  // namespace selene::vehicle
