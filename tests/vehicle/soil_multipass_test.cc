// The soil model's optional terms against closed forms written out here,
// independently of vehicle/src/soil_contact.cc: Bekker's bulldozing
// resistance, Ding et al.'s slip sinkage, and Wong's repetitive loading for
// a wheel in a rut (multi-pass), the last by the Wong-Reece integrals over
// the reloading pressure law, evaluated by a plain trapezoid rule.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numbers>

#include <gtest/gtest.h>

#include "selene/runtime/check.h"
#include "selene/terrain/deformation_layer.h"
#include "selene/vehicle/multibody_rover.h"
#include "selene/vehicle/soil_contact.h"
#include "selene/vehicle/velocity_controller.h"
#include "support.h"

namespace selene::vehicle {
namespace {

namespace fs = std::filesystem;
using terrain::SoilClass;

constexpr double kMpPi = std::numbers::pi;
constexpr double kMpMoonG = 1.625;

SoilClass MpSoil(const char* name) {
  return terrain::FindSoilClass(
      terrain::LoadSoilClasses(fs::path(selene_test::SourceDir()) / "terrain_cache/soils/reference_sets.json"), name);
}

// ---- closed forms -----------------------------------------------------------

// Terzaghi-type bearing-capacity factors: N_q (Prandtl-Reissner), N_c =
// (N_q - 1) cot phi, N_gamma = 2 (N_q + 1) tan phi (Vesic 1973).
struct MpBearing {
  double n_c, n_q, n_gamma;
};
MpBearing MpBearingFactors(double phi) {
  const double n_q = std::exp(kMpPi * std::tan(phi)) * std::pow(std::tan(kMpPi / 4 + phi / 2), 2);
  return {(n_q - 1) / std::tan(phi), n_q, 2 * (n_q + 1) * std::tan(phi)};
}

// Bekker's bulldozing resistance as Wong gives it: R_b = b (0.67 c z K_pc +
// 0.5 gamma z^2 K_pgamma), K_pc = (N_c - tan phi) cos^2 phi, K_pgamma =
// (2 N_gamma / tan phi + 1) cos^2 phi.
double MpBekkerBulldozing(const SoilClass& s, double b, double z, double g) {
  const MpBearing f = MpBearingFactors(s.friction_angle);
  const double c2 = std::pow(std::cos(s.friction_angle), 2), t = std::tan(s.friction_angle);
  return b * (0.67 * s.cohesion * z * (f.n_c - t) * c2 + 0.5 * s.density * g * z * z * (2 * f.n_gamma / t + 1) * c2);
}

// The rut ahead: depth z_u below the undisturbed surface and the largest
// pressure p_u the soil carried (0: virgin).
struct MpRut {
  double depth = 0, pressure = 0;
};

struct MpRef {
  double drawbar = 0, vertical = 0, torque = 0;
  double compaction = 0;  // r b Int sigma sin: the normal stresses' resistance
  double max_pressure = 0;
};

// A driven rigid wheel (slip 0 <= i < 1), exit angle 0, theta_m = (0.4 +
// 0.15 i) theta_f, sinkage exponent n0 + n1 i (Ding et al.), z below the
// undisturbed surface. In a rut, Wong's repetitive loading: p(d) =
// min(k d^n, max(0, p_u + k_u (d - z_u))), k_u = ratio k z_u^(n-1); the
// contact starts at d0 = z_u - p_u / k_u.
MpRef MpWongReece(const SoilClass& s, double r, double b, double z, double i, MpRut rut = {}, double n1 = 0,
                  double ratio = 10) {
  const double n = s.n + n1 * i, k = s.k_c / b + s.k_phi;
  const bool in_rut = rut.depth > 0 && rut.pressure > 0;
  const double ku = in_rut ? ratio * k * std::pow(rut.depth, n - 1) : 0;
  const double d0 = in_rut ? std::max(0.0, rut.depth - rut.pressure / ku) : 0;
  MpRef ref;
  if (z <= d0) return ref;
  const double tf = std::acos(1 - (z - d0) / r), tm = (0.4 + 0.15 * i) * tf;
  const auto pressure = [&](double d) {
    if (d <= 0) return 0.0;
    const double virgin = k * std::pow(d, n);
    return in_rut ? std::max(0.0, std::min(virgin, rut.pressure + ku * (d - rut.depth))) : virgin;
  };
  const auto sigma = [&](double t) {
    const double arg = t >= tm ? t : tf - t / tm * (tf - tm);  // Wong-Reece rear mapping
    return pressure(d0 + r * (std::cos(arg) - std::cos(tf)));
  };
  const auto tau = [&](double t) {
    const double j = r * ((tf - t) - (1 - i) * (std::sin(tf) - std::sin(t)));
    return (s.cohesion + sigma(t) * std::tan(s.friction_angle)) * (1 - std::exp(-std::abs(j) / s.shear_modulus)) *
           (j >= 0 ? 1 : -1);
  };
  const int m = 3000;
  for (int q = 0; q <= m; ++q) {
    const double t = tf * q / m, w = (q == 0 || q == m ? 0.5 : 1.0) * tf / m;
    ref.drawbar += w * r * b * (tau(t) * std::cos(t) - sigma(t) * std::sin(t));
    ref.vertical += w * r * b * (sigma(t) * std::cos(t) + tau(t) * std::sin(t));
    ref.torque += w * r * r * b * tau(t);
    ref.compaction += w * r * b * sigma(t) * std::sin(t);
  }
  ref.max_pressure = sigma(tm);
  return ref;
}

double MpSinkage(const SoilClass& s, double r, double b, double load, double i, MpRut rut = {}, double n1 = 0) {
  double lo = 0, hi = r;
  for (int it = 0; it < 42; ++it) {
    const double mid = 0.5 * (lo + hi);
    (MpWongReece(s, r, b, mid, i, rut, n1).vertical < load ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

// ---- one wheel on a carriage (load, travel and spin imposed) ---------------
struct MpRig {
  double r = 0.45, b = 0.30, load = 3000 * kMpMoonG / 6, g = kMpMoonG;
  double ramp_s = 2;
  double z = 0.45, vz = 0, x = 0, t = 0;
  WheelContactOutput out;
};

void MpStep(SoilWheelContact& c, MpRig& rig, double v, double spin, double dt) {
  WheelContactInput in;
  in.center = {rig.x, 0, rig.z};
  in.axle = {0, 1, 0};
  in.linear_velocity = {v, 0, rig.vz};
  in.angular_velocity = {0, spin, 0};
  in.radius = rig.r;
  in.width = rig.b;
  in.effective_mass = 60;
  in.dt = dt;
  c.Compute(in, &rig.out);
  const double load = rig.ramp_s > 0 ? rig.load * std::min(1.0, rig.t / rig.ramp_s) : rig.load;
  rig.vz += (rig.out.force.z() - load) / (rig.load / rig.g) * dt;
  rig.z += rig.vz * dt;
  rig.x += v * dt;
  rig.t += dt;
}

// Rolls a wheel at 1 m/s and slip i from x = 0 to x_end (the load put on
// over the first 2 s).
MpRig MpRoll(const SoilClass& s, const SoilModelParams& p, terrain::DeformationLayer* layer, double i, double x_end) {
  SoilWheelContact c(TerrainGround(nullptr), [&s](double, double) { return &s; }, p, layer);
  MpRig rig;
  const double v = 1.0, spin = v / (rig.r * (1 - i)), dt = 5e-4;
  while (rig.x < x_end) MpStep(c, rig, v, spin, dt);
  return rig;
}

// ---- bulldozing ---------------------------------------------------------------

// The factors against Vesic's published table (Foundation Engineering
// Handbook, 1975): phi 30 deg: N_c 30.14, N_q 18.40, N_gamma 22.40; 35 deg:
// 46.12, 33.30, 48.03. Then the model's resistance, alone and inside the
// stresses, against Bekker's formula: the pull drops by R_b, nothing else
// moves, and a standing wheel bulldozes nothing.
TEST(SoilBulldozing, ResistanceMatchesBekkersClosedForm) {
  const MpBearing f30 = MpBearingFactors(30 * kMpPi / 180), f35 = MpBearingFactors(35 * kMpPi / 180);
  EXPECT_NEAR(f30.n_c, 30.14, 0.01);
  EXPECT_NEAR(f30.n_q, 18.40, 0.01);
  EXPECT_NEAR(f30.n_gamma, 22.40, 0.01);
  EXPECT_NEAR(f35.n_c, 46.12, 0.01);
  EXPECT_NEAR(f35.n_q, 33.30, 0.01);
  EXPECT_NEAR(f35.n_gamma, 48.03, 0.01);
  SoilModelParams on;
  on.bulldozing = true;
  for (const char* name : {"lunar_classic", "grc1", "grc3", "earth_dry_sand"}) {
    const SoilClass s = MpSoil(name);
    on.gravity_m_s2 = s.name == "earth_dry_sand" ? 9.81 : kMpMoonG;
    for (const double z : {0.01, 0.05, 0.12}) {
      const double closed = MpBekkerBulldozing(s, 0.3, z, on.gravity_m_s2);
      EXPECT_NEAR(BulldozingResistance(s, 0.3, z, on.gravity_m_s2), closed, 1e-9 * closed) << name << " z " << z;
      SoilWheelState st;
      st.sinkage_m = z;
      st.slip = 0.2;
      const SoilWheelForces plain = SoilStresses(s, {}, 0.45, 0.3, st), with = SoilStresses(s, on, 0.45, 0.3, st);
      EXPECT_NEAR(plain.drawbar_pull - with.drawbar_pull, closed, 1e-9 * closed) << name << " z " << z;
      EXPECT_NEAR(with.bulldozing, closed, 1e-9 * closed);
      EXPECT_EQ(with.vertical, plain.vertical);
      EXPECT_EQ(with.torque, plain.torque);
      if (z == 0.05) {
        std::printf("%-15s z 5 cm: R_b %.1f N (Bekker %.1f N), pull %.1f -> %.1f N\n", name, with.bulldozing, closed,
                    plain.drawbar_pull, with.drawbar_pull);
      }
      st.standing = 1;
      EXPECT_EQ(SoilStresses(s, on, 0.45, 0.3, st).bulldozing, 0.0) << name;
    }
  }
  SoilModelParams bad = on;
  bad.gravity_m_s2 = 0;
  EXPECT_THROW(ValidateSoil(MpSoil("grc1"), 0.3, bad), Error);
}

// A wheel rolling at 1 m/s and slip 0.2 with bulldozing on settles on the
// reference's sinkage (bulldozing carries no load) and on the reference's
// pull less Bekker's R_b at that sinkage.
TEST(SoilBulldozing, RollingWheelLosesBekkersResistance) {
  for (const char* name : {"lunar_classic", "grc1"}) {
    const SoilClass s = MpSoil(name);
    SoilModelParams on;
    on.bulldozing = true;
    const MpRig rig = MpRoll(s, on, nullptr, 0.2, 6.0);
    const double z = MpSinkage(s, rig.r, rig.b, rig.load, 0.2);
    const double expect = MpWongReece(s, rig.r, rig.b, z, 0.2).drawbar - MpBekkerBulldozing(s, rig.b, z, kMpMoonG);
    std::printf("%-15s bulldozing on: sinkage %.2f mm (reference %.2f), pull %.1f N (reference less R_b %.1f N)\n",
                name, 1e3 * (rig.r - rig.z), 1e3 * z, rig.out.force.x(), expect);
    EXPECT_NEAR(rig.r - rig.z, z, 0.005 * z) << name;
    EXPECT_NEAR(rig.out.force.x(), expect, 0.005 * std::max(std::abs(expect), 0.1 * rig.load)) << name;
  }
}

// ---- slip sinkage -------------------------------------------------------------

// n = n0 + n1 |i| (Ding et al. 2011): the sinkage for the load at each slip
// against the reference with that exponent, and deeper than without.
TEST(SoilSlipSinkage, SinkageFollowsDingsExponent) {
  const double r = 0.45, b = 0.30, load = 3000 * kMpMoonG / 6, n1 = 0.4;
  SoilModelParams p;
  p.slip_sinkage_n1 = n1;
  for (const char* name : {"lunar_classic", "grc1"}) {
    const SoilClass s = MpSoil(name);
    EXPECT_EQ(SoilSinkageForLoad(s, p, r, b, load, 0, 0), SoilSinkageForLoad(s, {}, r, b, load, 0, 0));
    double last = 0;
    for (const double i : {0.1, 0.3, 0.5, 0.7}) {
      const double model = SoilSinkageForLoad(s, p, r, b, load, i, 0), ref = MpSinkage(s, r, b, load, i, {}, n1);
      const double without = SoilSinkageForLoad(s, {}, r, b, load, i, 0);
      std::printf("%-15s slip %.1f: sinkage %.2f mm (reference %.2f mm; %.2f mm without slip sinkage)\n", name, i,
                  1e3 * model, 1e3 * ref, 1e3 * without);
      EXPECT_NEAR(model, ref, 2e-4 * ref) << name << " i " << i;
      EXPECT_GT(model, without * (1 + 0.5 * n1 * i)) << name << " i " << i;
      EXPECT_GT(model, last);
      last = model;
    }
  }
  SoilModelParams bad;
  bad.slip_sinkage_n1 = -1;
  EXPECT_THROW(ValidateSoil(MpSoil("grc1"), 0.3, bad), Error);
}

// The dynamic contact at slip 0.5 digs in to the reference's slip sinkage.
TEST(SoilSlipSinkage, RollingWheelDigsInAsTheReference) {
  const SoilClass s = MpSoil("lunar_classic");
  SoilModelParams p;
  p.slip_sinkage_n1 = 0.4;
  const MpRig rig = MpRoll(s, p, nullptr, 0.5, 6.0);
  const double z = MpSinkage(s, rig.r, rig.b, rig.load, 0.5, {}, 0.4);
  std::printf("slip 0.5, n1 0.4: sinkage %.2f mm (reference %.2f mm)\n", 1e3 * (rig.r - rig.z), 1e3 * z);
  EXPECT_NEAR(rig.r - rig.z, z, 0.005 * z);
}

// ---- multi-pass ---------------------------------------------------------------

// A wheel rolls 8 m over fresh soil and leaves its rut in the layer; a
// second wheel of the same load rolls along the same rut. The rut the first
// leaves is the reference's sinkage and its peak stress sigma(theta_m); the
// second's sinkage, pull and torque are the reference's in that rut (Wong's
// repetitive loading), and it sinks far less into it and meets less
// compaction resistance than the first did on fresh soil. Measured: the
// increment within 0.9 %, pull and torque within 0.5 % (1 % allowed).
TEST(SoilMultipass, SecondPassMatchesTheRepetitiveLoadingModel) {
  const double i = 0.1;
  for (const char* name : {"lunar_classic", "grc1"}) {
    const SoilClass s = MpSoil(name);
    terrain::DeformationLayer layer;
    const MpRig first = MpRoll(s, {}, &layer, i, 8.0);
    const double z1 = MpSinkage(s, first.r, first.b, first.load, i);
    const MpRef ref1 = MpWongReece(s, first.r, first.b, z1, i);
    const terrain::SoilDeformation cell = layer.At(6.0, 0.0);
    EXPECT_NEAR(cell.rut_depth_m, z1, 0.005 * z1) << name;
    EXPECT_NEAR(cell.max_pressure_pa, ref1.max_pressure, 0.01 * ref1.max_pressure) << name;
    // the second pass, in the rut as it was written
    const MpRut rut{cell.rut_depth_m, cell.max_pressure_pa};
    const MpRig second = MpRoll(s, {}, &layer, i, 6.0);
    const double z2 = MpSinkage(s, first.r, first.b, first.load, i, rut);
    const MpRef ref2 = MpWongReece(s, first.r, first.b, z2, i, rut);
    const double sink2 = second.r - second.z;
    std::printf("%-15s pass 1: sinkage %.2f mm (reference %.2f), pull %.1f N (%.1f), torque %.1f N m (%.1f), peak "
                "stress %.1f kPa (%.1f); pass 2 in that rut: sinkage %.3f mm more (reference %.3f), pull %.1f N "
                "(%.1f), torque %.1f N m (%.1f); compaction resistance %.1f -> %.1f N\n",
                name, 1e3 * (first.r - first.z), 1e3 * z1, first.out.force.x(), ref1.drawbar, -first.out.torque.y(),
                ref1.torque, 1e-3 * cell.max_pressure_pa, 1e-3 * ref1.max_pressure, 1e3 * (sink2 - rut.depth),
                1e3 * (z2 - rut.depth), second.out.force.x(), ref2.drawbar, -second.out.torque.y(), ref2.torque,
                ref1.compaction, ref2.compaction);
    EXPECT_NEAR(sink2 - rut.depth, z2 - rut.depth, 0.03 * (z2 - rut.depth)) << name;
    EXPECT_NEAR(second.out.force.x(), ref2.drawbar, 0.01 * std::max(std::abs(ref2.drawbar), 0.1 * first.load))
        << name;
    EXPECT_NEAR(-second.out.torque.y(), ref2.torque, 0.01 * ref2.torque) << name;
    EXPECT_NEAR(second.out.normal_force / first.load, 1.0, 0.005) << name;
    // Wong's multi-pass: the second pass sinks a fraction of the first and
    // meets a fraction of its compaction resistance. Its contact is shorter
    // (it starts near the rut's floor), so at the same slip it shears less
    // soil: less torque, and less pull too.
    EXPECT_LT(z2 - rut.depth, 0.25 * z1) << name;
    EXPECT_LT(ref2.compaction, 0.6 * ref1.compaction) << name;
    EXPECT_LT(-second.out.torque.y(), 0.6 * -first.out.torque.y()) << name;
  }
}

// The LER with one layer under its six wheels drives 7.6 m straight on
// lunar soil: the middle and rear wheels sink into the front wheels' rut by
// less than half what the front wheels sank (and less than half a single
// wheel of a sixth of the weight on fresh soil); a second traverse over the
// same ground deepens the rut less again and takes less wheel work.
TEST(SoilMultipass, RearWheelsOfTheRoverSinkLessAndASecondTraverseDiffers) {
  const SoilClass s = MpSoil("lunar_classic");
  const VehicleDescription v = LoadVehicle(selene_test::SourceDir() + "/vehicle/models/ler.yaml");
  terrain::DeformationLayer layer;
  const double x_probe = 5.0, y_left = 0.5 * v.track_m;
  struct Traverse {
    double depth[3] = {0, 0, 0};  // the rut at the probe after the front, middle and rear axle
    double work = 0;
  };
  const auto drive = [&]() {
    MultibodyRoverOptions o;
    o.gravity = kMpMoonG;
    MultibodyRover rover(v, o, SoilContacts(6, InclinedPlane(0), [&s](double, double) { return &s; }, {}, &layer));
    const VelocityControllerParams cp = ControllerParamsFor(rover);
    VelocityControllerState cs;
    Traverse t;
    const double marks[3] = {x_probe - 0.25 * v.wheelbase_m, x_probe + 0.25 * v.wheelbase_m,
                             x_probe + 0.75 * v.wheelbase_m};
    int next = 0;
    const int settle = static_cast<int>(1.0 / rover.step_s());
    for (int k = 0; k < 40000 && next < 3; ++k) {
      VelocityControllerOutput out;
      StepVelocityController(cp, {k < settle ? 0.0 : 1.0, 0.0}, rover.step_s(), &cs, &out);
      rover.Step({out.steer, out.wheel_speed, -1});
      if (rover.state().position.x() > marks[next]) t.depth[next++] = layer.At(x_probe, y_left).rut_depth_m;
    }
    EXPECT_EQ(next, 3);
    EXPECT_LT(std::abs(rover.state().position.y()), 0.03);
    t.work = rover.state().wheel_work_J;
    return t;
  };
  const Traverse one = drive(), two = drive();
  const double single = SoilSinkageForLoad(s, {}, v.wheel_radius_m, v.wheel_width_m,
                                           v.total_mass_kg() * kMpMoonG / 6, 0.0, 0.0);
  std::printf("rut at x %.1f m: front %.2f mm (a single wheel of a sixth of the weight: %.2f mm), then +%.3f mm "
              "(middle), +%.3f mm (rear); second traverse +%.3f, +%.3f, +%.3f mm; wheel work %.0f J, then %.0f J\n",
              x_probe, 1e3 * one.depth[0], 1e3 * single, 1e3 * (one.depth[1] - one.depth[0]),
              1e3 * (one.depth[2] - one.depth[1]), 1e3 * (two.depth[0] - one.depth[2]),
              1e3 * (two.depth[1] - two.depth[0]), 1e3 * (two.depth[2] - two.depth[1]), one.work, two.work);
  EXPECT_NEAR(one.depth[0], single, 0.3 * single);
  for (int a = 1; a < 3; ++a) {
    EXPECT_LT(one.depth[a] - one.depth[a - 1], 0.5 * one.depth[0]) << "axle " << a;
    EXPECT_LT(one.depth[a] - one.depth[a - 1], 0.5 * single) << "axle " << a;
    EXPECT_GE(one.depth[a], one.depth[a - 1]);
  }
  EXPECT_LT(two.depth[0] - one.depth[2], 0.5 * one.depth[0]);
  EXPECT_GE(two.depth[2], one.depth[2]);
  EXPECT_LT(two.work, one.work);
}

}  // namespace
}  // namespace selene::vehicle
