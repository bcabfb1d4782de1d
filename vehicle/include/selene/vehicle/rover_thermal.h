// The rover's temperatures: a lumped-node model of four assets (battery,
// avionics, radiator, structure), each an isothermal node with a heat
// capacity, conductive links between them, and external faces that see the
// Sun, the Earth, the ground and cold space.
//
//   C_i dT_i/dt = sum_faces [ a S max(0, n.s) v                       direct sunlight
//                           + a F_g R_g                               sunlight the ground reflects
//                           + e F_g e_g sigma T_g^4                   the regolith's infrared
//                           + (a E_r + e E_ir) max(0, n.u_E) v_E      earthshine
//                           - e sigma T_i^4 ] A
//               + sum_j G_ij (T_j - T_i) + P_dissipation,i + P_heater,i
//
// with n a face's outward normal and s, u_E the unit vectors to the Sun and
// the Earth, all in the body frame; F_g = (1 - n.u)/2 the view factor from a
// face to an infinite flat ground (u the local up in the body frame: a face
// looking up sees none of it, a vertical one half, one looking down all),
// the rest of its hemisphere being space at ~3 K (taken as 0 K). The ground
// is gray and Lambertian; internal radiation between nodes is folded into G.
//
// Heaters are thermostats with hysteresis (on below on_below_K, off above
// off_above_K, decided from the temperature at the start of the step), and
// only heat while the battery can supply them (Input::heater_power_available);
// their power is an Output for the power model's consumer.
//
// Integration: backward Euler with T^4 linearised about the step's start,
// one 4x4 solve per step: stable at any dt. Units SI (K, W, J, m^2). A step
// never allocates or throws.
#pragma once

#include <array>
#include <cstdint>

#include "selene/vehicle/power.h"

namespace selene::vehicle {

enum ThermalNode : int { kBatteryNode = 0, kAvionicsNode = 1, kRadiatorNode = 2, kStructureNode = 3 };
inline constexpr int kThermalNodes = 4;
inline constexpr int kThermalFacesPerNode = 6;
const char* ThermalNodeName(int node);  // "battery", "avionics", "radiator", "structure"

struct ThermalFace {
  Vec3 normal_body{0, 0, 1};  // outward, body frame (normalised at validation)
  double area_m2 = 0;         // 0: no face
  double absorptivity = 0.3;  // solar
  double emissivity = 0.8;    // infrared
};

struct ThermalNodeParams {
  double capacity_J_K = 1e4;
  double dissipation_W = 0;  // electronics' heat, constant
  std::array<ThermalFace, kThermalFacesPerNode> faces{};
  double heater_power_W = 0;  // 0: no heater
  double heater_on_below_K = 0, heater_off_above_K = 0;
  double min_K = 0, max_K = 1e4;  // operating limits (hazards in the report)
  double initial_K = 293.15;
};

struct RoverThermalParams {
  std::array<ThermalNodeParams, kThermalNodes> nodes{};
  // conductive links, W/K; symmetric (only i < j is read)
  std::array<std::array<double, kThermalNodes>, kThermalNodes> conductance_W_K{};
  double ground_emissivity = 0.95;  // regolith infrared emissivity [sourced: Hayne et al. 2017 Table A1]
};

// A rover of the LER's class (Selene's default vehicle): a 3 x 2 x 1.5 m
// body under MLI, a 20 kWh battery in an insulated box, 150 W of avionics
// on a 1 m^2 zenith radiator; every figure [assumed] or [sourced] in the .cc.
RoverThermalParams DefaultRoverThermalParams();

// Throws selene::Error naming the node and field for a value out of range.
void ValidateRoverThermalParams(const RoverThermalParams& p);

struct RoverThermalState {
  std::array<double, kThermalNodes> T_K{};
  std::array<bool, kThermalNodes> heater_on{};
  std::array<double, kThermalNodes> min_seen_K{}, max_seen_K{};
  std::array<double, kThermalNodes> below_min_s{}, above_max_s{};  // time spent past the limits
  double heater_energy_J = 0;                             // all heaters
  std::array<double, kThermalNodes> heater_node_energy_J{};  // each node's
  double time_s = 0;
  int64_t nonfinite_steps = 0;  // steps whose solve failed (the temperatures were kept)
};

RoverThermalState InitialRoverThermalState(const RoverThermalParams& p);

struct RoverThermalInput {
  double dt_s = 0;
  Vec3 sun_dir_body{0, 0, 1};  // unit vector to the Sun's centre, body frame
  double solar_W_m2 = 0;       // S at the Moon: S0 (1 AU / d)^2
  double sun_visible = 0;      // 0..1: the unobstructed fraction of the disc
  Vec3 up_body{0, 0, 1};       // the local vertical (away from the ground), body frame
  double ground_temperature_K = 250;
  double ground_reflected_W_m2 = 0;  // sunlight leaving the ground: albedo * S cos(i_ground) * visible
  Vec3 earth_dir_body{0, 0, 1};
  double earth_reflected_W_m2 = 0, earth_infrared_W_m2 = 0;  // earthshine, normal to the Earth's direction
  double earth_visible = 0;         // 0..1
  double battery_loss_W = 0;        // the battery's own dissipation (charge/discharge losses) into its node
  bool heater_power_available = true;  // false: the battery cannot supply the heaters
};

struct RoverThermalOutput {
  std::array<double, kThermalNodes> T_K{};
  std::array<double, kThermalNodes> heater_W{};
  double heater_power_W = 0;      // all heaters this step (what the battery supplies)
  double absorbed_solar_W = 0;    // direct and ground-reflected sunlight, all faces
  double absorbed_ground_ir_W = 0, absorbed_earthshine_W = 0;
  double emitted_W = 0;
  std::array<bool, kThermalNodes> below_min{}, above_max{};
};

void StepRoverThermal(const RoverThermalParams& p, const RoverThermalInput& in, RoverThermalState* s,
                      RoverThermalOutput* out);

// Earthshine at the Moon, W/m^2 on a surface facing the Earth: sunlight the
// Earth reflects (a Lambert sphere of Bond albedo 0.30 at the given phase
// angle, the Sun-Earth-observer angle) and its thermal infrared (255 K
// effective), both scaled by (R_E / d)^2. Small (< 0.2 W/m^2) beside the Sun.
struct Earthshine {
  double reflected_W_m2 = 0, infrared_W_m2 = 0;
};
Earthshine ComputeEarthshine(double earth_distance_km, double phase_angle_rad, double solar_W_m2);

}  // namespace selene::vehicle
