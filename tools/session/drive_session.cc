#include "session/drive_session.h"

#include "report/validation_report.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cerrno>
#include <cmath>
#include <mutex>
#include <numbers>
#include <optional>
#include <thread>

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include "report/loop_summary.h"
#include "selene/hmi/console_messages.h"
#include "selene/hmi/console_ros2.h"
#include "selene/hmi/foxglove_server.h"
#include "selene/hmi/joystick.h"
#include "selene/io/command_validation.h"
#include "selene/io/link.h"
#include "selene/vehicle/sight.h"
#include "selene/render/image_file.h"
#include "selene/render/render_thread.h"
#include "selene/render/scene.h"
#include "selene/render/time_warp.h"
#include "selene/terrain/terrain_maps.h"
#include "session/command_ramp.h"
#include "selene/runtime/check.h"
#include "selene/runtime/data_dir.h"
#include "selene/runtime/handoff.h"
#include "selene/runtime/latency_histogram.h"
#include "selene/runtime/log.h"
#include "selene/terrain/tile_cache.h"
#include "selene/vehicle/predictor.h"
#include "selene/vehicle/velocity_controller.h"

namespace selene::session {

namespace {

struct Command {
  double v = 0, w = 0;
};

struct RoverSample {
  double t_s = -1;
  vehicle::RoverState state;
  double soc = 0;
};

uint64_t Ns(double t_s) { return static_cast<uint64_t>(std::llround(std::max(0.0, t_s) * 1e9)); }

int64_t UnixNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// foxglove.CompressedImage JSON plus the wall time the frame was rendered,
// so a client can measure rendered -> shown: for the predicted view when
// it finished (it is published at once); for the delayed view when its
// snapshot was taken, the instant the image link's delay runs from (the
// rendering happens within that delay), so that shown - rendered - the
// downlink delay is what the bridge and the browser add
std::string ImageJson(uint64_t t_ns, const std::string& frame_id, const std::string& jpeg, int64_t rendered_unix_ns) {
  std::string j = hmi::CompressedImageJson(t_ns, frame_id, "jpeg", jpeg);
  j.insert(j.size() - 1, fmt::format(",\"rendered_unix_ns\":{}", rendered_unix_ns));
  return j;
}

// The rover's footprint (body box) at a pose, a closed ribbon 12 cm wide just above the ground.
render::Renderer::OverlayLine Footprint(const vehicle::VehicleDescription& v, double x, double y, double z, double yaw,
                                        Eigen::Vector3f rgb) {
  render::Renderer::OverlayLine l;
  l.rgb = rgb;
  l.width_m = 0.12;
  const double hl = 0.5 * v.body_length_m, hw = 0.5 * v.track_m + 0.5 * v.wheel_width_m;
  const double c = std::cos(yaw), s = std::sin(yaw);
  for (const auto& [a, b] : {std::pair{hl, hw}, {hl, -hw}, {-hl, -hw}, {-hl, hw}, {hl, hw}})
    l.points.emplace_back(x + c * a - s * b, y + s * a + c * b, z + 0.1);
  return l;
}

}  // namespace

struct DriveSession::Impl {
  explicit Impl(const SimClock& c) : clock(c) {}
  ~Impl() { StopDisplay(); }
  DriveOptions o;
  vehicle::MissionParams mp;
  render::RenderParams rp;
  SimClock clock;
  io::LinkParams lp;
  vehicle::VehicleDescription vehicle;
  // operator input
  std::unique_ptr<hmi::FoxgloveServer> server;
  std::mutex console_mutex;
  Command console_cmd;
  std::chrono::steady_clock::time_point console_at{};
  bool console_seen = false;  // a console Twist has come
  bool console_fresh = false;           // a Twist not yet on the uplink
  LatencyHistogram input_to_uplink;     // console Twist received -> sent up the link (wall)
  int64_t console_twists = 0, console_rejected = 0;
  std::unique_ptr<hmi::JoystickDevice> joystick;
  hmi::TeleopParams teleop;
  // the uplink (operator -> rover): the main thread sends, the sim thread receives
  std::mutex uplink_mutex;
  std::unique_ptr<io::DelayLine<Command>> uplink;
  Command rover_cmd;
  double rover_cmd_arrived = -1;  // none yet
  // rover state for the operator's side
  TryLockBox<RoverSample> sample_box;
  int64_t sample_every = 1;
  // the downlink (rover -> operator), main thread only
  std::unique_ptr<io::DelayLine<RoverSample>> downlink;
  double last_sample_sent = -1;
  std::optional<RoverSample> last_telemetry;
  // images: the real view's frames go through the image link
  std::mutex image_mutex;
  std::unique_ptr<io::ImageLink> image_link;
  int64_t images_rendered = 0;
  // prediction
  render::SceneTerrain op_terrain;
  std::unique_ptr<vehicle::Predictor> predictor;
  double next_command = 0, next_predicted_view = 0, next_link_status = 0, next_power = 0;
  int64_t commands_sent = 0, predictions = 0;
  // views
  std::unique_ptr<render::RenderThread> real_view, predicted_view;
  std::atomic<int64_t> predicted_frames{0};
  // the predicted view's display (render.predicted_display_hz > 0): the
  // newest full render with its depth and camera (the render thread's sink)
  // and the newest predicted pose (Service); a thread warps the one to the
  // other at the display rate (render/time_warp.h) and publishes the frames
  struct WarpSource {
    render::Frame frame;
    render::Camera camera;
    std::vector<std::string> caption;
    double t_s = 0;
  };
  struct DisplayPose {
    double t_s = 0;  // the arrival time it is predicted for
    vehicle::PredictedPose pose;
  };
  std::mutex display_mutex;
  std::shared_ptr<const WarpSource> warp_source;
  std::optional<DisplayPose> display_pose;
  double next_display_pose = 0;
  std::atomic<bool> display_stop{false};
  std::thread display_thread;
  std::atomic<int64_t> warped_frames{0};
  std::chrono::steady_clock::time_point display_first{}, display_last{};
  std::string display_error;  // display_mutex
  int64_t real_period_ticks = 1;
  // the operator's commands through the console rules, and line of sight
  io::ValidationRules console_rules;
  std::unique_ptr<io::CommandValidator> validator;
  uint64_t violations_published = 0;
  // the operator's input shaped within the console rules before it goes up
  CommandRampState ramp;
  double last_command_sent = -1;  // operator time (-1: none, or the input went stale)
  int64_t uplink_silences = 0;    // times the input went stale and the uplink fell silent
  double predictor_last_apply = 0;  // the newest command's time of effect told to the predictor
  // the rover's stop after the uplink falls silent: when it fell silent
  // (operator time, main thread; -1: sending), and how long the rover took
  // to come to rest after that (sim thread)
  std::atomic<double> silent_since{-1};
  double stop_measured_for = -1, stop_after_silence_s = -1;
  double next_los = 0;
  int64_t los_samples = 0, los_visible = 0;
  std::optional<bool> los_now;  // the newest line-of-sight answer
  // channels
  uint32_t ch_los = 0, ch_validation = 0, ch_map = 0;
  // the plan view for the console's map panel, sent every few seconds
  std::string map_json;
  double next_map = 0;
  uint32_t ch_odom = 0, ch_odom_pred = 0, ch_power = 0, ch_link = 0;
  // Foxglove's standard topics (the images, transforms, poses and the 3D
  // scene), each as a JSON channel and its ROS 2 (CDR) twin; a message is
  // encoded only for a channel someone subscribes to
  struct Twin {
    uint32_t json = 0, cdr = 0;
  };
  Twin ch_delayed, ch_predicted, ch_tf, ch_pose, ch_pose_pred, ch_scene;
  Twin TwinOf(const std::string& topic) const { return {server->channel(topic), server->channel(hmi::Ros2Topic(topic))}; }
  template <class Json, class Cdr>
  void PublishTwin(const Twin& c, uint64_t t_ns, Json json, Cdr cdr) {
    if (server->has_subscribers(c.json)) server->Publish(c.json, t_ns, json());
    if (server->has_subscribers(c.cdr)) server->Publish(c.cdr, t_ns, cdr());
  }
  void PublishTransforms(uint64_t t_ns, const std::vector<hmi::FrameTransformMessage>& tf) {
    PublishTwin(ch_tf, t_ns, [&] { return hmi::FrameTransformsJson(tf); }, [&] { return hmi::FrameTransformsCdr(tf); });
  }
  void PublishPose(const Twin& c, const hmi::OdometryMessage& om) {
    const hmi::Quaternion q = hmi::QuaternionFromYawPitchRoll(om.yaw, om.pitch, om.roll);
    PublishTwin(c, om.t_ns, [&] { return hmi::PoseInFrameJson(om.t_ns, "odom", om.x, om.y, om.z, q); },
                [&] { return hmi::PoseInFrameCdr(om.t_ns, "odom", om.x, om.y, om.z, q); });
  }
  void PublishScene(uint64_t t_ns, const std::vector<hmi::SceneEntityMessage>& entities) {
    PublishTwin(ch_scene, t_ns, [&] { return hmi::SceneUpdateJson(t_ns, entities); },
                [&] { return hmi::SceneUpdateCdr(t_ns, entities); });
  }
  void PublishImage(const Twin& c, uint64_t t_ns, const std::string& frame_id, const std::string& jpeg,
                    int64_t rendered_unix_ns) {
    PublishTwin(c, t_ns, [&] { return ImageJson(t_ns, frame_id, jpeg, rendered_unix_ns); },
                [&] { return hmi::CompressedImageCdr(t_ns, frame_id, "jpeg", jpeg); });
  }
  double next_scene = 0;

