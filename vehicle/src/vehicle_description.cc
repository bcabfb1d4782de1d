#include "selene/vehicle/vehicle_description.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "selene/runtime/check.h"
#include "selene/runtime/data_dir.h"

namespace selene::vehicle {

namespace {
void LoadRigidChassis(const Config& c, const std::function<std::string(const char*)>& where, VehicleDescription* v);
void LoadDoubleWishbone(const Config& c, const std::function<std::string(const char*)>& where, VehicleDescription* v);
void LoadRockerBogie(const Config& c, const std::function<std::string(const char*)>& where, VehicleDescription* v);
void LoadCornerRevolute(const Config& c, const std::function<std::string(const char*)>& where, VehicleDescription* v);
void LoadDoubleAckermann(const Config& c, const std::function<std::string(const char*)>& where, VehicleDescription* v);
void LoadSkidSteering(const Config& c, const std::function<std::string(const char*)>& where, VehicleDescription* v);
void LoadDcMotorGearbox(const Config& c, const std::function<std::string(const char*)>& where, VehicleDescription* v);
}  // namespace

TemplateRegistry& TemplateRegistry::Instance() {
  static TemplateRegistry r = [] {
    TemplateRegistry t;
    t.Register("chassis", "rigid_chassis", LoadRigidChassis);
    t.Register("chassis", "rigid_chassis_with_cabin", LoadRigidChassis);
    t.Register("suspension", "double_wishbone", LoadDoubleWishbone);
    t.Register("suspension", "rocker_bogie", LoadRockerBogie);
    t.Register("steering", "corner_revolute", LoadCornerRevolute);
    t.Register("steering", "double_ackermann", LoadDoubleAckermann);
    t.Register("steering", "skid", LoadSkidSteering);
    t.Register("drive", "dc_motor_gearbox", LoadDcMotorGearbox);
    return t;
  }();
  return r;
}

void TemplateRegistry::Register(const std::string& kind, const std::string& name, Loader load) {
  if (!Has(kind, name)) entries_.push_back({kind, name, load});
}

bool TemplateRegistry::Has(const std::string& kind, const std::string& name) const {
  return std::any_of(entries_.begin(), entries_.end(), [&](const Entry& e) { return e.kind == kind && e.name == name; });
}

std::vector<std::string> TemplateRegistry::Names(const std::string& kind) const {
  std::vector<std::string> out;
  for (const Entry& e : entries_)
    if (e.kind == kind) out.push_back(e.name);
  return out;
}

TemplateRegistry::Loader TemplateRegistry::LoaderOf(const std::string& kind, const std::string& name) const {
  for (const Entry& e : entries_)
    if (e.kind == kind && e.name == name) return e.load;
  return nullptr;
}

int VehicleDescription::steered_count() const {
  return static_cast<int>(std::count_if(wheels.begin(), wheels.end(), [](const WheelMount& w) { return w.steered; }));
}

const Schema& VehicleSchema() {
  static const Schema schema = [] {
    Schema s;
    s.AddString("name", "", "vehicle name");
    s.AddString("description", "", "free text");
    s.AddString("templates.chassis", "rigid_chassis", "chassis template");
    s.AddString("templates.suspension", "double_wishbone", "suspension template");
    s.AddString("templates.steering", "corner_revolute", "steering template");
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
    s.AddInt("geometry.axles", 3, 2, kMaxWheels / 2, "", "axles of two wheels each, spread evenly over the wheelbase");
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
    s.AddDouble("suspension.rocker_pivot_x_m", 0, -10, 10, "m", "rocker_bogie: the rockers' pivot on the body, along x");
    s.AddDouble("suspension.rocker_pivot_height_m", 0.2, 0.001, 5, "m",
                "rocker_bogie: the rockers' pivot above the wheel centres' plane");
    s.AddDouble("suspension.bogie_pivot_x_m", 0, -10, 10, "m", "rocker_bogie: the bogies' pivot on the rockers, along x");
    s.AddDouble("suspension.bogie_pivot_height_m", 0.1, 0.001, 5, "m",
                "rocker_bogie: the bogies' pivot above the wheel centres' plane");
    s.AddDouble("suspension.rocker_mass_kg", 1, 0.01, 1000, "kg", "rocker_bogie: one rocker");
    s.AddDouble("suspension.bogie_mass_kg", 0.5, 0.01, 1000, "kg", "rocker_bogie: one bogie");
    s.AddDouble("suspension.rocker_travel_deg", 30, 1, 90, "deg", "rocker_bogie: rocker stops, each way from level");
    s.AddDouble("suspension.bogie_travel_deg", 45, 1, 90, "deg", "rocker_bogie: bogie stops, each way from level");
    s.AddDouble("differential.lever_m", 0.1, 0.001, 5, "m", "rocker_bogie: the lever on each rocker that drives the differential bar");
    s.AddDouble("differential.link_m", 0.1, 0.001, 5, "m", "rocker_bogie: the link from a rocker's lever to the bar's end");
    s.AddDouble("differential.bar_half_length_m", 0.1, 0.001, 5, "m", "rocker_bogie: the bar's pivot to either end");
    s.AddDouble("differential.pivot_distance_m", 0.1, 0.001, 5, "m", "rocker_bogie: the rocker axis to the bar's pivot");
    s.AddString("steering.steered_axles", "all",
                "which axles steer: all, none, or a comma list of front, middle (3 axles), second, third (4), rear");
    s.AddDouble("steering.max_angle_deg", 100, 1, 180, "deg", "steer limit each way");
    s.AddDouble("steering.max_rate_deg_s", 60, 0.1, 3600, "deg/s", "steer rate limit");
    s.AddDouble("drive.speed_kp_V_s_rad", 2.0, 0, 1e4, "V s/rad", "wheel speed loop: proportional gain");
    s.AddDouble("drive.speed_ki_V_rad", 20.0, 0, 1e5, "V/rad", "wheel speed loop: integral gain");
    s.AddDouble("drive.integral_limit_rad", 5.0, 1e-3, 1e3, "rad", "wheel speed loop: the integral's clamp");
    for (const char* m : {"drive_motor", "steer_motor"}) {
      const std::string k = m;
      s.AddEnum(k + ".winding", "permanent_magnet", {"permanent_magnet", "shunt", "series"},
                "field winding: permanent_magnet or shunt (constant field, Kt and Ke), series (field_inductance_H)");
      s.AddDouble(k + ".field_inductance_H", 0, 0, 10, "N m/A^2",
                  "series winding: field-armature mutual inductance L (torque L i^2, EMF L i w)");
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
  m.winding = c.GetString(k + ".winding") == "series" ? DcMotorWinding::kSeries : DcMotorWinding::kPermanentMagnet;
  m.field_inductance = c.GetDouble(k + ".field_inductance_H");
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

bool Given(const Config& c, const char* key) { return c.Origin(key) != "default"; }

// Keys a template has no use for and would contradict if given.
void RefuseKeys(const Config& c, const std::function<std::string(const char*)>& where,
                std::initializer_list<const char*> keys, const std::string& why) {
  for (const char* k : keys) SELENE_THROW_UNLESS(!Given(c, k), "{}: {}", where(k), why);
}

// Keys a template needs and has no default for.
void RequireKeys(const Config& c, const std::function<std::string(const char*)>& where,
                 std::initializer_list<const char*> keys, const std::string& what) {
  for (const char* k : keys) SELENE_THROW_UNLESS(Given(c, k), "{}: the key is missing; {}", where(k), what);
}

void LoadRigidChassis(const Config& c, const std::function<std::string(const char*)>& where, VehicleDescription* v) {
  v->cabin_mass_kg = c.GetDouble("cabin.mass_kg");
  SELENE_THROW_UNLESS(v->chassis_template == "rigid_chassis_with_cabin" || v->cabin_mass_kg == 0,
                      "{}: a cabin of {} kg needs templates.chassis: rigid_chassis_with_cabin", where("cabin.mass_kg"),
                      v->cabin_mass_kg);
}

const char* const kRockerBogieKeys[] = {
    "suspension.rocker_pivot_x_m", "suspension.rocker_pivot_height_m", "suspension.bogie_pivot_x_m",
    "suspension.bogie_pivot_height_m", "suspension.rocker_mass_kg", "suspension.bogie_mass_kg",
    "suspension.rocker_travel_deg", "suspension.bogie_travel_deg", "differential.lever_m", "differential.link_m",
    "differential.bar_half_length_m", "differential.pivot_distance_m"};

void LoadDoubleWishbone(const Config& c, const std::function<std::string(const char*)>& where, VehicleDescription* v) {
  for (const char* k : kRockerBogieKeys)
    RefuseKeys(c, where, {k},
               "a double_wishbone suspension has no rockers, bogies or differential (templates.suspension: "
               "rocker_bogie has)");
  v->suspension = SuspensionKind::kDoubleWishbone;
  v->four_bar = {c.GetDouble("suspension.ground_link_m"), c.GetDouble("suspension.lower_link_m"),
                 c.GetDouble("suspension.upright_m"), c.GetDouble("suspension.upper_link_m")};
  {
    // A four-bar closes only if its longest link is shorter than the
    // other three together.
    const double l[4] = {v->four_bar.ground_m, v->four_bar.lower_m, v->four_bar.upright_m, v->four_bar.upper_m};
    const double longest = *std::max_element(l, l + 4), sum = l[0] + l[1] + l[2] + l[3];
    SELENE_THROW_UNLESS(longest < sum - longest,
                        "{}: the suspension four-bar cannot close: its longest link ({} m) is not shorter than the "
                        "other three together ({} m) (keys suspension.ground_link_m, lower_link_m, upright_m, "
                        "upper_link_m)",
                        c.source(), longest, sum - longest);
  }
  v->spring_stiffness_N_m = c.GetDouble("suspension.spring_stiffness_N_m");
  v->damping_N_s_m = c.GetDouble("suspension.damping_N_s_m");
  v->spring_mount_fraction = c.GetDouble("suspension.spring_mount_fraction");
  v->ride_height_min_m = c.GetDouble("suspension.ride_height_min_m");
  v->ride_height_max_m = c.GetDouble("suspension.ride_height_max_m");
  v->ride_height_nominal_m = c.GetDouble("suspension.ride_height_nominal_m");
  SELENE_THROW_UNLESS(v->ride_height_min_m <= v->ride_height_nominal_m && v->ride_height_nominal_m <= v->ride_height_max_m,
                      "{}: ride heights must satisfy min {} <= nominal {} <= max {} m", c.source(), v->ride_height_min_m,
                      v->ride_height_nominal_m, v->ride_height_max_m);
}

void LoadRockerBogie(const Config& c, const std::function<std::string(const char*)>& where, VehicleDescription* v) {
  RefuseKeys(c, where,
             {"suspension.spring_stiffness_N_m", "suspension.damping_N_s_m", "suspension.spring_mount_fraction",
              "suspension.ground_link_m", "suspension.lower_link_m", "suspension.upright_m", "suspension.upper_link_m",
              "suspension.ride_height_min_m", "suspension.ride_height_max_m", "suspension.ride_height_nominal_m"},
             "a rocker_bogie suspension has no springs, dampers, four-bars or ride height to command (its rockers, "
             "bogies and differential are passive links)");
  RequireKeys(c, where,
              {"suspension.rocker_pivot_x_m", "suspension.rocker_pivot_height_m", "suspension.bogie_pivot_x_m",
               "suspension.bogie_pivot_height_m", "differential.lever_m", "differential.link_m",
               "differential.bar_half_length_m", "differential.pivot_distance_m"},
              "a rocker_bogie suspension needs its pivots and its differential");
  SELENE_THROW_UNLESS(v->axles == 3, "{}: a rocker_bogie has three axles (the rocker's front wheel, the bogie's two), not {}",
                      where("geometry.axles"), v->axles);
  v->suspension = SuspensionKind::kRockerBogie;
  RockerBogieGeometry& g = v->rocker_bogie;
  const double deg = std::numbers::pi / 180;
  g.rocker_pivot_x_m = c.GetDouble("suspension.rocker_pivot_x_m");
  g.rocker_pivot_height_m = c.GetDouble("suspension.rocker_pivot_height_m");
  g.bogie_pivot_x_m = c.GetDouble("suspension.bogie_pivot_x_m");
  g.bogie_pivot_height_m = c.GetDouble("suspension.bogie_pivot_height_m");
  g.rocker_mass_kg = c.GetDouble("suspension.rocker_mass_kg");
  g.bogie_mass_kg = c.GetDouble("suspension.bogie_mass_kg");
  g.rocker_travel_rad = c.GetDouble("suspension.rocker_travel_deg") * deg;
  g.bogie_travel_rad = c.GetDouble("suspension.bogie_travel_deg") * deg;
  g.lever_m = c.GetDouble("differential.lever_m");
  g.link_m = c.GetDouble("differential.link_m");
  g.bar_half_length_m = c.GetDouble("differential.bar_half_length_m");
  g.pivot_distance_m = c.GetDouble("differential.pivot_distance_m");
  // the bogie between the middle and rear wheels, the rocker's pivot
  // between the bogie's and the front wheel: each level carries load on
  // both its ends
  const double x_front = v->wheels[0].x_m, x_mid = v->wheels[2].x_m, x_rear = v->wheels[4].x_m;
  SELENE_THROW_UNLESS(x_rear < g.bogie_pivot_x_m && g.bogie_pivot_x_m < x_mid,
                      "{}: the bogie pivot at x = {} m must lie between the rear ({} m) and middle ({} m) axles",
                      where("suspension.bogie_pivot_x_m"), g.bogie_pivot_x_m, x_rear, x_mid);
  SELENE_THROW_UNLESS(g.bogie_pivot_x_m < g.rocker_pivot_x_m && g.rocker_pivot_x_m < x_front,
                      "{}: the rocker pivot at x = {} m must lie between the bogie pivot ({} m) and the front axle ({} m)",
                      where("suspension.rocker_pivot_x_m"), g.rocker_pivot_x_m, g.bogie_pivot_x_m, x_front);
  SELENE_THROW_UNLESS(v->cg_height_m > v->wheel_radius_m + g.rocker_pivot_height_m,
                      "{}: the rocker pivot {} m above the wheel centres must lie below the centre of mass ({} m above "
                      "the ground, wheels of {} m radius)",
                      where("suspension.rocker_pivot_height_m"), g.rocker_pivot_height_m, v->cg_height_m,
                      v->wheel_radius_m);
  {
    // the differential's four bars (the body between the rocker axis and
    // the bar's pivot, the lever, the link, the half bar) close only if the
    // longest is shorter than the other three together
    const double l[4] = {g.pivot_distance_m, g.lever_m, g.link_m, g.bar_half_length_m};
    const double longest = *std::max_element(l, l + 4), sum = l[0] + l[1] + l[2] + l[3];
    SELENE_THROW_UNLESS(longest < sum - longest,
                        "{}: the differential cannot close: its longest bar ({} m) is not shorter than the other three "
                        "together ({} m) (keys differential.pivot_distance_m, lever_m, link_m, bar_half_length_m)",
                        where("differential.link_m"), longest, sum - longest);
  }
  // no ride height to command: nominal, min and max all the stance's
  v->ride_height_min_m = v->ride_height_max_m = v->ride_height_nominal_m = 0;
}

// steering.steered_axles: "all", "none" or a comma list of axle names.
void ReadSteeredAxles(const Config& c, const std::function<std::string(const char*)>& where, VehicleDescription* v) {
  const std::string list = c.GetString("steering.steered_axles");
  std::vector<std::string> names;
  if (v->axles == 2) names = {"front", "rear"};
  if (v->axles == 3) names = {"front", "middle", "rear"};
  if (v->axles == 4) names = {"front", "second", "third", "rear"};
  std::vector<bool> steered(v->axles, list == "all");
  if (list != "all" && list != "none") {
    size_t from = 0;
    while (from <= list.size()) {
      size_t to = list.find(',', from);
      if (to == std::string::npos) to = list.size();
      std::string name = list.substr(from, to - from);
      name.erase(0, name.find_first_not_of(' '));
      name.erase(name.find_last_not_of(' ') + 1);
      const auto it = std::find(names.begin(), names.end(), name);
      std::string known;
      for (const auto& n : names) known += (known.empty() ? "" : ", ") + n;
      SELENE_THROW_UNLESS(it != names.end(), "{}: no axle '{}' on a {}-axle vehicle; known: all, none, {}",
                          where("steering.steered_axles"), name, v->axles, known);
      steered[it - names.begin()] = true;
      from = to + 1;
    }
  }
  for (WheelMount& w : v->wheels) w.steered = steered[w.axle];
  SELENE_THROW_UNLESS(v->steered_count() > 0,
                      "{}: templates.steering: {} steers no wheel with steered_axles '{}' (templates.steering: skid "
                      "steers none)",
                      where("steering.steered_axles"), v->steering_template, list);
  v->max_steer_rad = c.GetDouble("steering.max_angle_deg") * std::numbers::pi / 180;
  v->max_steer_rate_rad_s = c.GetDouble("steering.max_rate_deg_s") * std::numbers::pi / 180;
}

void LoadCornerRevolute(const Config& c, const std::function<std::string(const char*)>& where, VehicleDescription* v) {
  v->steering = SteeringKind::kCornerRevolute;
  ReadSteeredAxles(c, where, v);
}

void LoadDoubleAckermann(const Config& c, const std::function<std::string(const char*)>& where, VehicleDescription* v) {
  v->steering = SteeringKind::kDoubleAckermann;
  ReadSteeredAxles(c, where, v);
  // a linkage turns its wheels less than a quarter turn each way
  SELENE_THROW_UNLESS(v->max_steer_rad < std::numbers::pi / 2,
                      "{}: an Ackermann linkage steers below 90 deg each way, not {} deg", where("steering.max_angle_deg"),
                      v->max_steer_rad * 180 / std::numbers::pi);
}

void LoadSkidSteering(const Config& c, const std::function<std::string(const char*)>& where, VehicleDescription* v) {
  SELENE_THROW_UNLESS(!Given(c, "steering.steered_axles") || c.GetString("steering.steered_axles") == "none",
                      "{}: templates.steering: skid steers no wheel; name corner_revolute or double_ackermann to steer "
                      "'{}'",
                      where("steering.steered_axles"), c.GetString("steering.steered_axles"));
  RefuseKeys(c, where, {"steering.max_angle_deg", "steering.max_rate_deg_s"},
             "templates.steering: skid has no steer joints to limit");
  v->steering = SteeringKind::kSkid;
  for (WheelMount& w : v->wheels) w.steered = false;
  v->max_steer_rad = 0;
  v->max_steer_rate_rad_s = 0;
}

void LoadDcMotorGearbox(const Config& c, const std::function<std::string(const char*)>& where, VehicleDescription* v) {
  v->drive_motor = Motor(c, "drive_motor");
  v->steer_motor = Motor(c, "steer_motor");
  if (v->drive_motor.winding == DcMotorWinding::kSeries) {
    RequireKeys(c, where, {"drive_motor.field_inductance_H"}, "a series-wound motor needs its field inductance");
    RefuseKeys(c, where, {"drive_motor.torque_constant_N_m_A", "drive_motor.back_emf_constant_V_s"},
               "a series-wound motor's torque and EMF follow its current (field_inductance_H), not constants");
  } else {
    RefuseKeys(c, where, {"drive_motor.field_inductance_H"},
               "only a series-wound motor (drive_motor.winding: series) has a field inductance");
  }
  ValidateDcMotorParams(v->drive_motor);
  ValidateDcMotorParams(v->steer_motor);
  v->drive.motor = v->drive_motor;
  v->drive.speed_kp_V_s_rad = c.GetDouble("drive.speed_kp_V_s_rad");
  v->drive.speed_ki_V_rad = c.GetDouble("drive.speed_ki_V_rad");
  v->drive.integral_limit_rad = c.GetDouble("drive.integral_limit_rad");
  ValidateDriveParams(v->drive);
}

}  // namespace

std::filesystem::path DefaultVehicleFile() { return DataFile("vehicle/models/ler.yaml"); }

VehicleDescription LoadVehicle(const std::filesystem::path& file) {
  const Config c = LoadConfig(VehicleSchema(), file);
  const std::string src = c.source();
  const std::function<std::string(const char*)> where = [&](const char* key) {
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
  v.axles = static_cast<int>(c.GetInt("geometry.axles"));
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
  // axles evenly from the front (+wheelbase/2) to the rear, left wheel first
  for (int a = 0; a < v.axles; ++a) {
    const double x = 0.5 * v.wheelbase_m - v.wheelbase_m * a / (v.axles - 1);
    for (const bool left : {true, false}) v.wheels.push_back({x, (left ? 0.5 : -0.5) * v.track_m, a, left, false});
  }
  // each template reads and checks its own keys; the drive and the
  // geometry first, which the others refer to
  for (const auto& [kind, name] : {std::pair<const char*, const std::string*>{"drive", &v.drive_template},
                                   {"chassis", &v.chassis_template},
                                   {"suspension", &v.suspension_template},
                                   {"steering", &v.steering_template}}) {
    const TemplateRegistry::Loader load = TemplateRegistry::Instance().LoaderOf(kind, *name);
    SELENE_DEMAND(load != nullptr);
    load(c, where, &v);
  }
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
