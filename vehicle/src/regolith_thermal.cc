#include "selene/vehicle/regolith_thermal.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include "selene/runtime/check.h"
#include "selene/runtime/ephemeris.h"
#include "selene/runtime/sim_time.h"
#include "selene/vehicle/power.h"

namespace selene::vehicle {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// Hayne et al. (2017) Eq. A6 coefficients, J/(kg K^(n+1)) [sourced]
constexpr double kCp[5] = {-3.6125, 2.7431, 2.3616e-3, -1.2340e-5, 8.9093e-9};

double SurfaceSkinDepth(const RegolithParams& p) {
  const double c = p.polynomial_heat_capacity ? RegolithHeatCapacity(p, 250.0) : p.heat_capacity_J_kgK;
  const double kappa = p.conductivity_surface_W_mK / (p.density_surface_kg_m3 * c);
  return std::sqrt(kappa * p.period_s / std::numbers::pi);
}

}  // namespace

void ValidateRegolithParams(const RegolithParams& p) {
  auto positive = [](double v) { return std::isfinite(v) && v > 0; };
  SELENE_THROW_UNLESS(positive(p.density_surface_kg_m3) && positive(p.density_deep_kg_m3),
                      "regolith density {} / {} kg/m^3 must be > 0", p.density_surface_kg_m3, p.density_deep_kg_m3);
  SELENE_THROW_UNLESS(positive(p.h_parameter_m), "regolith h_parameter_m {} must be > 0", p.h_parameter_m);
  SELENE_THROW_UNLESS(positive(p.conductivity_surface_W_mK) && positive(p.conductivity_deep_W_mK),
                      "regolith conductivity {} / {} W/(m K) must be > 0", p.conductivity_surface_W_mK,
                      p.conductivity_deep_W_mK);
  SELENE_THROW_UNLESS(p.radiative_chi >= 0 && p.radiative_chi < 100, "regolith radiative_chi {} must lie in [0, 100)",
                      p.radiative_chi);
  SELENE_THROW_UNLESS(p.polynomial_heat_capacity || positive(p.heat_capacity_J_kgK),
                      "regolith heat_capacity_J_kgK {} must be > 0", p.heat_capacity_J_kgK);
  SELENE_THROW_UNLESS(p.albedo_normal >= 0 && p.albedo_normal < 1, "regolith albedo {} must lie in [0, 1)",
                      p.albedo_normal);
  SELENE_THROW_UNLESS(p.albedo_a >= 0 && p.albedo_b >= 0 && p.albedo_normal + p.albedo_a + p.albedo_b < 1,
                      "regolith albedo terms a {} and b {} must be >= 0 and keep the albedo below 1", p.albedo_a,
                      p.albedo_b);
  SELENE_THROW_UNLESS(p.emissivity > 0 && p.emissivity <= 1, "regolith emissivity {} must lie in (0, 1]",
                      p.emissivity);
  SELENE_THROW_UNLESS(p.heat_flow_W_m2 >= 0 && p.heat_flow_W_m2 < 10, "regolith heat_flow_W_m2 {} must lie in [0, 10)",
                      p.heat_flow_W_m2);
  SELENE_THROW_UNLESS(p.first_layer_fraction > 0 && p.first_layer_fraction <= 1,
                      "regolith first_layer_fraction {} must lie in (0, 1]", p.first_layer_fraction);
  SELENE_THROW_UNLESS(p.growth >= 1 && p.growth <= 2, "regolith growth {} must lie in [1, 2]", p.growth);
  SELENE_THROW_UNLESS(positive(p.period_s), "regolith period_s {} must be > 0", p.period_s);
  SELENE_THROW_UNLESS(p.depth_m > 2 * p.first_layer_fraction * SurfaceSkinDepth(p) && p.depth_m <= 100,
                      "regolith depth_m {} must hold at least two layers and be <= 100 m", p.depth_m);
  SELENE_THROW_UNLESS(p.theta >= 0.5 && p.theta <= 1, "regolith theta {} must lie in [0.5, 1]", p.theta);
  SELENE_THROW_UNLESS(p.iterations >= 1 && p.iterations <= 20, "regolith iterations {} must lie in [1, 20]",
                      p.iterations);
}

double RegolithAlbedo(const RegolithParams& p, double incidence_rad) {
  const double i = std::clamp(incidence_rad, 0.0, std::numbers::pi / 2);
  return p.albedo_normal + p.albedo_a * std::pow(i / (std::numbers::pi / 4), 3) + p.albedo_b * std::pow(i / (std::numbers::pi / 2), 8);
}

