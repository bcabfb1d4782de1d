#include "cli/render_command.h"

#include <cmath>
#include <cstdio>
#include <numbers>

#include <nlohmann/json.hpp>

#include "session/assets.h"
#include "session/run.h"
#include "session/scenario_schema.h"
#include "selene/render/gl_context.h"
#include "selene/render/image_file.h"
#include "selene/render/scene.h"
#include "selene/runtime/check.h"
#include "selene/runtime/runtime_params.h"
#include "selene/runtime/sim_time.h"

namespace selene::cli {

namespace {
constexpr double kDeg = std::numbers::pi / 180;
}

int RenderFrame(const RenderOptions& o) {
  session::RunOptions run;
  run.scenario = o.scenario;
  run.overrides = o.overrides;
  const Config config = session::LoadScenario(o.scenario, session::EffectiveOverrides(run));
  const RuntimeParams runtime = RuntimeParamsFromConfig(config);
  // with assets: the first rover's view, the habitat at the base
  const vehicle::MissionParams mp = session::ScenarioMissionParams(config);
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
  const render::SceneTerrain terrain = render::OpenSceneTerrain(mp);
  terrain::TerrainQuery* query = terrain.query.get();
  const double x = o.pose ? o.pose->x() : mp.traverse_params.start_x;
  const double y = o.pose ? o.pose->y() : mp.traverse_params.start_y;
  const double yaw = o.pose ? o.pose->z() * kDeg : mp.rover_start_yaw_rad;
  const render::RenderScene scene = render::LoadRenderScene(mp, rp, query, x, y, tai_ns);
  const vehicle::RoverState state = render::StandingRover(query, scene.vehicle ? &*scene.vehicle : nullptr, x, y, yaw);
  if (scene.vehicle) rp.mast.head_body = render::MastHeadFor(*scene.vehicle);
  render::GlContext ctx;
  render::Renderer r(&ctx, rp.renderer);
  render::ApplyRenderScene(scene, rp, &r);
  r.SetRoverState(state);
  r.SetIllumination(scene.light);
  render::Camera cam;
  if (rp.camera == "free") {
    cam.intrinsics = rp.intrinsics;
    cam.camera_to_world = render::LookAt(*o.eye, *o.target);
  } else {
    cam = render::ScenarioCamera(rp, state);
  }
  render::FrameRequest req{true, !o.radiance_out.empty(), false};
  req.settle_exposure = true;  // a still: metered on itself
  const render::Frame f = r.Render(cam, req);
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
                      {"exposure_stops", std::log2(f.stats.exposure_gain)},
                      {"exposure_passes", f.stats.exposure_passes},
                      {"render_ms", f.stats.gpu_ms}};
  if (o.json) {
    std::printf("%s\n", j.dump(2).c_str());
  } else {
    std::printf("wrote %s (%dx%d, %s) at %s: Sun %.2f deg elevation, %.1f deg azimuth; %lld terrain triangles, "
                "exposure +%.1f stops, %.1f ms\n",
                o.out.string().c_str(), f.width, f.height, ctx.renderer().c_str(), FormatUtcIso8601(tai_ns).c_str(),
                sun_elev, j["sun_azimuth_deg"].get<double>(), static_cast<long long>(f.stats.terrain_triangles),
                std::log2(f.stats.exposure_gain), f.stats.gpu_ms);
  }
  if (f.stats.terrain_triangles == 0) {
    // nothing of the ground in view: say so rather than leave a black frame unexplained
    const Eigen::Vector3d eye = cam.camera_to_world.translation();
    std::fprintf(stderr,
                 "selene: warning: the %s camera sees no terrain (0 terrain triangles drawn): its eye at (%.1f, %.1f, "
                 "%.1f) m is outside the scenario's terrain or looks away from it, so %s shows only sky; check %s "
                 "against the terrain's extent (`selene terrain info`, or the scenario's terrain.synthetic.size and "
                 "spacing_m)\n",
                 rp.camera.c_str(), eye.x(), eye.y(), eye.z(), o.out.string().c_str(),
                 rp.camera == "free" ? "--eye and --target" : "--pose");
  }
  return 0;
}

}  // namespace selene::cli
