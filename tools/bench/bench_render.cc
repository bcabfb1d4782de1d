#include "bench/bench_render.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>

#include "selene/render/camera.h"
#include "selene/render/gl_context.h"
#include "selene/render/renderer.h"
#include "selene/runtime/check.h"
#include "selene/runtime/random.h"
#include "selene/terrain/synthetic.h"
#include "selene/vehicle/vehicle_description.h"

namespace selene::bench {

namespace {

double Percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(q * (v.size() - 1) + 0.5))];
}

}  // namespace

nlohmann::json BenchRender(const BenchRenderOptions& b) {
  const auto& sizes = b.sizes;
  const int frames = b.frames, los_queries = b.los_queries;
  SELENE_THROW_UNLESS(frames >= 1 && los_queries >= 1, "bench render: --frames and --los must be >= 1");
  using Clock = std::chrono::steady_clock;
  // rough synthetic terrain: 512 m at 0.5 m, fBm, craters and rocks
  terrain::SyntheticParams sp;
  sp.size = 1025;
  sp.spacing_m = 0.5;
  sp.seed = 3;
  sp.fbm_rms_m = 1.5;
  const terrain::SyntheticTerrain t = terrain::GenerateSynthetic(sp);
  render::GlContext ctx;
  render::RendererOptions o;
  o.soft_shadows = b.soft_shadows;
  o.shadows = b.shadows;
  o.depth_prepass = b.depth_prepass;
  o.auto_exposure = b.auto_exposure;
  if (b.lod_tolerance_px > 0) o.lod_tolerance_px = b.lod_tolerance_px;
  if (b.triangle_budget > 0) o.triangle_budget = b.triangle_budget;
  if (b.rock_range_m >= 0) o.rock_range_m = b.rock_range_m;
  o.photometry.model = render::ParseReflectanceModel(b.reflectance);
  render::Renderer r(&ctx, o);
  r.SetTerrain(t.grid, t.rocks);
  const vehicle::VehicleDescription ler = vehicle::LoadVehicle(vehicle::DefaultVehicleFile());
  render::MastMount mast;
  mast.head_body = render::MastHeadFor(ler);
  r.SetRover(ler, mast);
  render::Illumination light;
  const double el = 15 * std::numbers::pi / 180, az = 2.0;
  light.sun_dir = Eigen::Vector3d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
  light.earth_dir = Eigen::Vector3d(0.3, -0.5, 0.8).normalized();
  light.earth_irradiance = 0.05;
  r.SetIllumination(light);
  nlohmann::json out = {{"renderer", ctx.renderer()},
                        {"platform", ctx.platform()},
                        {"terrain", {{"posts", sp.size}, {"spacing_m", sp.spacing_m}, {"rocks", t.rocks.size()}}},
                        {"shadows", !b.shadows ? "off" : b.soft_shadows ? "soft (PCSS, Sun disc)" : "hard (2x2 PCF)"},
                        {"reflectance", b.reflectance},
                        {"depth_prepass", b.depth_prepass},
                        {"auto_exposure", b.auto_exposure},
                        {"lod_tolerance_px", o.lod_tolerance_px},
                        {"triangle_budget", o.triangle_budget},
                        {"rock_range_m", o.rock_range_m}};
  // the rover drives east across the middle at 1 m/s, one frame each 1/30 s
  auto state_at = [&](int k) {
    vehicle::RoverState s;
    const double x = 100 + k / 30.0, y = 256;
    s.position = Eigen::Vector3d(x, y, t.grid.Sample(x, y).value_or(0) + ler.cg_height_m);
    s.yaw = 0.1;
    return s;
  };
  nlohmann::json views = nlohmann::json::array();
  for (const auto& [w, h] : sizes) {
    render::Camera cam;
    cam.intrinsics = render::Intrinsics::FromHorizontalFov(w, h, 70);
    std::vector<double> wall, gpu, tris, rocks;
    int64_t refreshes0 = -1, refreshes1 = 0;
    for (int k = -5; k < frames; ++k) {  // five warm-up frames
      const vehicle::RoverState s = state_at(k + 5);
      r.SetRoverState(s);
      cam.camera_to_world = render::MastCameraPose(s, mast);
      const auto t0 = Clock::now();
      const render::Frame f = r.Render(cam);
      const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
      if (k < 0) continue;
      if (refreshes0 < 0) refreshes0 = f.stats.static_shadow_refreshes;
      refreshes1 = f.stats.static_shadow_refreshes;
      wall.push_back(ms);
      gpu.push_back(f.stats.gpu_ms);
      tris.push_back(static_cast<double>(f.stats.terrain_triangles));
      rocks.push_back(f.stats.rocks_drawn);
    }
    const double median = Percentile(wall, 0.5);
    views.push_back({{"width", w},
                     {"height", h},
                     {"frames", frames},
                     {"frame_ms_median", median},
                     {"frame_ms_p90", Percentile(wall, 0.9)},
                     {"fps_median", 1000 / median},
                     {"draw_ms_median", Percentile(gpu, 0.5)},
                     {"terrain_triangles_median", Percentile(tris, 0.5)},
                     {"rocks_drawn_median", Percentile(rocks, 0.5)},
                     {"static_shadow_refreshes", refreshes1 - refreshes0}});
  }
  out["views"] = views;
  // line of sight: random pairs 20-400 m apart, sensors 1-3 m above the ground
  Random rng(9);
  std::vector<double> los_us;
  int visible = 0;
  for (int k = 0; k < los_queries; ++k) {
    Eigen::Vector3d a, z;
    do {
      const double ax = rng.Uniform(50, 462), ay = rng.Uniform(50, 462);
      const double bx = rng.Uniform(50, 462), by = rng.Uniform(50, 462);
      a = Eigen::Vector3d(ax, ay, *t.grid.Sample(ax, ay) + rng.Uniform(1, 3));
      z = Eigen::Vector3d(bx, by, *t.grid.Sample(bx, by) + rng.Uniform(1, 3));
    } while ((a - z).norm() < 20 || (a - z).norm() > 400);
    const auto t0 = Clock::now();
    visible += r.SightLine(a, z).visible;
    los_us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
  }
  out["line_of_sight"] = {{"queries", los_queries},
                          {"visible", visible},
                          {"latency_us_median", Percentile(los_us, 0.5)},
                          {"latency_us_p95", Percentile(los_us, 0.95)}};
  return out;
}

}  // namespace selene::bench
