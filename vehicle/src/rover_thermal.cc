#include "selene/vehicle/rover_thermal.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "selene/runtime/check.h"
#include "selene/vehicle/regolith_thermal.h"

namespace selene::vehicle {
namespace {

Vec3 Unit(const Vec3& v) {
  const double n = Norm(v);
  return n > 0 ? Vec3{v[0] / n, v[1] / n, v[2] / n} : Vec3{0, 0, 0};
}

ThermalFace Face(Vec3 n, double area, double absorptivity, double emissivity) {
  ThermalFace f;
  f.normal_body = n;
  f.area_m2 = area;
  f.absorptivity = absorptivity;
  f.emissivity = emissivity;
  return f;
}

}  // namespace

const char* ThermalNodeName(int node) {
  switch (node) {
    case kBatteryNode: return "battery";
    case kAvionicsNode: return "avionics";
    case kRadiatorNode: return "radiator";
    case kStructureNode: return "structure";
    default: return "?";
  }
}

RoverThermalParams DefaultRoverThermalParams() {
  RoverThermalParams p;
  // Battery: ~130 kg of Li-ion cells for 20 kWh at ~150 Wh/kg [assumed], specific
  // heat ~1000 J/(kg K) [sourced: Li-ion cells 0.8-1.1 kJ/(kg K), e.g. Maleki et
  // al. 1999, J. Electrochem. Soc. 146, 947]; in an insulated box inside the body.
  // Limits: discharge at -20..+50 C [assumed: typical Li-ion cell datasheet range];
  // a 100 W heater holds it above -5 C [assumed].
  ThermalNodeParams& bat = p.nodes[kBatteryNode];
  bat.capacity_J_K = 130 * 1000.0;
  bat.min_K = 253.15;
  bat.max_K = 323.15;
  bat.heater_power_W = 100;
  bat.heater_on_below_K = 268.15;
  bat.heater_off_above_K = 273.15;
  bat.initial_K = 293.15;
  // Avionics: 40 kg of boxes at 900 J/(kg K) (aluminium chassis) [assumed],
  // 150 W of the 300 W hotel load dissipated [assumed]; operating -40..+60 C
  // [assumed: common flight-electronics qualification range], a 40 W heater
  // below -30 C.
  ThermalNodeParams& av = p.nodes[kAvionicsNode];
  av.capacity_J_K = 40 * 900.0;
  av.dissipation_W = 150;
  av.min_K = 233.15;
  av.max_K = 333.15;
  av.heater_power_W = 40;
  av.heater_on_below_K = 243.15;
  av.heater_off_above_K = 248.15;
  av.initial_K = 293.15;
  // Radiator: 1 m^2 facing the zenith, silvered Teflon / optical solar
  // reflector, alpha 0.10, eps 0.80 [sourced: Gilmore, Spacecraft Thermal
  // Control Handbook (2002), Appendix A, OSR alpha 0.05-0.15, eps 0.80]; 15 kg
  // of aluminium panel [assumed].
  ThermalNodeParams& rad = p.nodes[kRadiatorNode];
  rad.capacity_J_K = 15 * 900.0;
  rad.faces[0] = Face({0, 0, 1}, 1.0, 0.10, 0.80);
  rad.initial_K = 283.15;
  // Structure: a 3 x 2 x 1.5 m body (x forward) of 300 kg of aluminium
  // [assumed] under multi-layer insulation whose outer layer (beta cloth)
  // has alpha 0.32, eps 0.86 [sourced: Gilmore (2002) Appendix A]; the
  // blanket's own resistance is folded into the links below.
  ThermalNodeParams& st = p.nodes[kStructureNode];
  st.capacity_J_K = 300 * 900.0;
  const double a = 0.32, e = 0.86;
  st.faces[0] = Face({1, 0, 0}, 2.0 * 1.5, a, e);
  st.faces[1] = Face({-1, 0, 0}, 2.0 * 1.5, a, e);
  st.faces[2] = Face({0, 1, 0}, 3.0 * 1.5, a, e);
  st.faces[3] = Face({0, -1, 0}, 3.0 * 1.5, a, e);
  st.faces[4] = Face({0, 0, 1}, 3.0 * 2.0 - 1.0, a, e);  // the radiator takes 1 m^2 of the top
  st.faces[5] = Face({0, 0, -1}, 3.0 * 2.0, a, e);
  st.initial_K = 273.15;
  // Links, W/K [assumed]: battery box to structure through its insulation
  // and mounts 0.4; avionics to the radiator (heat pipes, baseplate) 4;
  // avionics to structure 0.3, to the battery 0.2; radiator to structure
  // (isolating mounts) 0.1.
  auto link = [&p](int i, int j, double g) { p.conductance_W_K[std::min(i, j)][std::max(i, j)] = g; };
  link(kBatteryNode, kStructureNode, 0.4);
  link(kAvionicsNode, kRadiatorNode, 4.0);
  link(kAvionicsNode, kStructureNode, 0.3);
  link(kAvionicsNode, kBatteryNode, 0.2);
  link(kRadiatorNode, kStructureNode, 0.1);
  return p;
}

void ValidateRoverThermalParams(const RoverThermalParams& p) {
  for (int i = 0; i < kThermalNodes; ++i) {
    const ThermalNodeParams& n = p.nodes[i];
    const char* name = ThermalNodeName(i);
    SELENE_THROW_UNLESS(std::isfinite(n.capacity_J_K) && n.capacity_J_K > 0,
                        "thermal node {}: capacity_J_K {} must be > 0", name, n.capacity_J_K);
    SELENE_THROW_UNLESS(std::isfinite(n.dissipation_W) && n.dissipation_W >= 0,
                        "thermal node {}: dissipation_W {} must be >= 0", name, n.dissipation_W);
    SELENE_THROW_UNLESS(std::isfinite(n.heater_power_W) && n.heater_power_W >= 0,
                        "thermal node {}: heater_power_W {} must be >= 0", name, n.heater_power_W);
    SELENE_THROW_UNLESS(n.heater_power_W == 0 || (n.heater_on_below_K > 0 && n.heater_off_above_K > n.heater_on_below_K),
                        "thermal node {}: heater thresholds on below {} K, off above {} K must satisfy 0 < on < off",
                        name, n.heater_on_below_K, n.heater_off_above_K);
    SELENE_THROW_UNLESS(n.min_K >= 0 && n.max_K > n.min_K, "thermal node {}: limits min_K {} < max_K {} expected",
                        name, n.min_K, n.max_K);
    SELENE_THROW_UNLESS(n.initial_K > 0 && n.initial_K < 1000, "thermal node {}: initial_K {} must lie in (0, 1000)",
                        name, n.initial_K);
    for (const ThermalFace& f : n.faces) {
      if (f.area_m2 == 0) continue;
      SELENE_THROW_UNLESS(std::isfinite(f.area_m2) && f.area_m2 > 0, "thermal node {}: face area {} m^2 must be >= 0",
                          name, f.area_m2);
      SELENE_THROW_UNLESS(Norm(f.normal_body) > 1e-9, "thermal node {}: a face's normal must not be zero", name);
      SELENE_THROW_UNLESS(f.absorptivity >= 0 && f.absorptivity <= 1 && f.emissivity >= 0 && f.emissivity <= 1,
                          "thermal node {}: face absorptivity {} and emissivity {} must lie in [0, 1]", name,
                          f.absorptivity, f.emissivity);
    }
    for (int j = i + 1; j < kThermalNodes; ++j)
      SELENE_THROW_UNLESS(std::isfinite(p.conductance_W_K[i][j]) && p.conductance_W_K[i][j] >= 0,
                          "thermal link {}-{}: conductance {} W/K must be >= 0", name, ThermalNodeName(j),
                          p.conductance_W_K[i][j]);
  }
  SELENE_THROW_UNLESS(p.ground_emissivity >= 0 && p.ground_emissivity <= 1,
                      "thermal ground_emissivity {} must lie in [0, 1]", p.ground_emissivity);
}

RoverThermalState InitialRoverThermalState(const RoverThermalParams& p) {
  RoverThermalState s;
  for (int i = 0; i < kThermalNodes; ++i) {
    s.T_K[i] = s.min_seen_K[i] = s.max_seen_K[i] = p.nodes[i].initial_K;
    s.heater_on[i] = false;
  }
  return s;
}

void StepRoverThermal(const RoverThermalParams& p, const RoverThermalInput& in, RoverThermalState* s,
                      RoverThermalOutput* out) {
  constexpr int n = kThermalNodes;
  const double dt = in.dt_s;
  const Vec3 sun = Unit(in.sun_dir_body), up = Unit(in.up_body), earth = Unit(in.earth_dir_body);
  const double sun_v = std::clamp(in.sun_visible, 0.0, 1.0), earth_v = std::clamp(in.earth_visible, 0.0, 1.0);
  const double tg = std::max(in.ground_temperature_K, 0.0);
  const double ground_ir = p.ground_emissivity * kStefanBoltzmann * tg * tg * tg * tg;
  *out = RoverThermalOutput{};

  // the linear system A T' = b of the backward Euler step
  double A[n][n] = {};
  double b[n] = {};
  for (int i = 0; i < n; ++i) {
    const ThermalNodeParams& np = p.nodes[i];
    const double T = s->T_K[i];
    // heater: thermostat with hysteresis, powered only while the battery can
    if (np.heater_power_W > 0) {
      if (T < np.heater_on_below_K) s->heater_on[i] = true;
      if (T > np.heater_off_above_K) s->heater_on[i] = false;
    }
    const double heater = s->heater_on[i] && in.heater_power_available ? np.heater_power_W : 0.0;
    out->heater_W[i] = heater;
    out->heater_power_W += heater;
    double q = np.dissipation_W + heater + (i == kBatteryNode ? std::max(in.battery_loss_W, 0.0) : 0.0);
    double rad_lin = 0;  // sum of eps sigma A over the faces
    for (const ThermalFace& f : np.faces) {
      if (f.area_m2 <= 0) continue;
      const Vec3 nrm = Unit(f.normal_body);
      const double fg = 0.5 * (1.0 - std::clamp(Dot(nrm, up), -1.0, 1.0));  // view factor to the ground
      const double direct = f.absorptivity * in.solar_W_m2 * std::max(0.0, Dot(nrm, sun)) * sun_v;
      const double reflected = f.absorptivity * fg * std::max(in.ground_reflected_W_m2, 0.0);
      const double ir = f.emissivity * fg * ground_ir;
      const double es = (f.absorptivity * in.earth_reflected_W_m2 + f.emissivity * in.earth_infrared_W_m2) *
                        std::max(0.0, Dot(nrm, earth)) * earth_v;
      out->absorbed_solar_W += (direct + reflected) * f.area_m2;
      out->absorbed_ground_ir_W += ir * f.area_m2;
      out->absorbed_earthshine_W += es * f.area_m2;
      q += (direct + reflected + ir + es) * f.area_m2;
      rad_lin += f.emissivity * kStefanBoltzmann * f.area_m2;
    }
    // C/dt (T' - T) = q - rad (4 T^3 T' - 3 T^4) + sum_j G_ij (T'_j - T'_i)
    A[i][i] += np.capacity_J_K / dt + 4.0 * rad_lin * T * T * T;
    b[i] += np.capacity_J_K / dt * T + q + 3.0 * rad_lin * T * T * T * T;
    for (int j = 0; j < n; ++j) {
      if (j == i) continue;
      const double g = p.conductance_W_K[std::min(i, j)][std::max(i, j)];
      A[i][i] += g;
      A[i][j] -= g;
    }
  }
  // Gaussian elimination with partial pivoting (4 x 4)
  bool ok = dt > 0;
  for (int c = 0; ok && c < n; ++c) {
    int piv = c;
    for (int r = c + 1; r < n; ++r)
      if (std::abs(A[r][c]) > std::abs(A[piv][c])) piv = r;
    if (!(std::abs(A[piv][c]) > 0)) {
      ok = false;
      break;
    }
    if (piv != c) {
      for (int k = 0; k < n; ++k) std::swap(A[c][k], A[piv][k]);
      std::swap(b[c], b[piv]);
    }
    for (int r = c + 1; r < n; ++r) {
      const double m = A[r][c] / A[c][c];
      for (int k = c; k < n; ++k) A[r][k] -= m * A[c][k];
      b[r] -= m * b[c];
    }
  }
  double x[n] = {};
  for (int r = n - 1; ok && r >= 0; --r) {
    double v = b[r];
    for (int k = r + 1; k < n; ++k) v -= A[r][k] * x[k];
    x[r] = v / A[r][r];
    ok = std::isfinite(x[r]) && x[r] > 0;
  }
  if (ok) {
    for (int i = 0; i < n; ++i) s->T_K[i] = x[i];
  } else if (dt > 0) {
    ++s->nonfinite_steps;
  }
  s->time_s += std::max(dt, 0.0);
  s->heater_energy_J += out->heater_power_W * std::max(dt, 0.0);
  for (int i = 0; i < n; ++i) {
    const double T = s->T_K[i];
    const ThermalNodeParams& np = p.nodes[i];
    out->T_K[i] = T;
    s->heater_node_energy_J[i] += out->heater_W[i] * std::max(dt, 0.0);
    s->min_seen_K[i] = std::min(s->min_seen_K[i], T);
    s->max_seen_K[i] = std::max(s->max_seen_K[i], T);
    out->below_min[i] = T < np.min_K;
    out->above_max[i] = T > np.max_K;
    if (out->below_min[i]) s->below_min_s[i] += std::max(dt, 0.0);
    if (out->above_max[i]) s->above_max_s[i] += std::max(dt, 0.0);
    double rad = 0;
    for (const ThermalFace& f : np.faces)
      if (f.area_m2 > 0) rad += f.emissivity * kStefanBoltzmann * f.area_m2 * T * T * T * T;
    out->emitted_W += rad;
  }
}

Earthshine ComputeEarthshine(double earth_distance_km, double phase_angle_rad, double solar_W_m2) {
  constexpr double kEarthMeanRadiusKm = 6371.0;  // [sourced: IUGG mean radius]
  constexpr double kEarthBondAlbedo = 0.30;      // [sourced: NASA Earth fact sheet, 0.306]
  constexpr double kEarthEffectiveK = 255.0;     // [sourced: NASA Earth fact sheet, black-body temperature 254 K]
  const double r2 = std::pow(kEarthMeanRadiusKm / std::max(earth_distance_km, kEarthMeanRadiusKm), 2);
  const double a = std::clamp(phase_angle_rad, 0.0, std::numbers::pi);
  // Lambert sphere: geometric albedo 2/3 of the Bond albedo, phase function
  // (sin a + (pi - a) cos a) / pi
  const double phase = (std::sin(a) + (std::numbers::pi - a) * std::cos(a)) / std::numbers::pi;
  Earthshine e;
  e.reflected_W_m2 = solar_W_m2 * (2.0 / 3.0) * kEarthBondAlbedo * phase * r2;
  e.infrared_W_m2 = kStefanBoltzmann * std::pow(kEarthEffectiveK, 4) * r2;
  return e;
}

}  // namespace selene::vehicle
