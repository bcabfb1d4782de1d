#include "session/assets.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <fmt/format.h>

#include "selene/runtime/check.h"
#include "selene/vehicle/traverse.h"
#include "selene/vehicle/vehicle_description.h"

namespace selene::session {

const char* AssetKindName(AssetKind k) {
  switch (k) {
    case AssetKind::kRover: return "rover";
    case AssetKind::kHabitat: return "habitat";
    case AssetKind::kMast: return "mast";
  }
  return "?";
}

const char* AssetDriveName(AssetDrive d) {
  switch (d) {
    case AssetDrive::kWaypoints: return "waypoints";
    case AssetDrive::kCommandFile: return "command_file";
    case AssetDrive::kDds: return "dds";
    case AssetDrive::kParked: return "parked";
  }
  return "?";
}

void AddAssetSchema(Schema* schema) {
  Schema item;
  item.AddString("name", "", "the asset's name (unique; the report's and the DDS namespace's)");
  item.AddEnum("type", "rover", {"rover", "habitat", "mast"},
               "rover: a multibody rover; habitat: the base (the links' end, an obstacle); mast: a repeater mast");
  item.AddDouble("x_m", 0, -1e7, 1e7, "m", "position, terrain frame (a rover's start)");
  item.AddDouble("y_m", 0, -1e7, 1e7, "m", "position, terrain frame (a rover's start)");
  item.AddDouble("yaw_deg", 0, -360, 360, "deg", "a rover's heading at the start, from east counter-clockwise");
  item.AddPath("vehicle_file", PathKind::kInputFile, "a rover's vehicle file; empty: rover.vehicle_file");
  item.AddEnum("command", "navigator", {"navigator", "external"},
               "a rover's driver: navigator (waypoints_file, or parked without one) or external (command_file, "
               "else DDS on rt/<namespace>/<io.dds.cmd_topic>)");
  item.AddPath("waypoints_file", PathKind::kInputFile, "a rover's CSV of x_m,y_m[,dwell_s] navigation points");
  item.AddPath("command_file", PathKind::kInputFile,
               "a rover's timed velocity commands (CSV t_s,linear_m_s,yaw_rate_rad_s) for command external");
  item.AddDouble("speed_m_s", 0, 0, 20, "m/s", "a rover's driving speed between points; 0: traverse.speed_m_s");
  item.AddString("namespace", "", "a rover's DDS namespace (topics rt/<namespace>/...); empty: its name");
  item.AddString("can_interface", "", "a rover's CAN interface (needs io.can.enabled); empty: none");
  item.AddDouble("antenna_height_m", -1, -1, 1000, "m",
                 "antenna above the ground; -1: comms.rover_antenna_height_m (rover), comms.base_antenna_height_m "
                 "(habitat), 10 (mast)");
  item.AddDouble("radius_m", 0, 0, 1000, "m",
                 "a habitat's or mast's footprint radius; 0: 2.5 (habitat, as drawn), 0.5 (mast)");
  item.AddDouble("height_m", 0, 0, 1000, "m", "a habitat's or mast's height; 0: 3.5 (habitat), its antenna (mast)");
  item.AddBool("relay", false, "others' links may go through this asset (a mast always relays)");
  item.AddString("via", "", "comma-separated relays this asset's link may use; empty: every relay");
  schema->AddList("assets", std::move(item),
                  "several assets in one world: rovers (each its own vehicle, drive, namespace and CAN interface), the "
                  "habitat (the base) and repeater masts; without it the scenario is the one rover of rover.*");
}

namespace {

std::vector<std::string> SplitNames(const std::string& text) {
  std::vector<std::string> out;
  size_t at = 0;
  while (at <= text.size()) {
    const size_t comma = std::min(text.find(',', at), text.size());
    std::string part = text.substr(at, comma - at);
    const size_t b = part.find_first_not_of(" \t"), e = part.find_last_not_of(" \t");
    if (b != std::string::npos) out.push_back(part.substr(b, e - b + 1));
    at = comma + 1;
  }
  return out;
}

bool RosNameOk(const std::string& s) {
  if (s.empty() || s.front() == '/' || s.back() == '/' || std::isdigit(static_cast<unsigned char>(s.front())))
    return false;
  return std::all_of(s.begin(), s.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '/';
  });
}

}  // namespace