  // The transforms of a rover pose (parent odom) and of its mast camera's
  // optical frame below it (x right, y down, z forward: REP-103), which the
  // images' frame_id names.
  std::vector<hmi::FrameTransformMessage> PoseTransforms(uint64_t t_ns, const std::string& base,
                                                         const std::string& camera, double x, double y, double z,
                                                         double yaw, double pitch, double roll) const {
    const hmi::Quaternion head = hmi::QuaternionFromYawPitchRoll(rp.mast.pan_rad, -rp.mast.tilt_rad, 0);
    const hmi::Quaternion optical{-0.5, 0.5, -0.5, 0.5};
    const auto mul = [](const hmi::Quaternion& a, const hmi::Quaternion& b) {
      return hmi::Quaternion{a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y, a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x,
                             a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w, a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z};
    };
    return {{t_ns, "odom", base, x, y, z, hmi::QuaternionFromYawPitchRoll(yaw, pitch, roll)},
            {t_ns, base, camera, rp.mast.head_body.x(), rp.mast.head_body.y(), rp.mast.head_body.z(), mul(head, optical)}};
  }

  // The 3D scene around a point: the operator's terrain as a triangle mesh
  // (48 m square, 1.5 m cells, shaded by height), the base's habitat, and
  // the rover's body box riding on base_link.
  std::vector<hmi::SceneEntityMessage> Scene(double cx, double cy) const {
    std::vector<hmi::SceneEntityMessage> out;
    if (op_terrain.query) {
      constexpr int kCells = 32;
      constexpr double kCell = 1.5;
      hmi::SceneEntityMessage t;
      t.id = "terrain";
      hmi::SceneEntityMessage::Triangles mesh;
      mesh.color = {0.62, 0.60, 0.57, 1.0};  // regolith grey
      const double x0 = cx - 0.5 * kCells * kCell, y0 = cy - 0.5 * kCells * kCell;
      const auto h = [&](double x, double y) -> std::optional<double> { return op_terrain.query->Height(x, y); };
      for (int j = 0; j < kCells; ++j) {
        for (int i = 0; i < kCells; ++i) {
          const double xa = x0 + i * kCell, ya = y0 + j * kCell, xb = xa + kCell, yb = ya + kCell;
          const auto a = h(xa, ya), b = h(xb, ya), c = h(xb, yb), d = h(xa, yb);
          if (!a || !b || !c || !d) continue;  // missing data stays a hole
          mesh.points.insert(mesh.points.end(), {{xa, ya, *a}, {xb, ya, *b}, {xb, yb, *c}});
          mesh.points.insert(mesh.points.end(), {{xa, ya, *a}, {xb, yb, *c}, {xa, yb, *d}});
        }
      }
      t.triangles.push_back(std::move(mesh));
      out.push_back(std::move(t));
    }
    if (mp.comms) {
      hmi::SceneEntityMessage b;
      b.id = "base";
      const double z = op_terrain.query ? op_terrain.query->Height(mp.base_x, mp.base_y).value_or(0.0) : 0.0;
      const double r = render::Renderer::kHabitatRadiusM;
      b.cubes.push_back({{mp.base_x, mp.base_y, z + 1.5}, 0, 2 * r, 2 * r, 3.0, {0.9, 0.9, 0.85, 1.0}});
      b.lines.push_back({{{mp.base_x, mp.base_y, z}, {mp.base_x, mp.base_y, z + mp.base_antenna_height_m}}, 0.1,
                         {0.8, 0.8, 0.8, 1.0}});
      out.push_back(std::move(b));
    }
    hmi::SceneEntityMessage rover;
    rover.id = "rover";
    rover.frame_id = "base_link";
    rover.cubes.push_back({{0, 0, 0}, 0, vehicle.body_length_m, vehicle.body_width_m, vehicle.body_height_m,
                           {0.85, 0.75, 0.3, 1.0}});
    out.push_back(std::move(rover));
    return out;
  }

