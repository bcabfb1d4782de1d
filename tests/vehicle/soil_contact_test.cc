// The wheel-soil model against independent references: Bekker's closed
// form for the static sinkage, and the Wong-Reece integrals evaluated here
// by a plain trapezoid rule written from the textbook formulas (J.Y. Wong,
// Theory of Ground Vehicles, ch. 2) -- never the model's own earlier output.
#include "selene/vehicle/soil_contact.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>

#include <gtest/gtest.h>

#include "selene/runtime/check.h"
#include "selene/vehicle/multibody_rover.h"
#include "selene/vehicle/velocity_controller.h"
#include "support.h"

namespace selene::vehicle {
namespace {

namespace fs = std::filesystem;
using terrain::SoilClass;

const fs::path kSets = fs::path(selene_test::SourceDir()) / "terrain_cache/soils/reference_sets.json";
const std::string kSoilLer = selene_test::SourceDir() + "/vehicle/models/ler.yaml";
constexpr double kMoonG = 1.625, kEarthG = 9.81;
constexpr double kSoilPi = std::numbers::pi;

std::vector<SoilClass> Sets() { return terrain::LoadSoilClasses(kSets); }
double GravityFor(const SoilClass& s) { return s.name == "earth_dry_sand" ? kEarthG : kMoonG; }

// ---- the independent reference: Wong-Reece by the trapezoid rule ----------
struct Reference {
  double drawbar = 0, vertical = 0, torque = 0;
};

// A driven rigid wheel (slip 0 <= i < 1), exit angle 0, theta_m = (c1 +
// c2 i) theta_f.
Reference WongReece(const SoilClass& s, double r, double b, double z, double i, double c1 = 0.4, double c2 = 0.15) {
  const double tf = std::acos(1 - z / r), tm = (c1 + c2 * i) * tf;
  const double k = s.k_c / b + s.k_phi;
  const auto sigma = [&](double t) {
    const double arg = t >= tm ? t : tf - t / tm * (tf - tm);  // Wong-Reece rear mapping
    return k * std::pow(r, s.n) * std::pow(std::max(0.0, std::cos(arg) - std::cos(tf)), s.n);
  };
  const auto tau = [&](double t) {
    const double j = r * ((tf - t) - (1 - i) * (std::sin(tf) - std::sin(t)));
    return (s.cohesion + sigma(t) * std::tan(s.friction_angle)) * (1 - std::exp(-std::abs(j) / s.shear_modulus)) *
           (j >= 0 ? 1 : -1);
  };
  const int n = 4000;
  Reference ref;
  for (int m = 0; m <= n; ++m) {
    const double t = tf * m / n, w = (m == 0 || m == n ? 0.5 : 1.0) * tf / n;
    ref.drawbar += w * r * b * (tau(t) * std::cos(t) - sigma(t) * std::sin(t));
    ref.vertical += w * r * b * (sigma(t) * std::cos(t) + tau(t) * std::sin(t));
    ref.torque += w * r * r * b * tau(t);
  }
  return ref;
}

double ReferenceSinkage(const SoilClass& s, double r, double b, double load, double i) {
  double lo = 0, hi = r;
  for (int it = 0; it < 50; ++it) {
    const double mid = 0.5 * (lo + hi);
    (WongReece(s, r, b, mid, i).vertical < load ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

// ---- one wheel on a carriage: load, travel speed and spin imposed ----------
struct Rig {
  double r = 0.45, b = 0.30, load = 0, g = kMoonG;
  double ramp_s = 0;  // the load grows from 0 over this time (0: all at once)
  double z = 0, vz = 0, x = 0, t = 0;  // wheel centre height and rate, travel, time
  WheelContactOutput out;
};

void StepRig(SoilWheelContact& c, Rig& rig, double v, double spin, double dt) {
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
  const double mass = rig.load / rig.g;
  const double load = rig.ramp_s > 0 ? rig.load * std::min(1.0, rig.t / rig.ramp_s) : rig.load;
  rig.vz += (rig.out.force.z() - load) / mass * dt;
  rig.z += rig.vz * dt;
  rig.x += v * dt;
  rig.t += dt;
}

TEST(SoilSets, ReferenceSetsHoldThePublishedValues) {
  const auto sets = Sets();
  ASSERT_EQ(sets.size(), 4u);
  const SoilClass& lunar = terrain::FindSoilClass(sets, "lunar_classic");
  EXPECT_DOUBLE_EQ(lunar.k_c, 1400);
  EXPECT_DOUBLE_EQ(lunar.k_phi, 820000);
  EXPECT_DOUBLE_EQ(lunar.n, 1.0);
  EXPECT_DOUBLE_EQ(lunar.cohesion, 170);
  EXPECT_NEAR(lunar.friction_angle, 35 * kSoilPi / 180, 1e-12);
  EXPECT_DOUBLE_EQ(lunar.shear_modulus, 0.0178);
  const SoilClass& g1 = terrain::FindSoilClass(sets, "grc1");
  EXPECT_DOUBLE_EQ(g1.k_phi, 2.99e6);
  EXPECT_DOUBLE_EQ(g1.k_c, -2.02e5);
  EXPECT_DOUBLE_EQ(g1.n, 1.27);
  EXPECT_DOUBLE_EQ(g1.cohesion, 1587);
  EXPECT_NEAR(g1.friction_angle, 21 * kSoilPi / 180, 1e-12);
  EXPECT_DOUBLE_EQ(g1.shear_modulus, 0.0184);
  const SoilClass& g3 = terrain::FindSoilClass(sets, "grc3");
  EXPECT_DOUBLE_EQ(g3.k_phi, 3.66e6);
  EXPECT_DOUBLE_EQ(g3.k_c, -1.55e5);
  EXPECT_DOUBLE_EQ(g3.n, 1.29);
  EXPECT_DOUBLE_EQ(g3.cohesion, 2044);
  EXPECT_NEAR(g3.friction_angle, 25 * kSoilPi / 180, 1e-12);
  EXPECT_DOUBLE_EQ(g3.shear_modulus, 0.0114);
  for (const auto& s : sets) {
    EXPECT_FALSE(s.source.empty()) << s.name;
    for (int f = 0; f < terrain::kSoilParamCount; ++f) EXPECT_NE(s.spread[f].kind, terrain::SoilSpread::Kind::kNone);
  }
  try {
    terrain::FindSoilClass(sets, "mud");
    FAIL();
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "no soil class 'mud' (there are: lunar_classic, grc1, grc3, earth_dry_sand)");
  }
}

TEST(SoilSets, PerturbationFollowsTheSpreadAndTheSeed) {
  const SoilClass lunar = terrain::FindSoilClass(Sets(), "lunar_classic");
  // the same seed, the same draw; another seed, another
  const SoilClass a = terrain::PerturbSoilClass(lunar, 7), b = terrain::PerturbSoilClass(lunar, 7);
  const SoilClass c = terrain::PerturbSoilClass(lunar, 8);
  EXPECT_EQ(a.k_phi, b.k_phi);
  EXPECT_EQ(a.friction_angle, b.friction_angle);
  EXPECT_NE(a.k_phi, c.k_phi);
  // statistics over many draws: lognormal keeps the median, normal the mean
  std::vector<double> kphi, phi;
  for (uint64_t seed = 0; seed < 4000; ++seed) {
    const SoilClass d = terrain::PerturbSoilClass(lunar, seed);
    kphi.push_back(d.k_phi);
    phi.push_back(d.friction_angle);
    EXPECT_GE(d.n, 0.1);
    EXPECT_GE(d.cohesion, 0.0);
  }
  std::sort(kphi.begin(), kphi.end());
  EXPECT_NEAR(kphi[kphi.size() / 2] / lunar.k_phi, 1.0, 0.03);
  double mean = 0, var = 0;
  for (double p : phi) mean += p / phi.size();
  for (double p : phi) var += (p - mean) * (p - mean) / (phi.size() - 1);
  EXPECT_NEAR(mean, lunar.friction_angle, 0.2 * kSoilPi / 180);
  EXPECT_NEAR(std::sqrt(var), 3.0 * kSoilPi / 180, 0.2 * kSoilPi / 180);
}

TEST(SoilSets, BadSpreadsNameTheField) {
  const fs::path p = selene_test::TempPath("soil_spread_bad.json");
  std::ofstream(p) << R"({"format":"selene-soil-classes","version":1,"classes":[{"id":0,"name":"x","n":1,
    "k_c_N_per_m_n1":1,"k_phi_N_per_m_n2":1,"cohesion_Pa":1,"friction_angle_deg":30,"shear_modulus_m":0.01,
    "density_kg_m3":1500,"spread":{"friction_angle_deg":{"gamma":2}}}]})";
  try {
    terrain::LoadSoilClasses(p);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), p.string() + ": class 0: spread of 'friction_angle_deg': unknown distribution "
                                                   "'gamma' (normal, lognormal, uniform)");
  }
  std::ofstream(p, std::ios::trunc) << R"({"format":"selene-soil-classes","version":1,"classes":[{"id":0,"name":"x",
    "n":1,"k_c_N_per_m_n1":1,"k_phi_N_per_m_n2":1,"cohesion_Pa":1,"friction_angle_deg":30,"shear_modulus_m":0.01,
    "density_kg_m3":1500,"spread":{"phi":{"normal":2}}}]})";
  EXPECT_THROW(terrain::LoadSoilClasses(p), Error);
}

