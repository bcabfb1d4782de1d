// The vehicle module's part of a scenario: site, terrain, traverse, power
// assembly, communications. Keys (see `selene scenario schema`):
//   site.lat_deg, site.lon_deg, site.height_m, site.body_radius_m
//   terrain.cache, terrain.budget_mb, terrain.synthetic.*
//   traverse.waypoints_file, traverse.speed_m_s, traverse.capture_radius_m,
//   traverse.start_x_m, traverse.start_y_m, traverse.stop_after_m,
//   traverse.end_when_complete, traverse.stops_file, traverse.plan.*
//   rover.model, rover.command, rover.command_file, rover.vehicle_file,
//   rover.gravity_m_s2, rover.contact
//   soil.classes_file, soil.class, soil.map_file, soil.perturb, soil.bulldozing,
//   soil.slip_sinkage_n1, soil.multipass, soil.multipass_cell_m, soil.multipass_budget_mb
//   power.enabled, power.panel.*, power.battery.*, power.consumer.*,
//   power.vehicle_file
//   thermal.enabled, thermal.battery.*, thermal.avionics.*, thermal.radiator.area_m2,
//   thermal.spinup_lunations
//   comms.enabled, comms.base_x_m, comms.base_y_m, comms.base_at_start, comms.base_antenna_height_m,
//   comms.rover_antenna_height_m, comms.clearance_m, comms.link.*
// Paths are relative to the scenario file's folder.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "selene/runtime/config.h"
#include "selene/terrain/soil_map.h"
#include "selene/terrain/synthetic.h"
#include "selene/vehicle/mission_thermal.h"
#include "selene/vehicle/power.h"
#include "selene/vehicle/relay_link.h"
#include "selene/vehicle/traverse.h"

namespace selene::vehicle {

struct MissionParams {
  double site_lat_deg = 0, site_lon_deg = 0, site_height_m = 0;
  double body_radius_m = 1737400;  // site.body_radius_m: frame sphere and ray curvature (0: flat)
  std::filesystem::path terrain_cache;  // empty: flat ground
  int64_t terrain_budget_bytes = 256LL << 20;
  // terrain.synthetic.*: a synthetic terrain generated into
  // synthetic_cache_root/synth-<hash of the parameters> when missing, centred
  // on the site in its local frame (LocalFrameWkt on body_radius_m);
  // terrain_cache is then that directory.
  bool synthetic = false;
  terrain::SyntheticParams synthetic_params;
  std::filesystem::path synthetic_cache_root;
  bool traverse = false;
  TraverseParams traverse_params;
  double stop_after_m = 0;         // end the run once this distance is driven (0: off)
  bool end_when_complete = false;  // end the run when the last point is reached (and its dwell done)
  // traverse.stops_file: science stops as lat, lon, dwell; the navigation
  // points between them are planned over the terrain's slope (route_planner.h)
  std::filesystem::path stops_file;
  double plan_max_slope_deg = 20, plan_cell_m = 0, plan_slope_weight = 1;
  // rover.command_file: a timed velocity command trace (t_s,linear_m_s,yaw_rate_rad_s)
  std::filesystem::path command_file;
  // rover.model: the kinematic point, or the multibody rover of rover.vehicle_file
  bool multibody = false;
  std::filesystem::path rover_vehicle_file;
  double rover_gravity_m_s2 = 1.625;
  double rover_start_yaw_rad = 0;  // the multibody rover's heading at the start (from east, counter-clockwise)
  bool external_command = false;  // rover.command: velocity commands from io instead of the navigator
  // rover.contact: the wheel-soil model on soil.* (else the rigid contact)
  bool soil_contact = true;
  std::vector<terrain::SoilClass> soil_classes;  // loaded from soil.classes_file
  std::string soil_class;                        // everywhere, unless a map is given
  std::filesystem::path soil_map_file;           // raster of class ids; empty: none
  bool soil_perturb = false;                     // draw each class from its spreads
  uint64_t soil_seed = 1;                        // the run's seed
  // the soil model's options (SoilModelParams), all off by default
  bool soil_bulldozing = false;       // Bekker's bulldozing resistance
  double soil_slip_sinkage_n1 = 0;    // Ding et al.'s slip sinkage: n + n1 |slip|
  bool soil_multipass = false;        // ruts in a deformation layer every wheel reads and writes
  double soil_multipass_cell_m = 0.05;
  double soil_multipass_budget_mb = 16;
  bool power = false;
  SolarPanelParams panel;
  BatteryParams battery;
  ConsumerParams consumer;
  // vehicle file whose drive motors give the motor-model power (empty: none)
  std::filesystem::path vehicle_file;
  // thermal.*: the regolith under the rover and the rover's nodes; the
  // heaters draw from the battery (needs power)
  bool thermal = false;
  MissionThermalParams thermal_params;
  bool comms = false;
  bool base_at_start = false;  // the base stands at the traverse's start
  double base_x = 0, base_y = 0, base_antenna_height_m = 10, rover_antenna_height_m = 2, comms_clearance_m = 0;
  LinkBudgetParams link;  // comms.link.*: each hop's budget between assets (relay_link.h)
};

void AddMissionSchema(Schema* schema);
// Reads and checks the keys; loads the waypoint file. Throws selene::Error
// naming the key or the file.
MissionParams MissionParamsFromConfig(const Config& config);

// The terrain a scenario's rover drives on, as a tile cache: terrain.cache,
// or the cache of terrain.synthetic.* (generated on first use); empty for
// flat ground. Every command that reads the terrain (the physics, the
// renderer, the operator's predictor) opens this one folder.
std::filesystem::path ScenarioTerrainCache(const MissionParams& m);

}  // namespace selene::vehicle
