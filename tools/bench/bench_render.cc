#include "bench/bench_render.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <memory>
#include <mutex>
#include <numbers>
#include <thread>

#include <time.h>

#include "bench/bench_command.h"
#include "selene/render/camera.h"
#include "selene/render/gl_context.h"
#include "selene/render/image_file.h"
#include "selene/render/image_metrics.h"
#include "selene/render/render_thread.h"
#include "selene/render/renderer.h"
#include "selene/render/time_warp.h"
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

double BenchRenderCpuMs(clockid_t clock) {
  timespec ts{};
  clock_gettime(clock, &ts);
  return 1e3 * static_cast<double>(ts.tv_sec) + 1e-6 * static_cast<double>(ts.tv_nsec);
}

// The predicted view: the rover on an arc (1 m/s, 0.2 rad/s), its mast
// camera at wall time t.
struct PipelinePose {
  const terrain::HeightGrid* grid;
  const vehicle::VehicleDescription* ler;
  vehicle::RoverState At(double t) const {
    vehicle::RoverState s;
    const double v = 1.0, w = 0.2, yaw0 = 0.1;
    const double yaw = yaw0 + w * t;
    const double x = 100 + v / w * (std::sin(yaw) - std::sin(yaw0)), y = 256 - v / w * (std::cos(yaw) - std::cos(yaw0));
    s.position = Eigen::Vector3d(x, y, grid->Sample(x, y).value_or(0) + ler->cg_height_m);
    s.yaw = yaw;
    return s;
  }
};