std::vector<AssetSpec> AssetsFromConfig(const Config& config, const vehicle::MissionParams& mission) {
  std::vector<AssetSpec> out;
  const std::vector<Config>& items = config.GetList("assets");
  for (const Config& c : items) {
    AssetSpec a;
    a.item = c.item_name();
    a.origin = c.Origin("name") == "default" ? config.source() : c.Origin("name");
    a.name = c.GetString("name");
    const auto fail = [&](const std::string& what) {
      throw Error(fmt::format("{}: {}{}: {}", a.origin, a.item, a.name.empty() ? "" : " '" + a.name + "'", what));
    };
    if (a.name.empty()) fail("key 'name' is missing: every asset needs a name");
    if (!RosNameOk(a.name))
      fail(fmt::format("key 'name': '{}' must be letters, digits and underscores, not starting with a digit", a.name));
    const std::string& type = c.GetString("type");
    a.kind = type == "habitat" ? AssetKind::kHabitat : type == "mast" ? AssetKind::kMast : AssetKind::kRover;
    a.x_m = c.GetDouble("x_m");
    a.y_m = c.GetDouble("y_m");
    a.yaw_rad = c.GetDouble("yaw_deg") * std::numbers::pi / 180;
    a.relay = a.kind == AssetKind::kMast || c.GetBool("relay");
    a.via = SplitNames(c.GetString("via"));
    const double antenna = c.GetDouble("antenna_height_m");
    const auto rover_only = [&](const char* key) {
      if (a.kind != AssetKind::kRover && c.Origin(key) != "default")
        fail(fmt::format("key '{}' is a rover's; this asset is a {}", key, AssetKindName(a.kind)));
    };
    for (const char* key : {"vehicle_file", "waypoints_file", "command_file", "command", "speed_m_s", "namespace",
                            "can_interface", "yaw_deg"})
      rover_only(key);
    if (a.kind == AssetKind::kRover) {
      a.vehicle_file = c.GetPath("vehicle_file");
      if (a.vehicle_file.empty()) a.vehicle_file = mission.rover_vehicle_file;
      if (a.vehicle_file.empty()) fail("no vehicle file: give key 'vehicle_file' or rover.vehicle_file");
      const vehicle::VehicleDescription v = vehicle::LoadVehicle(a.vehicle_file);
      a.radius_m = 0.5 * std::hypot(v.body_length_m, v.body_width_m);
      a.height_m = v.body_height_m;
      a.waypoints_file = c.GetPath("waypoints_file");
      a.command_file = c.GetPath("command_file");
      const bool external = c.GetString("command") == "external";
      if (external) {
        if (!a.waypoints_file.empty()) fail("key 'waypoints_file' needs command: navigator");
        a.drive = a.command_file.empty() ? AssetDrive::kDds : AssetDrive::kCommandFile;
      } else {
        if (!a.command_file.empty()) fail("key 'command_file' needs command: external");
        a.drive = a.waypoints_file.empty() ? AssetDrive::kParked : AssetDrive::kWaypoints;
      }
      if (a.drive == AssetDrive::kDds && !config.GetBool("io.dds.enabled"))
        fail("command external without a command_file reads DDS, which needs io.dds.enabled: true");
      a.speed_m_s = c.GetDouble("speed_m_s") > 0 ? c.GetDouble("speed_m_s") : mission.traverse_params.speed_m_s;
      a.ns = c.GetString("namespace").empty() ? a.name : c.GetString("namespace");
      if (!RosNameOk(a.ns)) fail(fmt::format("key 'namespace': '{}' is no ROS 2 namespace", a.ns));
      a.can_interface = c.GetString("can_interface");
      if (!a.can_interface.empty() && !config.GetBool("io.can.enabled"))
        fail("key 'can_interface' needs io.can.enabled: true");
      a.antenna_height_m = antenna >= 0 ? antenna : mission.rover_antenna_height_m;
    } else if (a.kind == AssetKind::kHabitat) {
      a.radius_m = c.GetDouble("radius_m") > 0 ? c.GetDouble("radius_m") : 2.5;
      a.height_m = c.GetDouble("height_m") > 0 ? c.GetDouble("height_m") : 3.5;
      a.antenna_height_m = antenna >= 0 ? antenna : mission.base_antenna_height_m;
    } else {
      a.radius_m = c.GetDouble("radius_m") > 0 ? c.GetDouble("radius_m") : 0.5;
      a.antenna_height_m = antenna >= 0 ? antenna : 10.0;
      a.height_m = c.GetDouble("height_m") > 0 ? c.GetDouble("height_m") : a.antenna_height_m;
    }
    out.push_back(std::move(a));
  }
  // across assets: names, namespaces, CAN interfaces, footprints, relays
  int habitats = 0;
  for (size_t i = 0; i < out.size(); ++i) {
    const AssetSpec& a = out[i];
    const auto fail = [&](const std::string& what) {
      throw Error(fmt::format("{}: {} '{}': {}", a.origin, a.item, a.name, what));
    };
    habitats += a.kind == AssetKind::kHabitat;
    if (a.kind == AssetKind::kHabitat && habitats > 1)
      fail("a second habitat: the one habitat is the base the links end at");
    for (size_t j = 0; j < i; ++j) {
      const AssetSpec& b = out[j];
      const std::string other = fmt::format("{} '{}' ({})", b.item, b.name, b.origin);
      if (a.name == b.name) fail(fmt::format("the name '{}' is taken by {}", a.name, other));
      if (a.kind == AssetKind::kRover && b.kind == AssetKind::kRover) {
        if (a.ns == b.ns)
          fail(fmt::format("DDS namespace '{}' is also {}'s: two rovers would share rt/{}/cmd_vel", a.ns, other,
                           a.ns));
        if (!a.can_interface.empty() && a.can_interface == b.can_interface)
          fail(fmt::format("CAN interface '{}' is also {}'s", a.can_interface, other));
      }
      const double d = std::hypot(a.x_m - b.x_m, a.y_m - b.y_m);
      if (d < a.radius_m + b.radius_m)
        fail(fmt::format("placed at ({}, {}) inside {}: their footprints ({:.2f} m and {:.2f} m in radius) are "
                         "{:.2f} m apart, centre to centre; move one by at least {:.2f} m",
                         a.x_m, a.y_m, other, a.radius_m, b.radius_m, d, a.radius_m + b.radius_m - d));
    }
    for (const std::string& v : a.via) {
      const auto it = std::find_if(out.begin(), out.end(), [&](const AssetSpec& x) { return x.name == v; });
      std::vector<std::string> names;
      for (const AssetSpec& x : out)
        if (x.relay && x.name != a.name) names.push_back(x.name);
      std::string listed;
      for (const std::string& n : names) listed += (listed.empty() ? "" : ", ") + n;
      std::vector<std::string> all;
      for (const AssetSpec& x : out) all.push_back(x.name);
      if (it == out.end())
        fail(fmt::format("key 'via': relay '{}' is no asset of this scenario{}{}", v, DidYouMean(all, v),
                         listed.empty() ? "" : " (relays: " + listed + ")"));
      if (it->name == a.name) fail(fmt::format("key 'via': '{}' is this asset itself", v));
      if (!it->relay)
        fail(fmt::format("key 'via': '{}' is no relay (a {} with relay: false); set relay: true on it", v,
                         AssetKindName(it->kind)));
    }
  }
  if (!out.empty()) {
    SELENE_THROW_UNLESS(std::any_of(out.begin(), out.end(), [](const AssetSpec& a) { return a.kind == AssetKind::kRover; }),
                        "{}: key 'assets' lists no rover", config.source());
    SELENE_THROW_UNLESS(mission.multibody, "{}: key 'assets': the rovers are multibody rovers: set rover.model: "
                        "multibody (and rover.vehicle_file, their default vehicle)", config.source());
    const bool habitat =
        std::any_of(out.begin(), out.end(), [](const AssetSpec& a) { return a.kind == AssetKind::kHabitat; });
    for (const char* key : {"comms.base_x_m", "comms.base_y_m", "comms.base_at_start", "traverse.stops_file",
                            "traverse.waypoints_file", "rover.command_file"}) {
      const bool base_key = std::string_view(key).starts_with("comms.");
      SELENE_THROW_UNLESS(config.Origin(key) == "default" || (base_key && !habitat),
                          "key '{}' ({}): {}", key, config.Origin(key),
                          base_key ? "the habitat of 'assets' is the base; leave the base's keys out"
                                   : "with 'assets' each rover has its own waypoints_file or command_file");
    }
  }
  return out;
}