TEST(SoilModel, SoilsThatCannotCarryTheWheelAreRejected) {
  const SoilClass g1 = terrain::FindSoilClass(Sets(), "grc1");
  // k_c < 0: a wheel narrower than -k_c / k_phi = 6.8 cm has no bearing
  try {
    ValidateSoil(g1, 0.05, {});
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("soil 'grc1' cannot carry a wheel 0.05 m wide"), std::string::npos)
        << e.what();
  }
  SoilModelParams bad;
  bad.c1 = 0.9;
  EXPECT_THROW(ValidateSoil(g1, 0.3, bad), Error);
  bad = {};
  bad.quadrature_points = 40;
  EXPECT_THROW(ValidateSoil(g1, 0.3, bad), Error);
}

// Static sinkage of a standing wheel against Bekker's closed form. Bekker
// takes the contact under the wheel as a parabola, x^2 = D (z0 - z); the
// pressure k z^n integrated over both sides of the bottom gives
//   W = 2 b k sqrt(D) z0^(n + 1/2) I(n),  I(n) = Int_0^1 (1 - u^2)^n du
//     = sqrt(pi) Gamma(n + 1) / (2 Gamma(n + 3/2)),
// of which Bekker's familiar (3 - n) / 3 is the two-term series (exact at
// n = 1, 7 % low at n = 1.27, hence the exact form here).
TEST(SoilModel, StaticSinkageMatchesBekkersClosedForm) {
  for (const SoilClass& s : Sets()) {
    Rig rig;
    rig.g = GravityFor(s);
    rig.load = 3000 * rig.g / 6;  // a sixth of the LER, put on slowly
    rig.ramp_s = 3;
    rig.z = rig.r;
    SoilWheelContact c(TerrainGround(nullptr), [&s](double, double) { return &s; }, {});
    for (int k = 0; k < 10000; ++k) StepRig(c, rig, 0, 0, 5e-4);
    const double sinkage = rig.r - rig.z;
    const double k = s.k_c / rig.b + s.k_phi, d = 2 * rig.r;
    const double integral = std::sqrt(kSoilPi) * std::tgamma(s.n + 1) / (2 * std::tgamma(s.n + 1.5));
    const double closed = std::pow(rig.load / (2 * rig.b * k * std::sqrt(d) * integral), 2 / (2 * s.n + 1));
    std::printf("%-15s load %6.0f N: sinkage %.2f mm, Bekker %.2f mm (%+.2f %%), standing %.2f\n", s.name.c_str(),
                rig.load, 1e3 * sinkage, 1e3 * closed, 100 * (sinkage / closed - 1), c.standing());
    EXPECT_NEAR(sinkage / closed, 1.0, 0.03) << s.name;
    EXPECT_NEAR(rig.out.normal_force / rig.load, 1.0, 5e-3) << s.name;  // the last of the elastic ringing
    EXPECT_NEAR(rig.out.force.x(), 0.0, 1e-6 * rig.load) << s.name << ": a standing wheel is pushed sideways";
    // the sinkage is plastic: taking most of the load off leaves the wheel
    // almost where it was
    rig.load *= 0.2;
    rig.ramp_s = 0;
    for (int step = 0; step < 4000; ++step) StepRig(c, rig, 0, 0, 5e-4);
    EXPECT_GT(rig.r - rig.z, 0.85 * sinkage) << s.name;
    EXPECT_NEAR(c.plastic_sinkage(), sinkage, 0.01 * sinkage) << s.name;
  }
}