  // The predicted view's display thread: each 1 / predicted_display_hz, the
  // newest full render warped to the newest predicted pose, captioned and
  // published. 5 nice levels below the thread that starts it: below the
  // sim loop, above the renderers (10 below), so the operator's view keeps
  // its rate while the full renders behind it slow down.
  void DisplayLoop() {
    using Clock = std::chrono::steady_clock;
    const auto tid = static_cast<id_t>(syscall(SYS_gettid));
    errno = 0;
    const int nice_base = getpriority(PRIO_PROCESS, tid);
    if (errno == 0) setpriority(PRIO_PROCESS, tid, std::min(nice_base + 5, 19));
    render::TimeWarp warp;
    render::Frame out;
    const auto period = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / rp.predicted_display_hz));
    auto next = Clock::now();
    while (!display_stop.load()) {
      std::this_thread::sleep_until(next);
      next += period;
      std::shared_ptr<const WarpSource> src;
      std::optional<DisplayPose> pose;
      {
        std::lock_guard<std::mutex> lock(display_mutex);
        src = warp_source;
        pose = display_pose;
      }
      if (src) {
        render::Camera cam = src->camera;
        double t = src->t_s;
        if (pose) {
          vehicle::RoverState st;
          st.position = Eigen::Vector3d(pose->pose.x, pose->pose.y, pose->pose.z);
          st.yaw = pose->pose.yaw;
          st.pitch = pose->pose.pitch;
          st.roll = pose->pose.roll;
          cam = render::ScenarioCamera(rp, st);
          t = pose->t_s;
        }
        try {
          warp.Warp(src->frame, src->camera, cam, &out);
        } catch (const std::exception& e) {
          std::lock_guard<std::mutex> lock(display_mutex);
          display_error = e.what();
          return;
        }
        PublishImage(ch_predicted, Ns(t), "mast_predicted", render::EncodeCaptionedJpeg(out, src->caption, 80), UnixNs());
        ++predicted_frames;
        const auto done = Clock::now();
        if (warped_frames++ == 0) display_first = done;
        display_last = done;
      }
      const auto now = Clock::now();
      if (next < now) next = now;  // behind: the next frame at once, never a burst
    }
  }
  void StopDisplay() {
    display_stop.store(true);
    if (display_thread.joinable()) display_thread.join();
  }

  render::Illumination Light(double t_s) const {
    return render::SkyIllumination(clock.TaiNs(0) + Ns(t_s), mp.site_lat_deg, mp.site_lon_deg, mp.site_height_m);
  }
  // The operator's terrain as a shaded-relief image (at most 512 posts a
  // side, lit from where the Sun stands at the start, or from the north-west
  // at 30 deg at night), JPEG, with where its pixels lie; empty on flat ground.
  std::string PlanViewJson() {
    if (!op_terrain.query) return {};
    const terrain::CacheIndex& index = op_terrain.tiles->index();
    const int level = terrain::LevelForSide(index, 512);
    const render::Illumination sky = Light(0);
    double az = 315, el = 30;
    if (sky.sun_dir.z() > 0.02) {
      az = std::atan2(sky.sun_dir.x(), sky.sun_dir.y()) * 180 / M_PI;
      el = std::asin(std::clamp(sky.sun_dir.z(), -1.0, 1.0)) * 180 / M_PI;
    }
    const terrain::RgbImage img = terrain::ShadedRelief(op_terrain.query.get(), level, az < 0 ? az + 360 : az, el);
    const terrain::GridGeometry& g = index.levels[level].geometry;
    nlohmann::json j = nlohmann::json::parse(
        hmi::CompressedImageJson(0, "map", "jpeg", render::EncodeJpeg(img.width, img.height, img.rgb, 80)));
    // the image's west and south edges and its pixel size (ShadedRelief may
    // draw a post as several pixels); row 0 is the north edge
    const double px = g.spacing_x * g.width / img.width;
    j["origin_x_m"] = g.origin_x - 0.5 * g.spacing_x;
    j["origin_y_m"] = g.origin_y - 0.5 * g.spacing_y;
    j["spacing_m"] = px;
    j["width"] = img.width;
    j["height"] = img.height;
    if (mp.comms) j["base"] = {{"x", mp.base_x}, {"y", mp.base_y}, {"z", 0.0}};
    return j.dump();
  }
  // a render thread's set-up, with the terrain cache it owns
  void Setup(render::Renderer* r, render::SceneTerrain* terrain) {
    *terrain = render::OpenSceneTerrain(mp);
    const render::RenderScene scene = render::LoadRenderScene(
        mp, rp, terrain->query.get(), mp.traverse_params.start_x, mp.traverse_params.start_y, clock.TaiNs(0));
    render::ApplyRenderScene(scene, rp, r);
  }
  // the link's counters, each under its own lock: commands on the uplink, images dropped on the downlink
  struct LinkCounts {
    size_t commands_in_flight = 0;
    int64_t images_dropped = 0;
  };
  LinkCounts Counts() {
    LinkCounts c;
    {
      std::lock_guard<std::mutex> lock(uplink_mutex);
      c.commands_in_flight = uplink->in_flight();
    }
    std::lock_guard<std::mutex> lock(image_mutex);
    c.images_dropped = image_link->dropped();
    return c;
  }
  render::RenderThread::Setup SetupFn() {
    return [this, terrain = std::make_shared<render::SceneTerrain>()](render::Renderer* r) {
      Setup(r, terrain.get());
    };
  }
};

