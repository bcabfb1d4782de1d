#include "cli/render_command.h"

#include <cmath>
#include <cstdio>
#include <numbers>

#include <nlohmann/json.hpp>

#include "cli/run_command.h"
#include "cli/scenario_schema.h"
#include "selene/render/gl_context.h"
#include "selene/runtime/check.h"
#include "selene/runtime/runtime_params.h"
#include "selene/runtime/sim_time.h"
#include "selene/terrain/tile_cache.h"

namespace selene::cli {

namespace {
constexpr double kDeg = std::numbers::pi / 180;
}

RenderScene LoadRenderScene(const vehicle::MissionParams& mp, const render::RenderParams& rp,
                            terrain::TerrainQuery* terrain, double cx, double cy, int64_t tai_ns) {
  RenderScene s;
  const double half = 0.5 * rp.window_m;
  if (terrain != nullptr) {
    const auto& levels = terrain->cache().index().levels;
    int level = 0;
    while (level + 1 < static_cast<int>(levels.size()) &&
           rp.window_m / levels[level].geometry.spacing_x > 2048)
      ++level;
    s.grid = terrain->Window(cx, cy, half, half, level);
    SELENE_THROW_UNLESS(s.grid.ValidFraction() > 0, "render: the terrain cache {} has no data within {} m of ({}, {})",
                        mp.terrain_cache.string(), half, cx, cy);
  } else {
    // flat ground at z = 0, 1 m posts (at most 2049 a side)
    const double spacing = std::max(1.0, rp.window_m / 2048);
    const int n = static_cast<int>(std::ceil(rp.window_m / spacing)) + 1;
    s.grid = terrain::HeightGrid(terrain::GridGeometry{n, n, spacing, spacing, cx - half, cy - half});
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) s.grid.Set(i, j, 0.0f);
  }
  if (mp.comms) {
    const double z = terrain ? terrain->Height(mp.base_x, mp.base_y).value_or(0.0) : 0.0;
    s.habitat = Eigen::Vector3d(mp.base_x, mp.base_y, z);
  }
  const std::filesystem::path vf = !mp.rover_vehicle_file.empty() ? mp.rover_vehicle_file : mp.vehicle_file;
  s.vehicle = vehicle::LoadVehicle(vf.empty() ? std::filesystem::path(SELENE_SOURCE_DIR "/vehicle/models/ler.yaml") : vf);
  s.light = render::SkyIllumination(tai_ns, mp.site_lat_deg, mp.site_lon_deg, mp.site_height_m);
  return s;
}

void ApplyRenderScene(const RenderScene& scene, const render::RenderParams& p, render::Renderer* r) {
  r->SetTerrain(scene.grid);
  if (scene.habitat) r->SetHabitat(*scene.habitat);
  if (!scene.vehicle) return;
  render::MastMount mast = p.mast;
  mast.head_body = render::MastHeadFor(*scene.vehicle);
  r->SetRover(*scene.vehicle, mast);
  if (p.headlights) {
    const double x = 0.5 * scene.vehicle->body_length_m, y = 0.25 * scene.vehicle->body_width_m;
    const double z = scene.vehicle->belly_clearance_m - scene.vehicle->cg_height_m + 0.5 * scene.vehicle->body_height_m;
    r->SetHeadlights({render::Headlight{{x, y, z}, {1, 0, -0.25}}, render::Headlight{{x, -y, z}, {1, 0, -0.25}}});
  }
}

vehicle::RoverState StandingRover(terrain::TerrainQuery* terrain, const vehicle::VehicleDescription* v, double x,
                                  double y, double yaw) {
  vehicle::RoverState s;
  double z = 0;
  Eigen::Vector3d n = Eigen::Vector3d::UnitZ();
  if (terrain != nullptr) {
    const auto h = terrain->Height(x, y);
    SELENE_THROW_UNLESS(h.has_value(), "render: no terrain height at the rover's position ({}, {})", x, y);
    z = *h;
    n = terrain->Normal(x, y).value_or(n);
  }
  const Eigen::Vector3d f(std::cos(yaw), std::sin(yaw), 0), l(-std::sin(yaw), std::cos(yaw), 0);
  // slopes along and across the heading; Bullet's pitch is + nose down, roll + left up
  s.pitch = -std::atan(-n.dot(f) / n.z());
  s.roll = std::atan(-n.dot(l) / n.z());
  s.yaw = yaw;
  s.position = Eigen::Vector3d(x, y, z) + n * (v ? v->cg_height_m : 0.5);
  return s;
}

