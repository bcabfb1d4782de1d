// Several assets in one world (LSOS's coordinated operations): a scenario's
// `assets:` list of rovers, the habitat (the base) and repeater masts.
//
//   assets:
//     - {name: hab, type: habitat, x_m: -60, y_m: -30}
//     - {name: rover1, type: rover, x_m: -50, y_m: -20, waypoints_file: ridge.csv, relay: true}
//     - {name: rover2, type: rover, x_m: -50, y_m: -40, waypoints_file: crater.csv, via: rover1}
//
// Every rover is a multibody rover of its own vehicle file on the scenario's
// terrain, soil, Sun and clock; it drives by its own waypoints, command trace
// or DDS commands on rt/<namespace>/cmd_vel (namespace: its name unless
// given), or stands parked. A scenario without `assets` is the one rover of
// rover.* and traverse.* as before. What the keys mean: AddAssetSchema.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "selene/runtime/config.h"
#include "selene/vehicle/mission_params.h"

namespace selene::session {

enum class AssetKind { kRover, kHabitat, kMast };
const char* AssetKindName(AssetKind k);

// How a rover is driven.
enum class AssetDrive {
  kWaypoints,    // its navigator along waypoints_file
  kCommandFile,  // a timed command trace (rover.command_file's format)
  kDds,          // geometry_msgs/Twist on rt/<namespace>/<io.dds.cmd_topic> (needs io.dds.enabled)
  kParked,       // stands where it is placed
};
const char* AssetDriveName(AssetDrive d);

struct AssetSpec {
  std::string name;
  std::string item;    // "assets[1]", for messages
  std::string origin;  // FILE:LINE of the item's name
  AssetKind kind = AssetKind::kRover;
  double x_m = 0, y_m = 0, yaw_rad = 0;
  // rovers
  std::filesystem::path vehicle_file;  // rover.vehicle_file unless given
  AssetDrive drive = AssetDrive::kParked;
  std::filesystem::path waypoints_file, command_file;
  double speed_m_s = 1;                // traverse.speed_m_s unless given
  std::string ns;                      // DDS namespace (its name unless given)
  std::string can_interface;           // empty: no CAN
  // all kinds
  double antenna_height_m = 2;  // above the ground
  double radius_m = 0;          // its footprint: a rover's half diagonal, a habitat's or mast's radius
  double height_m = 0;          // a habitat's or mast's height
  bool relay = false;           // others' links may go through it
  std::vector<std::string> via;  // the relays this one may use (empty: every relay)
};

void AddAssetSchema(Schema* schema);

// The scenario's assets (empty without an `assets` list), checked: one
// clear selene::Error naming the item and key for two assets with one name,
// namespace or CAN interface, an asset placed inside another, a via naming
// an unknown asset, itself or one that is no relay, a rover without a
// vehicle file, DDS driving without io.dds.enabled, more than one habitat.
std::vector<AssetSpec> AssetsFromConfig(const Config& config, const vehicle::MissionParams& mission);

// The scenario's mission parameters as the commands that show one view of
// it read them (selene render, the scene tests): MissionParamsFromConfig,
// and with assets the first rover's start, heading and vehicle, the base at
// the habitat (else comms.base_*, or the first rover's start with
// comms.base_at_start).
vehicle::MissionParams ScenarioMissionParams(const Config& config);

// The mission parameters of one rover: the scenario's (terrain, soil, Sun,
// power, comms) with the rover's start, heading, vehicle and drive.
vehicle::MissionParams RoverMissionParams(const vehicle::MissionParams& scenario, const AssetSpec& rover);

}  // namespace selene::session