DriveSession::DriveSession(const Config& config, const vehicle::MissionParams& mp, const render::RenderParams& rp,
                           const SimClock& clock, const DriveOptions& o)
    : impl_(std::make_unique<Impl>(clock)) {
  Impl& m = *impl_;
  m.o = o;
  m.mp = mp;
  m.rp = rp;
  m.lp = io::LinkParamsFromConfig(config);
  m.vehicle = vehicle::LoadVehicle(mp.rover_vehicle_file);
  m.rp.mast.head_body = render::MastHeadFor(m.vehicle);
  m.uplink = std::make_unique<io::DelayLine<Command>>(m.lp.uplink, m.lp.seed);
  m.downlink = std::make_unique<io::DelayLine<RoverSample>>(m.lp.downlink, m.lp.seed + 1);
  m.image_link = std::make_unique<io::ImageLink>(m.lp, [](io::LinkImage* im, size_t fits) {
    // re-encode smaller: the same frame at lower JPEG quality until it fits
    return render::ShrinkJpeg(&im->data, fits);
  });
  m.sample_every = std::max<int64_t>(1, clock.TicksIn(0.05));  // telemetry at 20 Hz
  m.real_period_ticks = std::max<int64_t>(1, clock.TicksIn(1.0 / rp.rate_hz));
  // the operator's copy of the terrain and the predictor
  m.op_terrain = render::OpenSceneTerrain(mp);
  vehicle::PredictorParams pp;
  {
    // the controller the rover runs, from its vehicle file (as ControllerParamsFor)
    vehicle::VelocityControllerParams& c = pp.controller;
    pp.stance = vehicle::StanceGeometryOf(m.vehicle);  // the wheel layout, for the controller and the stance
    c.wheel_x = pp.stance.wheel_x;
    c.wheel_y = pp.stance.wheel_y;
    c.wheel_radius = m.vehicle.wheel_radius_m;
    c.max_steer = m.vehicle.max_steer_rad;
    c.max_steer_rate = m.vehicle.max_steer_rate_rad_s;
    c.max_speed = m.vehicle.max_speed_m_s;
    c.max_yaw_rate = m.vehicle.max_yaw_rate_rad_s;
    c.max_accel = m.vehicle.max_accel_m_s2;
    c.max_jerk = m.vehicle.max_jerk_m_s3;
  }
  pp.cg_height_m = m.vehicle.cg_height_m;  // predicted z is the centre of mass's, as the telemetry's
  m.predictor = std::make_unique<vehicle::Predictor>(
      pp, m.op_terrain.query ? vehicle::TerrainGround(m.op_terrain.query.get()) : vehicle::GroundFn());
  // operator input
  m.teleop = hmi::LoadTeleop(o.teleop_file.empty() ? hmi::DefaultTeleopFile() : o.teleop_file);
  if (!o.joystick.empty()) m.joystick = std::make_unique<hmi::JoystickDevice>(o.joystick);
  hmi::ServerOptions so;
  so.bind_address = o.bind_address;
  so.port = o.port;
  so.token = o.token;
  so.web_root = DataFile("hmi_bridge/web");
  so.name = "selene drive";
  m.server = std::make_unique<hmi::FoxgloveServer>(so, hmi::ConsoleChannels(), [&m](const hmi::ClientMessage& c) {
    if (c.topic != "/cmd_vel") return;
    Command cmd;
    try {
      hmi::ParseTwistJson(c.payload, &cmd.v, &cmd.w);
    } catch (const Error&) {
      std::lock_guard<std::mutex> lock(m.console_mutex);
      ++m.console_rejected;
      throw;  // reported to that client
    }
    std::lock_guard<std::mutex> lock(m.console_mutex);
    m.console_cmd = cmd;
    m.console_at = std::chrono::steady_clock::now();
    m.console_seen = true;
    m.console_fresh = true;
    ++m.console_twists;
  });
  m.ch_delayed = m.TwinOf("/camera/delayed");
  m.ch_predicted = m.TwinOf("/camera/predicted");
  m.ch_odom = m.server->channel("/odom");
  m.ch_odom_pred = m.server->channel("/odom/predicted");
  m.ch_power = m.server->channel("/power");
  m.ch_link = m.server->channel("/link");
  m.ch_los = m.server->channel("/los");
  m.ch_validation = m.server->channel("/validation");
  m.ch_map = m.server->channel("/map");
  m.ch_tf = m.TwinOf("/tf");
  m.ch_pose = m.TwinOf("/pose");
  m.ch_pose_pred = m.TwinOf("/pose/predicted");
  m.ch_scene = m.TwinOf("/scene");
  m.map_json = m.PlanViewJson();
  m.console_rules = io::LoadValidationRules(DataFile("hmi_bridge/config/console_rules.yaml"));
  m.validator = std::make_unique<io::CommandValidator>(m.console_rules);
  // the two views, each on its own render thread
  auto camera = [&m](const render::RenderSnapshot& s) { return render::ScenarioCamera(m.rp, s.state); };
  m.real_view = std::make_unique<render::RenderThread>(
      rp.renderer, rp.rate_hz, m.SetupFn(), camera,
      [&m](const render::RenderSnapshot& s, const render::Frame& f) {
        io::LinkImage im;
        // when it was rendered, as the image link counts: at its snapshot
        // (the frame's own tick is in sent_s), however long the render took
        im.id = s.taken_wall_ns;
        im.data = render::EncodeJpeg(f, 80);
        std::lock_guard<std::mutex> lock(m.image_mutex);
        ++m.images_rendered;
        m.image_link->Send(s.sim_time_s, std::move(im));
      });
  // the predicted view: each full render published, or with a display
  // rate handed (with its depth) to the display thread that time-warps it
  const bool warp = rp.predicted_display_hz > 0;
  render::FrameRequest predicted_request;
  predicted_request.depth = warp;
  m.predicted_view = std::make_unique<render::RenderThread>(
      rp.renderer, rp.rate_hz, m.SetupFn(), camera,
      [&m, warp](const render::RenderSnapshot& s, const render::Frame& f) {
        if (warp) {
          auto src = std::make_shared<Impl::WarpSource>();
          src->frame = f;
          src->camera = render::ScenarioCamera(m.rp, s.state);
          src->caption = s.caption;
          src->t_s = s.sim_time_s;
          std::lock_guard<std::mutex> lock(m.display_mutex);
          m.warp_source = std::move(src);
          return;
        }
        const std::string jpeg = render::EncodeCaptionedJpeg(f, s.caption, 80);
        m.PublishImage(m.ch_predicted, Ns(s.sim_time_s), "mast_predicted", jpeg, UnixNs());
        ++m.predicted_frames;
      },
      nullptr, predicted_request);
  if (warp) m.display_thread = std::thread([&m] { m.DisplayLoop(); });
  log::Info("drive: console at http://{}:{}/ (Foxglove: {}), link {:.2f} s up, {:.2f} s down", o.bind_address,
            m.server->port(), m.server->url(), m.lp.uplink.delay_s + m.lp.uplink.processing_s,
            m.lp.downlink.delay_s + m.lp.downlink.processing_s);
}

