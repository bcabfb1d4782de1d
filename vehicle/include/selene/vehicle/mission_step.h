// The mission step: what `selene run` advances once per tick beyond the loop
// itself. A kinematic traverse over the terrain cache or the multibody rover
// (navigator -> velocity-mode controller -> rover, in physics substeps), the
// power assembly under the Sun (solar panel, consumer, battery, and the drive
// motors' power beside it), the sky (sky.h), the rover's hazards
// (hazards.h), line of sight to the base and the 1 Hz series
// (mission_series.h). The pieces, MuJoCo's model/data split:
//   MissionModel   what the step reads and never changes (opened once)
//   MissionWorld   the objects it works through: the terrain's tile cache
//                  (loads and evicts tiles) and the multibody rover (a
//                  Bullet world, whose RoverState is its plain data)
//   MissionState   everything else that changes: plain copyable data
//   MissionInput / MissionOutput   the tick and its command / its motion
// One tick: StepMission(model, {tick, command}, &world, &state, &out) runs
// the stages in order: sky (every 10 s), motion, thermal and power, end, stops, sample
// (every second). A new model adds its Params to MissionModel, its State to
// MissionState and one stage to StepMission.
// Frames: the terrain's (x east, y north, z up, metres); SI units.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string_view>
#include <vector>

#include "selene/runtime/sim_time.h"
#include "selene/terrain/deformation_layer.h"
#include "selene/terrain/dem.h"
#include "selene/terrain/soil_map.h"
#include "selene/terrain/terrain_query.h"
#include "selene/terrain/tile_cache.h"
#include "selene/vehicle/hazards.h"
#include "selene/vehicle/mission_params.h"
#include "selene/vehicle/mission_series.h"
#include "selene/vehicle/mission_thermal.h"
#include "selene/vehicle/multibody_rover.h"
#include "selene/vehicle/navigator.h"
#include "selene/vehicle/power.h"
#include "selene/vehicle/route_planner.h"
#include "selene/vehicle/sky.h"
#include "selene/vehicle/traverse.h"
#include "selene/vehicle/vehicle_description.h"
#include "selene/vehicle/velocity_controller.h"

namespace selene::vehicle {

// Why a mission ends before its duration.
enum class MissionEnd : uint8_t {
  kNone,               // it goes on
  kStopAfterDistance,  // traverse.stop_after_m driven
  kTraverseComplete,   // traverse.end_when_complete: the last point reached, its dwell done
};
// The report's name of an end: "stop_after_m", "traverse_complete"; "" for kNone.
std::string_view MissionEndName(MissionEnd end);

struct MissionModel {
  MissionModel(const MissionParams& p, const SimClock& c) : params(p), clock(c) {}
  // the scenario's, as resolved by OpenMission: the terrain cache (a
  // synthetic one's folder), the planned route's waypoints and start, the
  // base at the start
  MissionParams params;
  SimClock clock;
  int substeps = 1;  // physics substeps of the multibody rover per tick
  int64_t sky_period_ticks = 1, sample_period_ticks = 1;
  double prefetch_radius_m = 150;  // tiles kept resident around the rover
  SkyParams sky;
  NavigatorParams navigator;
  VelocityControllerParams controller;
  HazardParams hazards;
  std::optional<VehicleDescription> power_vehicle;  // power.vehicle_file: the motor-model power
  std::vector<ScienceStop> stops;                   // traverse.stops_file
  std::optional<PlannedRoute> route;                // planned through them
};

struct MissionWorld {
  std::unique_ptr<terrain::TileCache> tiles;      // null: flat ground
  std::unique_ptr<terrain::TerrainQuery> terrain;
  // the terrain frame's latitude and longitude (null: the sky at the site)
  std::unique_ptr<terrain::FrameGeography> geo;
  std::unique_ptr<terrain::SoilMap> soil;         // outlives the rover's contacts
  // soil.multipass: the ruts the wheels leave (outlives the rover's
  // contacts); the scene can draw them (DeformationLayer::RutDepths, on
  // the thread that steps the mission). Null without soil.multipass. World,
  // not MissionState: a copied state stepped again meets the first's ruts.
  std::unique_ptr<terrain::DeformationLayer> deformation;
  std::unique_ptr<MultibodyRover> rover;          // rover.model multibody; else null
};

// The power assembly's tally (power.enabled).
struct MissionPower {
  BatteryState battery;
  double soc = 0;
  double generated_Wh = 0, consumed_Wh = 0;
  // the same motion through the power vehicle's drive motors
  double motor_Wh = 0, wheel_work_Wh = 0, over_limit_s = 0;
  std::optional<double> empty_at_s;  // when the battery first ran empty
};

struct MissionState {
  int64_t ticks_run = 0;
  // the rover's ground point, distance and progress (the multibody rover's
  // too: its centre of mass less the height of it)
  TraverseState traverse;
  NavigatorState navigator;
  VelocityControllerState controller;
  double commanded_v = 0;  // the latest substep's commanded speed
  SkyState sky;
  HazardState hazards;  // the multibody rover's
  MissionPower power;
  // thermal.enabled: the regolith and the rover's nodes, this tick's output,
  // the battery's losses of the last tick (heat into its node), and when the
  // battery first fell below its minimum / the avionics rose above their maximum
  MissionThermalState thermal;
  MissionThermalOutput thermal_now;
  double battery_loss_W = 0;
  std::optional<double> battery_cold_at_s, avionics_hot_at_s;
  // line of sight to the base, sampled
  int64_t los_samples = 0, los_visible_samples = 0;
  // the terrain's slope under the rover, sampled (the kinematic rover's
  // only measure of it)
  double path_slope_max_deg = 0, path_over_limit_s = 0;
  std::vector<double> stop_arrival_s;  // simulated time of arrival at stops 1..n-1
  MissionEnd end = MissionEnd::kNone;
  MissionSeries series;
};

struct MissionInput {
  int64_t tick = 0;
  VelocityCommand command;  // rover.command external: drives every substep of the tick
};

struct MissionOutput {
  TraverseOutput motion;  // this tick's speeds
};

// Opens the terrain cache (generating a synthetic one), plans the route
// through the stops, loads the vehicles, places the multibody rover on the
// ground and reserves the series for total_ticks; world and state are
// written. Throws selene::Error when the terrain cache cannot be opened, the
// route cannot be planned or the start is off the terrain.
MissionModel OpenMission(const MissionParams& params, const SimClock& clock, int64_t total_ticks,
                         MissionWorld* world, MissionState* state);

// Advances the mission by one tick. Never throws on its own (a tile that
// cannot be read does); allocates only for what OpenMission did not reserve.
void StepMission(const MissionModel& model, const MissionInput& in, MissionWorld* world, MissionState* state,
                 MissionOutput* out);

}  // namespace selene::vehicle
