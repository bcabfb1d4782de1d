#include "session/assets_run.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <utility>
#include <fstream>
#include <limits>
#include <memory>
#include <thread>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "report/assets_report.h"
#include "report/json_file.h"
#include "report/loop_summary.h"
#include "report/plot.h"
#include "session/assets.h"
#include "session/command_source.h"
#include "session/mission.h"
#include "selene/io/dds.h"
#include "selene/io/io_params.h"
#include "selene/io/socketcan.h"
#include "selene/io/telemetry_log.h"
#include "selene/render/render_params.h"
#include "selene/runtime/check.h"
#include "selene/runtime/fixed_rate_loop.h"
#include "selene/runtime/log.h"
#include "selene/runtime/realtime.h"
#include "selene/runtime/runtime_params.h"
#include "selene/runtime/sim_time.h"
#include "selene/terrain/terrain_maps.h"
#include "selene/vehicle/relay_link.h"

namespace selene::session {
namespace {

// A rover's link at one sample.
enum LinkState : uint8_t { kLinkDirect = 0, kLinkRelayed = 1, kLinkNone = 2 };

struct AssetRover {
  const AssetSpec* spec = nullptr;
  std::unique_ptr<Mission> mission;
  std::unique_ptr<io::DdsParticipant> dds;
  std::unique_ptr<io::DdsTelemetrySink> telemetry;
  std::unique_ptr<io::DdsCommandSource> dds_commands;
  std::unique_ptr<CanLink> can;
  CommandInputs inputs;
  std::unique_ptr<CommandSource> source;
  std::unique_ptr<Watchdog> watchdog;
  std::unique_ptr<io::TelemetryLog> log;
  std::string cmd_topic;
  // the link at each sample (the mission's series rows, one to one)
  std::vector<double> link_t_s;
  std::vector<uint8_t> link_state;
  std::vector<float> link_margin_db;  // the path's worst hop; NaN: no link
  std::vector<int16_t> link_route;    // into routes
  std::vector<std::vector<int>> routes;  // node indices, source first
};

std::string AssetsErrorText(const std::exception_ptr& e) {
  try {
    if (e) std::rethrow_exception(e);
  } catch (const std::exception& x) {
    return x.what();
  } catch (...) {
    return "unknown error";
  }
  return {};
}

io::TelemetrySample AssetTelemetrySample(uint32_t due, double stamp_s, const vehicle::RoverState& r,
                                         const Mission& mission, bool power, const LatchedCommand& cmd,
                                         const io::DdsCommandSource* commands) {
  io::TelemetrySample t;
  t.topics = due;
  t.stamp_s = stamp_s;
  t.x = r.position.x();
  t.y = r.position.y();
  t.z = r.position.z();
  t.yaw = r.yaw;
  t.pitch = r.pitch;
  t.roll = r.roll;
  t.vx = r.velocity.x();
  t.vy = r.velocity.y();
  t.vz = r.velocity.z();
  t.wx = r.angular_velocity.x();
  t.wy = r.angular_velocity.y();
  t.wz = r.angular_velocity.z();
  for (int k = 0; k < 3; ++k) {
    t.gyro[k] = r.imu_gyro[k];
    t.accel[k] = r.imu_accel[k];
  }
  for (int k = 0; k < 6; ++k) {
    t.steer[k] = r.steer[k];
    t.wheel_speed[k] = r.wheel_speed[k];
    t.wheel_angle[k] = r.wheel_angle[k];
  }
  if (power) {
    t.battery = true;
    t.battery_soc = mission.battery_soc();
  }
  t.command_fresh = cmd.fresh;
  t.command_age_s = cmd.age_s;
  if (commands) {
    const io::CommandSourceStats st = commands->stats();
    t.commands_received = st.received;
    t.commands_rejected = st.rejected;
  }
  return t;
}

// Steps a tick's rovers on several threads: rover i on thread i % n, thread
// 0 the caller's. The rovers share nothing that changes (each has its own
// world, terrain cache and state), so the order does not matter and the
// bits are those of one thread.
class RoverStepPool {
 public:
  // Each worker takes the loop's scheduling priority (realtime.fifo_priority),
  // neither its CPU nor the memory lock, which are the loop thread's.
  RoverStepPool(int threads, size_t rovers, std::function<void(size_t)> step, const RealtimeSettings& realtime)
      : n_(std::max(1, threads)), rovers_(rovers), step_(std::move(step)) {
    const RealtimeSettings worker{.fifo_priority = realtime.fifo_priority, .cpu = -1, .lock_memory = false};
    for (int k = 1; k < n_; ++k)
      workers_.emplace_back([this, k, worker] {
        if (worker.fifo_priority > 0) ApplyRealtimeSettings(worker);
        Work(k);
      });
  }
  ~RoverStepPool() {
    {
      std::lock_guard<std::mutex> l(m_);
      stop_ = true;
    }
    start_.notify_all();
    for (std::thread& t : workers_) t.join();
  }
  RoverStepPool(const RoverStepPool&) = delete;
  RoverStepPool& operator=(const RoverStepPool&) = delete;

