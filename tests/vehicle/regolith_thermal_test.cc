// The regolith column against closed forms (a sinusoidally forced
// half-space, the steady state under the interior heat flow, radiative
// equilibrium at noon) and against Diviner's equatorial temperatures.
#include "selene/vehicle/regolith_thermal.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include <gtest/gtest.h>

#include "selene/runtime/check.h"
#include "selene/runtime/ephemeris.h"
#include "selene/runtime/sim_time.h"
#include "selene/vehicle/power.h"

namespace selene::vehicle {
namespace regolith_thermal_test {  // named: the sanitizer presets compile test files together

constexpr double kPi = std::numbers::pi;
constexpr double kSigma = 5.670374419e-8;

// Constant properties, no heat flow: the linear heat equation.
RegolithParams LinearColumn() {
  RegolithParams p;
  p.density_surface_kg_m3 = p.density_deep_kg_m3 = 1500;
  p.conductivity_surface_W_mK = p.conductivity_deep_W_mK = 2e-3;
  p.radiative_chi = 0;
  p.polynomial_heat_capacity = false;
  p.heat_capacity_J_kgK = 600;
  p.heat_flow_W_m2 = 0;
  p.depth_m = 0.8;  // ~19 skin depths: the half-space's bottom is not felt
  return p;
}

// Surface held at T = Tm + dT sin(w t): the steady periodic solution of a
// half-space is T(z, t) = Tm + dT exp(-z/d) sin(w t - z/d), d = sqrt(2 kappa / w)
// (Carslaw & Jaeger, Conduction of Heat in Solids, 2nd ed., sec. 2.6).
void CheckHalfSpace(double theta, int steps_per_period) {
  RegolithParams p = LinearColumn();
  p.theta = theta;
  ValidateRegolithParams(p);
  const double Tm = 250, dT = 60, P = p.period_s, w = 2 * kPi / P;
  const double kappa = 2e-3 / (1500.0 * 600.0), d = std::sqrt(2 * kappa / w);
  RegolithState s = InitialRegolithState(p, Tm);
  RegolithOutput out;
  const int periods = 12;
  const double dt = P / steps_per_period;
  const size_t n = s.T_K.size();
  std::vector<double> a_sin(n, 0), a_cos(n, 0);
  for (int k = 1; k <= periods * steps_per_period; ++k) {
    const double t = k * dt;
    RegolithInput in;
    in.dt_s = dt;
    in.surface_temperature_K = Tm + dT * std::sin(w * t);
    StepRegolith(p, in, &s, &out);
    if (k > (periods - 1) * steps_per_period) {  // Fourier projection over the last period
      for (size_t i = 0; i < n; ++i) {
        a_sin[i] += (s.T_K[i] - Tm) * std::sin(w * t) * 2 / steps_per_period;
        a_cos[i] += (s.T_K[i] - Tm) * std::cos(w * t) * 2 / steps_per_period;
      }
    }
  }
  double worst_amp = 0, worst_phase = 0;
  int checked = 0;
  for (size_t i = 1; i < n && s.z_m[i] < 4 * d; ++i) {
    const double amp = std::hypot(a_sin[i], a_cos[i]) / dT;
    const double amp_cf = std::exp(-s.z_m[i] / d), lag_cf = s.z_m[i] / d;
    double lag = -std::atan2(a_cos[i], a_sin[i]);  // T ~ sin(wt - lag), unwrapped near the closed form
    while (lag < lag_cf - kPi) lag += 2 * kPi;
    worst_amp = std::max(worst_amp, std::abs(amp / amp_cf - 1));
    worst_phase = std::max(worst_phase, std::abs(lag - lag_cf));
    // the grid's error: relative to the local amplitude, and to the surface's
    EXPECT_NEAR(amp / amp_cf, 1.0, 0.04) << "z/d " << s.z_m[i] / d << " theta " << theta;
    EXPECT_NEAR(amp, amp_cf, 0.002) << "z/d " << s.z_m[i] / d << " theta " << theta;
    EXPECT_NEAR(lag, lag_cf, 0.03) << "z/d " << s.z_m[i] / d << " theta " << theta;
    ++checked;
  }
  EXPECT_GE(checked, 15);
  std::printf("half-space, theta %.1f, %d steps/period: worst amplitude error %.4f (relative), phase %.4f rad over "
              "%d nodes to 4 skin depths\n",
              theta, steps_per_period, worst_amp, worst_phase, checked);
}

TEST(RegolithColumn, SinusoidalSurfaceMatchesTheHalfSpaceSolution) {
  CheckHalfSpace(0.5, 2000);
  CheckHalfSpace(1.0, 2000);
}

// In the dark the steady column carries the interior heat flow Q up to the
// surface, which radiates it: eps sigma T0^4 = Q, and K dT/dz = Q across every
// layer (the closed form of the steady problem).
TEST(RegolithColumn, DarkSteadyStateRadiatesTheHeatFlow) {
  RegolithParams p;  // Hayne et al.'s temperature-dependent column
  ValidateRegolithParams(p);
  RegolithState s = InitialRegolithState(p, 150);
  RegolithOutput out;
  for (int k = 0; k < 400; ++k) {
    RegolithInput in;
    in.dt_s = 1e9;  // implicit: large steps march to the steady state
    StepRegolith(p, in, &s, &out);
  }
  const double t0 = std::pow(p.heat_flow_W_m2 / (p.emissivity * kSigma), 0.25);
  EXPECT_NEAR(out.surface_temperature_K, t0, 0.01 * t0);
  EXPECT_NEAR(out.emitted_W_m2, p.heat_flow_W_m2, 1e-3 * p.heat_flow_W_m2);
  for (size_t i = 0; i + 1 < s.T_K.size(); ++i) {
    const double k = 0.5 * (RegolithConductivity(p, s.contact_k[i], s.T_K[i]) +
                            RegolithConductivity(p, s.contact_k[i + 1], s.T_K[i + 1]));
    EXPECT_NEAR(k * (s.T_K[i + 1] - s.T_K[i]) / (s.z_m[i + 1] - s.z_m[i]), p.heat_flow_W_m2, 1e-3 * p.heat_flow_W_m2)
        << "layer " << i;
  }
  EXPECT_EQ(s.nonfinite_steps, 0);
}

// An equatorial day from an analytic Sun (noon at t = 0, the subsolar point
// on the equator): steady periodic after spin-up, what the surface absorbs
// plus the heat flow equals what it emits over a lunation, and the column's
// heat content comes back to where it was.
TEST(RegolithColumn, SteadyPeriodicLunationBalancesEnergy) {
  RegolithParams p;
  ValidateRegolithParams(p);
  RegolithState s = InitialRegolithState(p, 250);
  RegolithOutput out;
  const int steps = 2880, lunations = 60;
  const double dt = p.period_s / steps, w = 2 * kPi / p.period_s;
  double absorbed_J = 0, emitted_J = 0, h0 = 0;
  for (int k = 1; k <= lunations * steps; ++k) {
    const bool last = k > (lunations - 1) * steps;
    if (k == (lunations - 1) * steps + 1) h0 = RegolithHeatContent(p, s);
    const double h = w * k * dt;  // hour angle
    RegolithInput in;
    in.dt_s = dt;
    in.solar_W_m2 = std::max(0.0, 1361.0 * std::cos(h));
    in.incidence_rad = std::acos(std::clamp(std::abs(std::cos(h)), 0.0, 1.0));
    StepRegolith(p, in, &s, &out);
    if (last) {
      absorbed_J += out.absorbed_W_m2 * dt;
      emitted_J += out.emitted_W_m2 * dt;
    }
  }
  const double stored_J = RegolithHeatContent(p, s) - h0;
  const double budget_J = absorbed_J + p.heat_flow_W_m2 * p.period_s - emitted_J;
  std::printf("lunation: absorbed %.4g J/m^2, emitted %.4g, absorbed + Q P - emitted %.3g, stored %.3g\n", absorbed_J,
              emitted_J, budget_J, stored_J);
  EXPECT_LT(std::abs(budget_J), 2e-3 * absorbed_J);
  EXPECT_LT(std::abs(stored_J), 2e-3 * absorbed_J);
  EXPECT_EQ(s.nonfinite_steps, 0);
}

// Diviner at the equator: daytime maximum ~385-400 K near noon and a
// pre-dawn minimum of ~90-100 K (Vasavada et al. 2012, JGR 117, E00H18,
// the equatorial diurnal curves; Williams et al. 2017, Icarus 283, 300-325,
// the global maps of maximum and minimum temperature). The noon value also
// sits within a few kelvin below zero-inertia radiative equilibrium,
// ((1 - A0) S / (eps sigma))^(1/4) at the subsolar point, a closed form.
TEST(RegolithAtSite, EquatorMatchesDiviner) {
  RegolithParams p;
  const RegolithSite site{0.0, 0.0, 0.0, 0.0};
  const int64_t t = ParseUtcIso8601("2021-03-21T18:08:00Z");
  RegolithAtSite r = ComputeRegolithAtSite(p, site, t);
  // one more lunation, recording the extremes
  const int steps = 2880;
  const int64_t period_ns = static_cast<int64_t>(std::llround(kSynodicMonthS * 1e9));
  double tmax = 0, tmin = 1e9, noon_flux = 0, noon_albedo = 0;
  for (int k = 1; k <= steps; ++k) {
    const int64_t now = t + period_ns * k / steps;
    const SiteInsolation ins = ComputeSiteInsolation(site, now);
    RegolithInput in;
    in.dt_s = kSynodicMonthS / steps;
    in.solar_W_m2 = ins.solar_W_m2;
    in.incidence_rad = ins.incidence_rad;
    RegolithOutput out;
    StepRegolith(p, in, &r.state, &out);
    if (out.surface_temperature_K > tmax) {
      tmax = out.surface_temperature_K;
      noon_flux = ins.solar_W_m2;
      noon_albedo = out.albedo;
    }
    tmin = std::min(tmin, out.surface_temperature_K);
  }
  const double t_eq = std::pow((1 - noon_albedo) * noon_flux / (p.emissivity * kSigma), 0.25);
  std::printf("equator: deepest node %.2f K, max %.2f K (radiative equilibrium %.1f K), min %.1f K\n", r.state.T_K.back(), tmax, t_eq, tmin);
  EXPECT_GE(tmax, 385.0);
  EXPECT_LE(tmax, 400.0);
  EXPECT_GE(tmin, 90.0);
  EXPECT_LE(tmin, 100.0);
  EXPECT_LT(tmax, t_eq);
  EXPECT_GT(tmax, t_eq - 5.0);
}

// The default spin-up has reached the steady periodic state: a shorter one
// (60 lunations) gives the same column within 0.05 K, at the equator and at
// the south-pole scenario's site (where the seasons still move the deep layer).
TEST(RegolithAtSite, SpinUpHasConverged) {
  const RegolithParams p;
  const int64_t t = ParseUtcIso8601("2021-03-21T18:08:00Z");
  for (double lat : {0.0, -89.45}) {
    const RegolithSite site{lat, 222.0, 0.0, 0.0};
    RegolithSpinUp shorter;
    shorter.lunations = 60;
    const RegolithAtSite a = ComputeRegolithAtSite(p, site, t), b = ComputeRegolithAtSite(p, site, t, shorter);
    double worst = 0;
    for (size_t i = 0; i < a.state.T_K.size(); ++i) worst = std::max(worst, std::abs(a.state.T_K[i] - b.state.T_K[i]));
    std::printf("lat %.2f: 60 vs 100 lunations of spin-up differ by at most %.4f K\n", lat, worst);
    EXPECT_LT(worst, 0.05) << "lat " << lat;
  }
}

TEST(RegolithAtSite, SunBelowTheHorizonAtNightAndHalfTheDiscAtSunset) {
  const RegolithSite site{0.0, 0.0, 0.0, 0.0};
  // day (the Sun 88.5 deg up): the whole disc, S0 (1 AU / d)^2 sin(elevation)
  const SiteInsolation day = ComputeSiteInsolation(site, ParseUtcIso8601("2021-03-28T12:00:00Z"));
  ASSERT_GT(day.sun_elevation_deg, 80);
  EXPECT_NEAR(day.disc_visible, 1.0, 1e-12);
  EXPECT_NEAR(day.solar_W_m2, 1361.0 * std::pow(kAuKm / day.sun_distance_km, 2) * std::sin(day.sun_elevation_deg * kPi / 180),
              1e-6);
  // night
  const SiteInsolation night = ComputeSiteInsolation(site, ParseUtcIso8601("2021-04-12T00:00:00Z"));
  ASSERT_LT(night.sun_elevation_deg, -10);
  EXPECT_EQ(night.solar_W_m2, 0.0);
  EXPECT_EQ(night.disc_visible, 0.0);
  // sunset (found by bisection to 1 s, the Sun sinks ~0.5 deg an hour): the
  // horizontal plane through the disc's centre leaves half of it, and when
  // the centre is r/2 above it, (2 pi / 3 + sqrt(3) / 4) / pi of it (the
  // circular segment's area)
  int64_t lo = ParseUtcIso8601("2021-04-04T21:00:00Z"), hi = ParseUtcIso8601("2021-04-05T01:00:00Z");
  ASSERT_GT(ComputeSiteInsolation(site, lo).sun_elevation_deg, 0.0);
  ASSERT_LT(ComputeSiteInsolation(site, hi).sun_elevation_deg, 0.0);
  const auto bisect = [&](double target_deg) {
    int64_t a = lo, b = hi;
    while (b - a > 1'000'000'000) {
      const int64_t mid = a + (b - a) / 2;
      (ComputeSiteInsolation(site, mid).sun_elevation_deg > target_deg ? a : b) = mid;
    }
    return ComputeSiteInsolation(site, a);
  };
  const SiteInsolation set = bisect(0.0);
  EXPECT_NEAR(set.disc_visible, 0.5, 0.01);
  const double r_deg = std::asin(kSunRadiusKm / set.sun_distance_km) * 180 / kPi;
  const SiteInsolation half_r = bisect(r_deg / 2);
  EXPECT_NEAR(half_r.disc_visible, (2 * kPi / 3 + std::sqrt(3.0) / 4) / kPi, 0.01);
  EXPECT_GT(set.solar_W_m2, 0.0);  // the visible half's centroid is above the horizon
  // a 30 deg slope facing the low Sun's azimuth: incidence 90 - (elevation + 30)
  RegolithSite sloped = site;
  sloped.slope_deg = 30;
  const int64_t t_low = ParseUtcIso8601("2021-04-04T12:00:00Z");
  const SiteInsolation flat_low = ComputeSiteInsolation(site, t_low);
  sloped.slope_azimuth_deg = flat_low.sun_azimuth_deg;
  ASSERT_GT(flat_low.sun_elevation_deg, 1.0);
  ASSERT_LT(flat_low.sun_elevation_deg, 30.0);
  EXPECT_NEAR(ComputeSiteInsolation(sloped, t_low).solar_W_m2,
              1361.0 * std::pow(kAuKm / flat_low.sun_distance_km, 2) * std::sin((flat_low.sun_elevation_deg + 30) * kPi / 180),
              1e-6);
}

TEST(RegolithAtSite, BadInputIsNamed) {
  RegolithParams p;
  const int64_t t = ParseUtcIso8601("2021-03-21T18:08:00Z");
  try {
    ComputeRegolithAtSite(p, {95.0, 0.0, 0.0, 0.0}, t);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("latitude 95"), std::string::npos) << e.what();
  }
  try {
    ComputeRegolithAtSite(p, {0.0, 0.0, 0.0, 0.0}, ParseUtcIso8601("1952-01-01T00:00:00Z"));
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("spin-up"), std::string::npos) << e.what();
  }
  p.emissivity = 1.5;
  EXPECT_THROW(ValidateRegolithParams(p), Error);
}

}  // namespace regolith_thermal_test
}  // namespace selene::vehicle
