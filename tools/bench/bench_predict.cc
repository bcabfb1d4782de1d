#include "bench/bench_predict.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <numbers>

#include <fmt/format.h>

#include <unistd.h>

#include "bench/bench_command.h"
#include "selene/io/link.h"
#include "selene/render/camera.h"
#include "selene/render/gl_context.h"
#include "selene/render/image_file.h"
#include "selene/render/image_metrics.h"
#include "selene/render/renderer.h"
#include "selene/runtime/check.h"
#include "selene/terrain/soil_map.h"
#include "selene/terrain/synthetic.h"
#include "selene/terrain/terrain_query.h"
#include "selene/terrain/tile_cache.h"
#include "selene/vehicle/multibody_rover.h"
#include "selene/vehicle/predictor.h"
#include "selene/vehicle/soil_contact.h"
#include "selene/vehicle/vehicle_description.h"

namespace selene::bench {

namespace {

struct Stats {
  std::vector<double> v;
  nlohmann::json Json(double scale = 1) const {
    if (v.empty()) return nullptr;
    std::vector<double> s = v;
    std::sort(s.begin(), s.end());
    double sq = 0;
    for (double x : s) sq += x * x;
    return {{"rms", scale * std::sqrt(sq / static_cast<double>(s.size()))},
            {"p95", scale * s[std::min(s.size() - 1, static_cast<size_t>(0.95 * (s.size() - 1) + 0.5))]},
            {"max", scale * s.back()},
            {"samples", s.size()}};
  }
};

struct Pose {
  double t, x, y, z, yaw, pitch, roll;
};

// The operator's joystick: about 1 m/s with gentle slowdowns, curving left
// and right around a loop (a circle of ~50 m radius on average), so the
// drive stays on a 512 m terrain for as long as asked.
void Operator(double t, double speed, double* v, double* w) {
  *v = speed * (0.85 + 0.15 * std::cos(2 * std::numbers::pi * t / 47.0));
  if (std::fmod(t, 90.0) > 80.0) *v = 0.3 * speed;  // a slow stretch every 90 s
  *w = *v / 50.0 + 0.06 * std::sin(2 * std::numbers::pi * t / 23.0) + 0.03 * std::sin(2 * std::numbers::pi * t / 7.3);
}

struct Guess {
  double t;  // rover time the command arrives
  vehicle::PredictedPose predicted;
  vehicle::PredictorTelemetry stale;  // the newest telemetry at the time: the unpredicted view
};

nlohmann::json Distribution(const std::vector<double>& v) {
  if (v.empty()) return nullptr;
  std::vector<double> s = v;
  std::sort(s.begin(), s.end());
  const auto at = [&](double q) { return s[std::min(s.size() - 1, static_cast<size_t>(q * (s.size() - 1) + 0.5))]; };
  return {{"median", at(0.5)}, {"p10", at(0.1)}, {"p90", at(0.9)}, {"min", s.front()}, {"max", s.back()},
          {"samples", s.size()}};
}

// The mast camera's view of the rover standing at a pose, with world positions for the horizon.
render::Frame View(render::Renderer& r, const render::MastMount& mast, int w, int h, double x, double y, double z,
                   double yaw, double pitch, double roll) {
  vehicle::RoverState s;
  s.position = Eigen::Vector3d(x, y, z);
  s.yaw = yaw;
  s.pitch = pitch;
  s.roll = roll;
  r.SetRoverState(s);
  render::Camera cam;
  cam.intrinsics = render::Intrinsics::FromHorizontalFov(w, h, 70);
  cam.camera_to_world = render::MastCameraPose(s, mast);
  render::FrameRequest req;
  req.positions = true;
  return r.Render(cam, req);
}

// At `frames` predictions spread over the drive (after its first 10 s):
// the predicted view, and the delayed real view (the true pose when the
// newest telemetry was taken), each against the true view at the instant
// the command arrives.
template <class TruthAt>
nlohmann::json CompareViews(const BenchPredictOptions& b, const terrain::HeightGrid& grid,
                            const vehicle::VehicleDescription& v, const std::vector<Guess>& guesses,
                            const TruthAt& truth_at) {
  std::vector<const Guess*> chosen;
  std::vector<const Guess*> usable;
  for (const Guess& g : guesses)
    if (g.t >= 10) usable.push_back(&g);
  if (usable.empty()) return nullptr;
  const size_t n = std::min<size_t>(static_cast<size_t>(b.frames), usable.size());
  for (size_t k = 0; k < n; ++k) chosen.push_back(usable[(2 * k + 1) * usable.size() / (2 * n)]);
  render::GlContext ctx;
  render::Renderer r(&ctx, render::RendererOptions{});
  r.SetTerrain(grid);
  render::MastMount mast;
  mast.head_body = render::MastHeadFor(v);
  r.SetRover(v, mast);
  render::Illumination light;  // the default scenario's Sun: 13 deg up in the north-west
  const double el = 13.4 * std::numbers::pi / 180, az = 2.3;
  light.sun_dir = Eigen::Vector3d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
  light.earth_dir = Eigen::Vector3d(0.0, 0.95, 0.3).normalized();
  light.earth_irradiance = 0.05;
  r.SetIllumination(light);
  std::vector<double> ssim, ssim_delayed, horizon, horizon_delayed;
  for (const Guess* g : chosen) {
    const Pose tr = truth_at(g->t), old = truth_at(g->stale.t_s);
    const int w = b.frame_width, h = b.frame_height;
    const render::Frame truth = View(r, mast, w, h, tr.x, tr.y, tr.z, tr.yaw, tr.pitch, tr.roll);
    const vehicle::PredictedPose& p = g->predicted;
    const render::Frame predicted = View(r, mast, w, h, p.x, p.y, p.z, p.yaw, p.pitch, p.roll);
    const render::Frame delayed = View(r, mast, w, h, old.x, old.y, old.z, old.yaw, old.pitch, old.roll);
    if (!b.frames_dir.empty()) {
      const std::string stem = fmt::format("{:07.1f}s_", g->t);
      std::filesystem::create_directories(b.frames_dir);
      render::WriteImage(std::filesystem::path(b.frames_dir) / (stem + "truth.png"), truth);
      render::WriteImage(std::filesystem::path(b.frames_dir) / (stem + "predicted.png"), predicted);
      render::WriteImage(std::filesystem::path(b.frames_dir) / (stem + "delayed.png"), delayed);
    }
    ssim.push_back(render::Ssim(predicted, truth));
    ssim_delayed.push_back(render::Ssim(delayed, truth));
    const auto ht = render::HorizonAngleDeg(truth), hp = render::HorizonAngleDeg(predicted),
               hd = render::HorizonAngleDeg(delayed);
    if (ht && hp) horizon.push_back(std::abs(*hp - *ht));
    if (ht && hd) horizon_delayed.push_back(std::abs(*hd - *ht));
  }
  return {{"frames", chosen.size()},
          {"size", {b.frame_width, b.frame_height}},
          {"ssim_predicted_vs_truth", Distribution(ssim)},
          {"ssim_delayed_vs_truth", Distribution(ssim_delayed)},
          {"horizon_error_deg_predicted", Distribution(horizon)},
          {"horizon_error_deg_delayed", Distribution(horizon_delayed)},
          {"median_ssim_goal", 0.85},
          {"median_ssim_goal_met", Median(ssim) >= 0.85}};
}

}  // namespace

nlohmann::json BenchPredict(const BenchPredictOptions& b) {
  SELENE_THROW_UNLESS(b.minutes > 0 && b.minutes <= 600, "bench predict: --minutes {} must lie in (0, 600]", b.minutes);
  SELENE_THROW_UNLESS(b.round_trip_s >= 0 && b.speed_m_s > 0, "bench predict: --rtt >= 0 and --speed > 0");
  SELENE_THROW_UNLESS(b.telemetry_hz > 0 && b.command_hz > 0, "bench predict: rates must be > 0");
  SELENE_THROW_UNLESS(b.frames >= 0 && b.frames <= 10000, "bench predict: --frames {} must lie in [0, 10000]", b.frames);
  SELENE_THROW_UNLESS(b.frame_width >= 32 && b.frame_height >= 32 && b.frame_width <= 4096 && b.frame_height <= 4096,
                      "bench predict: frames of {}x{}: each side 32..4096", b.frame_width, b.frame_height);
  using Clock = std::chrono::steady_clock;
  // the terrain, shared by the rover (truth) and the operator (its copy)
  terrain::SyntheticParams sp;
  sp.size = 1025;
  sp.spacing_m = 0.5;
  sp.seed = b.seed;
  sp.fbm_rms_m = b.rough ? 0.5 : 0.0;
  sp.crater_max_diameter_m = 5;  // walls the LER climbs (deeper ones stall it: no path planner here)
  sp.crater_density_c = b.rough ? 0.03 : 0.0;
  // no rocks: the scripted operator does not steer round them, and the first
  // one taller than the LER's 0.5 m belly clearance high-centres it for good
  sp.rocks = false;
  const terrain::SyntheticTerrain t = terrain::GenerateSynthetic(sp);
  const auto dir = std::filesystem::temp_directory_path() / ("selene_bench_predict_" + std::to_string(getpid()));
  terrain::WriteCache(t.grid, terrain::CacheIndex{}, dir, 64);
  terrain::TileCache cache(dir, 256LL << 20), operator_cache(dir, 256LL << 20);
  terrain::TerrainQuery q(&cache), operator_q(&operator_cache);
  const vehicle::VehicleDescription v = vehicle::LoadVehicle(vehicle::DefaultVehicleFile());
  const terrain::SoilClass soil =
      terrain::FindSoilClass(terrain::LoadSoilClasses(vehicle::ReferenceSoilSets()), "lunar_classic");
  const vehicle::GroundFn ground = vehicle::TerrainGround(&q);
  vehicle::MultibodyRoverOptions o;
  const double x0 = 256, y0 = 206;
  o.start = {x0, y0, *q.Height(x0, y0)};
  o.collision.ground = ground;
  vehicle::MultibodyRover rover(v, o, vehicle::SoilContacts(v.wheel_count(), ground, [&soil](double, double) { return &soil; }));
  const vehicle::VelocityControllerParams cp = vehicle::ControllerParamsFor(rover);
  vehicle::VelocityControllerState cs;
  vehicle::PredictorParams pp;
  pp.controller = cp;
  pp.stance = vehicle::StanceGeometryOf(v);
  pp.cg_height_m = v.cg_height_m;
  vehicle::Predictor predictor(pp, vehicle::TerrainGround(&operator_q));
  // the link, half the round trip each way
  io::LinkParams lp;
  lp.uplink.delay_s = lp.downlink.delay_s = 0.5 * b.round_trip_s;
  lp.uplink.jitter_s = lp.downlink.jitter_s = b.jitter_s;
  lp.seed = b.seed;
  struct Cmd {
    double v, w;
  };
  io::DelayLine<Cmd> uplink(lp.uplink, lp.seed);
  io::DelayLine<vehicle::PredictorTelemetry> downlink(lp.downlink, lp.seed + 1);
  const double h = rover.step_s(), end = b.minutes * 60;
  const int64_t steps = static_cast<int64_t>(std::ceil(end / h));
  const double cmd_period = 1 / b.command_hz, tel_period = 1 / b.telemetry_hz;
  double next_cmd = 0, next_tel = 0;
  Cmd applied{0, 0};
  std::vector<Pose> truth;  // every step
  truth.reserve(static_cast<size_t>(steps) + 1);
  std::vector<Guess> guesses;
  vehicle::PredictorTelemetry last_tel;
  const auto t0 = Clock::now();
  for (int64_t k = 0; k <= steps; ++k) {
    const double now = k * h;
    const vehicle::RoverState& st = rover.state();
    truth.push_back({now, st.position.x(), st.position.y(), st.position.z(), st.yaw, st.pitch, st.roll});
    // operator side: telemetry that has come down, then a command, then the prediction
    vehicle::PredictorTelemetry tel;
    while (downlink.Receive(now, &tel)) {
      predictor.OnTelemetry(tel);
      last_tel = tel;
    }
    if (now >= next_cmd - 1e-9) {
      next_cmd += cmd_period;
      Cmd c;
      Operator(now, b.speed_m_s, &c.v, &c.w);
      uplink.Send(now, c);
      const double arrives = now + lp.uplink.delay_s + lp.uplink.processing_s;
      predictor.OnCommand(arrives, c.v, c.w);
      if (predictor.has_telemetry() && arrives <= end) {
        Guess g;
        g.t = arrives;
        g.predicted = predictor.Predict(arrives);
        g.stale = last_tel;
        guesses.push_back(g);
      }
    }
    // rover side: commands that have come up, telemetry down, one physics step
    Cmd c;
    while (uplink.Receive(now, &c)) applied = c;
    if (now >= next_tel - 1e-9) {
      next_tel += tel_period;
      const double cy = std::cos(st.yaw), sy = std::sin(st.yaw);
      downlink.Send(now, {now, st.position.x(), st.position.y(), st.position.z(), st.yaw,
                          cy * st.velocity.x() + sy * st.velocity.y(), st.angular_velocity.z()});
    }
    vehicle::VelocityControllerOutput out;
    vehicle::StepVelocityController(cp, {applied.v, applied.w}, h, &cs, &out);
    rover.Step({out.steer, out.wheel_speed, -1});
  }
  const double wall = std::chrono::duration<double>(Clock::now() - t0).count();
  Stats pos, head, pitch, roll, stale_pos, stale_head;
  auto truth_at = [&](double time) {
    const size_t i = std::min(truth.size() - 2, static_cast<size_t>(time / h));
    const Pose& a = truth[i];
    const Pose& c = truth[i + 1];
    const double u = std::clamp((time - a.t) / h, 0.0, 1.0);
    return Pose{time,
                a.x + u * (c.x - a.x),
                a.y + u * (c.y - a.y),
                a.z + u * (c.z - a.z),
                a.yaw + u * std::remainder(c.yaw - a.yaw, 2 * std::numbers::pi),
                a.pitch + u * (c.pitch - a.pitch),
                a.roll + u * (c.roll - a.roll)};
  };
  double distance = 0;
  nlohmann::json track = nlohmann::json::array();
  const size_t every = static_cast<size_t>(std::max(1.0, 30.0 / h));
  for (size_t i = 1; i < truth.size(); ++i) {
    distance += std::hypot(truth[i].x - truth[i - 1].x, truth[i].y - truth[i - 1].y);
    if (i % every == 0) track.push_back({truth[i].t, truth[i].x, truth[i].y});
  }
  for (const Guess& g : guesses) {
    if (g.t < 10) continue;  // the first seconds: no steady telemetry yet
    const Pose tr = truth_at(g.t);
    pos.v.push_back(std::hypot(g.predicted.x - tr.x, g.predicted.y - tr.y));
    head.v.push_back(std::abs(std::remainder(g.predicted.yaw - tr.yaw, 2 * std::numbers::pi)));
    pitch.v.push_back(std::abs(g.predicted.pitch - tr.pitch));
    roll.v.push_back(std::abs(g.predicted.roll - tr.roll));
    // the unpredicted view: the newest telemetry's pose taken for where the rover is
    stale_pos.v.push_back(std::hypot(g.stale.x - tr.x, g.stale.y - tr.y));
    stale_head.v.push_back(std::abs(std::remainder(g.stale.yaw - tr.yaw, 2 * std::numbers::pi)));
  }
  const nlohmann::json views = b.frames > 0 ? CompareViews(b, t.grid, v, guesses, truth_at) : nlohmann::json(nullptr);
  terrain::RemoveCacheFiles(dir);
  std::filesystem::remove_all(dir);
  const double deg = 180 / std::numbers::pi;
  return {{"vehicle", v.name},
          {"terrain", b.rough ? "rough synthetic (fBm 0.5 m RMS at 0.5 m posts, craters to 5 m, no rocks), lunar_classic soil"
                              : "flat, lunar_classic soil"},
          {"minutes", b.minutes},
          {"round_trip_s", b.round_trip_s},
          {"jitter_s", b.jitter_s},
          {"distance_m", distance},
          {"predictions", pos.v.size()},
          {"position_error_m", pos.Json()},
          {"heading_error_deg", head.Json(deg)},
          {"pitch_error_deg", pitch.Json(deg)},
          {"roll_error_deg", roll.Json(deg)},
          {"unpredicted_position_error_m", stale_pos.Json()},
          {"unpredicted_heading_error_deg", stale_head.Json(deg)},
          {"learnt_speed_gain", predictor.speed_gain()},
          {"learnt_yaw_gain", predictor.yaw_gain()},
          {"views", views},
          {"track_every_30s", track},
          {"end_state", {{"pitch_deg", rover.state().pitch * deg}, {"roll_deg", rover.state().roll * deg},
                         {"body_contact_force_N", rover.state().body_contact_force},
                         {"slope_deg", q.Slope(rover.state().position.x(), rover.state().position.y()).value_or(-1) * deg},
                         {"sinkage_m", rover.state().sinkage}, {"slip", rover.state().slip}}},
          {"wall_s", wall}};
}

}  // namespace selene::bench
