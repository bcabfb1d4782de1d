#include "session/run_render.h"

#include <atomic>
#include <chrono>
#include <mutex>


#include "selene/render/gl_context.h"
#include "selene/render/image_file.h"
#include "selene/render/scene.h"
#include "selene/runtime/check.h"
#include "selene/runtime/log.h"

namespace selene::session {

struct RunRender::Impl {
  Impl(const render::RenderParams& params, const vehicle::MissionParams& mission, const SimClock& c, bool rt,
       std::filesystem::path frames)
      : p(params), mp(mission), clock(c), realtime(rt), frames_dir(std::move(frames)) {}
  render::RenderParams p;
  vehicle::MissionParams mp;
  SimClock clock;
  bool realtime;
  std::filesystem::path frames_dir;
  int64_t period_ticks = 1;
  vehicle::RoverState standing;  // the rover without a multibody model
  bool have_standing = false;
  // owned by the thread that renders (the render thread, or the sim thread in batch)
  render::SceneTerrain scene_terrain;
  terrain::TerrainQuery* query = nullptr;
  // batch
  std::unique_ptr<render::GlContext> ctx;
  std::unique_ptr<render::Renderer> renderer;
  int64_t sync_frames = 0;
  double sync_total_ms = 0, sync_max_ms = 0;
  // real time
  std::unique_ptr<render::RenderThread> thread;
  std::string renderer_name;
  // both: frames saved, line-of-sight comparisons (render thread or sim thread)
  std::mutex mutex;
  int64_t saved = 0, frames_seen = 0;
  int64_t los_queries = 0, los_agree = 0, los_render_visible = 0, los_ray_visible = 0;
  double los_total_us = 0;
  JpegSink jpeg_sink;  // guarded by mutex

  void Setup(render::Renderer* r) {
    scene_terrain = render::OpenSceneTerrain(mp);
    query = scene_terrain.query.get();
    const render::RenderScene scene =
        render::LoadRenderScene(mp, p, query, mp.traverse_params.start_x, mp.traverse_params.start_y, clock.TaiNs(0));
    render::ApplyRenderScene(scene, p, r);
    if (scene.vehicle) p.mast.head_body = render::MastHeadFor(*scene.vehicle);  // the camera on the mast drawn
  }

  void Prepare(const render::RenderSnapshot& s, render::Renderer* r) {
    if (!mp.comms) return;
    const double gx = s.state.position.x(), gy = s.state.position.y();
    const double rover_ground = query ? query->Height(gx, gy).value_or(0.0) : 0.0;
    const double base_ground = query ? query->Height(mp.base_x, mp.base_y).value_or(0.0) : 0.0;
    const Eigen::Vector3d a(gx, gy, rover_ground + mp.rover_antenna_height_m);
    const Eigen::Vector3d b(mp.base_x, mp.base_y, base_ground + mp.base_antenna_height_m);
    if ((a - b).norm() < 1.0) return;
    const auto t0 = std::chrono::steady_clock::now();
    const bool rendered = r->SightLine(a, b).visible;
    const double us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
    const bool ray = query ? query->LineOfSight(a, b).visibility == terrain::Visibility::kVisible : true;
    r->SetSightOverlay(render::Renderer::SightOverlay{a, b, rendered});
    std::lock_guard<std::mutex> lock(mutex);
    ++los_queries;
    los_agree += rendered == ray;
    los_render_visible += rendered;
    los_ray_visible += ray;
    los_total_us += us;
  }

  void Sink(const render::RenderSnapshot& s, const render::Frame& f) {
    int64_t n;
    JpegSink jpeg;
    {
      std::lock_guard<std::mutex> lock(mutex);
      n = frames_seen++;
      jpeg = jpeg_sink;
    }
    if (jpeg && !f.rgb.empty()) {
      const std::string bytes = render::EncodeJpeg(f, 85);
      jpeg(s.sim_time_s, std::vector<uint8_t>(bytes.begin(), bytes.end()));
    }
    if (p.save_every > 0 && n % p.save_every == 0) {
      render::WriteImage(frames_dir / fmt::format("frame_{:08d}.png", s.tick), f);
      std::lock_guard<std::mutex> lock(mutex);
      ++saved;
    }
  }

