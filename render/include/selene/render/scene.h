// The scene of a scenario, the one path every command that renders takes
// (selene render, selene run with render.enabled, selene drive, the render
// and predict benchmarks): the terrain the physics drives on (terrain.cache
// or the synthetic terrain's cache: vehicle::ScenarioTerrainCache), the
// habitat at the comms base, the rover of the vehicle file, the Sun and the
// Earth at a time.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>

#include <Eigen/Core>

#include "selene/render/render_params.h"
#include "selene/render/renderer.h"
#include "selene/terrain/terrain_query.h"
#include "selene/terrain/tile_cache.h"
#include "selene/vehicle/mission_params.h"
#include "selene/vehicle/vehicle_description.h"

namespace selene::render {

// A scenario's terrain opened for reading; query is null on flat ground.
struct SceneTerrain {
  std::filesystem::path cache;  // empty: flat ground
  std::unique_ptr<terrain::TileCache> tiles;
  std::unique_ptr<terrain::TerrainQuery> query;
};
// Opens vehicle::ScenarioTerrainCache(mission) (generating a synthetic
// terrain on first use) with the scenario's terrain budget.
SceneTerrain OpenSceneTerrain(const vehicle::MissionParams& mission);

// The vehicle a scenario shows: rover.vehicle_file, else power.vehicle_file,
// else the LER shipped with the sources.
std::filesystem::path SceneVehicleFile(const vehicle::MissionParams& mission);

struct RenderScene {
  terrain::HeightGrid grid;  // the terrain window about the centre
  std::optional<Eigen::Vector3d> habitat;
  std::optional<vehicle::VehicleDescription> vehicle;
  Illumination light;
};
// The window about (cx, cy) (level chosen for at most 2049 posts a side;
// flat ground at z = 0 when terrain is null), the habitat, the vehicle and
// the sky at tai_ns. Throws selene::Error when the terrain has no data there.
RenderScene LoadRenderScene(const vehicle::MissionParams& mission, const RenderParams& render,
                            terrain::TerrainQuery* terrain, double cx, double cy, int64_t tai_ns);

// Puts a scene into a renderer: terrain, habitat, the rover with its mast
// (render.mast_* on the vehicle's mast head) and, with render.headlights,
// two headlights at the front of the body.
void ApplyRenderScene(const RenderScene& scene, const RenderParams& params, Renderer* renderer);

// A rover standing at (x, y) with heading yaw: on the plane through its six
// wheels' contacts (vehicle::StanceOnGround), the centre of mass cg_height
// above it along its normal. Throws selene::Error when the terrain has no
// data under the rover.
vehicle::RoverState StandingRover(terrain::TerrainQuery* terrain, const vehicle::VehicleDescription* vehicle, double x,
                                  double y, double yaw_rad);

}  // namespace selene::render
