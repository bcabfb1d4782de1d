// The multibody rover on flat rigid ground: statics and velocity-mode
// kinematics against the geometry.
#include "selene/vehicle/multibody_rover.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <span>
#include <cstdio>
#include <cstring>
#include <numbers>
#include <tuple>

#include <gtest/gtest.h>

#include "selene/runtime/check.h"
#include "selene/vehicle/velocity_controller.h"
#include "support.h"

namespace selene::vehicle {
namespace {

const std::string kLer = selene_test::SourceDir() + "/vehicle/models/ler.yaml";

WheelContacts FlatContacts() { return RigidContacts(6, TerrainGround(nullptr)); }

// At rest on flat ground the six wheel loads carry the whole weight, and by
// the symmetry of the geometry (centre of mass over the middle axle, equal
// springs) each carries a sixth.
TEST(MultibodyRover, StaticWheelLoadsCarryTheWeight) {
  const VehicleDescription v = LoadVehicle(kLer);
  for (const double g : {1.625, 9.81}) {
    MultibodyRoverOptions o;
    o.gravity = g;
    MultibodyRover rover(v, o, FlatContacts());
    for (int k = 0; k < static_cast<int>(8.0 / rover.step_s()); ++k) rover.Step({});
    double sum = 0;
    const std::span<const double> loads(rover.state().normal_force.data(), rover.wheel_count());
    for (double f : loads) sum += f;
    const double weight = v.total_mass_kg() * g;
    std::printf("g %.3f: wheel loads sum %.2f N of %.2f N (%.4f); per wheel %.1f .. %.1f N\n", g, sum, weight,
                sum / weight, *std::min_element(loads.begin(), loads.end()), *std::max_element(loads.begin(), loads.end()));
    EXPECT_NEAR(sum / weight, 1.0, 0.005) << "g = " << g;
    for (double f : loads) EXPECT_NEAR(f / (weight / 6), 1.0, 0.02) << "g = " << g;
    EXPECT_NEAR(rover.state().velocity.norm(), 0.0, 1e-3);
  }
}

struct Drive {
  double speed = 0, yaw_rate = 0;
};

Drive DriveFor(double v_cmd, double w_cmd, double seconds) {
  const VehicleDescription v = LoadVehicle(kLer);
  MultibodyRoverOptions o;
  MultibodyRover rover(v, o, FlatContacts());
  const VelocityControllerParams cp = ControllerParamsFor(rover);
  VelocityControllerState cs;
  const int steps = static_cast<int>(seconds / rover.step_s());
  Drive d;
  int n = 0;
  for (int k = 0; k < steps; ++k) {
    VelocityControllerOutput out;
    const bool go = k * rover.step_s() >= 2;
    StepVelocityController(cp, {go ? v_cmd : 0.0, go ? w_cmd : 0.0}, rover.step_s(), &cs, &out);
    RoverCommand c;
    c.steer = out.steer;
    c.wheel_speed = out.wheel_speed;
    rover.Step(c);
    if (k > steps - 5000) {  // the last 5 s
      d.speed += rover.state().velocity.head<2>().norm();
      d.yaw_rate += rover.state().angular_velocity.z();
      ++n;
    }
  }
  d.speed /= n;
  d.yaw_rate /= n;
  return d;
}

TEST(MultibodyRover, CommandedSpeedAndTurnRadiusOnFlatGround) {
  const Drive straight = DriveFor(1.0, 0.0, 20);
  std::printf("straight: speed %.4f m/s, yaw rate %.5f rad/s\n", straight.speed, straight.yaw_rate);
  EXPECT_NEAR(straight.speed, 1.0, 0.02);
  EXPECT_NEAR(straight.yaw_rate, 0.0, 1e-3);
  const Drive arc = DriveFor(1.0, 0.1, 20);  // radius 10 m
  std::printf("arc: speed %.4f m/s, yaw rate %.5f rad/s, radius %.3f m\n", arc.speed, arc.yaw_rate,
              arc.speed / arc.yaw_rate);
  EXPECT_NEAR(arc.speed, 1.0, 0.02);
  EXPECT_NEAR(arc.speed / arc.yaw_rate, 10.0, 0.3);
}

// The IMU on a rover at rest reads the specific force of gravity, +g up,
// and no rotation; the wheel encoders count what the wheels turn.
TEST(MultibodyRover, ImuAndEncodersReadTheMotion) {
  const VehicleDescription v = LoadVehicle(kLer);
  MultibodyRoverOptions o;
  MultibodyRover rover(v, o, FlatContacts());
  for (int k = 0; k < static_cast<int>(5.0 / rover.step_s()); ++k) rover.Step({});
  const RoverState& st = rover.state();
  EXPECT_NEAR(st.imu_samples, 500, 1);  // 100 Hz for 5 s
  EXPECT_NEAR(st.imu_accel[2], 1.625, 0.01);
  EXPECT_NEAR(st.imu_accel[0], 0.0, 0.01);
  EXPECT_NEAR(st.imu_gyro[2], 0.0, 0.01);
  RoverCommand c;
  for (auto& w : c.wheel_speed) w = 2.0;  // rad/s
  for (int k = 0; k < static_cast<int>(10.0 / rover.step_s()); ++k) rover.Step(c);
  for (int w = 0; w < 6; ++w) {
    // ~2 rad/s for ~10 s (less the spin-up): counts = angle * 4096 / 2 pi
    const double angle = 2.0 * std::numbers::pi * static_cast<double>(rover.state().encoder_count[w]) / 4096;
    EXPECT_NEAR(angle, 20.0, 1.0) << w;
  }
}

// A point turn stays in place: less than 5 cm of drift per revolution.
TEST(MultibodyRover, PointTurnStaysInPlace) {
  const VehicleDescription v = LoadVehicle(kLer);
  MultibodyRoverOptions o;
  MultibodyRover rover(v, o, FlatContacts());
  const VelocityControllerParams cp = ControllerParamsFor(rover);
  VelocityControllerState cs;
  double yaw_turned = 0;
  // settle, let the wheels steer for the turn, then turn one full revolution
  Eigen::Vector3d start = Eigen::Vector3d::Zero();
  for (int k = 0;; ++k) {
    const double t = k * rover.step_s();
    VelocityControllerOutput out;
    StepVelocityController(cp, {0.0, t < 1 ? 0.0 : 0.2}, rover.step_s(), &cs, &out);
    rover.Step({out.steer, out.wheel_speed, -1});
    if (k == 999) start = rover.state().position;
    if (t >= 1) yaw_turned += rover.state().angular_velocity.z() * rover.step_s();
    if (yaw_turned >= 2 * M_PI || t > 120) break;
  }
  const double drift = (rover.state().position - start).head<2>().norm();
  std::printf("point turn: %.3f rad turned, drift %.4f m\n", yaw_turned, drift);
  EXPECT_GE(yaw_turned, 2 * M_PI);
  EXPECT_LT(drift, 0.05);
}

// Active suspension: the commanded ride height is reached within 1 cm.
TEST(MultibodyRover, RideHeightIsReached) {
  const VehicleDescription v = LoadVehicle(kLer);
  MultibodyRoverOptions o;
  MultibodyRover rover(v, o, FlatContacts());
  for (int k = 0; k < static_cast<int>(5.0 / rover.step_s()); ++k) rover.Step({});
  const double nominal_z = rover.state().position.z();
  for (const double ride : {v.ride_height_max_m, v.ride_height_min_m}) {
    RoverCommand c;
    c.ride_height = ride;
    for (int k = 0; k < static_cast<int>(8.0 / rover.step_s()); ++k) rover.Step(c);
    const double change = rover.state().position.z() - nominal_z;
    std::printf("ride height %.2f m: chassis moved %.4f m (commanded %.4f)\n", ride, change,
                ride - v.ride_height_nominal_m);
    EXPECT_NEAR(change, ride - v.ride_height_nominal_m, 0.01);
  }
}

}  // namespace
}  // namespace selene::vehicle

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "selene/terrain/synthetic.h"
#include "selene/terrain/terrain_query.h"
#include "selene/terrain/tile_cache.h"
#include "selene/vehicle/navigator.h"
#include "selene/vehicle/soil_contact.h"

