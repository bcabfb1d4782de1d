#include "bench/bench_rover.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <vector>

#include "bench/bench_command.h"
#include "selene/runtime/check.h"
#include "selene/terrain/synthetic.h"
#include "selene/terrain/terrain_query.h"
#include "selene/terrain/tile_cache.h"
#include "selene/vehicle/multibody_rover.h"
#include "selene/vehicle/navigator.h"
#include "selene/vehicle/soil_contact.h"
#include "selene/vehicle/velocity_controller.h"

namespace selene::bench {
namespace {

using Clock = std::chrono::steady_clock;
double Seconds(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

struct Drive {
  double mean_speed = 0, rolling_resistance = 0;
};

// The rover on an incline (0: flat) of one soil, commanded straight ahead;
// figures from the second half.
Drive DriveOn(const vehicle::VehicleDescription& v, const terrain::SoilClass& soil, double angle, double speed,
              double seconds, double g) {
  vehicle::MultibodyRoverOptions o;
  o.gravity = g;
  o.start_pitch = angle;
  vehicle::MultibodyRover rover(v, o, vehicle::SoilContacts(v.wheel_count(), vehicle::InclinedPlane(angle), [&soil](double, double) { return &soil; }));
  const vehicle::VelocityControllerParams cp = vehicle::ControllerParamsFor(rover);
  vehicle::VelocityControllerState cs;
  const int steps = static_cast<int>(seconds / rover.step_s());
  double x0 = 0, torque = 0;
  int n = 0;
  for (int k = 0; k < steps; ++k) {
    vehicle::VelocityControllerOutput out;
    vehicle::StepVelocityController(cp, {speed, 0.0}, rover.step_s(), &cs, &out);
    rover.Step({out.steer, out.wheel_speed, -1});
    if (k == steps / 2) x0 = rover.state().position.x();
    if (k > steps / 2) {
      for (double t : rover.state().ground_torque) torque -= t;
      ++n;
    }
  }
  Drive d;
  d.mean_speed = (rover.state().position.x() - x0) / (0.5 * seconds) / std::cos(angle);
  d.rolling_resistance = torque / n / v.wheel_radius_m / (v.total_mass_kg() * g);
  return d;
}

}  // namespace

nlohmann::json BenchRover(const std::string& vehicle_file, double step_s, double distance_m, int repeats,
                          const std::string& contact) {
  SELENE_THROW_UNLESS(distance_m > 0 && distance_m <= 1000, "--distance {}: expected 0 < d <= 1000 m", distance_m);
  SELENE_THROW_UNLESS(repeats >= 1 && repeats <= 99, "--repeats {}: expected 1..99", repeats);
  SELENE_THROW_UNLESS(contact == "rigid" || contact == "soil" || contact == "both",
                      "--contact '{}': expected rigid, soil or both", contact);
  // rough ground: fBm, small craters and Surveyor 3 rocks; the rocks the
  // 0.5 m grid cannot show are collision shapes
  terrain::SyntheticParams sp = terrain::RoughGroundParams(static_cast<int>(std::min(8192.0, (distance_m + 60) / 0.5)));
  // a rock field the rover can cross on a straight line, without a path
  // planner: a fifth of the Surveyor 3 density, and flat rocks (the small
  // ones at most 0.25 m high, well under the 0.5 m belly clearance)
  sp.rock_max_height_m = 0.6;
  sp.rock_density_scale = 0.2;
  sp.rock_diameter_to_height = 4;
  const terrain::SyntheticTerrain t = terrain::GenerateSynthetic(sp);
  std::vector<terrain::Rock> small_rocks;
  for (const terrain::Rock& r : t.rocks)
    if (r.diameter < 2 * sp.spacing_m) small_rocks.push_back(r);
  const auto dir = std::filesystem::temp_directory_path() / "selene_bench_rover";
  terrain::WriteCache(t.grid, terrain::CacheIndex{}, dir, 64);
  terrain::TileCache cache(dir, 256LL << 20);
  terrain::TerrainQuery q(&cache);
  const vehicle::VehicleDescription v = vehicle::LoadVehicle(vehicle_file);
  const terrain::SoilClass soil = terrain::FindSoilClass(terrain::LoadSoilClasses(vehicle::ReferenceSoilSets()), "lunar_classic");
  const double y0 = 0.5 * t.grid.geometry().size_y();
  nlohmann::json result = {{"vehicle", v.name},
                            {"distance_m", distance_m},
                            {"repeats", repeats},
                            {"collision_rocks", small_rocks.size()}};
  // the two contacts alternate run by run, so that both see the same machine
  std::vector<std::string> kinds;
  if (contact != "soil") kinds.push_back("rigid");
  if (contact != "rigid") kinds.push_back("soil");
  std::vector<std::vector<double>> rtf(kinds.size());
  std::vector<double> sim_s(kinds.size()), step(kinds.size());
  for (int r = 0; r < repeats; ++r) {
    for (size_t c = 0; c < kinds.size(); ++c) {
      vehicle::MultibodyRoverOptions o;
      if (step_s > 0) o.step_s = step_s;
      o.start = {20, y0, *q.Height(20, y0)};
      const vehicle::GroundFn ground = vehicle::TerrainGround(&q);
      o.collision.ground = ground;
      o.collision.rocks = small_rocks;
      vehicle::MultibodyRover rover(v, o,
                                    kinds[c] == "rigid"
                                        ? vehicle::RigidContacts(v.wheel_count(), ground)
                                        : vehicle::SoilContacts(v.wheel_count(), ground, [&soil](double, double) { return &soil; }));
      const vehicle::VelocityControllerParams cp = vehicle::ControllerParamsFor(rover);
      vehicle::VelocityControllerState cs;
      // the navigator holds the line to a point straight ahead, beyond the
      // end so that it never slows down for it
      vehicle::NavigatorParams np;
      np.points = {{20 + distance_m + 20, y0, 0}};
      np.max_speed = 1.0;
      vehicle::NavigatorState ns;
      const auto t0 = Clock::now();
      for (int k = 0; rover.state().position.x() < 20 + distance_m && k * rover.step_s() < 10 * distance_m; ++k) {
        const vehicle::RoverState& st = rover.state();
        vehicle::NavigatorOutput nav;
        vehicle::StepNavigator(np, {st.position.x(), st.position.y(), st.yaw}, rover.step_s(), &ns, &nav);
        vehicle::VelocityControllerOutput out;
        vehicle::StepVelocityController(cp, {nav.v, nav.w}, rover.step_s(), &cs, &out);
        rover.Step({out.steer, out.wheel_speed, -1});
      }
      const double wall = Seconds(t0);
      sim_s[c] = rover.state().time_s;
      rtf[c].push_back(sim_s[c] / wall);
      step[c] = rover.step_s();
    }
  }
  for (size_t c = 0; c < kinds.size(); ++c) {
    std::sort(rtf[c].begin(), rtf[c].end());
    result[kinds[c]] = {{"step_s", step[c]},
                        {"sim_time_s", sim_s[c]},
                        {"real_time_factor_median", rtf[c][rtf[c].size() / 2]},
                        {"real_time_factor_min", rtf[c].front()},
                        {"real_time_factor_max", rtf[c].back()}};
  }
  return result;
}

nlohmann::json BenchSoil(const std::string& vehicle_file, int repeats) {
  SELENE_THROW_UNLESS(repeats >= 1 && repeats <= 99, "--repeats {}: expected 1..99", repeats);
  const auto sets = terrain::LoadSoilClasses(vehicle::ReferenceSoilSets());
  const terrain::SoilClass& lunar = terrain::FindSoilClass(sets, "lunar_classic");
  const vehicle::VehicleDescription v = vehicle::LoadVehicle(vehicle_file);
  nlohmann::json result = {{"vehicle", v.name}, {"repeats", repeats}};

  // cost per wheel-step: one wheel rolling at 1 m/s with 20 % slip,
  // weaving sideways, over gently undulating ground; soil and rigid
  // contacts side by side
  {
    const vehicle::GroundFn ground = [](double x, double y, double* z, Eigen::Vector3d* n) {
      *z = 0.02 * std::sin(0.7 * x) + 0.01 * std::cos(1.3 * y);
      *n = Eigen::Vector3d(-0.014 * std::cos(0.7 * x), 0.013 * std::sin(1.3 * y), 1).normalized();
      return true;
    };
    const int n = 400000;
    std::vector<double> soil_ns, rigid_ns;
    double sink = 0;
    for (int r = 0; r < repeats; ++r) {
      vehicle::SoilWheelContact soil(ground, [&lunar](double, double) { return &lunar; }, {});
      vehicle::RigidWheelContact rigid(ground, {});
      for (int which = 0; which < 2; ++which) {
        vehicle::WheelContact& c = which == 0 ? static_cast<vehicle::WheelContact&>(soil) : rigid;
        vehicle::WheelContactInput in;
        in.radius = v.wheel_radius_m;
        in.width = v.wheel_width_m;
        in.dt = 5e-4;
        in.effective_mass = 60;
        in.linear_velocity = {1.0, 0, 0};
        in.angular_velocity = {0, 1.0 / (0.8 * v.wheel_radius_m), 0};
        vehicle::WheelContactOutput out;
        const auto t0 = Clock::now();
        for (int k = 0; k < n; ++k) {
          const double x = k * 5e-4;
          // weaving sideways: lateral slip as in a turn
          in.center = {x, 0.1 * std::sin(x), v.wheel_radius_m - 0.03 + 0.02 * std::sin(0.7 * x)};
          in.linear_velocity = {1.0, 0.1 * std::cos(x), 0.014 * std::cos(0.7 * x)};
          c.Compute(in, &out);
          sink += out.penetration;
        }
        (which == 0 ? soil_ns : rigid_ns).push_back(Seconds(t0) / n * 1e9);
      }
    }
    result["wheel_step_ns"] = {{"soil_median", Median(soil_ns)}, {"rigid_median", Median(rigid_ns)},
                               {"checksum", sink}};
  }

  // rolling resistance on flat soil at 1 m/s: the ground's torque on the
  // wheels over the wheel radius, as a fraction of the weight
  {
    const Drive d = DriveOn(v, lunar, 0, 1.0, 20, 1.625);
    result["rolling_resistance"] = {{"soil", lunar.name}, {"speed_m_s", d.mean_speed},
                                    {"fraction_of_weight", d.rolling_resistance}};
  }

  // stall grade by bisection: stalled when the second half's mean speed
  // is under a tenth of the 0.5 m/s commanded
  nlohmann::json grades = nlohmann::json::array();
  for (const char* name : {"lunar_classic", "grc1", "grc3"}) {
    const terrain::SoilClass& s = terrain::FindSoilClass(sets, name);
    double lo = 0, hi = 40 * std::numbers::pi / 180;
    for (int it = 0; it < 6; ++it) {
      const double a = 0.5 * (lo + hi);
      (DriveOn(v, s, a, 0.5, 16, 1.625).mean_speed > 0.05 ? lo : hi) = a;
    }
    grades.push_back({{"soil", name},
                      {"stall_grade_deg_low", lo * 180 / std::numbers::pi},
                      {"stall_grade_deg_high", hi * 180 / std::numbers::pi}});
  }
  result["gradeability"] = grades;
  return result;
}

}  // namespace selene::bench