DriveSession::~DriveSession() = default;

std::string DriveSession::console_url() const {
  return fmt::format("http://{}:{}/", impl_->o.bind_address, impl_->server->port());
}

SourceCommand DriveSession::RoverCommand(double t_s) {
  Impl& m = *impl_;
  std::unique_lock<std::mutex> lock(m.uplink_mutex, std::try_to_lock);
  if (lock.owns_lock()) {
    Command c;
    double at = 0;
    while (m.uplink->Receive(t_s, &c, &at)) {
      m.rover_cmd = c;
      m.rover_cmd_arrived = at;
    }
  }
  // the run's watchdog (ConsoleSource: 1 s) stops the rover when the link goes quiet
  SourceCommand out;
  out.now_s = t_s;
  out.arrival_s = m.rover_cmd_arrived;
  out.cmd = {m.rover_cmd.v, m.rover_cmd.w};
  return out;
}

void DriveSession::OnTick(int64_t tick, const vehicle::RoverState* state, double soc) {
  Impl& m = *impl_;
  if (state == nullptr) return;
  const double t = m.clock.ElapsedS(tick + 1);
  if (tick % m.sample_every == 0) m.sample_box.TrySet({t, *state, soc});
  if (const double silent = m.silent_since.load(std::memory_order_relaxed);
      silent >= 0 && silent != m.stop_measured_for && t > silent && state->velocity.head<2>().norm() < 0.02) {
    m.stop_after_silence_s = t - silent;  // at rest (2 cm/s)
    m.stop_measured_for = silent;
  }
  if (tick % m.real_period_ticks == 0) {
    render::RenderSnapshot s;
    s.taken_wall_ns = UnixNs();
    s.tick = tick;
    s.sim_time_s = t;
    s.state = *state;
    s.light = m.Light(t);
    m.real_view->Publish(s);
  }
}