namespace selene::vehicle {
namespace {

// The contacts a rover test runs on: the rigid one, and the soil model on
// the classic lunar soil.
WheelContacts ContactsFor(const std::string& kind, const GroundFn& ground) {
  if (kind == "rigid") return RigidContacts(6, ground);
  static const terrain::SoilClass lunar =
      terrain::FindSoilClass(terrain::LoadSoilClasses(ReferenceSoilSets()), "lunar_classic");
  return SoilContacts(6, ground, [](double, double) { return &lunar; });
}

// A 20 cm step under the front-left wheel's track: the body's response is
// bounded and damped out, at each contact's validated step.
TEST(MultibodyRover, StepUnderOneWheelIsDampedAndBounded) {
  const VehicleDescription v = LoadVehicle(kLer);
  for (const std::string kind : {"rigid", "soil"}) {
    MultibodyRoverOptions o;
    MultibodyRover rover(v, o, ContactsFor(kind, [](double x, double y, double* z, Eigen::Vector3d* n) {
      *z = (x > 5.0 && y > 0.5) ? 0.2 : 0.0;  // the step, on the left side only
      *n = Eigen::Vector3d::UnitZ();
      return true;
    }));
    const VelocityControllerParams cp = ControllerParamsFor(rover);
    VelocityControllerState cs;
    double max_roll = 0, max_susp = 0;
    std::vector<double> roll_tail;
    const int steps = static_cast<int>(30.0 / rover.step_s()), tail = static_cast<int>(25.0 / rover.step_s());
    for (int k = 0; k < steps; ++k) {
      VelocityControllerOutput out;
      // drive until the front-left wheel is up the step, then stop
      const bool drive = rover.state().position.x() < 5.0 + 0.5 * v.wheelbase_m + 0.6;
      StepVelocityController(cp, {drive ? 0.5 : 0.0, 0.0}, rover.step_s(), &cs, &out);
      rover.Step({out.steer, out.wheel_speed, -1});
      max_roll = std::max(max_roll, std::abs(rover.state().roll));
      for (double s : rover.state().suspension) max_susp = std::max(max_susp, std::abs(s));
      if (k >= tail) roll_tail.push_back(rover.state().roll);
    }
    const auto [lo, hi] = std::minmax_element(roll_tail.begin(), roll_tail.end());
    std::printf("%s, %.1f ms: 20 cm step: max roll %.4f rad, max suspension travel %.3f m, roll swing in the last 5 s "
                "%.2e rad\n",
                kind.c_str(), rover.step_s() * 1e3, max_roll, max_susp, *hi - *lo);
    EXPECT_LT(max_roll, 0.2) << kind;         // bounded: no tip-over, no wild motion
    EXPECT_LT(max_susp, 0.3 + 0.15) << kind;  // inside the bump stops
    EXPECT_LT(*hi - *lo, 1e-3) << kind;       // damped: at rest again
    EXPECT_GT(rover.state().position.x(), 5.0 + 0.5 * v.wheelbase_m) << kind << ": did not climb the step";
  }
}

// The navigator drives the multibody rover through its points, each within 3 m.
TEST(MultibodyRover, NavigatorReachesEveryPoint) {
  const VehicleDescription v = LoadVehicle(kLer);
  MultibodyRoverOptions o;
  o.step_s = 2e-3;
  MultibodyRover rover(v, o, FlatContacts());
  const VelocityControllerParams cp = ControllerParamsFor(rover);
  VelocityControllerState cs;
  NavigatorParams np;
  np.points = {{20, 0, 0}, {20, 15, 5}, {0, 15, 0}};
  np.max_speed = 1.5;
  np.max_yaw_rate = 0.3;
  NavigatorState ns;
  std::vector<double> closest(np.points.size(), 1e9);
  for (int k = 0; k < 150000 && !ns.done; ++k) {
    const RoverState& st = rover.state();
    NavigatorOutput nav;
    const size_t before = ns.next;
    StepNavigator(np, {st.position.x(), st.position.y(), st.yaw}, rover.step_s(), &ns, &nav);
    if (before < np.points.size())
      closest[before] =
          std::min(closest[before], std::hypot(np.points[before].x - st.position.x(), np.points[before].y - st.position.y()));
    VelocityControllerOutput out;
    StepVelocityController(cp, {nav.v, nav.w}, rover.step_s(), &cs, &out);
    rover.Step({out.steer, out.wheel_speed, -1});
  }
  EXPECT_TRUE(ns.done);
  EXPECT_EQ(ns.reached, 3);
  for (size_t k = 0; k < closest.size(); ++k) EXPECT_LE(closest[k], 3.0) << k;
}

}  // namespace
}  // namespace selene::vehicle

