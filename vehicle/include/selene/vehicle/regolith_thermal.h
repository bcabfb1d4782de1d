// The regolith's temperature: a 1-D conduction column under the Sun, after
// the standard model of Hayne et al. (2017), "Global regolith thermophysical
// properties of the Moon from the Diviner Lunar Radiometer Experiment", JGR
// Planets 122, 2371-2400, Appendix A (their Table A1 gives the defaults below;
// Vasavada et al. 2012, JGR 117, E00H18, the same form at the equator).
//
//   rho c dT/dt = d/dz (K dT/dz),  z down from the surface (m)
//   rho(z) = rho_d - (rho_d - rho_s) exp(-z/H)                      (A2)
//   Kc(z)  = K_d - (K_d - K_s) exp(-z/H),  K = Kc (1 + chi (T/350)^3) (A4, A5)
//   c(T)   = c0 + c1 T + c2 T^2 + c3 T^3 + c4 T^4                    (A6)
//   surface: (1 - A(i)) S cos(i) + (other absorbed) = eps sigma T0^4 - K dT/dz|0
//   A(i)   = A0 + a (i / (pi/4))^3 + b (i / (pi/2))^8  (Keihm 1984)
//   bottom: the interior heat flow Q enters the column from below.
//
// Discretisation: finite volumes on nodes whose spacing grows geometrically
// from a fraction of the surface's diurnal skin depth; a theta scheme in
// time (1: backward Euler, the default, L-stable against the surface node's
// fast radiative mode; 0.5: Crank-Nicolson); within a step the conductivity
// and heat capacity are refreshed and the T^4 term linearised about the
// latest iterate (a few Picard-Newton passes), then one tridiagonal solve.
//
// Units SI (K, W/m^2, m, s). A step never allocates or throws: the column's
// arrays live in RegolithState, sized once by InitialRegolithState.
#pragma once

#include <cstdint>
#include <vector>