void DriveSession::Service() {
  Impl& m = *impl_;
  RoverSample sample;
  uint64_t version = 0;
  sample = m.sample_box.Get(&version);
  if (sample.t_s < 0) return;
  const double now = sample.t_s;  // operator time: the simulation's clock (real time)
  // rover -> downlink
  if (sample.t_s > m.last_sample_sent) {
    m.downlink->Send(sample.t_s, sample);
    m.last_sample_sent = sample.t_s;
  }
  RoverSample tel;
  while (m.downlink->Receive(now, &tel)) {
    const vehicle::RoverState& st = tel.state;
    const double c = std::cos(st.yaw), s = std::sin(st.yaw);
    vehicle::PredictorTelemetry pt{tel.t_s, st.position.x(), st.position.y(), st.position.z(), st.yaw,
                                   c * st.velocity.x() + s * st.velocity.y(), st.angular_velocity.z()};
    m.predictor->OnTelemetry(pt);
    hmi::OdometryMessage om{Ns(tel.t_s), st.position.x(), st.position.y(), st.position.z(), st.yaw, st.pitch,
                            st.roll, pt.v, pt.w};
    m.server->Publish(m.ch_odom, om.t_ns, hmi::OdometryJson(om));
    m.PublishTransforms(om.t_ns,
                        m.PoseTransforms(om.t_ns, "base_link", "mast", om.x, om.y, om.z, om.yaw, om.pitch, om.roll));
    m.PublishPose(m.ch_pose, om);
    m.last_telemetry = tel;
  }
  // images that have come down
  {
    std::lock_guard<std::mutex> lock(m.image_mutex);
    io::LinkImage im;
    double at = 0;
    while (m.image_link->Receive(now, &im, &at))
      m.PublishImage(m.ch_delayed, Ns(im.sent_s), "mast", im.data, im.id);
  }
  // the operator's command at 10 Hz: joystick first, else the console's
  // newest Twist while it is under half a second old. With neither (the
  // page closed, its link cut, the stick released from its deadman) the
  // uplink falls silent: the rover's watchdog stops it a second after the
  // last command arrives. What is sent is ramped within the console rules
  // (command_ramp.h), so ordinary driving breaks none of them.
  if (now >= m.next_command) {
    m.next_command = now + 0.1;
    Command target;
    bool have_input = false;
    if (m.joystick) {
      m.joystick->Poll();
      const hmi::TeleopCommand tc = hmi::Teleop(m.teleop, m.joystick->state());
      if (tc.enabled) {
        target = {tc.v, tc.w};
        have_input = true;
      }
    }
    if (!have_input) {
      std::lock_guard<std::mutex> lock(m.console_mutex);
      const auto age = std::chrono::steady_clock::now() - m.console_at;
      if (m.console_seen && age < std::chrono::milliseconds(500)) {
        target = m.console_cmd;
        have_input = true;
      }
      if (m.console_fresh) {
        m.input_to_uplink.Record(std::chrono::duration_cast<std::chrono::nanoseconds>(age).count());
        m.console_fresh = false;
      }
    }
    if (!have_input) {
      // silent: the rover's watchdog stops it a second after the last
      // command arrives (the predictor knows), and the ramp starts again
      // from rest
      if (m.last_command_sent >= 0) {
        ++m.uplink_silences;
        m.silent_since.store(now);
        m.predictor_last_apply = m.last_command_sent + m.lp.uplink.delay_s + m.lp.uplink.processing_s + 1.0;
        m.predictor->OnCommand(m.predictor_last_apply, 0, 0);
      }
      m.last_command_sent = -1;
      m.ramp = {};
    } else {
      const double dt = m.last_command_sent >= 0 ? now - m.last_command_sent : 0.1;
      m.last_command_sent = now;
      m.silent_since.store(-1);
      const vehicle::VelocityCommand shaped =
          StepCommandRamp(m.console_rules, std::max(dt, 1e-3), {target.v, target.w}, &m.ramp);
      const Command cmd{shaped.v, shaped.w};
      {
        std::lock_guard<std::mutex> lock(m.uplink_mutex);
        m.uplink->Send(now, cmd);
      }
      ++m.commands_sent;
      m.validator->OnVelocityCommand(cmd.v, cmd.w, now, now, 1);
      if (m.validator->total() > m.violations_published) {
        const auto& kept = m.validator->violations();
        const io::Violation* last = kept.empty() ? nullptr : &kept.back();
        const nlohmann::json j = {{"timestamp", {{"sec", Ns(now) / 1000000000ULL}, {"nsec", Ns(now) % 1000000000ULL}}},
                                  {"rule", io::RuleName(m.validator->last_rule())},
                                  {"detail", last ? last->detail : std::string()},
                                  {"total", m.validator->total()}};
        m.server->Publish(m.ch_validation, Ns(now), j.dump());
        m.violations_published = m.validator->total();
      }
      // (after a short silence the stop it predicted may lie ahead still)
      m.predictor_last_apply = std::max(m.predictor_last_apply, now + m.lp.uplink.delay_s + m.lp.uplink.processing_s);
      m.predictor->OnCommand(m.predictor_last_apply, cmd.v, cmd.w);
    }
  }
  // the prediction: where the rover is when the command sent now arrives
  if (m.predictor->has_telemetry() && now >= m.next_predicted_view) {
    m.next_predicted_view = now + 1.0 / m.rp.rate_hz;
    const double arrive = now + m.lp.uplink.delay_s + m.lp.uplink.processing_s;
    std::vector<vehicle::PredictedPose> path;
    m.predictor->Predict(arrive + 15.0, &path, 0.25);  // and 15 s beyond, with the commands held
    vehicle::PredictedPose at_arrival = path.front();
    render::Renderer::OverlayLine line;
    line.rgb = Eigen::Vector3f(1.0f, 0.85f, 0.0f);
    line.width_m = 0.3;  // the predicted path: a ribbon as wide as a tyre track
    for (const auto& q : path) {
      if (q.t_s <= arrive + 1e-9) at_arrival = q;
      if (q.t_s >= arrive - 1e-9) line.points.emplace_back(q.x, q.y, q.z - m.vehicle.cg_height_m + 0.1);
    }
    ++m.predictions;
    hmi::OdometryMessage om{Ns(arrive), at_arrival.x, at_arrival.y, at_arrival.z, at_arrival.yaw, at_arrival.pitch,
                            at_arrival.roll, at_arrival.v, at_arrival.w};
    m.server->Publish(m.ch_odom_pred, om.t_ns, hmi::OdometryJson(om));
    m.PublishTransforms(om.t_ns, m.PoseTransforms(om.t_ns, "base_link_predicted", "mast_predicted", om.x, om.y, om.z,
                                                  om.yaw, om.pitch, om.roll));
    m.PublishPose(m.ch_pose_pred, om);
    {
      // the predicted path in the 3D scene, as on the predicted view
      hmi::SceneEntityMessage e;
      e.id = "predicted_path";
      hmi::SceneEntityMessage::Line l;
      l.thickness_m = 0.3;
      l.color = {1.0, 0.85, 0.0, 1.0};
      for (const auto& q : line.points) l.points.push_back({q.x(), q.y(), q.z()});
      if (l.points.size() >= 2) e.lines.push_back(std::move(l));
      m.PublishScene(om.t_ns, {e});
    }
    render::RenderSnapshot s;
    s.tick = static_cast<int64_t>(m.predictions);
    s.sim_time_s = arrive;
    s.state.position = Eigen::Vector3d(at_arrival.x, at_arrival.y, at_arrival.z);
    s.state.yaw = at_arrival.yaw;
    s.state.pitch = at_arrival.pitch;
    s.state.roll = at_arrival.roll;
    s.light = m.Light(arrive);
    const double ground = at_arrival.z - m.vehicle.cg_height_m;
    if (line.points.size() >= 2) s.overlays.push_back(line);
    s.overlays.push_back(Footprint(m.vehicle, at_arrival.x, at_arrival.y, ground, at_arrival.yaw, {0.2f, 0.9f, 1.0f}));
    if (m.last_telemetry) {
      const auto& g = m.last_telemetry->state;
      s.overlays.push_back(Footprint(m.vehicle, g.position.x(), g.position.y(), g.position.z() - m.vehicle.cg_height_m,
                                     g.yaw, {1.0f, 0.3f, 0.3f}));  // the ghost: the last known pose
    }
    if (m.mp.comms && m.los_now) {
      // the line of sight to the base from the predicted pose, green or red
      const double base = m.op_terrain.query ? m.op_terrain.query->Height(m.mp.base_x, m.mp.base_y).value_or(0.0) : 0.0;
      s.overlays.push_back({{Eigen::Vector3d(at_arrival.x, at_arrival.y, ground + m.mp.rover_antenna_height_m),
                             Eigen::Vector3d(m.mp.base_x, m.mp.base_y, base + m.mp.base_antenna_height_m)},
                            *m.los_now ? Eigen::Vector3f(0, 1, 0) : Eigen::Vector3f(1, 0, 0)});
    }
    // the caption: what the operator is looking at, how old its basis is, the link
    {
      const Impl::LinkCounts link = m.Counts();
      const double age = m.last_telemetry ? now - m.last_telemetry->t_s : -1.0;
      s.caption.push_back(fmt::format("PREDICTED  +{:.2f} s ahead of telemetry", arrive - (m.last_telemetry ? m.last_telemetry->t_s : now)));
      s.caption.push_back(fmt::format("link  up {:.2f} s  down {:.2f} s  telemetry age {:.2f} s",
                                      m.lp.uplink.delay_s + m.lp.uplink.processing_s,
                                      m.lp.downlink.delay_s + m.lp.downlink.processing_s, age));
      s.caption.push_back(fmt::format("commands in flight {}  images dropped {}{}", link.commands_in_flight,
                                      link.images_dropped,
                                      m.los_now ? (*m.los_now ? "  LOS base: visible" : "  LOS base: BLOCKED") : ""));
    }
    m.predicted_view->Publish(s);
  }
  // the pose the predicted view's display warps to, at its rate: where the
  // rover is when a command sent now arrives
  if (m.rp.predicted_display_hz > 0 && m.predictor->has_telemetry() && now >= m.next_display_pose) {
    m.next_display_pose = now + 1.0 / m.rp.predicted_display_hz;
    const double arrive = now + m.lp.uplink.delay_s + m.lp.uplink.processing_s;
    const Impl::DisplayPose p{arrive, m.predictor->Predict(arrive)};
    std::lock_guard<std::mutex> lock(m.display_mutex);
    m.display_pose = p;
  }
  if (now >= m.next_scene) {
    // the terrain around the last known pose, the base and the rover's body,
    // again every 5 s (a client that connects later has them within 5 s)
    m.next_scene = now + 5.0;
    const Eigen::Vector3d at = m.last_telemetry ? m.last_telemetry->state.position
                                                : Eigen::Vector3d(m.mp.traverse_params.start_x, m.mp.traverse_params.start_y, 0);
    m.PublishScene(Ns(now), m.Scene(at.x(), at.y()));
  }
  if (!m.map_json.empty() && now >= m.next_map) {
    m.next_map = now + 5.0;  // a console that connects later has it within 5 s
    m.server->Publish(m.ch_map, Ns(now), m.map_json);
  }
  if (now >= m.next_link_status) {
    m.next_link_status = now + 0.5;
    const Impl::LinkCounts link = m.Counts();
    // the clock and the sky the operator drives under (the sky at the site)
    const render::Illumination sky = m.Light(now);
    const auto elevation_deg = [](const Eigen::Vector3d& d) {
      return std::asin(std::clamp(d.normalized().z(), -1.0, 1.0)) * 180 / M_PI;
    };
    const nlohmann::json j = {{"timestamp", {{"sec", Ns(now) / 1000000000ULL}, {"nsec", Ns(now) % 1000000000ULL}}},
                              {"sim_time_s", now},
                              {"utc", FormatUtcIso8601(m.clock.TaiNs(0) + Ns(now))},
                              {"sun_elevation_deg", elevation_deg(sky.sun_dir)},
                              {"earth_elevation_deg", elevation_deg(sky.earth_dir)},
                              {"uplink_delay_s", m.lp.uplink.delay_s + m.lp.uplink.processing_s},
                              {"downlink_delay_s", m.lp.downlink.delay_s + m.lp.downlink.processing_s},
                              {"telemetry_age_s", m.last_telemetry ? now - m.last_telemetry->t_s : -1.0},
                              {"commands_in_flight", link.commands_in_flight},
                              {"images_dropped", link.images_dropped}};
    m.server->Publish(m.ch_link, Ns(now), j.dump());
  }
  if (m.mp.comms && m.last_telemetry && now >= m.next_los) {
    // line of sight to the base from the last known pose, on the operator's terrain
    m.next_los = now + 1.0;
    const Eigen::Vector3d& p = m.last_telemetry->state.position;
    const double ground = m.op_terrain.query ? m.op_terrain.query->Height(p.x(), p.y()).value_or(p.z()) : p.z() - m.vehicle.cg_height_m;
    const double base = m.op_terrain.query ? m.op_terrain.query->Height(m.mp.base_x, m.mp.base_y).value_or(0.0) : 0.0;
    const bool visible = !m.op_terrain.query || vehicle::AntennaLineOfSight(m.op_terrain.query.get(),
                                                                    {p.x(), p.y(), ground + m.mp.rover_antenna_height_m},
                                                                    {m.mp.base_x, m.mp.base_y, base + m.mp.base_antenna_height_m},
                                                                    m.mp.comms_clearance_m) == terrain::Visibility::kVisible;
    ++m.los_samples;
    m.los_visible += visible;
    m.los_now = visible;
    const nlohmann::json j = {{"timestamp", {{"sec", Ns(now) / 1000000000ULL}, {"nsec", Ns(now) % 1000000000ULL}}},
                              {"visible_terrain_ray", visible}};
    m.server->Publish(m.ch_los, Ns(now), j.dump());
  }
  if (now >= m.next_power && m.last_telemetry) {
    m.next_power = now + 1.0;
    const nlohmann::json j = {{"timestamp", {{"sec", Ns(now) / 1000000000ULL}, {"nsec", Ns(now) % 1000000000ULL}}},
                              {"state_of_charge", m.last_telemetry->soc},
                              {"energy_Wh", m.last_telemetry->state.electrical_energy_J / 3600.0}};
    m.server->Publish(m.ch_power, Ns(now), j.dump());
  }
}