int RenderFrame(const RenderOptions& o) {
  RunOptions run;
  run.scenario = o.scenario;
  run.overrides = o.overrides;
  const Config config = LoadConfig(ScenarioSchema(), o.scenario, EffectiveOverrides(run));
  const RuntimeParams runtime = RuntimeParamsFromConfig(config);
  const vehicle::MissionParams mp = vehicle::MissionParamsFromConfig(config);
  render::RenderParams rp = render::RenderParamsFromConfig(config);
  if (!o.camera.empty()) rp.camera = o.camera;
  SELENE_THROW_UNLESS(rp.camera == "mast" || rp.camera == "chase" || rp.camera == "free",
                      "--camera {}: expected mast, chase or free", rp.camera);
  SELENE_THROW_UNLESS(rp.camera != "free" || (o.eye && o.target), "--camera free needs --eye and --target");
  if (o.size) {
    const double hfov = 2 * std::atan(0.5 * rp.intrinsics.width / rp.intrinsics.fx) / kDeg;
    rp.intrinsics = render::Intrinsics::FromHorizontalFov(o.size->first, o.size->second, hfov);
  }
  int64_t tai_ns = 0;
  {
    char* end = nullptr;
    const double seconds = std::strtod(o.time.c_str(), &end);
    if (end != o.time.c_str() && *end == '\0') {
      tai_ns = runtime.epoch_tai_ns + static_cast<int64_t>(std::llround(seconds * 1e9));
    } else {
      tai_ns = ParseUtcIso8601(o.time);
    }
  }
  std::unique_ptr<terrain::TileCache> tiles;
  std::unique_ptr<terrain::TerrainQuery> query;
  if (!mp.terrain_cache.empty()) {
    tiles = std::make_unique<terrain::TileCache>(mp.terrain_cache, mp.terrain_budget_bytes);
    query = std::make_unique<terrain::TerrainQuery>(tiles.get());
  }
  const double x = o.pose ? o.pose->x() : mp.traverse_params.start_x;
  const double y = o.pose ? o.pose->y() : mp.traverse_params.start_y;
  const double yaw = o.pose ? o.pose->z() * kDeg : 0.0;
  const RenderScene scene = LoadRenderScene(mp, rp, query.get(), x, y, tai_ns);
  const vehicle::RoverState state = StandingRover(query.get(), scene.vehicle ? &*scene.vehicle : nullptr, x, y, yaw);
  if (scene.vehicle) rp.mast.head_body = render::MastHeadFor(*scene.vehicle);
  render::GlContext ctx;
  render::Renderer r(&ctx, rp.renderer);
  ApplyRenderScene(scene, rp, &r);
  r.SetRoverState(state);
  r.SetIllumination(scene.light);
  render::Camera cam;
  if (rp.camera == "free") {
    cam.intrinsics = rp.intrinsics;
    cam.camera_to_world = render::LookAt(*o.eye, *o.target);
  } else {
    cam = render::ScenarioCamera(rp, state);
  }
  const render::Frame f = r.Render(cam, render::FrameRequest{true, !o.radiance_out.empty(), false});
  if (o.out.has_parent_path()) std::filesystem::create_directories(o.out.parent_path());
  render::WriteImage(o.out, f);
  if (!o.radiance_out.empty()) render::WriteRadiance(o.radiance_out, f);
  const double sun_elev = std::asin(std::clamp(scene.light.sun_dir.z(), -1.0, 1.0)) / kDeg;
  const double sun_az = std::atan2(scene.light.sun_dir.x(), scene.light.sun_dir.y()) / kDeg;
  nlohmann::json j = {{"file", o.out.string()},
                      {"utc", FormatUtcIso8601(tai_ns)},
                      {"width", f.width},
                      {"height", f.height},
                      {"renderer", ctx.renderer()},
                      {"sun_elevation_deg", sun_elev},
                      {"sun_azimuth_deg", sun_az < 0 ? sun_az + 360 : sun_az},
                      {"sun_irradiance_W_m2", scene.light.sun_irradiance},
                      {"earthshine_W_m2", scene.light.earth_irradiance},
                      {"terrain_triangles", f.stats.terrain_triangles},
                      {"chunks_drawn", f.stats.chunks_drawn},
                      {"render_ms", f.stats.gpu_ms}};
  if (o.json) {
    std::printf("%s\n", j.dump(2).c_str());
  } else {
    std::printf("wrote %s (%dx%d, %s) at %s: Sun %.2f deg elevation, %.1f deg azimuth; %lld terrain triangles, %.1f ms\n",
                o.out.string().c_str(), f.width, f.height, ctx.renderer().c_str(), FormatUtcIso8601(tai_ns).c_str(),
                sun_elev, j["sun_azimuth_deg"].get<double>(), static_cast<long long>(f.stats.terrain_triangles),
                f.stats.gpu_ms);
  }
  return 0;
}

}  // namespace selene::cli