namespace selene::vehicle {

inline constexpr double kStefanBoltzmann = 5.670374419e-8;  // W m^-2 K^-4, CODATA 2018 [sourced]
inline constexpr double kSolarConstant = 1361.0;  // W/m^2 at 1 AU, Kopp & Lean (2011) [sourced]
inline constexpr double kSynodicMonthS = 29.530589 * 86400.0;  // mean synodic month [sourced: Meeus ch. 49]

struct RegolithParams {
  // Density and contact conductivity profile: Hayne et al. (2017) Table A1 [sourced].
  double density_surface_kg_m3 = 1100.0;
  double density_deep_kg_m3 = 1800.0;
  double h_parameter_m = 0.06;  // Table A1's standard model (the global mean is ~0.07 m)
  double conductivity_surface_W_mK = 7.4e-4;
  double conductivity_deep_W_mK = 3.4e-3;
  double radiative_chi = 2.7;  // radiative conductivity at 350 K over the contact one [sourced: Table A1]
  // Heat capacity: Hayne et al. (2017) Eq. A6, their fit to Hemingway et al.
  // (1981) and Ledlow et al. (1992) [sourced]; false: the constant below.
  bool polynomial_heat_capacity = true;
  double heat_capacity_J_kgK = 600.0;  // when !polynomial_heat_capacity [assumed]
  // Bolometric albedo at normal incidence and its incidence terms, the
  // highland-average standard model: Hayne et al. (2017) Table A1 [sourced].
  double albedo_normal = 0.12;
  double albedo_a = 0.06, albedo_b = 0.25;
  double emissivity = 0.95;          // infrared emissivity [sourced: Table A1]
  double heat_flow_W_m2 = 0.018;     // interior heat flow [sourced: Table A1; Apollo 15/17, Langseth et al. 1976]
  // Grid: the first layer is this fraction of the surface's diurnal skin
  // depth sqrt(kappa P / pi), each next one `growth` times thicker, down to
  // depth_m (several diurnal skin depths of the deep layer).
  double first_layer_fraction = 0.1;  // [assumed: 10 layers per skin depth, as Hayne et al. use]
  double growth = 1.1;                // [assumed]
  double depth_m = 0.5;               // ~10 deep diurnal skin depths [assumed]
  double period_s = kSynodicMonthS;   // the forcing period the grid is sized for
  double theta = 1.0;                 // time scheme: 1 backward Euler, 0.5 Crank-Nicolson
  int iterations = 3;                 // Picard-Newton passes per step
};

// Throws selene::Error naming the field for a value out of range.
void ValidateRegolithParams(const RegolithParams& p);

struct RegolithState {
  std::vector<double> z_m;          // node depths, z_m[0] = 0 (the surface)
  std::vector<double> volume_m;     // control-volume thickness of each node
  std::vector<double> density;      // kg/m^3 at each node
  std::vector<double> contact_k;    // contact conductivity at each node, W/(m K)
  std::vector<double> T_K;          // temperature at each node
  // scratch for the step (sized with the grid, never reallocated)
  std::vector<double> work_lower, work_diag, work_upper, work_rhs, work_iter, work_k, work_c;
  double time_s = 0;
  int64_t steps = 0;
  int64_t nonfinite_steps = 0;  // steps whose solve gave a non-finite value (kept the old profile)
};

// Builds the grid for p and sets every node to initial_K.
RegolithState InitialRegolithState(const RegolithParams& p, double initial_K);

struct RegolithInput {
  double dt_s = 0;
  double solar_W_m2 = 0;      // direct sunlight on the surface element: S cos(i) * visible, >= 0
  double incidence_rad = 0;   // of that sunlight (for the albedo), 0..pi/2
  double other_absorbed_W_m2 = 0;  // anything else absorbed (scattered light, IR from slopes)
  // When > 0, the surface node is held at this temperature (a Dirichlet
  // boundary, for tests against closed forms) instead of its energy balance.
  double surface_temperature_K = -1;
};

struct RegolithOutput {
  double surface_temperature_K = 0;
  double albedo = 0;
  double absorbed_W_m2 = 0;   // (1 - A) * solar + other
  double emitted_W_m2 = 0;    // eps sigma T0^4
  double conducted_W_m2 = 0;  // into the ground below the surface node (+ down)
};

double RegolithAlbedo(const RegolithParams& p, double incidence_rad);
double RegolithHeatCapacity(const RegolithParams& p, double T_K);                    // J/(kg K)
double RegolithConductivity(const RegolithParams& p, double contact_k, double T_K);  // W/(m K)

void StepRegolith(const RegolithParams& p, const RegolithInput& in, RegolithState* s, RegolithOutput* out);

// The column's heat content relative to 0 K, J/m^2 (for energy balances).
double RegolithHeatContent(const RegolithParams& p, const RegolithState& s);

// ---- a site on the Moon under the ephemeris' Sun ----

struct RegolithSite {
  double lat_deg = 0, lon_deg = 0;         // latitude [-90, 90], east longitude [-360, 360]
  double slope_deg = 0;                    // tilt of the surface [0, 90)
  double slope_azimuth_deg = 0;            // direction the slope faces (downhill), from north through east
};

// Throws selene::Error naming the field ("site latitude ...") when out of range.
void ValidateRegolithSite(const RegolithSite& site);

struct SiteInsolation {
  double solar_W_m2 = 0;          // direct sunlight on the (sloped) surface element
  double incidence_rad = 0;       // of the visible disc's centroid on that element
  double sun_elevation_deg = 0;   // of the Sun's centre above the site's horizontal
  double sun_azimuth_deg = 0;
  double disc_visible = 0;        // fraction of the solar disc above the horizontal and not eclipsed
  double sun_distance_km = 0;
};

// S0 (1 AU / d)^2 cos(i), the solar disc (angular radius from the Sun's
// distance) cut by the site's horizontal plane (no terrain horizon) and by
// an Earth eclipse. Throws selene::Error outside the ephemeris' 1950-2100.
SiteInsolation ComputeSiteInsolation(const RegolithSite& site, int64_t tai_ns);

struct RegolithSpinUp {
  // spin-up before the instant: the column is within ~0.01 K of a longer
  // spin-up after 100 lunations, equator and pole (regolith_thermal_test)
  int lunations = 100;
  int coarse_steps_per_lunation = 240;
  int final_steps_per_lunation = 2880;  // the last lunation: 15-minute steps
};

struct RegolithAtSite {
  RegolithState state;
  RegolithOutput output;             // at the instant
  SiteInsolation insolation;         // at the instant
};

// Runs the column at a site from spin.lunations synodic months before tai_ns
// up to tai_ns (the Sun from the ephemeris at every step), starting from a
// uniform profile at the site's radiative-mean temperature. Throws
// selene::Error for a bad site or when the spin-up would start before 1950
// or the instant lies after 2100 (naming both instants).
RegolithAtSite ComputeRegolithAtSite(const RegolithParams& p, const RegolithSite& site, int64_t tai_ns,
                                     const RegolithSpinUp& spin = {});

}  // namespace selene::vehicle