namespace selene::vehicle {
namespace {

// A 100 m drive over rough synthetic terrain at the default step and at half
// of it: end positions within 1 % of the distance. Also prints the real-time
// factor (a figure, not an assertion).
TEST(MultibodyRover, HalvingTheStepChangesA100mDriveByLessThan1Percent) {
  namespace fs = std::filesystem;
  terrain::SyntheticParams sp = terrain::RoughGroundParams(300);
  // no rocks: their contacts are events that make trajectories diverge
  // (a wheel meets a rock or just misses it); the rock tests check them
  sp.rocks = false;
  const terrain::SyntheticTerrain t = terrain::GenerateSynthetic(sp);
  const fs::path dir = selene_test::TempDir("rough");
  terrain::WriteCache(t.grid, terrain::CacheIndex{}, dir, 64);
  terrain::TileCache cache(dir, 64 << 20);
  terrain::TerrainQuery q(&cache);
  const GroundFn ground = TerrainGround(&q);
  const VehicleDescription v = LoadVehicle(kLer);
  for (const std::string kind : {"rigid", "soil"}) {
    const auto drive = [&](double step, double* wall_s) {
      MultibodyRoverOptions o;
      o.step_s = step;
      o.start = {20, 75, *q.Height(20, 75)};
      o.collision.ground = ground;  // the body against the heightfield window
      MultibodyRover rover(v, o, ContactsFor(kind, ground));
      const VelocityControllerParams cp = ControllerParamsFor(rover);
      VelocityControllerState cs;
      const auto t0 = std::chrono::steady_clock::now();
      for (int k = 0; rover.state().position.x() < 120 && k * step < 400; ++k) {
        VelocityControllerOutput out;
        StepVelocityController(cp, {k * step < 1 ? 0.0 : 1.0, 0.0}, step, &cs, &out);
        rover.Step({out.steer, out.wheel_speed, -1});
      }
      *wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      // energy bookkeeping over the run: electrical in = wheel work + losses
      const RoverState& st = rover.state();
      const double out = st.wheel_work_J + st.copper_loss_J + st.motor_damping_loss_J + st.gear_loss_J;
      std::printf("  %s, step %.2f ms: electrical %.1f J = wheel work %.1f + copper %.1f + damping %.1f + gear %.1f "
                  "J (%.3f %%)\n",
                  kind.c_str(), step * 1e3, st.electrical_energy_J, st.wheel_work_J, st.copper_loss_J,
                  st.motor_damping_loss_J, st.gear_loss_J, 100 * (out - st.electrical_energy_J) / st.electrical_energy_J);
      EXPECT_NEAR(out / st.electrical_energy_J, 1.0, 0.01) << kind;
      return std::tuple{st.position, st.time_s, st.electrical_energy_J};
    };
    const double step = ContactsFor(kind, ground)[0]->ValidatedStep();  // the default, validated here
    double wall1 = 0, wall2 = 0;
    const auto [p1, t1, e1] = drive(step, &wall1);
    const auto [p2, t2, e2] = drive(step / 2, &wall2);
    const double diff = (p1 - p2).head<2>().norm();
    std::printf("%s: 100 m over rough terrain: end points %.3f m apart (%.3f %%), times %.2f / %.2f s, drive energy "
                "%.1f / %.1f kJ (%.3f %%); real-time factor %.0fx at %.1f ms, %.0fx at %.2f ms\n",
                kind.c_str(), diff, diff, t1, t2, e1 / 1e3, e2 / 1e3, 100 * std::abs(e1 - e2) / e2, t1 / wall1,
                step * 1e3, t2 / wall2, step * 500);
    EXPECT_LT(diff, 1.0) << kind;  // 1 % of 100 m
    EXPECT_NEAR(t1, t2, 0.01 * t1) << kind;
    EXPECT_NEAR(e1 / e2, 1.0, 0.01) << kind;
  }
}

}  // namespace
}  // namespace selene::vehicle