  render::RenderSnapshot SnapshotOf(int64_t tick, const vehicle::RoverState* state) {
    render::RenderSnapshot s;
    s.tick = tick;
    s.sim_time_s = clock.ElapsedS(tick + 1);
    s.state = state ? *state : standing;
    s.light = render::SkyIllumination(clock.TaiNs(tick + 1), mp.site_lat_deg, mp.site_lon_deg, mp.site_height_m);
    return s;
  }
};

RunRender::RunRender(const render::RenderParams& p, const vehicle::MissionParams& mp, const SimClock& clock,
                     bool realtime, const std::filesystem::path& out_dir)
    : impl_(std::make_unique<Impl>(p, mp, clock, realtime, out_dir / "frames")) {
  Impl& m = *impl_;
  m.period_ticks = std::max<int64_t>(1, clock.TicksIn(1.0 / p.rate_hz));
  if (p.save_every > 0) std::filesystem::create_directories(m.frames_dir);
  {
    // where the rover stands when no multibody model moves it
    const render::SceneTerrain ground = render::OpenSceneTerrain(mp);
    const vehicle::VehicleDescription v = vehicle::LoadVehicle(render::SceneVehicleFile(mp));
    m.standing =
        render::StandingRover(ground.query.get(), &v, mp.traverse_params.start_x, mp.traverse_params.start_y, 0.0);
  }
  if (realtime) {
    m.thread = std::make_unique<render::RenderThread>(
        p.renderer, p.rate_hz, [&m](render::Renderer* r) { m.Setup(r); },
        [&m](const render::RenderSnapshot& s) { return render::ScenarioCamera(m.p, s.state); },
        [&m](const render::RenderSnapshot& s, const render::Frame& f) { m.Sink(s, f); },
        [&m](const render::RenderSnapshot& s, render::Renderer* r) { m.Prepare(s, r); });
  }
}

RunRender::~RunRender() {
  if (impl_->thread) impl_->thread->Stop();
}

void RunRender::OnTick(int64_t tick, const vehicle::RoverState* state) {
  Impl& m = *impl_;
  if (m.thread) {
    // the render thread takes what it can; publishing never waits (and the
    // snapshot is only built at the camera rate)
    if (tick % m.period_ticks == 0) m.thread->Publish(m.SnapshotOf(tick, state));
    return;
  }
  if (tick % m.period_ticks != 0) return;
  if (!m.renderer) {
    m.ctx = std::make_unique<render::GlContext>();
    m.renderer = std::make_unique<render::Renderer>(m.ctx.get(), m.p.renderer);
    m.renderer_name = m.ctx->renderer();
    m.Setup(m.renderer.get());
  }
  const render::RenderSnapshot s = m.SnapshotOf(tick, state);
  m.renderer->SetRoverState(s.state);
  m.renderer->SetIllumination(s.light);
  const auto t0 = std::chrono::steady_clock::now();
  m.Prepare(s, m.renderer.get());
  const render::Frame f = m.renderer->Render(render::ScenarioCamera(m.p, s.state));
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  ++m.sync_frames;
  m.sync_total_ms += ms;
  m.sync_max_ms = std::max(m.sync_max_ms, ms);
  m.Sink(s, f);
}

void RunRender::SetJpegSink(JpegSink fn) {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  impl_->jpeg_sink = std::move(fn);
}

void RunRender::EndOfSimThread() noexcept {
  impl_->renderer.reset();
  impl_->ctx.reset();
}

nlohmann::json RunRender::Finish() {
  Impl& m = *impl_;
  nlohmann::json j = {{"rate_hz", m.p.rate_hz},
                      {"width", m.p.intrinsics.width},
                      {"height", m.p.intrinsics.height},
                      {"camera", m.p.camera},
                      {"reflectance", render::ReflectanceModelName(m.p.renderer.photometry.model)}};
  if (m.thread) {
    m.thread->Stop();
    const render::RenderThreadStats st = m.thread->stats();
    j["mode"] = "render thread (newest state, wall clock)";
    j["renderer"] = m.thread->renderer_name();
    j["frames"] = st.frames;
    j["frame_ms_mean"] = st.frames > 0 ? st.total_ms / static_cast<double>(st.frames) : 0.0;
    j["frame_ms_max"] = st.max_ms;
    j["late_frames"] = st.late;
    j["periods_without_new_state"] = st.repeats_skipped;
    const std::string error = m.thread->error();
    if (!error.empty()) {
      // the run itself went on: report the camera's failure beside its figures
      j["error"] = error;
      log::Error("render: {}", error);
    }
  } else {
    j["mode"] = "synchronous (camera rate in simulation time)";
    j["renderer"] = m.renderer_name;
    j["frames"] = m.sync_frames;
    j["frame_ms_mean"] = m.sync_frames > 0 ? m.sync_total_ms / static_cast<double>(m.sync_frames) : 0.0;
    j["frame_ms_max"] = m.sync_max_ms;
  }
  std::lock_guard<std::mutex> lock(m.mutex);
  j["saved"] = m.saved;
  if (m.p.save_every > 0) j["frames_dir"] = m.frames_dir.string();
  if (m.los_queries > 0) {
    j["line_of_sight"] = {{"queries", m.los_queries},
                          {"agree_with_terrain_ray", m.los_agree},
                          {"visible_render", m.los_render_visible},
                          {"visible_terrain_ray", m.los_ray_visible},
                          {"render_query_us_mean", m.los_total_us / static_cast<double>(m.los_queries)}};
  }
  return j;
}

}  // namespace selene::session