// Drawbar pull and driving torque against slip at a fixed load, with the
// sinkage each side finds for that load: the model's quadrature (SoilStresses)
// against the reference trapezoid.
TEST(SoilModel, DrawbarPullAndTorqueMatchTheWongReeceIntegrals) {
  const double r = 0.45, b = 0.30;
  for (const SoilClass& s : Sets()) {
    const double load = 3000 * GravityFor(s) / 6;
    double last_dp = -1e300, last_t = -1e300, last_ref_dp = -1e300, worst_dp = 0, worst_t = 0;
    for (double i = 0; i <= 0.9001; i += 0.1) {
      const Reference ref = WongReece(s, r, b, ReferenceSinkage(s, r, b, load, i), i);
      SoilWheelState st;
      st.slip = i;
      st.sinkage_m = SoilSinkageForLoad(s, {}, r, b, load, i, 0);
      const SoilWheelForces f = SoilStresses(s, {}, r, b, st);
      EXPECT_NEAR(f.vertical / load, 1.0, 1e-6);
      // the two quadratures of the same integrals agree to 2.2e-5 of the
      // pull (or of 10 % of the load where the pull crosses zero) and 1.3e-5
      // of the torque, worst over the sets and slips (printed below; exact
      // at n = 1): about ten times that is allowed
      EXPECT_NEAR(f.drawbar_pull, ref.drawbar, 2.5e-4 * std::max(std::abs(ref.drawbar), 0.1 * load))
          << s.name << " i " << i;
      EXPECT_NEAR(f.torque, ref.torque, 1.5e-4 * std::abs(ref.torque)) << s.name << " i " << i;
      worst_dp = std::max(worst_dp, std::abs(f.drawbar_pull - ref.drawbar) / std::max(std::abs(ref.drawbar), 0.1 * load));
      worst_t = std::max(worst_t, std::abs(f.torque - ref.torque) / std::abs(ref.torque));
      // monotonic where the reference is: the torque always grows with
      // slip; the pull grows until slip sinkage's compaction overtakes the
      // saturating shear (soft, high-n soils at high slip)
      EXPECT_GT(f.torque, last_t) << s.name << " i " << i;
      if (ref.drawbar > last_ref_dp + 0.002 * load) {
        EXPECT_GT(f.drawbar_pull, last_dp) << s.name << " i " << i;
      }
      if (ref.drawbar < last_ref_dp - 0.002 * load) {
        EXPECT_LT(f.drawbar_pull, last_dp) << s.name << " i " << i;
      }
      last_dp = f.drawbar_pull;
      last_t = f.torque;
      last_ref_dp = ref.drawbar;
    }
    std::printf("%-15s slip 0..0.9: pull within %.5f %% (of the larger of the pull and 10 %% of the load), torque "
                "within %.5f %% of the reference quadrature\n",
                s.name.c_str(), 100 * worst_dp, 100 * worst_t);
  }
}

