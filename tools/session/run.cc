#include "session/run.h"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <numbers>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <thread>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "report/loop_summary.h"
#include "session/mission.h"
#include "report/mission_report.h"
#include "session/run_render.h"
#include "report/json_file.h"
#include "report/validation_report.h"
#include "session/assets_run.h"
#include "session/command_source.h"
#include "session/scenario_schema.h"
#include "selene/io/dds.h"
#include "selene/io/io_params.h"
#include "selene/io/telemetry_log.h"
#include "selene/io/mcap.h"
#include "selene/io/socketcan.h"
#include "selene/render/camera.h"
#include "selene/render/render_params.h"
#include "selene/runtime/check.h"
#include "selene/runtime/fixed_rate_loop.h"
#include "selene/runtime/handoff.h"
#include "selene/runtime/log.h"
#include "selene/runtime/runtime_params.h"
#include "selene/runtime/sim_time.h"
#include "selene/vehicle/stance.h"
#include "selene/vehicle/vehicle_description.h"

namespace selene::session {
namespace {

constexpr int kReportSchemaVersion = 1;

// What the loop publishes each tick for other threads.
struct Snapshot {
  int64_t tick = -1;
  int64_t missed_cycles = 0;
};

}  // namespace

std::string ProgressLine(double fraction, double sim_s, double wall_s) {
  fraction = std::clamp(fraction, 0.0, 1.0);
  constexpr int kWidth = 30;
  const int filled = static_cast<int>(fraction * kWidth);
  const double rtf = wall_s > 0 ? sim_s / wall_s : 0.0;
  const double left_s = fraction > 0 ? wall_s * (1 - fraction) / fraction : 0.0;
  const auto hms = [](double t) {
    const auto s = static_cast<long>(t);
    return fmt::format("{}:{:02d}:{:02d}", s / 3600, s / 60 % 60, s % 60);
  };
  return fmt::format("\r[{}{}] {:5.1f} %  sim {}  x{:.0f}  ETA {}   ", std::string(filled, '#'),
                     std::string(kWidth - filled, '.'), 100 * fraction, hms(sim_s), rtf, hms(left_s));
}

namespace {

std::string ErrorText(const std::exception_ptr& e) {
  try {
    if (e) std::rethrow_exception(e);
  } catch (const std::exception& x) {
    return x.what();
  } catch (...) {
    return "unknown error";
  }
  return {};
}

void PrepareOutDir(const std::filesystem::path& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  SELENE_THROW_UNLESS(!ec && std::filesystem::is_directory(dir), "--out {}: cannot create the output directory ({})",
                      dir.string(), ec ? ec.message() : "not a directory");
}


}  // namespace

// The rover's frames for /tf and /tf_static: the wheel hubs of the vehicle
// file (as the multibody rover places them: the chassis centre of mass is
// base_link) and the mast camera as the renderer mounts it.
io::RosFrames RosFramesOf(const vehicle::MissionParams& mp, const render::RenderParams& rnp) {
  io::RosFrames f;
  if (!mp.multibody || mp.rover_vehicle_file.empty()) return f;
  const vehicle::VehicleDescription v = vehicle::LoadVehicle(mp.rover_vehicle_file);
  const vehicle::StanceGeometry g = vehicle::StanceGeometryOf(v);
  // the ROS frames name six wheels (fl .. rr); another count publishes none yet
  f.wheels = v.wheel_count() == 6;
  for (int k = 0; f.wheels && k < 6; ++k) f.hub[k] = {g.wheel_x[k], g.wheel_y[k], v.wheel_radius_m - v.cg_height_m};
  f.camera = true;
  const Eigen::Vector3d head = render::MastHeadFor(v);
  for (int k = 0; k < 3; ++k) f.camera_position[k] = head[k];
  f.pan_rad = rnp.mast.pan_rad;
  f.tilt_rad = rnp.mast.tilt_rad;
  return f;
}

std::vector<std::string> EffectiveOverrides(const RunOptions& o) {
  std::vector<std::string> out = o.overrides;
  if (o.batch) out.push_back(*o.batch ? "loop.mode=batch" : "loop.mode=realtime");
  if (o.duration_s) out.push_back(fmt::format("time.duration_s={}", *o.duration_s));
  if (o.seed) out.push_back(fmt::format("seed={}", *o.seed));
  return out;
}

int RunScenario(const RunOptions& options) {
  // load and check everything before the loop starts
  const Config config = LoadScenario(options.scenario, EffectiveOverrides(options));
  // several rovers, the habitat and masts in one world (session/assets_run.h)
  if (!config.GetList("assets").empty()) return RunAssets(options, config);
  const io::IoParams iop = io::IoParamsFromConfig(config);
  const RuntimeParams rp = [&] {
    RuntimeParams p = RuntimeParamsFromConfig(config);
    // lockstep paces the loop by the controller's answers: ticks back to back, no sleeping
    if (iop.lockstep) {
      SELENE_THROW_UNLESS(p.mode == LoopMode::kBatch || config.Origin("loop.mode") == "default",
                          "key 'loop.mode' ({}): realtime does not go with io.dds.lockstep, which runs each tick as "
                          "soon as the controller has answered: leave loop.mode out or set batch",
                          config.Origin("loop.mode"));
      p.mode = LoopMode::kBatch;
    }
    return p;
  }();
  const vehicle::MissionParams mp = vehicle::MissionParamsFromConfig(config);
  if (iop.lockstep) {
    // the controller alone drives the rover
    SELENE_THROW_UNLESS(mp.external_command, "{}: io.dds.lockstep needs rover.command: external", config.source());
    SELENE_THROW_UNLESS(!options.pilot && !options.drive && options.replay_file.empty() && mp.command_file.empty() &&
                            !iop.can,
                        "{}: io.dds.lockstep: the lockstep controller drives the rover, so there can be no {}",
                        config.source(),
                        options.pilot                    ? "pilot"
                        : options.drive                  ? "console (selene drive)"
                        : !options.replay_file.empty()   ? "replay"
                        : !mp.command_file.empty()       ? "rover.command_file"
                                                         : "CAN input (io.can.enabled)");
  }
  log::SetLevel(rp.log_level);
  PrepareOutDir(options.out_dir);

  const SimClock sim_clock(rp.step_ns, rp.epoch_tai_ns);
  const int64_t total_ticks = sim_clock.TicksIn(rp.duration_s);
  const bool realtime = rp.mode == LoopMode::kRealTime;
  log::Info("scenario '{}' from {}: {} ticks of {} ms, {} mode{}, epoch {}", rp.name, config.source(), total_ticks,
            static_cast<double>(rp.step_ns) * 1e-6, realtime ? "realtime" : "batch",
            realtime && rp.real_time_factor != 1.0 ? fmt::format(" at {}x", rp.real_time_factor) : "",
            sim_clock.UtcIso8601(0));

  if (mp.power || mp.comms) {
    // the Sun and the Earth are needed over the whole run: check before it starts
    const int64_t first = sim_clock.TaiNs(0), last = sim_clock.TaiNs(total_ticks);
    const int64_t lo = ParseUtcIso8601("1950-01-01T00:00:00Z"), hi = ParseUtcIso8601("2101-01-01T00:00:00Z");
    SELENE_THROW_UNLESS(first >= lo && last < hi,
                        "{}: the run {} .. {} leaves the ephemeris range 1950-01-01 .. 2100-12-31 UTC (keys "
                        "time.epoch_utc and time.duration_s)",
                        config.source(), FormatUtcIso8601(first), FormatUtcIso8601(last));
  }
  Mission mission(mp, sim_clock, total_ticks);
  // the camera view (render.enabled)
  const render::RenderParams rnp = render::RenderParamsFromConfig(config);
  std::unique_ptr<RunRender> camera;
  if (rnp.enabled && !options.drive) camera = std::make_unique<RunRender>(rnp, mp, sim_clock, realtime, options.out_dir);
  std::unique_ptr<DriveSession> drive;
  if (options.drive) {
    SELENE_THROW_UNLESS(mp.multibody && mp.external_command, "{}: drive needs rover.model multibody and rover.command "
                        "external", config.source());
    drive = std::make_unique<DriveSession>(config, mp, rnp, sim_clock, *options.drive);
    std::printf("console: %s\n", drive->console_url().c_str());
    std::fflush(stdout);
  }
  // the command inputs the run has; one of them drives the rover (MakeCommandSource)
  CommandInputs inputs;
  inputs.watchdog_s = iop.watchdog_s;
  inputs.pilot = options.pilot;
  if (options.pilot) {
    SELENE_THROW_UNLESS(mp.multibody && mp.external_command,
                        "{}: pilot needs rover.model multibody and rover.command external", config.source());
  }
  // a replay: the recorded commands at their times, by the simulated clock;
  // rover.command_file: the scenario's own command trace, unless a replay names one
  const std::filesystem::path replay_file = options.pilot                  ? std::filesystem::path()
                                            : !options.replay_file.empty() ? options.replay_file
                                                                           : mp.command_file;
  if (!replay_file.empty()) {
    SELENE_THROW_UNLESS(mp.external_command, "{}: a replay needs rover.command: external", config.source());
    try {
      inputs.trace = ReadCommandTrace(replay_file);
    } catch (const Error& e) {
      if (options.replay_file.empty())
        throw Error(fmt::format("key 'rover.command_file' ({}): {}", config.Origin("rover.command_file"), e.what()));
      throw;
    }
    inputs.trace_name = replay_file.string();
    log::Info("replay: {} commands over {:.2f} s from {}", inputs.trace.size(), inputs.trace.back().t_s,
              replay_file.string());
  }
  if (drive) inputs.console = [&drive](double t_s) { return drive->RoverCommand(t_s); };
  // CAN: validated commands in (on the CAN link's own thread), telemetry frames out at their cycle times
  std::unique_ptr<CanLink> can;
  if (iop.can) {
    can = std::make_unique<CanLink>(iop.can_interface,
                                    io::SocketCanOptions{.receive_buffer_bytes = iop.can_receive_buffer_bytes},
                                    io::LoadValidationRules(iop.can_rules_file));
    log::Info("CAN: {} with the rules of {}, receive buffer {} KiB (as the kernel counts it)", iop.can_interface,
              iop.can_rules_file.string(), can->stats().receive_buffer_bytes / 1024);
    if (can->stats().receive_buffer_bytes / 2 < iop.can_receive_buffer_bytes)
      log::Warn("CAN: {} KiB of receive buffer granted for the {} KiB of io.can.receive_buffer_kb (net.core.rmem_max "
                "caps it without CAP_NET_ADMIN): frames beyond it are dropped by the kernel, and counted",
                can->stats().receive_buffer_bytes / 2048, iop.can_receive_buffer_bytes / 1024);
    inputs.can = can.get();
  }
  // DDS: telemetry out, and commands in on the command topic
  std::unique_ptr<io::DdsParticipant> dds;
  std::unique_ptr<io::DdsCommandSource> commands;
  std::unique_ptr<io::DdsStampedCommandReader> lockstep_commands;
  std::unique_ptr<io::DdsTelemetrySink> telemetry;
  std::unique_ptr<io::McapWriter> recording;
  std::unique_ptr<io::DdsRecorder> recorder;
  // shared with the camera's frame callback, which may outlive this scope's order of destruction
  std::shared_ptr<io::DdsCameraSink> camera_images;
  const std::string cmd_topic = io::RosTopic(iop.dds_config.ns, iop.cmd_topic);
  if (iop.dds) {
    dds = std::make_unique<io::DdsParticipant>(iop.dds_config);
    dds->AnnounceNode("selene");  // the ROS 2 graph's /<namespace>/selene
    const io::RosFrames frames = RosFramesOf(mp, rnp);
    // lockstep: the sim thread writes each tick's telemetry itself, so that it is out when the tick ends
    telemetry = std::make_unique<io::DdsTelemetrySink>(
        *dds, 64, frames, iop.lockstep ? io::DdsTelemetrySink::Delivery::kCaller
                                       : io::DdsTelemetrySink::Delivery::kPublisherThread);
    // the mast camera's images on <camera>/image_raw/compressed and camera_info
    // (a chase view is no sensor of the rover: not published)
    if (camera && frames.camera && rnp.camera == "mast") {
      // the renderer's principal point is in OpenGL's window coordinates
      // (pixel i spans [i, i + 1]); CameraInfo puts pixel centres on integers
      const render::Intrinsics& k = rnp.intrinsics;
      camera_images = std::make_shared<io::DdsCameraSink>(
          *dds, io::CameraModel{frames.camera_name, k.width, k.height, k.fx, k.fy, k.cx - 0.5, k.cy - 0.5});
      camera->SetJpegSink([sink = camera_images](double t, const std::vector<uint8_t>& jpeg) {
        sink->Push(t, "jpeg", jpeg);  // a full queue drops and counts
      });
    }
    if (iop.record) {
      recording = std::make_unique<io::McapWriter>(options.out_dir / "dds.mcap", "ros2");
      recorder = std::make_unique<io::DdsRecorder>(*dds, recording.get(), cmd_topic,
                                                   camera_images ? frames.camera_name : std::string(), iop.lockstep);
    }
  }
  // the loop stops on the caller's request (options.stop, mirrored by the
  // status loop below) or when the mission is finished (traverse.stop_after_m,
  // traverse.end_when_complete)
  std::atomic<bool> halt{false};
  std::unique_ptr<CommandSource> source;
  LockstepSource* lockstep = nullptr;
  if (iop.lockstep) {
    lockstep_commands = std::make_unique<io::DdsStampedCommandReader>(*dds, cmd_topic);
    auto l = std::make_unique<LockstepSource>(lockstep_commands.get(), cmd_topic, rp.step_ns, iop.lockstep_timeout_s,
                                              iop.limits, &halt);
    lockstep = l.get();
    source = std::move(l);
    log::Info("lockstep: each tick waits up to {} s for its geometry_msgs/TwistStamped on {}, stamped with its "
              "start time; odometry every tick, written before the next tick waits", iop.lockstep_timeout_s,
              cmd_topic);
  } else if (mp.external_command) {
    // DDS commands are read only when nothing ahead of them drives the rover
    // (in selene drive the console does; DDS carries the telemetry there)
    inputs.dds = nullptr;
    source = MakeCommandSource(inputs);
    if (!source && dds) {
      std::optional<io::ValidationRules> dds_rules;
      if (!iop.dds_rules_file.empty()) dds_rules = io::LoadValidationRules(iop.dds_rules_file);
      // no watchdog of its own (its longest): the run's watchdog applies io.dds.watchdog_ms
      commands = std::make_unique<io::DdsCommandSource>(*dds, cmd_topic, iop.limits, 60.0,
                                                        dds_rules ? &*dds_rules : nullptr);
      inputs.dds = commands.get();
      inputs.dds_topic = cmd_topic;
      source = MakeCommandSource(inputs);
    }
    SELENE_THROW_UNLESS(source != nullptr,
                        "{}: key 'rover.command' is external but no command input is enabled (io.dds.enabled, "
                        "io.can.enabled)",
                        config.source());
    log::Info("commands: {} (watchdog {})", source->name(),
              std::isfinite(source->watchdog_s()) ? fmt::format("{} ms", source->watchdog_s() * 1e3)
                                                  : std::string("the source's own"));
  }
  Watchdog watchdog(source ? source->watchdog_s() : 0.0);
  int can_counter = 0;
  const int64_t can_every_20ms = std::max<int64_t>(1, sim_clock.TicksIn(0.02));
  const int64_t can_every_100ms = std::max<int64_t>(1, sim_clock.TicksIn(0.1));
  std::array<double, 3> can_last_pose{};
  if (const vehicle::RoverState* r = mission.rover_state()) can_last_pose = {r->position.x(), r->position.y(), r->yaw};
  // each telemetry topic every so many ticks (0: never)
  std::array<int64_t, io::kTelemetryTopics> telemetry_every{};
  for (int k = 0; k < io::kTelemetryTopics; ++k)
    telemetry_every[k] = iop.rates_hz[k] > 0 ? std::max<int64_t>(1, sim_clock.TicksIn(1.0 / iop.rates_hz[k])) : 0;
  if (lockstep) telemetry_every[io::kOdom] = 1;  // the controller answers each tick's odometry
  const int64_t clock_every =
      iop.clock_rate_hz > 0 ? std::max<int64_t>(1, sim_clock.TicksIn(1.0 / iop.clock_rate_hz)) : 0;
  // the telemetry log (io.telemetry_log_hz)
  std::unique_ptr<io::TelemetryLog> telemetry_log;
  int64_t telemetry_log_every = 1;
  if (iop.telemetry_log_hz > 0) {
    telemetry_log = std::make_unique<io::TelemetryLog>(options.out_dir / "telemetry.csv", /*lossless=*/!realtime);
    telemetry_log_every = std::max<int64_t>(1, sim_clock.TicksIn(1.0 / iop.telemetry_log_hz));
  }
  MonotonicClock wall_clock(realtime ? rp.spin_ns : 0, rp.nap_ns);
  FixedRateLoop loop({.period_ns = rp.step_ns, .mode = rp.mode, .real_time_factor = rp.real_time_factor},
                     &wall_clock);
  TryLockBox<Snapshot> published;
  std::atomic<bool> finished{false};
  RealtimeOutcome rt_outcome;

  // One tick, in three calls: latch the command (the one source through the
  // one watchdog), advance the models with it, publish what the tick made
  // (the camera and the console's views, CAN and DDS telemetry, the
  // telemetry log, the status snapshot). Publishing never blocks: a full
  // queue drops and counts, a reader holding the box misses one tick. In
  // lockstep the latch waits for the controller's command for the tick, and
  // the sim thread writes the DDS telemetry itself.
  const auto latch = [&](int64_t tick) {
    if (!source) return LatchedCommand{};
    return watchdog.Latch(source->Newest(sim_clock.ElapsedS(tick), mission.rover_state()));
  };
  const auto advance = [&](int64_t tick, const LatchedCommand& cmd) {
    if (!mission.active()) return;
    mission.Step(tick, cmd.cmd);
    if (mission.finished() != vehicle::MissionEnd::kNone) halt.store(true, std::memory_order_relaxed);
  };
  // What telemetry carries of the state now: the topics due, stamped stamp_s.
  const auto sample = [&](uint32_t due, double stamp_s, const LatchedCommand& cmd) {
    io::TelemetrySample t;
    t.topics = due;
    t.stamp_s = stamp_s;
    if (const vehicle::RoverState* r = mission.rover_state()) {
      t.x = r->position.x();
      t.y = r->position.y();
      t.z = r->position.z();
      t.yaw = r->yaw;
      t.pitch = r->pitch;
      t.roll = r->roll;
      t.vx = r->velocity.x();
      t.vy = r->velocity.y();
      t.vz = r->velocity.z();
      t.wx = r->angular_velocity.x();
      t.wy = r->angular_velocity.y();
      t.wz = r->angular_velocity.z();
      for (int k = 0; k < 3; ++k) {
        t.gyro[k] = r->imu_gyro[k];
        t.accel[k] = r->imu_accel[k];
      }
      for (int k = 0; k < 6; ++k) {
        t.steer[k] = r->steer[k];
        t.wheel_speed[k] = r->wheel_speed[k];
        t.wheel_angle[k] = r->wheel_angle[k];
      }
    } else if (mp.traverse) {
      const vehicle::TraverseState& p = mission.traverse();
      t.x = p.x;
      t.y = p.y;
      t.z = p.z;
    }
    if (mp.power) {
      t.battery = true;
      t.battery_soc = mission.battery_soc();
    }
    if (commands) {
      const io::CommandSourceStats st = commands->stats();
      t.command_fresh = cmd.fresh;
      t.command_age_s = cmd.age_s;
      t.commands_received = st.received;
      t.commands_rejected = st.rejected;
    }
    if (lockstep) {
      t.command_fresh = cmd.fresh;
      t.command_age_s = cmd.age_s;
      t.commands_received = lockstep_commands->received();
      t.commands_rejected = lockstep->stats().rejected();
    }
    return t;
  };
  const auto publish = [&](int64_t tick, const LatchedCommand& cmd) {
    if (camera) camera->OnTick(tick, mission.rover_state());
    if (drive) drive->OnTick(tick, mission.rover_state(), mission.battery_soc());
    if (can) {
      // MOTION and POSE_INCREMENT every 20 ms, BATTERY and VALIDATION_STATUS every 100 ms
      const vehicle::RoverState* r = mission.rover_state();
      if (r && tick % can_every_20ms == 0) {
        const double c = std::cos(r->yaw), sn = std::sin(r->yaw);
        can->Send(io::EncodeMotion(c * r->velocity.x() + sn * r->velocity.y(), r->angular_velocity.z(),
                                   can_counter++));
        can->Send(io::EncodePoseIncrement(r->position.x() - can_last_pose[0], r->position.y() - can_last_pose[1],
                                          std::remainder(r->yaw - can_last_pose[2], 2 * std::numbers::pi)));
        can_last_pose = {r->position.x(), r->position.y(), r->yaw};
      }
      if (tick % can_every_100ms == 0) {
        can->Send(io::EncodeBattery(100 * mission.battery_soc(), 0, 0));
        const CanLink::State cs = can->state();
        const io::ValidatedCommand& vc = cs.command;
        can->Send(io::EncodeValidationStatus(cs.violations, static_cast<int>(cs.last_rule),
                                             vc.estop ? 2 : vc.armed ? 1 : 0, vc.safe_stop));
      }
    }
    if (telemetry && clock_every > 0 && tick % clock_every == 0) telemetry->SetClock(sim_clock.ElapsedS(tick + 1));
    uint32_t due = 0;
    for (int k = 0; k < io::kTelemetryTopics; ++k)
      if (telemetry_every[k] > 0 && tick % telemetry_every[k] == 0) due |= 1u << k;
    const bool log_due = telemetry_log && tick % telemetry_log_every == 0;
    if ((telemetry && due != 0) || log_due) {
      const io::TelemetrySample t = sample(due, sim_clock.ElapsedS(tick + 1), cmd);
      if (telemetry && due != 0) telemetry->Push(t);  // a full queue drops and counts; never waits
      if (log_due) telemetry_log->Push(t);  // real time: never waits; batch: loses nothing
    }
    published.TrySet({tick, loop.stats().missed_cycles});
  };

  // The first odometry of a lockstep run: the state before the first tick,
  // stamped 0, once the controller is there to read it.
  const auto lockstep_start = [&] {
    lockstep->AwaitController(iop.lockstep_connect_s, [&] { return telemetry->remote_odometry_readers(); },
                              io::RosTopic(iop.dds_config.ns, "odom"));
    telemetry->SetClock(0);
    telemetry->Push(sample(1u << io::kOdom, 0.0, LatchedCommand{}));
    log::Info("lockstep: the controller is matched; the first odometry (t = 0) is out");
  };

  // The sim thread runs the ticks. A failure inside the loop (a tile that
  // cannot be read) stops the run and is reported after the report is
  // written, not by std::terminate.
  std::exception_ptr failure;
  std::atomic<bool> failed{false};
  std::thread sim([&] {
    try {
      rt_outcome = ApplyRealtimeSettings(rp.realtime);
      if (lockstep) lockstep_start();
      loop.Run(0, total_ticks, [&](int64_t tick) {
        const LatchedCommand cmd = latch(tick);
        advance(tick, cmd);
        publish(tick, cmd);
      }, &halt);
    } catch (const LockstepHalted&) {
      // a stop request during a lockstep wait: the tick did not run
    } catch (...) {
      failure = std::current_exception();
      failed.store(true);
    }
    // the batch camera's GL context is current on this thread: freed here,
    // before the thread ends (a context current on an ended thread is never
    // freed)
    if (camera) camera->EndOfSimThread();
    finished.store(true, std::memory_order_release);
  });

  // Status lines from this thread, from the published snapshot only; in
  // batch mode on a terminal (not in CI), a progress bar with the achieved
  // real-time factor and the time left.
  const auto period = std::chrono::duration<double>(rp.status_period_s);
  auto next_status = std::chrono::steady_clock::now() + period;
  const bool progress = !realtime && isatty(STDERR_FILENO) && std::getenv("CI") == nullptr;
  const auto wall_start = std::chrono::steady_clock::now();
  auto next_bar = wall_start + std::chrono::milliseconds(500);
  bool bar_shown = false;
  while (!finished.load(std::memory_order_acquire)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(drive ? 10 : 20));
    if (options.stop != nullptr && options.stop->load()) halt.store(true);
    if (drive) drive->Service();
    if (progress && std::chrono::steady_clock::now() >= next_bar) {
      next_bar += std::chrono::milliseconds(250);
      const Snapshot s = published.Get();
      if (s.tick >= 0 && total_ticks > 0) {
        std::fputs(ProgressLine(static_cast<double>(s.tick + 1) / static_cast<double>(total_ticks),
                                sim_clock.ElapsedS(s.tick + 1),
                                std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count())
                       .c_str(),
                   stderr);
        bar_shown = true;
      }
    }
    if (realtime && rp.status_period_s > 0 && std::chrono::steady_clock::now() >= next_status) {
      next_status += std::chrono::duration_cast<std::chrono::steady_clock::duration>(period);
      const Snapshot s = published.Get();
      if (s.tick >= 0) {
        log::Info("t = {:.2f} s ({})  missed cycles {}", sim_clock.ElapsedS(s.tick + 1), sim_clock.UtcIso8601(s.tick + 1),
                  s.missed_cycles);
      }
    }
  }
  sim.join();
  if (bar_shown) std::fputs("\n", stderr);