nlohmann::json DriveSession::Finish() {
  Impl& m = *impl_;
  m.real_view->Stop();
  m.predicted_view->Stop();
  m.StopDisplay();
  const hmi::ServerStats ss = m.server->stats();
  nlohmann::json j = {
      {"console", {{"url", console_url()},
                   {"connections", ss.connections},
                   {"messages_sent", ss.messages_sent},
                   {"dropped_for_slow_clients", ss.dropped_for_slow_clients},
                   {"slow_clients_disconnected", ss.slow_clients_disconnected},
                   {"bad_messages", ss.bad_messages},
                   {"twists", m.console_twists},
                   {"twists_rejected", m.console_rejected},
                   {"input_to_uplink_us", report::HistogramJsonUs(m.input_to_uplink)}}},
      {"link", {{"uplink_delay_s", m.lp.uplink.delay_s + m.lp.uplink.processing_s},
                {"downlink_delay_s", m.lp.downlink.delay_s + m.lp.downlink.processing_s},
                {"commands_sent", m.commands_sent},
                {"commands_lost", m.uplink->lost()},
                {"telemetry_sent", m.downlink->sent()},
                {"telemetry_lost", m.downlink->lost()},
                {"images_rendered", m.images_rendered},
                {"images_dropped", m.image_link->dropped()},
                {"images_degraded", m.image_link->degraded()}}},
      {"command_violations", m.validator->total()},
      {"command_rules",
       [&] {
         // what judged the commands as they arrived, and what it found
         nlohmann::json v = report::ValidationJson(m.validator->Report());
         return nlohmann::json{{"file", "hmi_bridge/config/console_rules.yaml"},
                               {"period_s", m.console_rules.cmd_period_s},
                               {"max_accel_m_s2", m.console_rules.max_accel_m_s2},
                               {"max_jerk_m_s3", m.console_rules.max_jerk_m_s3},
                               {"by_rule", v["by_rule"]},
                               {"first_violations", v["first_violations"]}};
       }()},
      {"uplink_silences", m.uplink_silences},
      {"stop_after_silence_s", m.stop_after_silence_s >= 0 ? nlohmann::json(m.stop_after_silence_s) : nlohmann::json()},
      {"line_of_sight", {{"samples", m.los_samples}, {"visible", m.los_visible}}},
      {"predictions", m.predictions},
      {"predicted_frames", m.predicted_frames.load()},
      {"predicted_view",
       [&] {
         // full renders, and the frames displayed between them (time-warped)
         const render::RenderThreadStats st = m.predicted_view->stats();
         const int64_t warped = m.warped_frames.load();
         const double span = std::chrono::duration<double>(m.display_last - m.display_first).count();
         return nlohmann::json{{"full_renders", st.frames},
                               {"full_render_ms_mean", st.frames > 0 ? st.total_ms / static_cast<double>(st.frames) : 0.0},
                               {"display_hz_asked", m.rp.predicted_display_hz},
                               {"warped_frames", warped},
                               {"displayed_fps", warped > 1 && span > 0 ? static_cast<double>(warped - 1) / span : 0.0}};
       }()},
      {"real_view_frames", m.real_view->stats().frames},
      {"predictor_speed_gain", m.predictor->speed_gain()},
      {"predictor_yaw_gain", m.predictor->yaw_gain()}};
  for (auto* v : {m.real_view.get(), m.predicted_view.get()})
    if (!v->error().empty()) j["render_error"] = v->error();
  {
    std::lock_guard<std::mutex> lock(m.display_mutex);
    if (!m.display_error.empty()) j["render_error"] = m.display_error;
  }
  return j;
}

}  // namespace selene::session
