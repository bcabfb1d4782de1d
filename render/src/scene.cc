#include "selene/render/scene.h"

#include <algorithm>
#include <cmath>

#include "selene/runtime/check.h"
#include "selene/vehicle/stance.h"
#include "selene/vehicle/vehicle_description.h"
#include "selene/vehicle/wheel_contact.h"

namespace selene::render {

SceneTerrain OpenSceneTerrain(const vehicle::MissionParams& mp) {
  SceneTerrain t;
  t.cache = vehicle::ScenarioTerrainCache(mp);
  if (!t.cache.empty()) {
    t.tiles = std::make_unique<terrain::TileCache>(t.cache, mp.terrain_budget_bytes);
    t.query = std::make_unique<terrain::TerrainQuery>(t.tiles.get());
  }
  return t;
}

std::filesystem::path SceneVehicleFile(const vehicle::MissionParams& mp) {
  if (!mp.rover_vehicle_file.empty()) return mp.rover_vehicle_file;
  if (!mp.vehicle_file.empty()) return mp.vehicle_file;
  return vehicle::DefaultVehicleFile();
}

RenderScene LoadRenderScene(const vehicle::MissionParams& mp, const RenderParams& rp, terrain::TerrainQuery* terrain,
                            double cx, double cy, int64_t tai_ns) {
  RenderScene s;
  const double half = 0.5 * rp.window_m;
  if (terrain != nullptr) {
    const auto& levels = terrain->cache().index().levels;
    // the window, cut to the terrain's extent: the mesh's triangle budget is
    // spent on ground that exists (a 1024 m window over a 256 m terrain
    // otherwise left the near field coarser than a 256 m one)
    const terrain::GridGeometry& g0 = levels.front().geometry;
    const double x0 = std::max(cx - half, g0.origin_x), x1 = std::min(cx + half, g0.X(g0.width - 1));
    const double y0 = std::max(cy - half, g0.origin_y), y1 = std::min(cy + half, g0.Y(g0.height - 1));
    SELENE_THROW_UNLESS(x0 < x1 && y0 < y1, "render: the terrain cache {} has no data within {} m of ({}, {})",
                        terrain->cache().dir().string(), half, cx, cy);
    const double side = std::max(x1 - x0, y1 - y0);
    int level = 0;
    while (level + 1 < static_cast<int>(levels.size()) && side / levels[level].geometry.spacing_x > 2048) ++level;
    s.grid = terrain->Window(0.5 * (x0 + x1), 0.5 * (y0 + y1), 0.5 * (x1 - x0), 0.5 * (y1 - y0), level);
    SELENE_THROW_UNLESS(s.grid.ValidFraction() > 0, "render: the terrain cache {} has no data within {} m of ({}, {})",
                        terrain->cache().dir().string(), half, cx, cy);
  } else {
    // flat ground at z = 0, 1 m posts (at most 2049 a side)
    const double spacing = std::max(1.0, rp.window_m / 2048);
    const int n = static_cast<int>(std::ceil(rp.window_m / spacing)) + 1;
    s.grid = terrain::HeightGrid(terrain::GridGeometry{n, n, spacing, spacing, cx - half, cy - half});
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) s.grid.Set(i, j, 0.0f);
  }
  s.vehicle = vehicle::LoadVehicle(SceneVehicleFile(mp));
  if (mp.comms) {
    // with the base where the rover starts (comms.base_at_start, or base
    // coordinates at the start) the antenna stands there, as the line of
    // sight is computed; the habitat is drawn just behind the start (west of
    // it), not around the rover
    const double sx = mp.traverse_params.start_x, sy = mp.traverse_params.start_y;
    const double clear = Renderer::kHabitatRadiusM + 0.5 * std::hypot(s.vehicle->body_length_m, s.vehicle->body_width_m);
    double hx = mp.base_at_start ? sx : mp.base_x, hy = mp.base_at_start ? sy : mp.base_y;
    if (std::hypot(hx - sx, hy - sy) < clear + 1.0) {
      hx = sx - (clear + 3.0);
      hy = sy;
    }
    const double z = terrain ? terrain->Height(hx, hy).value_or(0.0) : 0.0;
    s.habitat = Eigen::Vector3d(hx, hy, z);
  }
  s.light = SkyIllumination(tai_ns, mp.site_lat_deg, mp.site_lon_deg, mp.site_height_m);
  return s;
}

void ApplyRenderScene(const RenderScene& scene, const RenderParams& p, Renderer* r) {
  r->SetTerrain(scene.grid);
  if (scene.habitat) r->SetHabitat(*scene.habitat);
  if (!scene.vehicle) return;
  MastMount mast = p.mast;
  mast.head_body = MastHeadFor(*scene.vehicle);
  r->SetRover(*scene.vehicle, mast);
  if (p.headlights) {
    const double x = 0.5 * scene.vehicle->body_length_m, y = 0.25 * scene.vehicle->body_width_m;
    const double z = scene.vehicle->belly_clearance_m - scene.vehicle->cg_height_m + 0.5 * scene.vehicle->body_height_m;
    r->SetHeadlights({Headlight{{x, y, z}, {1, 0, -0.25}}, Headlight{{x, -y, z}, {1, 0, -0.25}}});
  }
}

vehicle::RoverState StandingRover(terrain::TerrainQuery* terrain, const vehicle::VehicleDescription* v, double x,
                                  double y, double yaw) {
  const vehicle::StanceGeometry g = v ? vehicle::StanceGeometryOf(*v) : vehicle::StanceGeometry{};
  const vehicle::Stance st =
      vehicle::StanceOnGround(terrain ? vehicle::TerrainGround(terrain) : vehicle::GroundFn{}, g, x, y, yaw);
  SELENE_THROW_UNLESS(terrain == nullptr || st.on_ground, "render: no terrain height at the rover's position ({}, {})",
                      x, y);
  vehicle::RoverState s;
  s.pitch = st.pitch;
  s.roll = st.roll;
  s.yaw = yaw;
  s.position = Eigen::Vector3d(x, y, st.z) + st.normal * (v ? v->cg_height_m : 0.5);
  return s;
}

}  // namespace selene::render