namespace selene::vehicle {
namespace {

struct Pass {
  double max_x = 0, max_contact_force = 0, max_susp_front_left = 0;
  int max_rock_contacts = 0, max_active_rocks = 0;
  int64_t window_moves = 0;
};

// Drives straight at 1 m/s for the given time on ground `wheels` (what the
// wheel contacts stand on) with body collisions against `body` (null:
// none) and the given rocks.
Pass DriveThrough(const GroundFn& wheels, const GroundFn& body, std::vector<terrain::Rock> rocks, double seconds) {
  const VehicleDescription v = LoadVehicle(kLer);
  MultibodyRoverOptions o;
  o.collision.ground = body;
  o.collision.rocks = std::move(rocks);
  o.collision.window_m = 16;
  MultibodyRover rover(v, o, ContactsFor("soil", wheels));
  const VelocityControllerParams cp = ControllerParamsFor(rover);
  VelocityControllerState cs;
  Pass p;
  for (int k = 0; k < static_cast<int>(seconds / rover.step_s()); ++k) {
    VelocityControllerOutput out;
    StepVelocityController(cp, {1.0, 0.0}, rover.step_s(), &cs, &out);
    rover.Step({out.steer, out.wheel_speed, -1});
    p.max_x = std::max(p.max_x, rover.state().position.x());
    p.max_contact_force = std::max(p.max_contact_force, rover.state().body_contact_force);
    p.max_rock_contacts = std::max(p.max_rock_contacts, rover.state().rock_contacts);
    p.max_active_rocks = std::max(p.max_active_rocks, rover.state().active_rocks);
    p.max_susp_front_left = std::max(p.max_susp_front_left, rover.state().suspension[0]);
  }
  p.window_moves = rover.state().collision_window_moves;
  return p;
}

// A ridge 0.8 m high between the wheel tracks: the wheels pass beside it,
// the body (0.5 m of clearance) does not -- it stops against it, through
// the heightfield window, where the window's ramp from the post at 8 m to
// the one at 8.5 m reaches the belly (whatever the window's centre when it
// was last moved); without body collisions it would drive through.
TEST(MultibodyRover, BodyMeetsTheTerrainThroughTheHeightfieldWindow) {
  const GroundFn flat = TerrainGround(nullptr);
  const GroundFn ridge = [](double x, double y, double* z, Eigen::Vector3d* n) {
    *z = (std::abs(y) < 0.8 && x > 8 && x < 10) ? 0.8 : 0.0;
    *n = Eigen::Vector3d::UnitZ();
    return true;
  };
  const VehicleDescription v = LoadVehicle(kLer);
  const Pass blocked = DriveThrough(flat, ridge, {}, 20);
  const Pass ghost = DriveThrough(flat, nullptr, {}, 20);
  std::printf("ridge: with body collisions the centre stops at x %.2f m (contact force up to %.0f N); without, "
              "it reaches %.2f m\n",
              blocked.max_x, blocked.max_contact_force, ghost.max_x);
  const double ramp_at_belly = 8.0 + 0.5 * v.belly_clearance_m / 0.8;
  EXPECT_NEAR(blocked.max_x, ramp_at_belly - 0.5 * v.body_length_m, 0.1);
  EXPECT_GT(blocked.max_contact_force, 100.0);
  EXPECT_GT(ghost.max_x, 15.0);
  // the window follows the rover: 16 m wide, re-centred every 4 m
  const Pass long_drive = DriveThrough(flat, flat, {}, 30);
  EXPECT_GE(long_drive.window_moves, 6);
  EXPECT_LT(long_drive.max_contact_force, 1.0);  // flat ground never touches the body
}

// A rock smaller than the grid resolves (0.3 m across, 0.2 m high) in the
// left wheels' track: each wheel climbs it in turn, and the suspension
// shows it. A rock 100 m away never enters the world.
TEST(MultibodyRover, WheelsClimbRocksTheGridDoesNotResolve) {
  const GroundFn flat = TerrainGround(nullptr);
  const VehicleDescription v = LoadVehicle(kLer);
  const std::vector<terrain::Rock> rocks = {{6.0, 0.5 * v.track_m, 0.3, 0.2}, {100.0, 0.0, 1.0, 0.5}};
  const Pass with = DriveThrough(flat, flat, rocks, 16);
  const Pass without = DriveThrough(flat, flat, {}, 16);
  std::printf("rock: front-left suspension up to %.3f m with it (%d contacts), %.3f m without; %.2f / %.2f m "
              "driven\n",
              with.max_susp_front_left, with.max_rock_contacts, without.max_susp_front_left, with.max_x,
              without.max_x);
  EXPECT_GT(with.max_rock_contacts, 0);
  EXPECT_GT(with.max_susp_front_left, without.max_susp_front_left + 0.06);
  EXPECT_GT(with.max_x, 6.0 + v.wheelbase_m);  // the rear wheel over it too
  EXPECT_LT(with.max_x, without.max_x);        // climbing costs time
  EXPECT_EQ(with.max_active_rocks, 1);
}

// Bullet's own contact for a multibody removes a fifth of the depth each
// step as velocity (0.2 d / dt: 40 m/s for 10 cm at 0.5 ms). The body's
// contacts are a spring-damper instead: a rover started with its belly
// 10 cm into a mound rises out of it no faster than that spring can push
// it, d sqrt(k / m), and alike at any step.
TEST(MultibodyRover, BodyInTheGroundIsPushedOutByTheContactSpring) {
  const VehicleDescription v = LoadVehicle(kLer);
  const double depth = 0.1;
  const GroundFn mound = [&](double x, double y, double* z, Eigen::Vector3d* n) {
    *z = (std::abs(x) < 1.5 && std::abs(y) < 0.6) ? v.belly_clearance_m + depth : 0.0;
    *n = Eigen::Vector3d::UnitZ();
    return true;
  };
  for (const double step : {5e-4, 4e-3}) {
    MultibodyRoverOptions o;
    o.step_s = step;
    o.collision.ground = mound;  // the body only: the wheels stand on flat ground
    MultibodyRover rover(v, o, RigidContacts(6, TerrainGround(nullptr)));
    double max_up = 0;
    for (int k = 0; k < static_cast<int>(2.0 / step); ++k) {
      rover.Step({});
      max_up = std::max(max_up, rover.state().velocity.z());
    }
    const double bound = depth * std::sqrt(o.collision.contact_stiffness_N_m / (v.chassis_mass_kg + v.cabin_mass_kg));
    std::printf("belly %.0f cm in the ground, %.1f ms steps: rises at up to %.3f m/s (spring bound %.2f m/s)\n",
                depth * 100, step * 1e3, max_up, bound);
    EXPECT_GT(max_up, 0.0);
    EXPECT_LT(max_up, bound) << step;
  }
}

TEST(MultibodyRover, BadCollisionOptionsAreRejected) {
  const VehicleDescription v = LoadVehicle(kLer);
  MultibodyRoverOptions o;
  o.collision.ground = TerrainGround(nullptr);
  o.collision.spacing_m = 0.001;
  EXPECT_THROW(MultibodyRover(v, o, RigidContacts(6, TerrainGround(nullptr))), Error);
  o.collision.spacing_m = 0.5;
  o.collision.rocks = {{1, 1, 0, 0.2}};
  EXPECT_THROW(MultibodyRover(v, o, RigidContacts(6, TerrainGround(nullptr))), Error);
  o.collision.rocks.clear();
  o.collision.contact_stiffness_N_m = 0;
  EXPECT_THROW(MultibodyRover(v, o, RigidContacts(6, TerrainGround(nullptr))), Error);
}

}  // namespace
}  // namespace selene::vehicle