// The same through the dynamic contact: a wheel on a carriage at 1 m/s with
// its spin set for the slip, sinking freely under its load, settles on the
// reference's pull, torque and sinkage. After 6 s the last of the vertical
// ringing leaves the load within 6e-4 of the weight, and pull (of the
// larger of it and 10 % of the load), torque and sinkage within 6.7e-4 of
// the reference (worst over sets and slips, printed): 0.5 % is allowed.
// The slip is imposed (spin and travel speed), so it is exact.
TEST(SoilModel, DynamicContactSettlesOnTheSteadyStateIntegrals) {
  double worst = 0;
  for (const SoilClass& s : Sets()) {
    for (const double i : {0.05, 0.2, 0.5, 0.8}) {
      Rig rig;
      rig.g = GravityFor(s);
      rig.load = 3000 * rig.g / 6;
      rig.z = rig.r;
      SoilWheelContact c(TerrainGround(nullptr), [&s](double, double) { return &s; }, {});
      const double v = 1.0, spin = v / (rig.r * (1 - i));
      for (int k = 0; k < 12000; ++k) StepRig(c, rig, v, spin, 5e-4);
      const double sinkage = ReferenceSinkage(s, rig.r, rig.b, rig.load, i);
      const Reference ref = WongReece(s, rig.r, rig.b, sinkage, i);
      EXPECT_NEAR(rig.out.slip, i, 1e-9) << s.name;
      EXPECT_NEAR(rig.out.normal_force / rig.load, 1.0, 0.005) << s.name << " i " << i;
      EXPECT_NEAR(rig.out.force.x(), ref.drawbar, 0.005 * std::max(std::abs(ref.drawbar), 0.1 * rig.load))
          << s.name << " i " << i;
      EXPECT_NEAR(-rig.out.torque.y(), ref.torque, 0.005 * ref.torque) << s.name << " i " << i;
      EXPECT_NEAR(rig.r - rig.z, sinkage, 0.005 * sinkage) << s.name;
      worst = std::max({worst, std::abs(rig.out.normal_force / rig.load - 1),
                        std::abs(rig.out.force.x() - ref.drawbar) / std::max(std::abs(ref.drawbar), 0.1 * rig.load),
                        std::abs(-rig.out.torque.y() / ref.torque - 1), std::abs((rig.r - rig.z) / sinkage - 1)});
    }
  }
  std::printf("dynamic contact after 6 s: load, pull, torque and sinkage within %.2e of the reference\n", worst);
}