double RegolithHeatCapacity(const RegolithParams& p, double T_K) {
  if (!p.polynomial_heat_capacity) return p.heat_capacity_J_kgK;
  const double T = std::max(T_K, 2.0);  // the fit goes negative below ~1.3 K
  return kCp[0] + T * (kCp[1] + T * (kCp[2] + T * (kCp[3] + T * kCp[4])));
}

double RegolithConductivity(const RegolithParams& p, double contact_k, double T_K) {
  const double r = T_K / 350.0;
  return contact_k * (1.0 + p.radiative_chi * r * r * r);
}

RegolithState InitialRegolithState(const RegolithParams& p, double initial_K) {
  RegolithState s;
  // geometric grid from a fraction of the surface's skin depth
  double dz = p.first_layer_fraction * SurfaceSkinDepth(p);
  s.z_m.push_back(0.0);
  while (s.z_m.back() < p.depth_m) {
    s.z_m.push_back(s.z_m.back() + dz);
    dz *= p.growth;
  }
  const size_t n = s.z_m.size();
  s.volume_m.resize(n);
  for (size_t i = 0; i < n; ++i) {
    const double up = i > 0 ? s.z_m[i] - s.z_m[i - 1] : 0.0;
    const double down = i + 1 < n ? s.z_m[i + 1] - s.z_m[i] : 0.0;
    s.volume_m[i] = 0.5 * (up + down);
  }
  s.density.resize(n);
  s.contact_k.resize(n);
  for (size_t i = 0; i < n; ++i) {
    const double e = std::exp(-s.z_m[i] / p.h_parameter_m);
    s.density[i] = p.density_deep_kg_m3 - (p.density_deep_kg_m3 - p.density_surface_kg_m3) * e;
    s.contact_k[i] = p.conductivity_deep_W_mK - (p.conductivity_deep_W_mK - p.conductivity_surface_W_mK) * e;
  }
  s.T_K.assign(n, initial_K);
  for (auto* w : {&s.work_lower, &s.work_diag, &s.work_upper, &s.work_rhs, &s.work_iter, &s.work_k, &s.work_c})
    w->assign(n, 0.0);
  return s;
}

void StepRegolith(const RegolithParams& p, const RegolithInput& in, RegolithState* s, RegolithOutput* out) {
  const size_t n = s->T_K.size();
  const double dt = in.dt_s, th = p.theta;
  const double es = p.emissivity * kStefanBoltzmann;
  const bool dirichlet = in.surface_temperature_K > 0;
  const double albedo = RegolithAlbedo(p, in.incidence_rad);
  const double absorbed = (1.0 - albedo) * std::max(in.solar_W_m2, 0.0) + in.other_absorbed_W_m2;
  std::vector<double>& Ti = s->work_iter;  // the latest iterate
  std::vector<double>& kk = s->work_k;     // conductivity at each node
  std::vector<double>& cc = s->work_c;     // heat capacity per area of each node, J/(m^2 K)
  const std::vector<double>& T0 = s->T_K;  // the step's start
  std::copy(T0.begin(), T0.end(), Ti.begin());
  if (dt > 0) {
    for (int it = 0; it < p.iterations; ++it) {
      // properties at the latest iterate (the explicit part uses them too)
      for (size_t i = 0; i < n; ++i) {
        kk[i] = RegolithConductivity(p, s->contact_k[i], Ti[i]);
        cc[i] = s->density[i] * RegolithHeatCapacity(p, Ti[i]) * s->volume_m[i];
      }
      // rows: C/dt (T' - T) = th R(T') + (1 - th) R(T), R the net inflow of the node
      for (size_t i = 0; i < n; ++i) {
        const double gu = i > 0 ? 0.5 * (kk[i - 1] + kk[i]) / (s->z_m[i] - s->z_m[i - 1]) : 0.0;
        const double gd = i + 1 < n ? 0.5 * (kk[i] + kk[i + 1]) / (s->z_m[i + 1] - s->z_m[i]) : 0.0;
        double r_old = 0.0;
        if (i > 0) r_old += gu * (T0[i - 1] - T0[i]);
        if (i + 1 < n) r_old += gd * (T0[i + 1] - T0[i]);
        double diag = cc[i] / dt + th * (gu + gd);
        double rhs = cc[i] / dt * T0[i];
        if (i == 0) {
          // absorbed - eps sigma T^4, the new T^4 linearised about the iterate
          const double t3 = Ti[0] * Ti[0] * Ti[0];
          r_old += absorbed - es * T0[0] * T0[0] * T0[0] * T0[0];
          diag += th * 4.0 * es * t3;
          rhs += th * (absorbed + 3.0 * es * t3 * Ti[0]);
        }
        if (i + 1 == n) {
          r_old += p.heat_flow_W_m2;
          rhs += th * p.heat_flow_W_m2;
        }
        rhs += (1.0 - th) * r_old;
        s->work_lower[i] = -th * gu;
        s->work_upper[i] = -th * gd;
        s->work_diag[i] = diag;
        s->work_rhs[i] = rhs;
      }
      if (dirichlet) {
        s->work_diag[0] = 1.0;
        s->work_upper[0] = 0.0;
        s->work_rhs[0] = in.surface_temperature_K;
      }
      // Thomas algorithm (diagonally dominant: no pivoting needed)
      for (size_t i = 1; i < n; ++i) {
        const double m = s->work_lower[i] / s->work_diag[i - 1];
        s->work_diag[i] -= m * s->work_upper[i - 1];
        s->work_rhs[i] -= m * s->work_rhs[i - 1];
      }
      Ti[n - 1] = s->work_rhs[n - 1] / s->work_diag[n - 1];
      for (size_t i = n - 1; i-- > 0;) Ti[i] = (s->work_rhs[i] - s->work_upper[i] * Ti[i + 1]) / s->work_diag[i];
    }
  }
  bool finite = true;
  for (size_t i = 0; i < n; ++i) finite = finite && std::isfinite(Ti[i]) && Ti[i] > 0;
  if (finite) {
    std::copy(Ti.begin(), Ti.end(), s->T_K.begin());
  } else {
    ++s->nonfinite_steps;
  }
  s->time_s += dt;
  ++s->steps;
  const double t = s->T_K[0];
  const double g0 = n > 1 ? 0.5 * (RegolithConductivity(p, s->contact_k[0], s->T_K[0]) +
                                   RegolithConductivity(p, s->contact_k[1], s->T_K[1])) /
                                (s->z_m[1] - s->z_m[0])
                          : 0.0;
  out->surface_temperature_K = t;
  out->albedo = albedo;
  out->absorbed_W_m2 = absorbed;
  out->emitted_W_m2 = es * t * t * t * t;
  out->conducted_W_m2 = n > 1 ? g0 * (s->T_K[0] - s->T_K[1]) : 0.0;
}

