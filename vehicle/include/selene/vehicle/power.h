// The power assembly, after LSOS (seed 000, section IV.C): a solar panel
// feeds a battery, a consumer draws from it. Each model is Params (checked
// once), State (what changes), Input and Output, with a Step of the shape
// Step(params, input, &state, &output) that never allocates or throws.
//
//   Solar panel: P = P_max * (d0 / d)^2 * cos(i)^k * visible, i the
//     incidence of the Sun on the panel, d the Sun's distance (P_max is
//     the output at d0 = 1 AU, normal incidence), k the "sunlight intensity
//     decay" exponent (1: Lambert's cosine law), visible the unobstructed
//     fraction of the Sun (terrain horizon, Earth eclipse). A panel is fixed
//     to the body or on a two-axis sun-tracking gimbal (i = 0).
//   Battery: energy in Wh, clamped to [0, max_level * capacity]; charging
//     stores eta_c of what comes in, discharging draws 1/eta_d of what goes
//     out; what cannot be stored is spilled, what cannot be delivered is
//     unmet (and the rover must stop).
//   Consumer (LSOS's three formulas): rolling resistance fraction * weight
//     * horizontal speed + weight * max(0, vertical speed) + hotel load; no
//     energy is recovered downhill.
// Units: W, Wh, m/s, kg; frame-free except the panel normal (body frame).
#pragma once

#include <array>
#include <cmath>

namespace selene::vehicle {

using Vec3 = std::array<double, 3>;
inline double Dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
inline double Norm(const Vec3& v) { return std::sqrt(Dot(v, v)); }

inline constexpr double kAuKm = 149597870.7;

struct SolarPanelParams {
  double max_power_w = 1000.0;     // at 1 AU, normal incidence, unobstructed
  double incidence_exponent = 1.0; // k in cos(i)^k
  bool sun_tracking = false;       // two-axis gimbal: always at normal incidence
  Vec3 normal_body{0, 0, 1};       // panel normal in the body frame (fixed panels)
};

struct SolarPanelInput {
  Vec3 sun_dir_body{0, 0, 1};  // unit vector to the Sun, body frame
  double sun_distance_km = kAuKm;
  double visible_fraction = 1.0;  // 0..1: terrain horizon and eclipses
};

struct SolarPanelOutput {
  double power_w = 0.0;
  double incidence_rad = 0.0;
};

void ValidateSolarPanelParams(const SolarPanelParams& p);  // throws selene::Error
void StepSolarPanel(const SolarPanelParams& p, const SolarPanelInput& in, SolarPanelOutput* out);

struct BatteryParams {
  double capacity_kWh = 10.0;
  double max_level = 1.0;            // fraction of capacity it is never charged beyond
  double charge_efficiency = 0.95;
  double discharge_efficiency = 0.95;
  double initial_soc = 1.0;          // fraction of capacity
};

struct BatteryState {
  double energy_Wh = 0.0;
  double charged_Wh = 0.0;    // stored, after losses
  double delivered_Wh = 0.0;  // to the consumers
  double spilled_Wh = 0.0;    // generated but not storable
  double unmet_Wh = 0.0;      // asked for but not available
  bool empty = false;
};

struct BatteryInput {
  double generated_w = 0.0;
  double consumed_w = 0.0;
  double dt_s = 0.0;
};

struct BatteryOutput {
  double soc = 0.0;  // fraction of capacity
  bool empty = false;
};

void ValidateBatteryParams(const BatteryParams& p);
BatteryState InitialBatteryState(const BatteryParams& p);
void StepBattery(const BatteryParams& p, const BatteryInput& in, BatteryState* s, BatteryOutput* out);

struct ConsumerParams {
  double mass_kg = 3000.0;
  double gravity_m_s2 = 1.625;              // lunar surface gravity
  double rolling_resistance_fraction = 0.05;
  double hotel_load_w = 300.0;
};

struct ConsumerInput {
  double horizontal_speed_m_s = 0.0;
  double vertical_speed_m_s = 0.0;  // + up
};

struct ConsumerOutput {
  double power_w = 0.0;
  double rolling_w = 0.0, climbing_w = 0.0, hotel_w = 0.0;
};

void ValidateConsumerParams(const ConsumerParams& p);
void StepConsumer(const ConsumerParams& p, const ConsumerInput& in, ConsumerOutput* out);

}  // namespace selene::vehicle