// Grousers shear the soil at r + h: more pull and more torque at the same
// slip and sinkage.
TEST(SoilModel, GrousersAddPull) {
  const SoilClass s = terrain::FindSoilClass(Sets(), "lunar_classic");
  SoilModelParams grousers;
  grousers.grouser_height_m = 0.02;
  SoilWheelState st;
  st.sinkage_m = 0.03;
  st.slip = 0.2;
  const SoilWheelForces plain = SoilStresses(s, {}, 0.45, 0.3, st), with = SoilStresses(s, grousers, 0.45, 0.3, st);
  EXPECT_GT(with.drawbar_pull, plain.drawbar_pull * 1.05);
  EXPECT_GT(with.torque, plain.torque * 1.05);
}

// The soil follows the map: a wheel rolling from lunar soil onto GRC-1
// settles to each soil's own sinkage (the reference's, at slip 0.1).
TEST(SoilModel, SoilChangesAlongTheMap) {
  const auto sets = Sets();
  terrain::GridGeometry g;
  g.width = 2;
  g.height = 1;
  g.spacing_x = g.spacing_y = 10;
  g.origin_x = 5;  // cells centred at x = 5 and 15: the border at x = 10
  const terrain::SoilMap map(g, {sets[0], sets[1]}, {0, 1});
  Rig rig;
  rig.load = 3000 * kMoonG / 6;
  rig.z = rig.r;
  SoilWheelContact c(TerrainGround(nullptr), MapSoil(&map), {});
  double sink_lunar = 0;
  for (int k = 0; k < 40000 && rig.x < 18; ++k) {
    StepRig(c, rig, 1.0, 1.0 / (rig.r * 0.9), 5e-4);
    if (rig.x < 9.9) sink_lunar = rig.r - rig.z;
  }
  const double sink_grc1 = rig.r - rig.z;
  const double expect_lunar = ReferenceSinkage(sets[0], rig.r, rig.b, rig.load, 0.1);
  const double expect_grc1 = ReferenceSinkage(sets[1], rig.r, rig.b, rig.load, 0.1);
  std::printf("sinkage on lunar %.2f mm (reference %.2f), on GRC-1 %.2f mm (reference %.2f)\n", 1e3 * sink_lunar,
              1e3 * expect_lunar, 1e3 * sink_grc1, 1e3 * expect_grc1);
  EXPECT_NEAR(sink_lunar, expect_lunar, 0.03 * expect_lunar);
  EXPECT_NEAR(sink_grc1, expect_grc1, 0.03 * expect_grc1);
  EXPECT_NEAR(rig.out.normal_force / rig.load, 1.0, 0.02);
}

