// `selene render SCENARIO --time T --pose x,y,yaw --out FILE`: one frame of
// a scenario's camera, and the scene setup `selene run` shares.
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "selene/render/render_params.h"
#include "selene/render/renderer.h"
#include "selene/runtime/config.h"
#include "selene/terrain/terrain_query.h"
#include "selene/vehicle/mission_params.h"

namespace selene::cli {

struct RenderOptions {
  std::filesystem::path scenario;
  std::vector<std::string> overrides;  // --set key=value
  std::string time = "0";              // seconds after the scenario's epoch, or an ISO 8601 UTC instant
  std::optional<Eigen::Vector3d> pose;  // x, y (m), yaw (deg); default: the scenario's start, heading east
  std::string camera;                  // mast, chase or free; empty: the scenario's render.camera
  std::optional<Eigen::Vector3d> eye, target;  // free camera
  std::optional<std::pair<int, int>> size;     // --size WxH
  std::filesystem::path out = "frame.png";
  std::filesystem::path radiance_out;  // .tiff of linear radiance; empty: none
  bool json = false;
};

int RenderFrame(const RenderOptions& options);

// The scene of a scenario for a renderer: the terrain window about a point
// (level chosen for at most 2049 posts a side; flat ground when the
// scenario has no terrain), the habitat at the comms base, the rover of the
// vehicle file, the Sun and the Earth at the given time.
struct RenderScene {
  terrain::HeightGrid grid;
  std::optional<Eigen::Vector3d> habitat;
  std::optional<vehicle::VehicleDescription> vehicle;
  render::Illumination light;
};
RenderScene LoadRenderScene(const vehicle::MissionParams& mission, const render::RenderParams& render,
                            terrain::TerrainQuery* terrain, double cx, double cy, int64_t tai_ns);

// Puts a scene into a renderer: terrain, habitat, the rover with its mast
// (render.mast_* on the vehicle's mast head) and, with render.headlights,
// two headlights at the front of the body.
void ApplyRenderScene(const RenderScene& scene, const render::RenderParams& params, render::Renderer* renderer);

// A rover standing at (x, y) with yaw on the terrain: centre of mass at its
// height above the ground, pitch and roll from the ground's slope.
vehicle::RoverState StandingRover(terrain::TerrainQuery* terrain, const vehicle::VehicleDescription* vehicle, double x,
                                  double y, double yaw_rad);

}  // namespace selene::cli