vehicle::MissionParams ScenarioMissionParams(const Config& config) {
  vehicle::MissionParams mp = vehicle::MissionParamsFromConfig(config);
  if (config.GetList("assets").empty()) return mp;
  const std::vector<AssetSpec> assets = AssetsFromConfig(config, mp);
  const auto rover = std::find_if(assets.begin(), assets.end(), [](const AssetSpec& a) { return a.kind == AssetKind::kRover; });
  const auto habitat =
      std::find_if(assets.begin(), assets.end(), [](const AssetSpec& a) { return a.kind == AssetKind::kHabitat; });
  if (habitat != assets.end()) {
    mp.base_x = habitat->x_m;
    mp.base_y = habitat->y_m;
    mp.base_antenna_height_m = habitat->antenna_height_m;
  } else if (mp.base_at_start) {
    mp.base_x = rover->x_m;
    mp.base_y = rover->y_m;
  }
  mp.base_at_start = false;
  mp.traverse_params.start_x = rover->x_m;
  mp.traverse_params.start_y = rover->y_m;
  mp.rover_start_yaw_rad = rover->yaw_rad;
  mp.rover_vehicle_file = rover->vehicle_file;
  return mp;
}

vehicle::MissionParams RoverMissionParams(const vehicle::MissionParams& scenario, const AssetSpec& a) {
  vehicle::MissionParams p = scenario;
  p.multibody = true;
  p.rover_vehicle_file = a.vehicle_file;
  p.stops_file.clear();  // a rover of the list drives its own points
  p.traverse_params.start_x = a.x_m;
  p.traverse_params.start_y = a.y_m;
  p.rover_start_yaw_rad = a.yaw_rad;
  p.traverse_params.speed_m_s = a.speed_m_s;
  p.traverse_params.waypoints.clear();
  p.command_file.clear();
  p.external_command = a.drive != AssetDrive::kWaypoints;
  p.traverse = a.drive == AssetDrive::kWaypoints;
  if (a.drive == AssetDrive::kWaypoints) {
    try {
      p.traverse_params.waypoints = vehicle::LoadWaypoints(a.waypoints_file);
    } catch (const Error& e) {
      throw Error(fmt::format("{}: {} '{}': key 'waypoints_file': {}", a.origin, a.item, a.name, e.what()));
    }
  }
  if (a.drive == AssetDrive::kCommandFile) p.command_file = a.command_file;
  p.base_at_start = false;
  p.rover_antenna_height_m = a.antenna_height_m;
  return p;
}

}  // namespace selene::session