// Touch-down from 5 cm and lift-off: the force grows and falls with the
// sinkage, never in a jump. Dropped from h, the wheel's peak sinkage z1 and
// force follow from energy with Bekker's standing-wheel law W = C z^(n+1/2):
// m g (h + z1) = C z1^(n+3/2) / (n + 3/2); damping can only lower the peak.
TEST(SoilModel, NoForceSpikesAtTouchDownOrLiftOff) {
  for (const SoilClass& s : Sets()) {
    Rig rig;
    rig.g = GravityFor(s);
    rig.load = 3000 * rig.g / 6;
    const double h = 0.05;
    rig.z = rig.r + h;
    SoilWheelContact c(TerrainGround(nullptr), [&s](double, double) { return &s; }, {});
    double peak = 0, first = -1;
    for (int k = 0; k < 8000; ++k) {
      StepRig(c, rig, 0, 0, 5e-4);
      if (first < 0 && rig.out.in_contact) first = rig.out.normal_force;
      peak = std::max(peak, rig.out.normal_force);
    }
    const double kk = s.k_c / rig.b + s.k_phi;
    const double integral = std::sqrt(kSoilPi) * std::tgamma(s.n + 1) / (2 * std::tgamma(s.n + 1.5));
    const double cc = 2 * rig.b * kk * std::sqrt(2 * rig.r) * integral;
    double lo = 0, hi = rig.r;
    for (int it = 0; it < 60; ++it) {
      const double z1 = 0.5 * (lo + hi);
      (cc * std::pow(z1, s.n + 1.5) / (s.n + 1.5) < rig.load * (h + z1) ? lo : hi) = z1;
    }
    const double predicted = cc * std::pow(lo, s.n + 0.5);
    // lift the wheel out at 5 cm/s
    double last = rig.out.normal_force, jump = 0, before_lift_off = 0;
    bool monotonic = true;
    for (int k = 0; k < 20000 && rig.out.in_contact; ++k) {
      WheelContactInput in;
      rig.z += 0.05 * 5e-4;
      in.center = {rig.x, 0, rig.z};
      in.linear_velocity = {0, 0, 0.05};
      in.radius = rig.r;
      in.width = rig.b;
      in.dt = 5e-4;
      before_lift_off = last;
      c.Compute(in, &rig.out);
      jump = std::max(jump, std::abs(rig.out.normal_force - last));
      monotonic = monotonic && rig.out.normal_force <= last + 1e-9;
      last = rig.out.normal_force;
    }
    std::printf("%-15s touch-down: first %.2f %%, peak %.2f x load (energy bound %.2f x); lift-off: largest step "
                "%.2f %%, last %.2f %% of the load\n",
                s.name.c_str(), 100 * first / rig.load, peak / rig.load, predicted / rig.load, 100 * jump / rig.load,
                100 * before_lift_off / rig.load);
    EXPECT_LT(first, 0.02 * rig.load) << s.name;
    EXPECT_LT(peak, 1.02 * predicted) << s.name;
    EXPECT_GT(peak, 0.6 * predicted) << s.name;
    EXPECT_FALSE(rig.out.in_contact) << s.name;
    EXPECT_TRUE(monotonic) << s.name;
    // unloading is stiff (about ten times the loading slope, as Wong's
    // unloading-reloading tests show), so 25 um of lift per step takes off
    // about a tenth of the load: steep, but a line, not a step
    EXPECT_LT(jump, 0.15 * rig.load) << s.name;
    EXPECT_LT(before_lift_off, 0.15 * rig.load) << s.name;
  }
}