double RegolithHeatContent(const RegolithParams& p, const RegolithState& s) {
  // integral of c(T) dT from 0 K (the polynomial's antiderivative), per node
  double q = 0;
  for (size_t i = 0; i < s.T_K.size(); ++i) {
    const double T = s.T_K[i];
    double e;
    if (p.polynomial_heat_capacity) {
      e = T * (kCp[0] + T * (kCp[1] / 2 + T * (kCp[2] / 3 + T * (kCp[3] / 4 + T * kCp[4] / 5))));
    } else {
      e = p.heat_capacity_J_kgK * T;
    }
    q += s.density[i] * s.volume_m[i] * e;
  }
  return q;
}

void ValidateRegolithSite(const RegolithSite& site) {
  SELENE_THROW_UNLESS(std::isfinite(site.lat_deg) && site.lat_deg >= -90 && site.lat_deg <= 90,
                      "site latitude {} deg must lie in [-90, 90]", site.lat_deg);
  SELENE_THROW_UNLESS(std::isfinite(site.lon_deg) && site.lon_deg >= -360 && site.lon_deg <= 360,
                      "site longitude {} deg must lie in [-360, 360]", site.lon_deg);
  SELENE_THROW_UNLESS(std::isfinite(site.slope_deg) && site.slope_deg >= 0 && site.slope_deg < 90,
                      "site slope {} deg must lie in [0, 90)", site.slope_deg);
  SELENE_THROW_UNLESS(std::isfinite(site.slope_azimuth_deg) && site.slope_azimuth_deg >= -360 &&
                          site.slope_azimuth_deg <= 360,
                      "site slope azimuth {} deg must lie in [-360, 360]", site.slope_azimuth_deg);
}

