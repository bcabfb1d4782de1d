// The shipped vehicle files in the multibody rover against independent
// references: Bekker's closed forms for a rigid wheel's static sinkage and
// compaction resistance (J.Y. Wong, Theory of Ground Vehicles, 4th ed.,
// sec. 2.4: z0 = [3 W / ((3 - n)(k_c + b k_phi) sqrt(D))]^(2 / (2n + 1)),
// R_c = (k_c + b k_phi) z0^(n + 1) / (n + 1)), the series motor's steady
// state under that load, the rocker-bogie's static load shares from the
// moment balance of its links, and the published figures of the LRV.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numbers>
#include <span>

#include <gtest/gtest.h>

#include "selene/runtime/check.h"
#include "selene/vehicle/multibody_rover.h"
#include "selene/vehicle/soil_contact.h"
#include "selene/vehicle/velocity_controller.h"
#include "support.h"

namespace selene::vehicle {
namespace {

namespace fs = std::filesystem;
using terrain::SoilClass;

const fs::path kFidelityModels = fs::path(selene_test::SourceDir()) / "vehicle/models";
constexpr double kFidelityMoonG = 1.625;
constexpr double kFidelityPi = std::numbers::pi;

const SoilClass& LunarClassic() {
  static const SoilClass s = terrain::FindSoilClass(
      terrain::LoadSoilClasses(fs::path(selene_test::SourceDir()) / "terrain_cache/soils/reference_sets.json"),
      "lunar_classic");
  return s;
}

// Bekker's rigid wheel (Wong sec. 2.4): static sinkage and compaction
// resistance under a load W (N) for a wheel of diameter D and width b.
struct BekkerFigures {
  double sinkage_m = 0, resistance_N = 0;
};
BekkerFigures BekkerWheel(const SoilClass& s, double load, double diameter, double width) {
  const double k = s.k_c + width * s.k_phi;  // N/m^(n+1)
  BekkerFigures b;
  b.sinkage_m = std::pow(3 * load / ((3 - s.n) * k * std::sqrt(diameter)), 2 / (2 * s.n + 1));
  b.resistance_N = k * std::pow(b.sinkage_m, s.n + 1) / (s.n + 1);
  return b;
}

std::unique_ptr<MultibodyRover> OnSoil(const VehicleDescription& v, const GroundFn& ground, double pitch = 0) {
  MultibodyRoverOptions o;
  o.gravity = kFidelityMoonG;
  o.start_pitch = pitch;
  return std::make_unique<MultibodyRover>(
      v, o, SoilContacts(v.wheel_count(), ground, [](double, double) { return &LunarClassic(); }));
}

RoverCommand Straight(double wheel_speed) {
  RoverCommand c;
  c.wheel_speed.fill(wheel_speed);
  return c;
}

void RunFor(MultibodyRover* r, double seconds, const RoverCommand& c) {
  for (int k = 0; k < static_cast<int>(seconds / r->step_s()); ++k) r->Step(c);
}

// One LRV wheel on lunar_classic under a quarter of the loaded vehicle's
// lunar weight, on a rig: its centre free to move vertically under the
// load (put on over 3 s), its spin free (a towed wheel), drawn forward at
// `speed`. Returns the settled sinkage, the ground's pull along the travel
// (- the motion resistance) and the load.
struct WheelOnRig {
  double sinkage_m = 0, pull_N = 0, load_N = 0;
};
WheelOnRig LrvWheelOnRig(double speed) {
  const VehicleDescription v = LoadVehicle(kFidelityModels / "lrv.yaml");
  SoilWheelContact c(InclinedPlane(0), [](double, double) { return &LunarClassic(); }, {});
  WheelOnRig rig;
  rig.load_N = v.total_mass_kg() * kFidelityMoonG / 4;
  const double r = v.wheel_radius_m, m = v.wheel_mass_kg, spin_inertia = 0.5 * m * r * r, dt = 5e-4;
  double z = r, vz = 0, x = 0, omega = 0;
  const int steps = static_cast<int>(12.0 / dt), from = static_cast<int>(9.0 / dt);
  for (int k = 0; k < steps; ++k) {
    const double t = k * dt, drawn = t < 4 ? 0.0 : speed;
    WheelContactInput in;
    in.center = {x, 0, z};
    in.linear_velocity = {drawn, 0, vz};
    in.angular_velocity = {0, omega, 0};
    in.radius = r;
    in.width = v.wheel_width_m;
    in.effective_mass = m;
    in.dt = dt;
    WheelContactOutput out;
    c.Compute(in, &out);
    const double load = rig.load_N * std::min(1.0, t / 3);
    vz += dt * (out.force.z() - load) / m;
    z += dt * vz;
    omega += dt * out.torque.y() / spin_inertia;
    x += dt * drawn;
    if (k >= from) {
      rig.pull_N += out.force.x() / (steps - from);
      rig.sinkage_m += out.penetration / (steps - from);
    }
  }
  return rig;
}

// Standing: Bekker's pressure under both sides of the bottom, W = 2 b k
// sqrt(D) z^(n + 1/2) I(n) with I(1) = 2/3 (the soil model's own test
// derives it); rolling: the front half alone and the compaction resistance
// above (Wong sec. 2.4).
// Bekker's rigid wheel takes the pressure k z^n greatest at the bottom;
// Wong and Reece put its peak ahead, at theta_m = c1 theta_f, the rear part
// a mirror of the front (soil_contact.h), which carries less load at a
// given sinkage and so sinks deeper. For n = 1 and small angles, with
// a = c1 and the integrals of (theta_f^2 - theta^2) / 2 over each part:
// the load is L(a) of Bekker's at the same sinkage,
//   L(a) = 3 (2/3 - a + a^3 / 3) / (2 (1 - a)),
// and the horizontal resistance Q(a) of Bekker's,
//   Q(a) = 8 [(1/8 - a^2/4 + a^4/8) + (a / (1 - a))^2 G(a)],
//   G(a) = [u - u^2/2 - u^3/3 + u^4/4]_a^1 / 2.
double WongReeceLoadFactor(double a) { return 3 * (2.0 / 3 - a + a * a * a / 3) / (2 * (1 - a)); }
double WongReeceResistanceFactor(double a) {
  const auto g = [](double u) { return u - u * u / 2 - u * u * u / 3 + u * u * u * u / 4; };
  const double rear = (a / (1 - a)) * (a / (1 - a)) * (g(1) - g(a)) / 2;
  return 8 * ((1.0 / 8 - a * a / 4 + a * a * a * a / 8) + rear);
}

TEST(LrvFidelity, WheelSinkageAndMotionResistanceAgainstBekker) {
  const VehicleDescription v = LoadVehicle(kFidelityModels / "lrv.yaml");
  const SoilClass& s = LunarClassic();
  const WheelOnRig parked = LrvWheelOnRig(0), towed = LrvWheelOnRig(0.5);
  const double b = v.wheel_width_m, d = 2 * v.wheel_radius_m, k = s.k_c / b + s.k_phi;
  const double integral = std::sqrt(kFidelityPi) * std::tgamma(s.n + 1) / (2 * std::tgamma(s.n + 1.5));
  const double standing = std::pow(parked.load_N / (2 * b * k * std::sqrt(d) * integral), 2 / (2 * s.n + 1));
  const BekkerFigures rolling = BekkerWheel(s, towed.load_N, d, b);
  std::printf("LRV wheel, %.1f N on lunar_classic: parked sinkage %.2f mm (Bekker standing %.2f mm, %+.1f %%); towed "
              "at 0.5 m/s sinkage %.2f mm (Bekker rolling %.2f mm, %+.1f %%), motion resistance %.2f N (Bekker %.2f N, "
              "%+.1f %%; at the model's sinkage %.2f N)\n",
              parked.load_N, 1e3 * parked.sinkage_m, 1e3 * standing, 100 * (parked.sinkage_m / standing - 1),
              1e3 * towed.sinkage_m, 1e3 * rolling.sinkage_m, 100 * (towed.sinkage_m / rolling.sinkage_m - 1),
              -towed.pull_N, rolling.resistance_N, 100 * (-towed.pull_N / rolling.resistance_N - 1),
              b * k * std::pow(towed.sinkage_m, s.n + 1) / (s.n + 1));
  EXPECT_NEAR(parked.sinkage_m / standing, 1.0, 0.03);
  // rolling: Bekker's closed forms with the Wong-Reece distribution's
  // factors (c1 = 0.4 at zero slip; lunar_classic has n = 1)
  ASSERT_EQ(s.n, 1.0);
  const double c1 = SoilModelParams{}.c1;
  const double sinkage = rolling.sinkage_m * std::pow(1 / WongReeceLoadFactor(c1), 2.0 / 3);
  const double resistance = WongReeceResistanceFactor(c1) * b * k * sinkage * sinkage / 2;
  std::printf("  with Wong-Reece's peak at %.1f theta_f: sinkage %.2f mm (%+.1f %%), resistance %.2f N (%+.1f %%)\n",
              c1, 1e3 * sinkage, 100 * (towed.sinkage_m / sinkage - 1), resistance,
              100 * (-towed.pull_N / resistance - 1));
  EXPECT_NEAR(towed.sinkage_m / sinkage, 1.0, 0.05);
  EXPECT_NEAR(-towed.pull_N / resistance, 1.0, 0.05);
  // and the plain Bekker figures lie where those factors put them
  EXPECT_GT(towed.sinkage_m, rolling.sinkage_m);
  EXPECT_NEAR(-towed.pull_N / rolling.resistance_N, 1.4, 0.1);
}

TEST(LrvFidelity, ParkedWheelsCarryAQuarter) {
  const VehicleDescription v = LoadVehicle(kFidelityModels / "lrv.yaml");
  auto rover = OnSoil(v, InclinedPlane(0));
  RunFor(rover.get(), 6, {});
  const double load = v.total_mass_kg() * kFidelityMoonG / 4;
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(rover->state().normal_force[k] / load, 1.0, 0.03) << k;
}

// Flat lunar_classic, the speed loops asking more than the motors give:
// 36 V on each series motor. The speed it settles at is the motor's steady
// state (DcMotorSteady's closed form) under the wheel's ground torque, and
// near the published top speed of about 13 km/h.
TEST(LrvFidelity, SpeedOnFlatSoilAtFullVoltage) {
  const VehicleDescription v = LoadVehicle(kFidelityModels / "lrv.yaml");
  auto rover = OnSoil(v, InclinedPlane(0));
  RunFor(rover.get(), 2, {});
  RunFor(rover.get(), 20, Straight(30));
  double torque = 0, slip = 0, speed = 0, volt = 0;
  const int n = static_cast<int>(4.0 / rover->step_s());
  for (int k = 0; k < n; ++k) {
    rover->Step(Straight(30));
    for (int w = 0; w < 4; ++w) {
      torque += -rover->state().ground_torque[w] / (4.0 * n);
      slip += rover->state().slip[w] / (4.0 * n);
      volt += rover->state().motor_voltage[w] / (4.0 * n);
    }
    speed += rover->state().velocity.head<2>().norm() / n;
  }
  const DcMotorParams& m = v.drive_motor;
  const DcMotorSteadyState steady = DcMotorSteady(m, m.max_voltage, torque);
  const double predicted = steady.speed / m.gear_ratio * v.wheel_radius_m * (1 - slip);
  std::printf("LRV at full voltage (%.2f V) on flat lunar_classic: %.3f m/s (%.1f km/h; published about 13 km/h); the "
              "motor's steady state under the wheels' mean ground torque %.2f N m (%.1f N at the rim) at slip %.3f: "
              "%.3f m/s\n",
              volt, speed, 3.6 * speed, torque, torque / v.wheel_radius_m, slip, predicted);
  EXPECT_NEAR(volt, m.max_voltage, 1e-6);
  EXPECT_NEAR(speed / predicted, 1.0, 0.02);
  EXPECT_NEAR(speed * 3.6, 13.0, 2.0);
}

double ClimbSpeed(const VehicleDescription& v, double grade_deg, double* slip_out) {
  const double a = grade_deg * kFidelityPi / 180;
  auto rover = OnSoil(v, InclinedPlane(a), a);
  RunFor(rover.get(), 2, {});
  const VelocityControllerParams cp = ControllerParamsFor(*rover);
  VelocityControllerState cs;
  const auto drive = [&](double seconds) {
    for (int k = 0; k < static_cast<int>(seconds / rover->step_s()); ++k) {
      VelocityControllerOutput out;
      StepVelocityController(cp, {1.0, 0.0}, rover->step_s(), &cs, &out);
      rover->Step({out.steer, out.wheel_speed, -1});
    }
  };
  drive(8);
  const double x0 = rover->state().position.x();
  double slip = 0;
  const int n = static_cast<int>(8.0 / rover->step_s());
  for (int k = 0; k < n; ++k) {
    drive(rover->step_s());
    for (int w = 0; w < 4; ++w) slip += rover->state().slip[w] / (4.0 * n);
  }
  *slip_out = slip;
  return (rover->state().position.x() - x0) / 8.0 / std::cos(a);
}

// Asked for 1 m/s uphill on lunar_classic, the LRV climbs 20 deg and
// stalls on 25 deg (its slip past 0.9): its gradeability lies between
// them, as the 25 deg it was designed for [sourced] would have it on real
// regolith. A sweep gave 0.57 m/s at 20 deg (slip 0.44), 0.40 at 22 (0.60),
// 0.08 at 24 (0.92), 0.00 at 25 (0.995).
TEST(LrvFidelity, GradeabilityLiesBetween20And25Degrees) {
  const VehicleDescription v = LoadVehicle(kFidelityModels / "lrv.yaml");
  double slip_20 = 0, slip_25 = 0;
  const double at_20 = ClimbSpeed(v, 20, &slip_20), at_25 = ClimbSpeed(v, 25, &slip_25);
  std::printf("LRV at 1 m/s up lunar_classic: 20 deg %.3f m/s (slip %.3f), 25 deg %.3f m/s (slip %.3f)\n", at_20,
              slip_20, at_25, slip_25);
  EXPECT_GT(at_20, 0.3);
  EXPECT_LT(slip_20, 0.7);
  EXPECT_LT(at_25, 0.02);
  EXPECT_GT(slip_25, 0.9);
}

// The rocker-bogie's static wheel loads from the moment balance of its
// links, each wheel's mass at its wheel and the rockers' and bogies' at
// their pivots: per side the rocker pivot carries half the chassis and the
// rocker, P; the front wheel gets P (x_r - x_b) / (x_f - x_b), the bogie
// pivot P (x_f - x_r) / (x_f - x_b), which with the bogie's own weight the
// bogie shares between its wheels by the lever rule.
PerWheel<double> RockerBogieStaticLoads(const VehicleDescription& v, double g) {
  const RockerBogieGeometry& rb = v.rocker_bogie;
  const double xf = v.wheels[0].x_m, xm = v.wheels[2].x_m, xr = v.wheels[4].x_m;
  const double p = (0.5 * v.chassis_mass_kg + rb.rocker_mass_kg) * g, wheel = v.wheel_mass_kg * g;
  const double bogie = p * (xf - rb.rocker_pivot_x_m) / (xf - rb.bogie_pivot_x_m) + rb.bogie_mass_kg * g;
  PerWheel<double> n{};
  for (int sd = 0; sd < 2; ++sd) {
    n[sd] = wheel + p * (rb.rocker_pivot_x_m - rb.bogie_pivot_x_m) / (xf - rb.bogie_pivot_x_m);
    n[2 + sd] = wheel + bogie * (rb.bogie_pivot_x_m - xr) / (xm - xr);
    n[4 + sd] = wheel + bogie * (xm - rb.bogie_pivot_x_m) / (xm - xr);
  }
  return n;
}

TEST(RockerBogieFidelity, StaticLoadsFollowTheLinks) {
  const VehicleDescription v = LoadVehicle(kFidelityModels / "seed001_rocker_bogie.yaml");
  auto rover = OnSoil(v, InclinedPlane(0));
  RunFor(rover.get(), 8, {});
  const PerWheel<double> share = RockerBogieStaticLoads(v, kFidelityMoonG);
  double sum = 0;
  for (int k = 0; k < 6; ++k) {
    std::printf("rocker-bogie wheel %d parked: %.2f N, the links' share %.2f N\n", k, rover->state().normal_force[k],
                share[k]);
    EXPECT_NEAR(rover->state().normal_force[k] / share[k], 1.0, 0.04) << k;
    sum += rover->state().normal_force[k];
  }
  EXPECT_NEAR(sum / (v.total_mass_kg() * kFidelityMoonG), 1.0, 0.005);
  // no spring: the rockers and bogies stand where the ground puts them
  EXPECT_NEAR(rover->state().rocker[0], 0.0, 1e-3);
  EXPECT_NEAR(rover->state().bogie[0], 0.0, 1e-3);
}

// Bumps under the left wheels only (6 cm, 0.4 of a wheel diameter, 1.2 m
// apart), flat on the right, at the rover's 200 m/h over 2.4 m: the left
// rocker and bogie follow the bumps, the differential turns the right
// rocker the other way and the body pitches by their mean -- the rockers'
// angles to the body stay opposite -- and every wheel stays loaded.
TEST(RockerBogieFidelity, UnevenGroundKeepsEveryWheelLoadedAndThePitchAtTheRockersMean) {
  const VehicleDescription v = LoadVehicle(kFidelityModels / "seed001_rocker_bogie.yaml");
  constexpr double kBump = 0.06, kWave = 1.2;
  const GroundFn bumps = [](double x, double y, double* z, Eigen::Vector3d* n) {
    const double a = 2 * kFidelityPi / kWave;
    const bool left = y > 0;
    *z = left && x > 0.8 ? 0.5 * kBump * (1 - std::cos(a * (x - 0.8))) : 0.0;
    const double dzdx = left && x > 0.8 ? 0.5 * kBump * a * std::sin(a * (x - 0.8)) : 0.0;
    *n = Eigen::Vector3d(-dzdx, 0, 1).normalized();
    return true;
  };
  auto rover = OnSoil(v, bumps);
  RunFor(rover.get(), 4, {});
  const PerWheel<double> share = RockerBogieStaticLoads(v, kFidelityMoonG);
  const VelocityControllerParams cp = ControllerParamsFor(*rover);
  VelocityControllerState cs;
  PerWheel<double> lo{}, hi{};
  lo.fill(1e9);
  double sum_max = 0, diff_max = 0, pitch_lo = 1e9, pitch_hi = -1e9;
  while (rover->state().position.x() < 3.2 && rover->state().time_s < 120) {
    VelocityControllerOutput out;
    StepVelocityController(cp, {v.max_speed_m_s, 0.0}, rover->step_s(), &cs, &out);
    rover->Step({out.steer, out.wheel_speed, -1});
    const RoverState& st = rover->state();
    if (st.position.x() < 0.5) continue;  // under way
    for (int k = 0; k < 6; ++k) {
      lo[k] = std::min(lo[k], st.normal_force[k] / share[k]);
      hi[k] = std::max(hi[k], st.normal_force[k] / share[k]);
    }
    sum_max = std::max(sum_max, std::abs(st.rocker[0] + st.rocker[1]) / 2);
    diff_max = std::max(diff_max, std::abs(st.rocker[0] - st.rocker[1]) / 2);
    pitch_lo = std::min(pitch_lo, st.pitch);
    pitch_hi = std::max(pitch_hi, st.pitch);
  }
  EXPECT_GT(rover->state().position.x(), 3.2) << "it should cross the bumps";
  for (int k = 0; k < 6; ++k) {
    std::printf("rocker-bogie wheel %d over the bumps: load %.2f .. %.2f of its static share\n", k, lo[k], hi[k]);
    EXPECT_GT(lo[k], 0.3) << k;
    EXPECT_LT(hi[k], 2.0) << k;
  }
  std::printf("rockers: up to %.2f deg apart, their mean off the body by at most %.3f deg; body pitch %.2f .. %.2f deg\n",
              diff_max * 180 / kFidelityPi, sum_max * 180 / kFidelityPi, pitch_lo * 180 / kFidelityPi,
              pitch_hi * 180 / kFidelityPi);
  EXPECT_GT(diff_max, 1.0 * kFidelityPi / 180);  // the bumps do turn the rockers
  EXPECT_LT(sum_max, 0.03 * diff_max);           // and the body follows their mean
  EXPECT_GT(pitch_hi - pitch_lo, 0.5 * kFidelityPi / 180);
}

}  // namespace
}  // namespace selene::vehicle