// ---- the whole LER on soil ------------------------------------------------

struct Climb {
  double mean_speed = 0, mean_slip = 0, final_x = 0;
  bool finite = true;
};

Climb DriveUphill(const SoilClass& soil, double angle, double speed, double seconds, double g) {
  const VehicleDescription v = LoadVehicle(kSoilLer);
  MultibodyRoverOptions o;
  o.gravity = g;
  o.start_pitch = angle;
  MultibodyRover rover(v, o, SoilContacts(6, InclinedPlane(angle), [&soil](double, double) { return &soil; }));
  const VelocityControllerParams cp = ControllerParamsFor(rover);
  VelocityControllerState cs;
  Climb c;
  const int steps = static_cast<int>(seconds / rover.step_s()), settle = static_cast<int>(2.0 / rover.step_s());
  double x0 = 0;
  int n = 0;
  for (int k = 0; k < steps; ++k) {
    VelocityControllerOutput out;
    StepVelocityController(cp, {k < settle ? 0.0 : speed, 0.0}, rover.step_s(), &cs, &out);
    rover.Step({out.steer, out.wheel_speed, -1});
    if (k == steps / 2) x0 = rover.state().position.x();
    if (k > steps / 2) {
      for (double sl : rover.state().slip) c.mean_slip += sl / 6;
      ++n;
    }
    if (!rover.state().position.allFinite()) {
      c.finite = false;
      return c;
    }
  }
  c.mean_slip /= n;
  c.final_x = rover.state().position.x();
  c.mean_speed = (c.final_x - x0) / (0.5 * seconds) / std::cos(angle);
  return c;
}

// The traction balance: on a grade alpha each wheel carries m g cos(alpha)
// / 6 and must pull m g sin(alpha) / 6; the rover stalls where the pull the
// reference gives at high slip (0.9) no longer covers that.
double PredictedStallAngle(const SoilClass& s, double mass, double g) {
  double lo = 0, hi = 0.8;
  for (int it = 0; it < 30; ++it) {
    const double a = 0.5 * (lo + hi);
    const double load = mass * g * std::cos(a) / 6;
    const Reference ref = WongReece(s, 0.45, 0.30, ReferenceSinkage(s, 0.45, 0.30, load, 0.9), 0.9);
    (ref.drawbar > mass * g * std::sin(a) / 6 ? lo : hi) = a;
  }
  return 0.5 * (lo + hi);
}

// The rover's mean slip passes 0.9 at 0.3 deg (lunar_classic, predicted
// 22.2 deg) and 0.45 deg (GRC-1, 13.1 deg) above the predicted stall, from a
// sweep in 0.5 deg steps (slip 0.84 / 0.95 and 0.76 / 0.91 either side;
// unequal wheel loads on the grade and the climb's own speed move it): the
// slip-0.9 grade must lie within 1 deg of the prediction. One degree below
// it the rover still makes 0.20 and 0.23 m/s of its 0.5 m/s at slip 0.59
// and 0.53; one above it creeps at 3 and 5 mm/s at slip 0.98 and 0.97.
TEST(SoilRover, GradeabilityMatchesTheTractionBalance) {
  const VehicleDescription v = LoadVehicle(kSoilLer);
  for (const char* name : {"lunar_classic", "grc1"}) {
    const SoilClass s = terrain::FindSoilClass(Sets(), name);
    const double predicted = PredictedStallAngle(s, v.total_mass_kg(), kMoonG);
    const double band = 1 * kSoilPi / 180;
    const Climb below = DriveUphill(s, predicted - band, 0.5, 16, kMoonG);
    const Climb above = DriveUphill(s, predicted + band, 0.5, 16, kMoonG);
    std::printf("%-15s predicted stall %.2f deg; at %.2f deg: %.3f m/s, slip %.3f; at %.2f deg: %.3f m/s, slip %.3f\n",
                name, predicted * 180 / kSoilPi, (predicted - band) * 180 / kSoilPi, below.mean_speed, below.mean_slip,
                (predicted + band) * 180 / kSoilPi, above.mean_speed, above.mean_slip);
    ASSERT_TRUE(below.finite && above.finite);
    EXPECT_GT(below.mean_speed, 0.1) << name << ": should still climb below the predicted stall";
    EXPECT_LT(below.mean_slip, 0.9) << name;
    EXPECT_LT(above.mean_speed, 0.02) << name << ": should stall above the predicted angle";
    EXPECT_GT(above.mean_slip, 0.9) << name;
  }
}