  // Steps every rover; returns when all are done (rethrows a worker's failure).
  void Run() {
    if (n_ > 1) {
      std::lock_guard<std::mutex> l(m_);
      ++generation_;
      pending_ = n_ - 1;
    }
    start_.notify_all();
    Share(0);
    if (n_ > 1) {
      std::unique_lock<std::mutex> l(m_);
      done_.wait(l, [this] { return pending_ == 0; });
      if (failure_) std::rethrow_exception(std::exchange(failure_, nullptr));
    }
  }
  int threads() const { return n_; }

 private:
  void Share(int k) {
    for (size_t i = static_cast<size_t>(k); i < rovers_; i += static_cast<size_t>(n_)) step_(i);
  }
  void Work(int k) {
    int64_t seen = 0;
    for (;;) {
      {
        std::unique_lock<std::mutex> l(m_);
        start_.wait(l, [&] { return stop_ || generation_ != seen; });
        if (stop_) return;
        seen = generation_;
      }
      std::exception_ptr e;
      try {
        Share(k);
      } catch (...) {
        e = std::current_exception();
      }
      std::lock_guard<std::mutex> l(m_);
      if (e && !failure_) failure_ = e;
      if (--pending_ == 0) done_.notify_one();
    }
  }
  const int n_;
  const size_t rovers_;
  std::function<void(size_t)> step_;
  std::mutex m_;
  std::condition_variable start_, done_;
  int64_t generation_ = 0;
  int pending_ = 0;
  bool stop_ = false;
  std::exception_ptr failure_;
  std::vector<std::thread> workers_;
};

std::string RouteText(const std::vector<int>& route, const std::vector<std::string>& names) {
  std::string s;
  for (const int n : route) s += (s.empty() ? "" : " > ") + names[n];
  return s;
}

}  // namespace

int RunAssets(const RunOptions& options, const Config& config) {
  const io::IoParams iop = io::IoParamsFromConfig(config);
  const RuntimeParams rp = RuntimeParamsFromConfig(config);
  // the base at the habitat (ScenarioMissionParams); each rover's own start below
  const vehicle::MissionParams mp = ScenarioMissionParams(config);
  const std::vector<AssetSpec> assets = AssetsFromConfig(config, vehicle::MissionParamsFromConfig(config));
  // what a run of several rovers does not have (yet)
  SELENE_THROW_UNLESS(!options.pilot && !options.drive && options.replay_file.empty() && !iop.lockstep,
                      "{}: key 'assets': several rovers run with their own waypoints, command files or DDS "
                      "namespaces; {} drives one rover only",
                      config.source(),
                      options.pilot                  ? "the pilot"
                      : options.drive                ? "the console (selene drive)"
                      : !options.replay_file.empty() ? "a replay"
                                                     : "io.dds.lockstep");
  SELENE_THROW_UNLESS(!iop.can || std::any_of(assets.begin(), assets.end(),
                                              [](const AssetSpec& a) { return !a.can_interface.empty(); }),
                      "{}: io.can.enabled with 'assets': give each rover on CAN its own can_interface",
                      config.source());
  log::SetLevel(rp.log_level);
  {
    std::error_code ec;
    std::filesystem::create_directories(options.out_dir, ec);
    SELENE_THROW_UNLESS(!ec && std::filesystem::is_directory(options.out_dir),
                        "--out {}: cannot create the output directory ({})", options.out_dir.string(),
                        ec ? ec.message() : "not a directory");
  }
  const auto habitat =
      std::find_if(assets.begin(), assets.end(), [](const AssetSpec& a) { return a.kind == AssetKind::kHabitat; });
  vehicle::ValidateLinkBudgetParams(mp.link);

  const SimClock sim_clock(rp.step_ns, rp.epoch_tai_ns);
  const int64_t total_ticks = sim_clock.TicksIn(rp.duration_s);
  const bool realtime = rp.mode == LoopMode::kRealTime;
  if (mp.power || mp.comms) {
    const int64_t first = sim_clock.TaiNs(0), last = sim_clock.TaiNs(total_ticks);
    const int64_t lo = ParseUtcIso8601("1950-01-01T00:00:00Z"), hi = ParseUtcIso8601("2101-01-01T00:00:00Z");
    SELENE_THROW_UNLESS(first >= lo && last < hi,
                        "{}: the run {} .. {} leaves the ephemeris range 1950-01-01 .. 2100-12-31 UTC (keys "
                        "time.epoch_utc and time.duration_s)",
                        config.source(), FormatUtcIso8601(first), FormatUtcIso8601(last));
  }
  const render::RenderParams rnp = render::RenderParamsFromConfig(config);

  // every rover: its mission, its inputs, its DDS namespace and CAN interface
  std::vector<AssetRover> rovers;
  rovers.reserve(assets.size());
  for (const AssetSpec& a : assets) {
    if (a.kind != AssetKind::kRover) continue;
    AssetRover r;
    r.spec = &a;
    const vehicle::MissionParams rmp = RoverMissionParams(mp, a);
    try {
      r.mission = std::make_unique<Mission>(rmp, sim_clock, total_ticks);
    } catch (const Error& e) {
      throw Error(fmt::format("{}: {} '{}': {}", a.origin, a.item, a.name, e.what()));
    }
    r.inputs.watchdog_s = iop.watchdog_s;
    if (a.drive == AssetDrive::kCommandFile) {
      try {
        r.inputs.trace = ReadCommandTrace(a.command_file);
      } catch (const Error& e) {
        throw Error(fmt::format("{}: {} '{}': key 'command_file': {}", a.origin, a.item, a.name, e.what()));
      }
      r.inputs.trace_name = a.command_file.string();
    }
    if (!a.can_interface.empty()) {
      r.can = std::make_unique<CanLink>(a.can_interface,
                                        io::SocketCanOptions{.receive_buffer_bytes = iop.can_receive_buffer_bytes},
                                        io::LoadValidationRules(iop.can_rules_file));
      r.inputs.can = r.can.get();
    }
    if (iop.dds) {
      io::DdsConfig dc = iop.dds_config;
      dc.ns = dc.ns.empty() ? a.ns : dc.ns + "/" + a.ns;
      r.dds = std::make_unique<io::DdsParticipant>(dc);
      r.dds->AnnounceNode("selene");
      io::RosFrames frames = RosFramesOf(rmp, rnp);
      frames.camera = false;  // no camera per rover in a run of several
      frames.frame_prefix = a.ns + "/";
      r.telemetry = std::make_unique<io::DdsTelemetrySink>(*r.dds, 64, frames);
      r.cmd_topic = io::RosTopic(dc.ns, iop.cmd_topic);
      if (a.drive == AssetDrive::kDds) {
        r.dds_commands = std::make_unique<io::DdsCommandSource>(*r.dds, r.cmd_topic, iop.limits, 60.0, nullptr);
        r.inputs.dds = r.dds_commands.get();
        r.inputs.dds_topic = r.cmd_topic;
      }
    }
    if (a.drive != AssetDrive::kWaypoints && a.drive != AssetDrive::kParked) r.source = MakeCommandSource(r.inputs);
    r.watchdog = std::make_unique<Watchdog>(r.source ? r.source->watchdog_s() : 0.0);
    if (iop.telemetry_log_hz > 0) {
      std::filesystem::create_directories(options.out_dir / a.name);
      r.log = std::make_unique<io::TelemetryLog>(options.out_dir / a.name / "telemetry.csv", /*lossless=*/!realtime);
    }
    r.link_t_s.reserve(static_cast<size_t>(total_ticks / r.mission->model().sample_period_ticks + 2));
    r.link_state.reserve(r.link_t_s.capacity());
    r.link_margin_db.reserve(r.link_t_s.capacity());
    r.link_route.reserve(r.link_t_s.capacity());
    log::Info("{}: {} at ({:.1f}, {:.1f}), {}{}{}", a.name, r.mission->rover()->vehicle().name, a.x_m, a.y_m,
              AssetDriveName(a.drive), r.dds ? ", DDS " + r.cmd_topic : std::string(),
              r.can ? ", CAN " + a.can_interface : std::string());
    rovers.push_back(std::move(r));
  }

  // the link graph's nodes: the base, the rovers in order, the masts
  std::vector<std::string> node_names{habitat != assets.end() ? habitat->name : std::string("base")};
  std::vector<vehicle::LinkNode> nodes(1);
  std::vector<const AssetSpec*> node_spec{habitat != assets.end() ? &*habitat : nullptr};
  for (const AssetRover& r : rovers) {
    node_names.push_back(r.spec->name);
    nodes.push_back({Eigen::Vector3d::Zero(), r.spec->relay});
    node_spec.push_back(r.spec);
  }
  terrain::TerrainQuery* ground = rovers.front().mission->terrain_query();
  const auto ground_at = [&](double x, double y) { return ground ? ground->Height(x, y).value_or(NAN) : 0.0; };
  nodes[0].antenna = {mp.base_x, mp.base_y, ground_at(mp.base_x, mp.base_y) + mp.base_antenna_height_m};
  for (const AssetSpec& a : assets) {
    if (a.kind != AssetKind::kMast) continue;
    const double z = ground_at(a.x_m, a.y_m);
    SELENE_THROW_UNLESS(std::isfinite(z), "{}: {} '{}': ({}, {}) is off the terrain", a.origin, a.item, a.name, a.x_m,
                        a.y_m);
    node_names.push_back(a.name);
    nodes.push_back({Eigen::Vector3d(a.x_m, a.y_m, z + a.antenna_height_m), true});
    node_spec.push_back(&a);
  }
  SELENE_THROW_UNLESS(std::isfinite(nodes[0].antenna.z()), "{}: the base at ({}, {}) is off the terrain",
                      config.source(), mp.base_x, mp.base_y);
  // each rover's relays: its via list, else every relay
  std::vector<std::vector<bool>> allowed(rovers.size(), std::vector<bool>(nodes.size(), true));
  for (size_t i = 0; i < rovers.size(); ++i) {
    const std::vector<std::string>& via = rovers[i].spec->via;
    if (via.empty()) continue;
    for (size_t n = 0; n < nodes.size(); ++n)
      allowed[i][n] = std::find(via.begin(), via.end(), node_names[n]) != via.end();
  }

  // each telemetry topic every so many ticks (0: never)
  std::array<int64_t, io::kTelemetryTopics> telemetry_every{};
  for (int k = 0; k < io::kTelemetryTopics; ++k)
    telemetry_every[k] = iop.rates_hz[k] > 0 ? std::max<int64_t>(1, sim_clock.TicksIn(1.0 / iop.rates_hz[k])) : 0;
  const int64_t clock_every =
      iop.clock_rate_hz > 0 ? std::max<int64_t>(1, sim_clock.TicksIn(1.0 / iop.clock_rate_hz)) : 0;
  const int64_t log_every =
      iop.telemetry_log_hz > 0 ? std::max<int64_t>(1, sim_clock.TicksIn(1.0 / iop.telemetry_log_hz)) : 1;
  const int64_t sample_every = rovers.front().mission->model().sample_period_ticks;
  // the run ends when every rover that drives waypoints has finished (if any does)
  const bool can_finish = std::any_of(rovers.begin(), rovers.end(), [](const AssetRover& r) {
    return r.spec->drive == AssetDrive::kWaypoints;
  });

  MonotonicClock wall_clock(realtime ? rp.spin_ns : 0, rp.nap_ns);
  FixedRateLoop loop({.period_ns = rp.step_ns, .mode = rp.mode, .real_time_factor = rp.real_time_factor},
                     &wall_clock);
  std::atomic<bool> halt{false}, finished{false};
  RealtimeOutcome rt_outcome;
  std::vector<LatchedCommand> latched(rovers.size());

  // One tick: every rover's command latched, every rover advanced (in the
  // list's order), the links once a sample period, then each rover's
  // telemetry.
  const auto links = [&](int64_t tick) {
    for (size_t i = 0; i < rovers.size(); ++i) {
      const vehicle::TraverseState& tr = rovers[i].mission->traverse();
      nodes[1 + i].antenna = {tr.x, tr.y, tr.z + rovers[i].spec->antenna_height_m};
    }
    const vehicle::LinkGraph g = vehicle::BuildLinkGraph(nodes, mp.link, ground, mp.comms_clearance_m,
                                                         mp.body_radius_m);
    for (size_t i = 0; i < rovers.size(); ++i) {
      AssetRover& r = rovers[i];
      const vehicle::LinkPath p = vehicle::BestLinkPath(g, nodes, static_cast<int>(1 + i), 0, allowed[i]);
      r.link_t_s.push_back(sim_clock.ElapsedS(tick));
      r.link_state.push_back(!p.linked() ? kLinkNone : p.hops() == 1 ? kLinkDirect : kLinkRelayed);
      r.link_margin_db.push_back(p.linked() ? static_cast<float>(p.margin_db) : NAN);
      int16_t route = -1;
      if (p.linked()) {
        const auto it = std::find(r.routes.begin(), r.routes.end(), p.nodes);
        route = static_cast<int16_t>(it - r.routes.begin());
        if (it == r.routes.end()) r.routes.push_back(p.nodes);
      }
      r.link_route.push_back(route);
    }
  };
  // the rovers of a tick on loop.rover_threads threads (0: one a rover, at most the cores)
  int64_t step_tick = 0;
  const int threads_wanted = rp.rover_threads;
  const int cores = std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  RoverStepPool pool(std::min<int>(static_cast<int>(rovers.size()), threads_wanted > 0 ? threads_wanted : cores),
                     rovers.size(), [&](size_t i) { rovers[i].mission->Step(step_tick, latched[i].cmd); },
                     rp.realtime);
  const auto tick_fn = [&](int64_t tick) {
    const double t_s = sim_clock.ElapsedS(tick);
    for (size_t i = 0; i < rovers.size(); ++i) {
      AssetRover& r = rovers[i];
      latched[i] = r.source ? r.watchdog->Latch(r.source->Newest(t_s, r.mission->rover_state())) : LatchedCommand{};
    }
    step_tick = tick;
    pool.Run();
    bool all_done = can_finish;
    for (const AssetRover& r : rovers)
      if (r.spec->drive == AssetDrive::kWaypoints) all_done = all_done && r.mission->finished() != vehicle::MissionEnd::kNone;
    if (tick % sample_every == 0) links(tick);
    if (all_done) halt.store(true, std::memory_order_relaxed);
    uint32_t due = 0;
    for (int k = 0; k < io::kTelemetryTopics; ++k)
      if (telemetry_every[k] > 0 && tick % telemetry_every[k] == 0) due |= 1u << k;
    const bool log_due = iop.telemetry_log_hz > 0 && tick % log_every == 0;
    const double stamp_s = sim_clock.ElapsedS(tick + 1);
    for (size_t i = 0; i < rovers.size(); ++i) {
      AssetRover& r = rovers[i];
      if (r.telemetry && clock_every > 0 && tick % clock_every == 0 && i == 0) r.telemetry->SetClock(stamp_s);
      if (!((r.telemetry && due != 0) || (r.log && log_due))) continue;
      const io::TelemetrySample t = AssetTelemetrySample(due, stamp_s, *r.mission->rover_state(), *r.mission,
                                                         mp.power, latched[i], r.dds_commands.get());
      if (r.telemetry && due != 0) r.telemetry->Push(t);
      if (r.log && log_due) r.log->Push(t);
    }
  };

  std::exception_ptr failure;
  std::atomic<bool> failed{false};
  log::Info("scenario '{}' from {}: {} rovers{} on {} thread{}, {} ticks of {} ms, {} mode", rp.name, config.source(),
            rovers.size(), nodes.size() > rovers.size() + 1 ? fmt::format(" and {} masts", nodes.size() - rovers.size() - 1) : "",
            pool.threads(), pool.threads() == 1 ? "" : "s", total_ticks, static_cast<double>(rp.step_ns) * 1e-6,
            realtime ? "realtime" : "batch");
  std::thread sim([&] {
    try {
      rt_outcome = ApplyRealtimeSettings(rp.realtime);
      loop.Run(0, total_ticks, tick_fn, &halt);
    } catch (...) {
      failure = std::current_exception();
      failed.store(true);
    }
    finished.store(true, std::memory_order_release);
  });
  while (!finished.load(std::memory_order_acquire)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    if (options.stop != nullptr && options.stop->load()) halt.store(true);
  }
  sim.join();

  const LoopStats& st = loop.stats();
  const double sim_time_s = sim_clock.ElapsedS(st.ticks);
  const double wall_time_s = static_cast<double>(st.wall_ns()) * 1e-9;
  const bool ended = halt.load() && !(options.stop != nullptr && options.stop->load());
  const bool interrupted = st.ticks < total_ticks && !ended;
  nlohmann::json report = {
      {"schema_version", 1},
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
      {"error", failed ? nlohmann::json(AssetsErrorText(failure)) : nlohmann::json(nullptr)},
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
      {"rovers", rovers.size()},
      {"rover_threads", pool.threads()},
  };
  // the run's totals over its rovers (each rover's own under assets)
  double distance = 0, consumed = 0, generated = 0, soc_min = 1;
  int64_t reached = 0;
  nlohmann::json list = nlohmann::json::array();
  const double sample_s = sim_clock.ElapsedS(sample_every);
  report::PlanView view;
  for (const AssetSpec& a : assets) {
    nlohmann::json j = {{"name", a.name}, {"type", AssetKindName(a.kind)}, {"x_m", a.x_m}, {"y_m", a.y_m},
                        {"antenna_height_m", a.antenna_height_m}, {"relay", a.relay}};
    if (a.kind != AssetKind::kRover) {
      const double z = ground_at(a.x_m, a.y_m);
      j["ground_z_m"] = std::isfinite(z) ? nlohmann::json(z) : nlohmann::json(nullptr);
      j["radius_m"] = a.radius_m;
      j["height_m"] = a.height_m;
      if (a.kind == AssetKind::kHabitat) j["base"] = true;
      list.push_back(j);
      view.marks.push_back({a.x_m, a.y_m, a.kind == AssetKind::kHabitat ? a.name + " (base)" : a.name});
      continue;
    }
    const size_t i = static_cast<size_t>(
        std::find_if(rovers.begin(), rovers.end(), [&](const AssetRover& r) { return r.spec == &a; }) - rovers.begin());
    AssetRover& r = rovers[i];
    j["drive"] = AssetDriveName(a.drive);
    j["namespace"] = a.ns;
    j["via"] = a.via;
    if (r.dds) j["cmd_topic"] = r.cmd_topic;
    if (!a.can_interface.empty()) j["can_interface"] = a.can_interface;
    r.mission->AddReportFields(&j);
    if (r.source) j["commands"] = {{"source", r.source->name()}, {"watchdog_stops", r.watchdog->stops()}};
    if (r.telemetry) {
      const io::TelemetryStats ts = r.telemetry->stats();
      j["dds"] = {{"namespace", r.dds->config().ns}, {"telemetry_queued", ts.queued},
                  {"telemetry_dropped", ts.dropped}};
      if (r.dds_commands) {
        const io::CommandSourceStats cs = r.dds_commands->stats();
        j["dds"]["commands_received"] = cs.received;
        j["dds"]["commands_rejected"] = cs.rejected;
      }
    }
    if (r.can) {
      r.can->Stop();
      const io::SocketCanStats& cs = r.can->stats();
      const io::ValidationReport vr = r.can->report();
      j["can"] = {{"interface", a.can_interface}, {"frames_received", cs.received}, {"decoded", vr.decoded},
                  {"rejected", vr.rejected}, {"violations", vr.violations}};
    }
    distance += j.value("distance_m", 0.0);
    reached += j.value("waypoints_reached", 0);
    consumed += j.value("energy_consumed_Wh", 0.0);
    generated += j.value("energy_generated_Wh", 0.0);
    soc_min = std::min(soc_min, j.value("battery_soc_final", 1.0));
    // the link over time: seconds in each state, through whom, and the
    // intervals of one route each
    double direct_s = 0, relayed_s = 0, none_s = 0;
    float margin_min = std::numeric_limits<float>::infinity();
    nlohmann::json via_s = nlohmann::json::object();
    nlohmann::json intervals = nlohmann::json::array();
    const size_t n = r.link_state.size();
    for (size_t k = 0; k < n; ++k) {
      (r.link_state[k] == kLinkDirect ? direct_s : r.link_state[k] == kLinkRelayed ? relayed_s : none_s) += sample_s;
      if (r.link_state[k] == kLinkRelayed) {
        const std::string& first = node_names[r.routes[r.link_route[k]][1]];
        via_s[first] = via_s.value(first, 0.0) + sample_s;
      }
      if (std::isfinite(r.link_margin_db[k])) margin_min = std::min(margin_min, r.link_margin_db[k]);
      if (k == 0 || r.link_route[k] != r.link_route[k - 1]) {
        if (!intervals.empty()) intervals.back()["to_s"] = r.link_t_s[k];
        const int16_t route = r.link_route[k];
        intervals.push_back({{"from_s", r.link_t_s[k]},
                             {"to_s", nullptr},
                             {"state", route < 0 ? "none" : r.routes[route].size() == 2 ? "direct" : "relayed"},
                             {"route", route < 0 ? nlohmann::json(nullptr) : nlohmann::json(RouteText(r.routes[route], node_names))}});
      }
    }
    if (!intervals.empty()) intervals.back()["to_s"] = sim_time_s;
    j["link"] = {{"samples", n},
                 {"direct_s", direct_s},
                 {"relayed_s", relayed_s},
                 {"none_s", none_s},
                 {"via_s", via_s},
                 {"margin_min_db", std::isfinite(margin_min) ? nlohmann::json(margin_min) : nlohmann::json(nullptr)},
                 {"lost_direct", std::count(r.link_state.begin(), r.link_state.end(), kLinkDirect) <
                                     static_cast<std::ptrdiff_t>(n)},
                 {"intervals", intervals}};
    // the budget over time: the path's worst hop at each sample (null: no link)
    nlohmann::json margins = nlohmann::json::array();
    for (size_t k = 0; k < n; ++k)
      margins.push_back(std::isfinite(r.link_margin_db[k]) ? nlohmann::json(std::round(r.link_margin_db[k] * 100) / 100)
                                                           : nlohmann::json(nullptr));
    j["link"]["margin_db"] = margins;
    list.push_back(j);
    // its path coloured by link state, one point a sample
    const vehicle::MissionSeries& se = r.mission->state().series;
    report::PlanView::Path path;
    path.label = a.name;
    const size_t m = std::min(se.x_m.size(), n);
    for (size_t k = 0; k < m; ++k) {
      path.x.push_back(se.x_m[k]);
      path.y.push_back(se.y_m[k]);
      path.state.push_back(r.link_state[k]);
    }
    view.paths.push_back(std::move(path));
  }
  report["distance_m"] = distance;
  report["waypoints_reached"] = reached;
  if (mp.power) {
    report["energy_consumed_Wh"] = consumed;
    report["energy_generated_Wh"] = generated;
    report["battery_soc_final"] = soc_min;
  }
  report["link_budget"] = {{"formula", "P_r = P_t + 2 G - 20 log10(4 pi d f / c) - L_sys (Friis, free space); "
                                       "margin = P_r - sensitivity; a hop is up when its antennas see each other "
                                       "over the terrain and its margin >= 0 dB"},
                           {"frequency_hz", mp.link.frequency_hz},
                           {"tx_power_dbm", mp.link.tx_power_dbm},
                           {"antenna_gain_dbi", mp.link.antenna_gain_dbi},
                           {"system_loss_db", mp.link.system_loss_db},
                           {"rx_sensitivity_dbm", mp.link.rx_sensitivity_dbm},
                           {"sample_period_s", sample_s}};
  report["base"] = {{"name", node_names[0]}, {"x_m", mp.base_x}, {"y_m", mp.base_y},
                    {"antenna_z_m", nodes[0].antenna.z()}};
  report["assets"] = list;

  // links.csv: each rover's route and margin at each sample
  report::PlotList plots;
  {
    std::ofstream out(options.out_dir / "links.csv");
    out << "t_s";
    for (const AssetRover& r : rovers) out << fmt::format(",{0}_link,{0}_route,{0}_margin_db", r.spec->name);
    out << "\n";
    const size_t n = rovers.front().link_state.size();
    for (size_t k = 0; k < n; ++k) {
      out << fmt::format("{:.2f}", rovers.front().link_t_s[k]);
      for (const AssetRover& r : rovers) {
        const int16_t route = r.link_route[k];
        out << fmt::format(",{},{},{}",
                           r.link_state[k] == kLinkDirect ? "direct" : r.link_state[k] == kLinkRelayed ? "relayed" : "none",
                           route < 0 ? "" : RouteText(r.routes[route], node_names),
                           route < 0 ? std::string() : fmt::format("{:.2f}", r.link_margin_db[k]));
      }
      out << "\n";
    }
  }
  if (config.GetBool("report.plots")) {
    if (habitat == assets.end()) view.marks.insert(view.marks.begin(), {mp.base_x, mp.base_y, "base"});
    view.state_legends = {"direct to the base", "relayed", "no link"};
    if (ground) {
      view.title = "Paths coloured by the link to the base";
      const terrain::TileCache* tiles = rovers.front().mission->tile_cache();
      const int level = terrain::LevelForSide(tiles->index(), 1024);
      const terrain::RgbImage relief = terrain::ShadedRelief(ground, level, 315, 30);
      view.background = relief.rgb;
      view.background_width = relief.width;
      view.background_height = relief.height;
      view.geometry = tiles->index().levels[level].geometry;
    } else {
      view.title = "Paths coloured by the link to the base (flat ground)";
    }
    report::WritePlanView(options.out_dir / "plan.png", view);
    plots.files.push_back("plan.png");
  }
  // each rover's own series and plots in its folder
  for (AssetRover& r : rovers) {
    const std::filesystem::path dir = options.out_dir / r.spec->name;
    std::filesystem::create_directories(dir);
    const report::PlotList p = r.mission->WriteSeriesAndPlots(dir, config.GetBool("report.plots"));
    for (const std::string& f : p.files) plots.files.push_back(r.spec->name + "/" + f);
    for (const std::string& f : p.not_drawn) plots.not_drawn.push_back(r.spec->name + "/" + f);
  }
  std::string telemetry_log_error;
  for (AssetRover& r : rovers) {
    r.telemetry.reset();
    if (!r.log) continue;
    r.log->Close();
    const io::TelemetryLogStats ls = r.log->stats();
    for (nlohmann::json& j : report["assets"])
      if (j["name"] == r.spec->name)
        j["telemetry_log"] = {{"file", r.log->file().string()}, {"samples_written", ls.written},
                              {"samples_lost", ls.lost}};
    if (!ls.error.empty()) telemetry_log_error = ls.error;
  }
  if (!plots.not_drawn.empty()) report["plots_not_drawn"] = plots.not_drawn;
  report::WriteJsonFile(options.out_dir / "report.json", report);
  report::WriteAssetsReport(options.out_dir / "report.md", report, plots);
  log::Info("done: {:.2f} s simulated in {:.2f} s wall (x{:.2f}), {} rovers, {} deadline misses; report {}",
            sim_time_s, wall_time_s, wall_time_s > 0 ? sim_time_s / wall_time_s : 0.0, rovers.size(),
            st.missed_cycles, (options.out_dir / "report.json").string());
  if (failure) std::rethrow_exception(failure);
  SELENE_THROW_UNLESS(telemetry_log_error.empty(), "{}", telemetry_log_error);
  return interrupted ? 130 : 0;
}

}  // namespace selene::session