namespace selene::vehicle {
namespace {

// The terrain of `selene terrain synth --size 257 --spacing 0.5 --seed 8
// --fbm-rms 1` (the default craters and Surveyor 3 rocks up to 2 m high),
// here with post (0, 0) at the origin: the ground the navigator-driven
// rover was launched into the air from.
struct RoughGround {
  RoughGround() {
    terrain::SyntheticParams sp;
    sp.size = 257;
    sp.spacing_m = 0.5;
    sp.seed = 8;
    sp.fbm_rms_m = 1.0;
    const std::filesystem::path dir = selene_test::TempDir("rougher");
    terrain::WriteCache(terrain::GenerateSynthetic(sp).grid, terrain::CacheIndex{}, dir, 64);
    cache = std::make_unique<terrain::TileCache>(dir, 64 << 20);
    query = std::make_unique<terrain::TerrainQuery>(cache.get());
    ground = TerrainGround(query.get());
  }
  std::unique_ptr<terrain::TileCache> cache;
  std::unique_ptr<terrain::TerrainQuery> query;
  GroundFn ground;
};

RoughGround& Rough() {
  static RoughGround g;
  return g;
}

// PlaceOnGround: on a plane it is the plane's own start (no lift, the
// chassis along the grade); on rough ground neither a wheel nor the body
// starts in the ground.
TEST(MultibodyRover, PlaceOnGroundStandsTheRoverOnTheGround) {
  const VehicleDescription v = LoadVehicle(kLer);
  MultibodyRoverOptions flat;
  PlaceOnGround(v, TerrainGround(nullptr), 3, -2, 0.4, &flat);
  EXPECT_EQ(flat.start, Eigen::Vector3d(3, -2, 0));
  EXPECT_EQ(flat.start_yaw, 0.4);
  EXPECT_EQ(flat.start_pitch, 0.0);
  EXPECT_EQ(flat.start_roll, 0.0);
  const double grade = 0.2;
  MultibodyRoverOptions up, across;
  PlaceOnGround(v, InclinedPlane(grade), 10, 5, 0, &up);  // heading up the grade
  EXPECT_NEAR(up.start.z(), 10 * std::tan(grade), 1e-9);
  EXPECT_NEAR(up.start_pitch, grade, 1e-12);
  EXPECT_NEAR(up.start_roll, 0, 1e-12);
  PlaceOnGround(v, InclinedPlane(grade), 10, 5, std::numbers::pi / 2, &across);  // north: the left side is downhill
  EXPECT_NEAR(across.start.z(), 10 * std::tan(grade), 1e-9);
  EXPECT_NEAR(across.start_pitch, 0, 1e-12);
  EXPECT_NEAR(across.start_roll, -grade, 1e-12);

  const GroundFn& ground = Rough().ground;
  for (int i = 0; i < 6; ++i) {
    for (int j = 0; j < 6; ++j) {
      const double x = 20 + 16 * i, y = 20 + 16 * j, yaw = 0.9 * (i + 6 * j);
      MultibodyRoverOptions o;
      o.collision.ground = ground;
      PlaceOnGround(v, ground, x, y, yaw, &o);
      MultibodyRover rover(v, o, RigidContacts(6, ground));
      rover.Step({});
      // one 0.5 ms step from rest sinks nothing measurable
      const RoverState& st = rover.state();
      for (int w = 0; w < 6; ++w) EXPECT_LT(st.sinkage[w], 1e-5) << x << ", " << y << " wheel " << w;
      EXPECT_EQ(st.body_contact_force, 0.0) << x << ", " << y;
    }
  }
}

struct RoughDrive {
  double max_above = -1e9, max_speed = 0, max_gain_J = -1e9, path = 0;
};

// Drives from a placed start towards a point 40 m ahead at the commanded
// speed. Figures: how high the centre of mass gets over the ground under
// it (less its nominal height), the top speed, the path, and by how much
// the mechanical energy (kinetic and gravitational, of the whole mass at
// the chassis' motion, and the suspension springs' with their preload)
// ever exceeds the start's plus the work of the drive joints.
RoughDrive DriveRough(const std::string& kind, double x0, double y0, double yaw, double speed, double seconds) {
  const VehicleDescription v = LoadVehicle(kLer);
  const GroundFn& ground = Rough().ground;
  MultibodyRoverOptions o;
  o.collision.ground = ground;
  PlaceOnGround(v, ground, x0, y0, yaw, &o);
  MultibodyRover rover(v, o, ContactsFor(kind, ground));
  const VelocityControllerParams cp = ControllerParamsFor(rover);
  VelocityControllerState cs;
  NavigatorParams np;
  np.points = {{x0 + 40 * std::cos(yaw), y0 + 40 * std::sin(yaw), 0}};
  np.max_speed = speed;
  NavigatorState ns;
  const double mass = v.total_mass_kg();
  const double k = v.spring_stiffness_N_m * v.spring_mount_fraction;
  const double preload = (v.chassis_mass_kg + v.cabin_mass_kg) * o.gravity / 6;
  const auto energy = [&](const RoverState& st) {
    double e = 0.5 * mass * st.velocity.squaredNorm() + mass * o.gravity * st.position.z();
    for (double q : st.suspension) e += preload * q + 0.5 * k * q * q;
    return e;
  };
  const double e0 = energy(rover.state());
  RoughDrive d;
  Eigen::Vector3d prev = rover.state().position;
  for (int n = 0; n < static_cast<int>(seconds / rover.step_s()); ++n) {
    const RoverState& st = rover.state();
    NavigatorOutput nav;
    StepNavigator(np, {st.position.x(), st.position.y(), st.yaw}, rover.step_s(), &ns, &nav);
    VelocityControllerOutput out;
    StepVelocityController(cp, {nav.v, nav.w}, rover.step_s(), &cs, &out);
    rover.Step({out.steer, out.wheel_speed, -1});
    d.max_above = std::max(d.max_above, st.position.z() - *Rough().query->Height(st.position.x(), st.position.y()) -
                                            v.cg_height_m);
    d.max_speed = std::max(d.max_speed, st.velocity.norm());
    d.max_gain_J = std::max(d.max_gain_J, energy(st) - e0 - st.wheel_work_J);
    d.path += (st.position - prev).norm();
    prev = st.position;
  }
  std::printf("%s from (%.0f, %.0f) heading %.2f at %.1f m/s for %.0f s: path %.2f m, centre of mass up to %.2f m "
              "above its height over the ground under it, speed up to %.2f m/s, energy gain over the drive's work "
              "up to %.0f J\n",
              kind.c_str(), x0, y0, yaw, speed, seconds, d.path, d.max_above, d.max_speed, d.max_gain_J);
  return d;
}

// The navigator-driven rover over that ground stays on it. The first three
// starts are where the rover used to be spawned into the ground (the first
// is the `selene run` repro at (-20, 0): the body 0.25 m into the
// collision window, wheels up to 0.7 m into the terrain) and launched; on
// the last leg the body meets a rock face at 1.5 m/s, where Bullet's
// default multibody contact pushed the centimetres it penetrated out at
// metres per second and flew the rover.
TEST(MultibodyRover, NavigatorDriveOverRoughTerrainStaysOnTheGround) {
  const VehicleDescription v = LoadVehicle(kLer);
  struct Leg {
    std::string kind;
    double x, y, yaw, speed, seconds;
  };
  const std::vector<Leg> legs = {{"soil", 44, 64, 0, 1.0, 10},   {"rigid", 44, 64, 0, 1.0, 10},
                                 {"soil", 74, 45, 4.9, 1.0, 10}, {"rigid", 74, 45, 4.9, 1.0, 10},
                                 {"rigid", 54, 45, 3.5, 1.0, 10}, {"rigid", 64, 24, 3.05, 1.5, 8}};
  for (const Leg& l : legs) {
    const RoughDrive d = DriveRough(l.kind, l.x, l.y, l.yaw, l.speed, l.seconds);
    const std::string where = l.kind + " from " + std::to_string(l.x) + ", " + std::to_string(l.y);
    // 1 kJ raises the 3 t rover 0.2 m on the Moon; a launch gains tens of kJ to tens of MJ
    EXPECT_LT(d.max_gain_J, 1000.0) << where;
    // climbing rocks up to 2 m high, never metres above them
    EXPECT_LT(d.max_above, 2.0) << where;
    EXPECT_LT(d.max_speed, 2 * l.speed + 0.5) << where;
    EXPECT_LT(d.path, 1.3 * l.speed * l.seconds) << where;
    EXPECT_GT(d.path, 0.2 * l.speed * l.seconds) << where;
  }
}

// Every number of the state that the next step starts from, bit for bit.
void ExpectSameBits(const RoverState& a, const RoverState& b) {
  const auto same = [](double x, double y) { return std::memcmp(&x, &y, sizeof x) == 0; };
  for (int i = 0; i < 3; ++i) {
    EXPECT_TRUE(same(a.position[i], b.position[i])) << i << ": " << a.position[i] << " vs " << b.position[i];
    EXPECT_TRUE(same(a.velocity[i], b.velocity[i])) << i;
    EXPECT_TRUE(same(a.imu_accel[i], b.imu_accel[i])) << i;
  }
  ASSERT_EQ(a.coordinates.joints, b.coordinates.joints);
  for (int j = 0; j < a.coordinates.joints; ++j) {
    EXPECT_TRUE(same(a.coordinates.q[j], b.coordinates.q[j])) << j;
    EXPECT_TRUE(same(a.coordinates.qd[j], b.coordinates.qd[j])) << j;
  }
  for (int k = 0; k < a.wheels; ++k) {
    EXPECT_TRUE(same(a.drive[k].speed_integral_rad, b.drive[k].speed_integral_rad)) << k;
    EXPECT_TRUE(same(a.contact_history[k].plastic_sinkage_m, b.contact_history[k].plastic_sinkage_m)) << k;
    EXPECT_TRUE(same(a.contact_history[k].slip_x, b.contact_history[k].slip_x)) << k;
    EXPECT_EQ(a.encoder_count[k], b.encoder_count[k]) << k;
  }
  EXPECT_TRUE(same(a.electrical_energy_J, b.electrical_energy_J));
  EXPECT_TRUE(same(a.time_s, b.time_s));
  EXPECT_EQ(a.imu_samples, b.imu_samples);
  EXPECT_EQ(a.collision_window_moves, b.collision_window_moves);
}

// The rover's state is plain data: a copy restored, into the same rover or
// a second one built alike, steps on to the same bits as the rover that
// went on from it -- the speed loops' integrators, the IMU's noise stream,
// the encoders, the soil's ruts and relaxed slips, the collision window.
TEST(MultibodyRover, RestoredStateStepsOnToTheSameBits) {
  const VehicleDescription v = LoadVehicle(kLer);
  static const terrain::SoilClass lunar = terrain::FindSoilClass(
      terrain::LoadSoilClasses(selene_test::SourceDir() + "/terrain_cache/soils/reference_sets.json"), "lunar_classic");
  const auto make = [&] {
    MultibodyRoverOptions o;
    o.collision.ground = TerrainGround(nullptr);  // a window streamed along, never touched
    o.collision.window_m = 8;
    o.imu.gyro_noise = 1e-3;
    return std::make_unique<MultibodyRover>(
        v, o, SoilContacts(6, TerrainGround(nullptr), [](double, double) { return &lunar; }));
  };
  auto rover = make();
  const VelocityControllerParams cp = ControllerParamsFor(*rover);
  VelocityControllerState cs;
  const auto drive = [&](MultibodyRover* r, VelocityControllerState* s, int steps) {
    for (int k = 0; k < steps; ++k) {
      VelocityControllerOutput out;
      StepVelocityController(cp, {1.2, 0.1}, r->step_s(), s, &out);
      r->Step({out.steer, out.wheel_speed, -1});
    }
  };
  drive(rover.get(), &cs, 1500);
  const RoverState saved = rover->state();
  const VelocityControllerState saved_controller = cs;
  drive(rover.get(), &cs, 1500);
  const RoverState went_on = rover->state();
  EXPECT_GT(went_on.collision_window_moves, saved.collision_window_moves);  // the window moved meanwhile
  // back into the same rover
  rover->Restore(saved);
  cs = saved_controller;
  drive(rover.get(), &cs, 1500);
  ExpectSameBits(rover->state(), went_on);
  // into a second rover
  auto twin = make();
  twin->Restore(saved);
  VelocityControllerState twin_cs = saved_controller;
  drive(twin.get(), &twin_cs, 1500);
  ExpectSameBits(twin->state(), went_on);
  // a state of another layout does not fit
  const VehicleDescription lrv = LoadVehicle(selene_test::SourceDir() + "/vehicle/models/lrv.yaml");
  MultibodyRover four(lrv, {}, RigidContacts(4, TerrainGround(nullptr)));
  EXPECT_THROW(four.Restore(saved), Error);
}

// Advance substeps a tick; a tick that is no whole number of steps is refused.
TEST(MultibodyRover, AdvanceSubstepsATick) {
  const VehicleDescription v = LoadVehicle(kLer);
  MultibodyRoverOptions o;
  o.step_s = 0.002;
  MultibodyRover a(v, o, FlatContacts()), b(v, o, FlatContacts());
  RoverCommand c;
  c.wheel_speed.fill(1.0);
  EXPECT_EQ(a.Advance(0.01, c), 5);
  for (int k = 0; k < 5; ++k) b.Step(c);
  ExpectSameBits(a.state(), b.state());
  EXPECT_THROW(a.Advance(0.003, c), Error);
  EXPECT_THROW(a.Advance(0, c), Error);
}

}  // namespace
}  // namespace selene::vehicle