// Parked on a 10 degree slope of every set (wheels held at zero speed): it
// settles and then does not creep.
TEST(SoilRover, NoCreepAtRestOnASlope) {
  const VehicleDescription v = LoadVehicle(kSoilLer);
  for (const SoilClass& s : Sets()) {
    const double angle = 10 * kSoilPi / 180;
    MultibodyRoverOptions o;
    o.gravity = GravityFor(s);
    o.start_pitch = angle;
    MultibodyRover rover(v, o, SoilContacts(6, InclinedPlane(angle), [&s](double, double) { return &s; }));
    for (int k = 0; k < static_cast<int>(6.0 / rover.step_s()); ++k) rover.Step({});
    const Eigen::Vector3d p0 = rover.state().position;
    for (int k = 0; k < static_cast<int>(10.0 / rover.step_s()); ++k) rover.Step({});
    const double drift = (rover.state().position - p0).norm();
    std::printf("%-15s parked on 10 deg: drift %.3f mm in 10 s, sinkage %.1f mm\n", s.name.c_str(), 1e3 * drift,
                1e3 * rover.state().sinkage[2]);
    EXPECT_LT(drift, 2e-3) << s.name;
  }
}

// Driving on every set at the vehicle's step: finite, at the commanded
// speed, with sinkage and slip in sensible bounds.
TEST(SoilRover, StableAtTheVehicleStepOnEverySet) {
  const VehicleDescription v = LoadVehicle(kSoilLer);
  for (const SoilClass& s : Sets()) {
    const Climb c = DriveUphill(s, 0.0, 1.0, 12, GravityFor(s));
    std::printf("%-15s flat at 1 m/s: %.3f m/s, slip %.3f\n", s.name.c_str(), c.mean_speed, c.mean_slip);
    ASSERT_TRUE(c.finite) << s.name;
    EXPECT_NEAR(c.mean_speed, 1.0, 0.1) << s.name;
    EXPECT_LT(std::abs(c.mean_slip), 0.2) << s.name;
  }
}

// The same seed gives the same soil and a bit-identical trajectory.
TEST(SoilRover, SameSeedSameTrajectory) {
  const SoilClass lunar = terrain::FindSoilClass(Sets(), "lunar_classic");
  const auto run = [&](uint64_t seed) {
    const SoilClass s = terrain::PerturbSoilClass(lunar, seed);
    const VehicleDescription v = LoadVehicle(kSoilLer);
    MultibodyRoverOptions o;
    MultibodyRover rover(v, o, SoilContacts(6, InclinedPlane(0.05), [&s](double, double) { return &s; }));
    const VelocityControllerParams cp = ControllerParamsFor(rover);
    VelocityControllerState cs;
    for (int k = 0; k < 8000; ++k) {
      VelocityControllerOutput out;
      StepVelocityController(cp, {1.0, 0.05}, rover.step_s(), &cs, &out);
      rover.Step({out.steer, out.wheel_speed, -1});
    }
    return rover.state().position;
  };
  const Eigen::Vector3d a = run(11), b = run(11), c = run(12);
  EXPECT_EQ(a.x(), b.x());
  EXPECT_EQ(a.y(), b.y());
  EXPECT_EQ(a.z(), b.z());
  EXPECT_NE(a.x(), c.x());
}

}  // namespace
}  // namespace selene::vehicle