// setup: puts the scene into a renderer (the render thread's own); light: its sky.
nlohmann::json PredictedViewPipeline(render::Renderer& r, const render::MastMount& mast, const PipelinePose& pose,
                                     const render::RenderThread::Setup& setup, const render::Illumination& light,
                                     const BenchRenderOptions& b) {
  using Clock = std::chrono::steady_clock;
  const int w = b.pipeline_width, h = b.pipeline_height;
  const double hfov = 70;
  render::Camera display;
  display.intrinsics = render::Intrinsics::FromHorizontalFov(w, h, hfov);
  render::Camera source;
  source.intrinsics = render::Intrinsics::FromHorizontalFov(std::max(16, static_cast<int>(std::lround(w * b.source_scale))),
                                                            std::max(16, static_cast<int>(std::lround(h * b.source_scale))),
                                                            hfov);
  render::FrameRequest with_depth;
  with_depth.depth = true;
  const auto render_at = [&](double t, render::Camera* cam, const render::FrameRequest& req) {
    const vehicle::RoverState s = pose.At(t);
    r.SetRoverState(s);
    cam->camera_to_world = render::MastCameraPose(s, mast);
    return r.Render(*cam, req);
  };
  // quality: a full render at t warped to t + dt for the two displayed
  // frames between 10 Hz full renders and for a whole period, against the
  // full render at t + dt; the unwarped frame beside it
  const double dts[3] = {1.0 / 30, 2.0 / 30, 0.1};
  // CPU time beside wall time: on a shared machine the wall clock measures
  // the others' load too; the process's CPU time (the rasterizer's workers
  // included) and the warping thread's are what the pipeline itself costs
  std::vector<double> ssim[3], ssim_stale[3], full_ms, full_cpu_ms, warp_ms, warp_cpu_ms, jpeg_ms, jpeg_cpu_ms, covered;
  render::TimeWarp warp;
  for (int k = -1; k < b.warp_samples; ++k) {  // one warm-up
    const double t = 2.0 + 3.0 * std::max(k, 0);
    render::Camera src_cam = source;
    const auto t0 = Clock::now();
    const double c0 = BenchRenderCpuMs(CLOCK_PROCESS_CPUTIME_ID);
    const render::Frame src = render_at(t, &src_cam, with_depth);
    const double cpu = BenchRenderCpuMs(CLOCK_PROCESS_CPUTIME_ID) - c0;
    const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    if (k < 0) continue;
    full_ms.push_back(ms);
    full_cpu_ms.push_back(cpu);
    for (int d = 0; d < 3; ++d) {
      render::Camera truth_cam = display;
      const render::Frame truth = render_at(t + dts[d], &truth_cam, {});
      render::Frame warped;
      render::WarpStats st;
      warp.Warp(src, src_cam, truth_cam, &warped, &st);
      warp_ms.push_back(st.ms);
      warp_cpu_ms.push_back(st.cpu_ms);
      covered.push_back(st.covered_fraction);
      const auto e0 = Clock::now();
      const double j0 = BenchRenderCpuMs(CLOCK_THREAD_CPUTIME_ID);
      const std::string jpeg = render::EncodeJpeg(warped, 80);
      jpeg_cpu_ms.push_back(BenchRenderCpuMs(CLOCK_THREAD_CPUTIME_ID) - j0);
      jpeg_ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - e0).count());
      ssim[d].push_back(render::Ssim(warped, truth));
      if (b.source_scale == 1) ssim_stale[d].push_back(render::Ssim(src, truth));
    }
  }
  nlohmann::json quality = nlohmann::json::array();
  for (int d = 0; d < 3; ++d)
    quality.push_back({{"warp_ahead_ms", 1000 * dts[d]},
                       {"ssim_warped_median", Median(ssim[d])},
                       {"ssim_unwarped_median", ssim_stale[d].empty() ? nlohmann::json(nullptr) : nlohmann::json(Median(ssim_stale[d]))},
                       {"samples", ssim[d].size()}});

  // real time, as selene drive runs it: a render thread (10 nice levels
  // below this one) renders, with depth, the newest pose published here, as
  // fast as it can; this thread, each 1 / display_hz, publishes the pose of
  // the moment and warps the newest full render to it, and encodes it
  struct Source {
    render::Frame frame;
    render::Camera camera;
    double t = 0;
  };
  std::mutex mu;
  std::shared_ptr<const Source> newest;
  std::vector<double> display_ms, source_age_ms;
  int64_t displayed = 0, late = 0, full_renders = 0;
  const auto start = Clock::now();
  const auto now_s = [&] { return std::chrono::duration<double>(Clock::now() - start).count(); };
  const auto source_camera = [&](const vehicle::RoverState& st) {
    render::Camera c = source;
    c.camera_to_world = render::MastCameraPose(st, mast);
    return c;
  };
  render::RenderThread thread(
      r.options(), 1000, setup, [&](const render::RenderSnapshot& snap) { return source_camera(snap.state); },
      [&](const render::RenderSnapshot& snap, const render::Frame& f) {
        auto s = std::make_shared<Source>();
        s->frame = f;
        s->camera = source_camera(snap.state);
        s->t = snap.sim_time_s;
        std::lock_guard<std::mutex> lock(mu);
        newest = std::move(s);
        ++full_renders;
      },
      nullptr, with_depth);
  render::TimeWarp tw;
  render::Frame out;
  const auto period = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / b.display_hz));
  auto next = Clock::now();
  double first_display = -1;
  int64_t renders_at_first = 0;
  // the window of pipeline_seconds opens at the first displayed frame: the
  // render thread's start (scene, shaders; seconds under a sanitizer) is
  // not part of the pipeline's rates
  constexpr double kFirstRenderTimeoutS = 120;
  const auto in_window = [&] {
    const double t = now_s();
    return first_display < 0 ? t < kFirstRenderTimeoutS : t - first_display < b.pipeline_seconds;
  };
  for (int64_t tick = 0; in_window() && thread.running(); ++tick) {
    std::this_thread::sleep_until(next);
    next += period;
    const double t = now_s();
    render::RenderSnapshot snap;
    snap.tick = tick;
    snap.sim_time_s = t;
    snap.state = pose.At(t);
    snap.light = light;
    thread.Publish(snap);
    std::shared_ptr<const Source> src;
    {
      std::lock_guard<std::mutex> lock(mu);
      src = newest;
      if (src && first_display < 0) renders_at_first = full_renders;
    }
    if (!src) continue;
    const auto t0 = Clock::now();
    render::Camera cam = display;
    cam.camera_to_world = render::MastCameraPose(snap.state, mast);
    tw.Warp(src->frame, src->camera, cam, &out);
    const std::string jpeg = render::EncodeJpeg(out, 80);
    const auto t1 = Clock::now();
    if (first_display < 0) first_display = t;
    display_ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
    source_age_ms.push_back(1000 * (t - src->t));
    ++displayed;
    if (t1 > next) {
      ++late;
      next = t1;  // a late frame pushes the next one back, never a burst
    }
  }
  thread.Stop();
  SELENE_THROW_UNLESS(thread.error().empty(), "bench render: the pipeline's render thread: {}", thread.error());
  SELENE_THROW_UNLESS(first_display >= 0, "bench render: the pipeline's render thread gave no frame in {} s",
                      kFirstRenderTimeoutS);
  full_renders -= renders_at_first;
  const double span = b.pipeline_seconds;
  return {{"width", w},
          {"height", h},
          {"source_width", source.intrinsics.width},
          {"source_height", source.intrinsics.height},
          {"display_hz_asked", b.display_hz},
          {"full_render_with_depth_ms_median", Median(full_ms)},
          {"full_render_with_depth_cpu_ms_median", Median(full_cpu_ms)},
          {"warp_ms_median", Median(warp_ms)},
          {"warp_cpu_ms_median", Median(warp_cpu_ms)},
          {"jpeg_ms_median", Median(jpeg_ms)},
          {"jpeg_cpu_ms_median", Median(jpeg_cpu_ms)},
          // what each costs the machine: full renders at 10 Hz and displayed frames at display_hz, CPU s per s
          {"cpu_cores_full_10hz", 10 * Median(full_cpu_ms) / 1000},
          {"cpu_cores_display", b.display_hz * (Median(warp_cpu_ms) + Median(jpeg_cpu_ms)) / 1000},
          {"warp_covered_fraction_median", Median(covered)},
          {"quality", quality},
          {"realtime",
           {{"seconds", b.pipeline_seconds},
            {"full_renders", full_renders},
            {"full_render_hz", full_renders / span},
            {"displayed_frames", displayed},
            {"displayed_fps", displayed / span},
            {"late_frames", late},
            {"display_frame_ms_median", Median(display_ms)},
            {"source_age_ms_median", Median(source_age_ms)}}}};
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
  if (b.pipeline_width > 0 && b.pipeline_height > 0)
    out["predicted_view"] = PredictedViewPipeline(
        r, mast, PipelinePose{&t.grid, &ler},
        [&](render::Renderer* q) {
          q->SetTerrain(t.grid, t.rocks);
          q->SetRover(ler, mast);
          q->SetIllumination(light);
        },
        light, b);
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