  const LoopStats& st = loop.stats();
  const double sim_time_s = sim_clock.ElapsedS(st.ticks);
  const double wall_time_s = static_cast<double>(st.wall_ns()) * 1e-9;
  const bool interrupted = st.ticks < total_ticks && mission.finished() == vehicle::MissionEnd::kNone;
  nlohmann::json report = {
      {"schema_version", kReportSchemaVersion},
      {"scenario", rp.name},
      {"scenario_file", config.source()},
      {"seed", rp.seed},
      {"mode", realtime ? "realtime" : "batch"},
      {"real_time_factor_requested", realtime ? nlohmann::json(rp.real_time_factor) : nlohmann::json(nullptr)},
      {"epoch_utc", sim_clock.UtcIso8601(0)},
      {"end_utc", sim_clock.UtcIso8601(st.ticks)},
      {"step_s", sim_clock.dt_s()},
      {"ticks", st.ticks},
      {"interrupted", interrupted},
      {"error", failed ? nlohmann::json(ErrorText(failure)) : nlohmann::json(nullptr)},
      {"sim_time_s", sim_time_s},
      {"wall_time_s", wall_time_s},
      {"real_time_factor", wall_time_s > 0 ? nlohmann::json(sim_time_s / wall_time_s) : nlohmann::json(nullptr)},
      {"deadline_misses", st.missed_cycles},
      {"overruns", st.overruns},
      {"loop_jitter_us", realtime ? report::HistogramJsonUs(st.lateness_ns) : nlohmann::json(nullptr)},
      {"loop_period_error_us", realtime ? report::HistogramJsonUs(st.period_error_ns) : nlohmann::json(nullptr)},
      {"step_time_us", report::HistogramJsonUs(st.step_ns)},
      {"realtime", {{"fifo", rt_outcome.fifo}, {"pinned", rt_outcome.pinned},
                    {"memory_locked", rt_outcome.memory_locked}, {"warnings", rt_outcome.warnings}}},
  };
  // Fields of models that did not run are absent rather than zero.
  mission.AddReportFields(&report);
  if (const report::ReportReference ref = report::ReportReferenceFromConfig(config); !ref.source.empty())
    report["reference"] = report::ReferenceJson(ref);
  // other participants writing this run's topics (asked while its own
  // writers still exist): a second simulator in the namespace, or a stale one
  std::map<std::string, int> foreign_writers;
  if (dds) foreign_writers = dds->ForeignWriters();
  io::TelemetryStats ts;
  if (telemetry) {
    // let the last telemetry reach the recorder, then close the recording
    ts = telemetry->stats();
    telemetry.reset();
    if (recorder) {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      report["recording"] = {{"file", (options.out_dir / "dds.mcap").string()}, {"messages", recorder->recorded()}};
      recorder.reset();
      recording->Close();
    }
  }
  if (can) {
    can->Stop();  // the CAN thread ends; its counters and the validator are final
    const io::SocketCanStats& cs = can->stats();
    const io::ValidationReport vr = can->report();
    nlohmann::json vj = report::ValidationJson(vr);
    vj["source"] = "can:" + iop.can_interface;
    vj["frames_received"] = cs.received;
    vj["kernel_dropped"] = cs.kernel_dropped;
    report::WriteJsonFile(options.out_dir / "can_validation.json", vj);
    std::fputs(report::ValidationSummary(vr, "can:" + iop.can_interface).c_str(), stderr);
    std::fputs(fmt::format("can:{}: {} frames received, {} dropped by the kernel (receive queue full, buffer {} KiB)\n",
                           iop.can_interface, cs.received, cs.kernel_dropped, cs.receive_buffer_bytes / 1024)
                   .c_str(),
               stderr);
    report["can"] = {{"interface", iop.can_interface},
                     {"frames_received", cs.received},
                     {"kernel_dropped", cs.kernel_dropped},
                     {"receive_buffer_bytes", cs.receive_buffer_bytes},
                     {"frames_validated", vr.frames},
                     {"decoded", vr.decoded},
                     {"rejected", vr.rejected},
                     {"rejected_by_reason", vj["rejected_by_reason"]},
                     {"error_frames", cs.error_frames},
                     {"bus_off", cs.bus_off},
                     {"sent", cs.sent},
                     {"send_failed", cs.send_failed + can->send_queue_dropped()},
                     {"reopened", cs.reopened},
                     {"violations", vr.violations},
                     {"by_rule", vj["by_rule"]},
                     {"arrival_to_application_us", report::HistogramJsonUs(can->validator().latency())}};
  }
  if (source) report["commands"] = {{"source", source->name()}, {"watchdog_stops", watchdog.stops()}};
  if (lockstep) {
    const LockstepStats& ls = lockstep->stats();
    report["lockstep"] = {{"topic", cmd_topic},
                          {"timeout_s", lockstep->timeout_s()},
                          {"connect_s", iop.lockstep_connect_s},
                          {"commands_received", lockstep_commands->received()},
                          {"commands_taken", ls.accepted + ls.rejected()},
                          {"commands_dropped", lockstep_commands->dropped()},
                          {"ticks_answered", ls.accepted},
                          {"rejected", ls.rejected()},
                          {"rejected_stale", ls.stale},
                          {"rejected_ahead", ls.ahead},
                          {"rejected_off_tick", ls.off_tick},
                          {"rejected_invalid", ls.invalid},
                          {"last_rejection", ls.last_rejection.empty() ? nlohmann::json(nullptr)
                                                                       : nlohmann::json(ls.last_rejection)},
                          {"timed_out", ls.timed_out},
                          {"wait_us", report::HistogramJsonUs(ls.wait_ns)}};
    if (ls.rejected() > 0)
      log::Warn("lockstep: {} commands rejected ({} stale, {} ahead, {} at no tick's time, {} invalid); the last: {}",
                ls.rejected(), ls.stale, ls.ahead, ls.off_tick, ls.invalid, ls.last_rejection);
  }
  if (!inputs.trace.empty()) report["replay"] = {{"file", replay_file.string()}, {"commands", inputs.trace.size()}};
  if (!inputs.trace.empty() && !options.plan_rules.empty()) {
    // the plan's own commands through the rules, on its own clock
    io::ValidationRules rules = io::LoadValidationRules(options.plan_rules);
    if (options.plan_own_period) {
      std::vector<double> times;
      for (const TimedCommand& r : inputs.trace) times.push_back(r.t_s);
      if (const double own = io::NominalPeriod(times); own > 0) rules.cmd_period_s = own;
    }
    io::CommandValidator pv(rules);
    for (const TimedCommand& r : inputs.trace) pv.OnVelocityCommand(r.v, r.w, r.t_s, r.t_s, 0);
    const io::ValidationReport vr = pv.Report();
    nlohmann::json vj = report::ValidationJson(vr);
    vj["source"] = "plan:" + replay_file.string();
    vj["period_rule"] = {{"period_s", rules.cmd_period_s},
                         {"jitter_s", rules.period_jitter_s},
                         {"from", options.plan_own_period ? "the plan's median interval" : options.plan_rules.string()}};
    std::printf("period rule: %.2f +- %.2f ms (%s)\n", rules.cmd_period_s * 1e3, rules.period_jitter_s * 1e3,
                options.plan_own_period ? "the plan's own rate: its median interval; --rules FILE judges by FILE's"
                                        : options.plan_rules.c_str());
    report::WriteJsonFile(options.out_dir / options.plan_validation_file, vj);
    std::fputs(report::ValidationSummary(vr, replay_file.string()).c_str(), stdout);
    report["plan_validation"] = {{"violations", vr.violations}, {"by_rule", vj["by_rule"]}};
  }
  if (dds) {
    report["dds"] = {{"domain_id", iop.dds_config.domain_id},
                     {"namespace", iop.dds_config.ns},
                     {"telemetry_queued", ts.queued},
                     {"telemetry_dropped", ts.dropped},
                     {"clock_published", ts.clock_published},
                     {"foreign_writers", foreign_writers}};
    // /tf, /tf_static and the graph topic have many writers in any ROS 2
    // system; on the others a second writer is a conflict
    for (const auto& [topic, n] : foreign_writers)
      if (topic != "rt/tf" && topic != "rt/tf_static" && topic != "ros_discovery_info")
        log::Warn("DDS: {} other writer{} on {} besides this run (another simulator, or a stale one, on domain {}?): "
                  "a subscriber gets both", n, n == 1 ? "" : "s", topic, iop.dds_config.domain_id);
    if (camera_images) {
      const io::CameraStats cs = camera_images->stats();
      report["dds"]["camera_images_published"] = cs.published;
      report["dds"]["camera_images_dropped"] = cs.dropped;
    }
    if (commands) {
      const io::CommandSourceStats cs = commands->stats();
      report["dds"]["commands_received"] = cs.received;
      report["dds"]["commands_rejected"] = cs.rejected;
      report["dds"]["watchdog_stops"] = watchdog.stops();
      if (cs.rejected > 0) log::Warn("DDS: {} commands rejected; the last: {}", cs.rejected, commands->last_rejection());
      if (!iop.dds_rules_file.empty()) {
        const io::ValidationReport vr = commands->validation();
        nlohmann::json vj = report::ValidationJson(vr);
        vj["source"] = "dds:" + cmd_topic;
        report::WriteJsonFile(options.out_dir / "dds_validation.json", vj);
        report["dds"]["violations"] = vr.violations;
        report["dds"]["by_rule"] = vj["by_rule"];
      }
    }
  }
  if (camera) report["render"] = camera->Finish();
  if (drive) {
    report["drive"] = drive->Finish();
    report["drive"]["rover_watchdog_stops"] = watchdog.stops();
  }
  std::string telemetry_log_error;
  if (telemetry_log) {
    telemetry_log->Close();
    const io::TelemetryLogStats ls = telemetry_log->stats();
    report["telemetry_log"] = {{"file", telemetry_log->file().string()},
                               {"rate_hz", iop.telemetry_log_hz},
                               {"samples_written", ls.written},
                               {"samples_dropped", ls.dropped},
                               {"samples_lost", ls.lost}};
    if (!ls.error.empty()) report["telemetry_log"]["error"] = telemetry_log_error = ls.error;
  }
  const report::PlotList plots = mission.WriteSeriesAndPlots(options.out_dir, config.GetBool("report.plots"));
  if (!plots.not_drawn.empty()) report["plots_not_drawn"] = plots.not_drawn;
  const auto report_path = options.out_dir / "report.json";
  report::WriteJsonFile(report_path, report);
  if (mission.active()) report::WriteMissionReport(options.out_dir / "report.md", report, plots, report::ReportReferenceFromConfig(config));
  log::Info("done: {:.2f} s simulated in {:.2f} s wall (x{:.2f}), {} deadline misses; report {}", sim_time_s,
            wall_time_s, wall_time_s > 0 ? sim_time_s / wall_time_s : 0.0, st.missed_cycles, report_path.string());
  if (failure) std::rethrow_exception(failure);
  // the run went to its end but part of its recording is missing: a failure
  SELENE_THROW_UNLESS(telemetry_log_error.empty(), "{} ({} samples lost; the report has the rest)",
                      telemetry_log_error, report["telemetry_log"]["samples_lost"].get<uint64_t>());
  return interrupted ? 130 : 0;
}

}  // namespace selene::session