SiteInsolation ComputeSiteInsolation(const RegolithSite& site, int64_t tai_ns) {
  const MoonEphemeris e = ComputeMoonEphemeris(tai_ns);
  const Vec3 u = SiteEnuDirection(e.sun_km, site.lat_deg, site.lon_deg, 0.0);
  SiteInsolation out;
  out.sun_distance_km = e.sun_distance_km;
  const double el = std::asin(std::clamp(u[2], -1.0, 1.0));
  double az = std::atan2(u[0], u[1]);
  if (az < 0) az += 2 * std::numbers::pi;
  out.sun_elevation_deg = el / kDeg;
  out.sun_azimuth_deg = az / kDeg;
  // the disc cut by the horizontal: the segment above the line y = -el
  // (angles from the disc's centre, up positive), its area and centroid
  const double r = std::asin(kSunRadiusKm / e.sun_distance_km);
  double frac = 1.0, centroid_el = el;
  if (el <= -r) {
    frac = 0.0;
  } else if (el < r) {
    const double a = -el;
    const double h = std::sqrt(r * r - a * a);
    const double area = r * r * std::acos(a / r) - a * h;
    frac = area / (std::numbers::pi * r * r);
    centroid_el = el + (area > 0 ? 2.0 * h * h * h / (3.0 * area) : 0.0);
  }
  frac *= SunFractionNotEclipsed(SitePosition(site.lat_deg, site.lon_deg, 0.0), e.sun_km, e.earth_km);
  out.disc_visible = frac;
  // incidence on the (sloped) element, the disc's visible part as one direction
  const double s = site.slope_deg * kDeg, sa = site.slope_azimuth_deg * kDeg;
  const double nx = std::sin(s) * std::sin(sa), ny = std::sin(s) * std::cos(sa), nz = std::cos(s);
  const double dx = std::sin(az) * std::cos(centroid_el), dy = std::cos(az) * std::cos(centroid_el),
               dz = std::sin(centroid_el);
  const double cos_i = std::clamp(nx * dx + ny * dy + nz * dz, -1.0, 1.0);
  out.incidence_rad = std::acos(std::max(cos_i, 0.0));
  const double au = kAuKm / e.sun_distance_km;
  out.solar_W_m2 = frac > 0 && cos_i > 0 ? kSolarConstant * au * au * frac * cos_i : 0.0;
  return out;
}

RegolithAtSite ComputeRegolithAtSite(const RegolithParams& p, const RegolithSite& site, int64_t tai_ns,
                                     const RegolithSpinUp& spin) {
  ValidateRegolithParams(p);
  ValidateRegolithSite(site);
  SELENE_THROW_UNLESS(spin.lunations >= 1 && spin.lunations <= 1000, "thermal spin-up of {} lunations must lie in [1, 1000]",
                      spin.lunations);
  SELENE_THROW_UNLESS(spin.coarse_steps_per_lunation >= 24 && spin.final_steps_per_lunation >= 24,
                      "thermal spin-up needs at least 24 steps per lunation");
  const int64_t period_ns = static_cast<int64_t>(std::llround(kSynodicMonthS * 1e9));
  const int64_t start_ns = tai_ns - spin.lunations * period_ns;
  const int64_t first_ns = ParseUtcIso8601("1950-01-01T00:00:00Z"), last_ns = ParseUtcIso8601("2100-12-31T23:59:59Z");
  SELENE_THROW_UNLESS(start_ns >= first_ns && tai_ns <= last_ns,
                      "thermal at {}: the spin-up of {} lunations ({:.1f} years) before it must start after "
                      "1950-01-01 and the instant lie before 2100-12-31 UTC (the ephemeris' range)",
                      tai_ns > first_ns ? FormatUtcIso8601(tai_ns) : std::string("an instant before 1950"),
                      spin.lunations, spin.lunations * kSynodicMonthS / (365.25 * 86400));

  // start from the radiative-mean temperature of the first lunation (the
  // spin-up removes the rest)
  double mean_abs = 0;
  constexpr int kSamples = 96;
  for (int k = 0; k < kSamples; ++k) {
    const SiteInsolation ins = ComputeSiteInsolation(site, start_ns + period_ns * k / kSamples);
    mean_abs += (1.0 - RegolithAlbedo(p, ins.incidence_rad)) * ins.solar_W_m2 / kSamples;
  }
  const double t_init = 0.9 * std::pow((mean_abs + p.heat_flow_W_m2) / (p.emissivity * kStefanBoltzmann), 0.25);

  RegolithAtSite r;
  r.state = InitialRegolithState(p, t_init);
  int64_t t = start_ns;
  for (int lun = 0; lun < spin.lunations; ++lun) {
    const bool last = lun + 1 == spin.lunations;
    const int steps = last ? spin.final_steps_per_lunation : spin.coarse_steps_per_lunation;
    const int64_t lun_start = start_ns + lun * period_ns, lun_end = lun_start + period_ns;
    for (int k = 1; k <= steps; ++k) {
      const int64_t next = lun_start + (lun_end - lun_start) * k / steps;
      // backward Euler: the forcing at the step's end
      r.insolation = ComputeSiteInsolation(site, next);
      RegolithInput in;
      in.dt_s = static_cast<double>(next - t) * 1e-9;
      in.solar_W_m2 = r.insolation.solar_W_m2;
      in.incidence_rad = r.insolation.incidence_rad;
      StepRegolith(p, in, &r.state, &r.output);
      t = next;
    }
  }
  return r;
}

}  // namespace selene::vehicle
