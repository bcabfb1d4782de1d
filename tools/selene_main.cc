// selene: the command line and composition root.
#include <algorithm>
#include <cmath>
#include <csignal>
#include <filesystem>
#include <cstdio>
#include <iostream>
#include <sstream>
#include <tuple>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "bench/bench_command.h"
#include "bench/bench_dds.h"
#include "bench/bench_predict.h"
#include "bench/bench_render.h"
#include "cli/render_command.h"
#include "bench/bench_rover.h"
#include "cli/can_command.h"
#include "cli/validate_command.h"
#include "bench/bench_terrain.h"
#include "session/assets.h"
#include "session/pilot.h"
#include "session/run.h"
#include "session/scenario_schema.h"
#include "sweep/sweep_command.h"
#include "cli/terrain_command.h"
#include "selene/runtime/check.h"
#include "selene/runtime/config.h"
#include "selene/runtime/data_dir.h"
#include "selene/runtime/ephemeris.h"
#include "selene/vehicle/regolith_thermal.h"
#include "selene/runtime/sim_time.h"
#include "selene/vehicle/vehicle_description.h"
#include <nlohmann/json.hpp>
#include "selene/runtime/log.h"
#include "selene/runtime/runtime_params.h"

namespace {

std::atomic<bool> g_stop{false};

// Parses "A,B[,C...]" (min..max numbers); throws selene::Error naming the
// option and the expected form.
std::vector<double> ParseNumbers(const std::string& text, size_t min, size_t max, const std::string& option,
                                 const char* form) {
  std::vector<double> out;
  std::istringstream in(text);
  std::string part;
  const auto bad = [&] { return selene::Error(fmt::format("{} '{}': expected {}", option, text, form)); };
  while (std::getline(in, part, ',')) {
    try {
      size_t used = 0;
      const double v = std::stod(part, &used);
      if (used != part.size() || !std::isfinite(v)) throw bad();
      out.push_back(v);
    } catch (const std::logic_error&) {
      throw bad();
    }
  }
  if (out.size() < min || out.size() > max) throw bad();
  return out;
}
extern "C" void OnSignal(int) { g_stop.store(true); }

// A "did you mean" for a command line CLI11 refused: the first word that is
// not a subcommand where one is required, and every long option the
// command it was given to does not know.
std::string ParseHint(CLI::App& app, int argc, char** argv) {
  CLI::App* cur = &app;
  std::string hint;
  bool chosen = false;  // a subcommand of cur was given
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg.rfind("--", 0) == 0) {
      const std::string name = arg.substr(2, arg.find('=') == std::string::npos ? std::string::npos : arg.find('=') - 2);
      std::vector<std::string> names;
      bool known = false;
      for (const CLI::App* a = cur; a != nullptr; a = a->get_parent()) {
        for (const CLI::Option* o : a->get_options()) {
          for (const auto& l : o->get_lnames()) {
            names.push_back(l);
            known = known || l == name;
          }
        }
      }
      if (!known) {
        const std::string s = selene::DidYouMean(names, name);
        hint += fmt::format("selene {}: unknown option '{}'{}\n", cur->get_name().empty() ? "" : cur->get_name(), arg,
                            s.empty() ? "" : "; did you mean '--" + s.substr(s.find('\'') + 1));
      }
      continue;
    }
    if (arg.rfind("-", 0) == 0) continue;
    const auto subs = cur->get_subcommands([&](CLI::App* a) { return a->get_name() == arg; });
    if (!subs.empty()) {
      cur = subs.front();
      chosen = false;
      continue;
    }
    if (!chosen && cur->get_require_subcommand_min() > 0) {
      std::vector<std::string> names;
      for (const CLI::App* a : cur->get_subcommands([](CLI::App*) { return true; })) names.push_back(a->get_name());
      std::string list;
      for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
      const std::string of = cur == &app ? "" : " of '" + cur->get_name() + "'";
      const std::string mean = selene::DidYouMean(names, arg);
      hint += fmt::format("selene: '{}' is not a command{}{} The commands{}: {}\n", arg, of,
                          mean.empty() ? "." : mean, of, list);
      break;
    }
    chosen = true;  // a positional argument
  }
  return hint;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace selene;
  // past a file size limit (ulimit -f) a write fails with EFBIG and is
  // reported by whoever wrote, as a full disk is; the default would kill the run
  std::signal(SIGXFSZ, SIG_IGN);
  CLI::App app{"Selene: real-time teleoperation simulator for lunar surface vehicles"};
  app.set_version_flag("--version", std::string("selene ") + SELENE_VERSION);
  app.require_subcommand(1);
  app.footer("Data (vehicle files, the console page, rules, scenarios): $SELENE_DATA_DIR, else share/selene beside "
             "the binary (a build tree), else ../share/selene (an install).");
  std::string log_level = "info";
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error or off")->capture_default_str();

  // a duration: a number of seconds, not negative
  const CLI::Validator kSeconds(
      [](std::string& text) -> std::string {
        char* end = nullptr;
        const double v = std::strtod(text.c_str(), &end);
        if (end == text.c_str() || *end != '\0' || !std::isfinite(v) || v < 0)
          return fmt::format("'{}' is not a duration: expected simulated seconds >= 0, e.g. 60", text);
        return {};
      },
      "SECONDS", "seconds");
  // run
  session::RunOptions run;
  bool batch = false, realtime = false;
  double duration = -1;
  int64_t seed = -1;
  std::string out_dir = "selene-out";
  auto* run_cmd = app.add_subcommand("run", "run a scenario and write OUT/report.json");
  run_cmd->add_option("scenario", run.scenario, "scenario file (YAML)")->required();
  auto* batch_flag = run_cmd->add_flag("--batch", batch, "run without sleeping, as fast as possible");
  run_cmd->add_flag("--realtime", realtime, "pace the loop by the wall clock")->excludes(batch_flag);
  run_cmd->add_option("--duration", duration, "simulated seconds (overrides time.duration_s)")->check(kSeconds);
  run_cmd->add_option("--out", out_dir, "output directory for report.json")->capture_default_str();
  run_cmd->add_option("--seed", seed, "random seed (overrides seed)");
  run_cmd->add_option("--set", run.overrides, "override a scenario key: --set key=value (repeatable)");
  auto* pilot_cmd = app.add_subcommand(
      "pilot", "record a joystick-style command trace: a modelled operator drives the scenario's multibody rover along "
               "a route, the commands go to a plan CSV (rover.command_file)");
  std::filesystem::path pilot_route, pilot_trace;
  session::PilotParams pilot_params;
  pilot_cmd->add_option("scenario", run.scenario, "scenario file (YAML) with rover.command: external")->required();
  pilot_cmd->add_option("--route", pilot_route, "route to follow: CSV x_m,y_m[,dwell_s] (dwell: a stop)")->required();
  pilot_cmd->add_option("--trace", pilot_trace, "command trace to write (CSV t_s,linear_m_s,yaw_rate_rad_s)")->required();
  pilot_cmd->add_option("--speed", pilot_params.cruise_m_s, "cruise speed (m/s)")->capture_default_str();
  pilot_cmd->add_option("--pilot-seed", pilot_params.seed, "seed of the operator's unsteadiness")->capture_default_str();
  pilot_cmd->add_option("--out", out_dir, "output directory for the run's report")->capture_default_str();
  pilot_cmd->add_option("--duration", duration, "simulated seconds (overrides time.duration_s)")->check(kSeconds);
  pilot_cmd->add_option("--set", run.overrides, "override a scenario key: --set key=value (repeatable)");
  auto* replay_cmd = app.add_subcommand(
      "replay", "run a scenario with the velocity commands of a recording (MCAP) at their recorded times");
  replay_cmd->add_option("recording", run.replay_file, "MCAP file (io.dds.record writes OUT/dds.mcap)")->required();
  replay_cmd->add_option("--scenario", run.scenario, "scenario file (YAML) with rover.command: external")->required();
  replay_cmd->add_option("--out", out_dir, "output directory for report.json")->capture_default_str();
  replay_cmd->add_option("--duration", duration, "simulated seconds (overrides time.duration_s)")->check(kSeconds);
  replay_cmd->add_option("--set", run.overrides, "override a scenario key: --set key=value (repeatable)");
  replay_cmd->add_flag("--batch", batch, "run without sleeping, as fast as possible");

  // sweep
  sweep::SweepOptions sweep;
  std::string sweep_backend;
  int sweep_workers = 0;
  int64_t sweep_task = -1;
  auto* sweep_cmd = app.add_subcommand(
      "sweep", "parametric Monte Carlo runs of a scenario (local process pool or a Slurm job array), with statistics");
  sweep_cmd->add_option("sweep", sweep.sweep_file, "sweep file (YAML): scenario, runs, seed, parameters, figures")
      ->required();
  sweep_cmd->add_option("--out", sweep.out_dir, "output directory (runs/, sweep.json, summary.md, plots)")
      ->capture_default_str();
  sweep_cmd->add_option("--backend", sweep_backend, "local or slurm (overrides the file's backend.kind)");
  sweep_cmd->add_option("--workers", sweep_workers, "local: runs at a time (0: the cores; overrides backend.workers)");
  sweep_cmd->add_option("--task", sweep_task, "run only run I and record it (what each Slurm array task does)");
  sweep_cmd->add_flag("--aggregate", sweep.aggregate_only, "summarise OUT/runs as they are, running nothing");

  // drive
  session::DriveOptions drive_opt;
  std::string drive_scenario;  // empty: the data folder's default scenario, found only when it is driven
  auto* drive_cmd = app.add_subcommand(
      "drive", "drive the multibody rover in real time from the operator console across the Earth-Moon link");
  drive_cmd->add_option("scenario", drive_scenario,
                        "scenario file (YAML); default: tools/scenarios/default.yaml of the data folder");
  drive_cmd->add_option("--port", drive_opt.port, "console port (HTTP and WebSocket; 0: any free)")->capture_default_str();
  drive_cmd->add_option("--bind", drive_opt.bind_address, "console address (binding beyond loopback is explicit)")
      ->capture_default_str();
  drive_cmd->add_option("--token", drive_opt.token, "require ?token=... on WebSocket connections");
  drive_cmd->add_option("--joystick", drive_opt.joystick, "a joystick (/dev/input/js* or /dev/input/event*)");
  drive_cmd->add_option("--teleop", drive_opt.teleop_file, "joystick mapping (default hmi_bridge/config/teleop_xbox360.yaml)");
  drive_cmd->add_option("--duration", duration, "simulated seconds (overrides time.duration_s)")->check(kSeconds);
  drive_cmd->add_option("--out", out_dir, "output directory for report.json")->capture_default_str();
  drive_cmd->add_option("--set", run.overrides, "override a scenario key: --set key=value (repeatable)");

  // render
  cli::RenderOptions render_opt;
  std::string render_pose, render_eye, render_target, render_size;
  auto* render_cmd = app.add_subcommand("render", "render one frame of a scenario's camera (PNG or JPEG)");
  render_cmd->add_option("scenario", render_opt.scenario, "scenario file (YAML)")->required();
  render_cmd->add_option("--time", render_opt.time, "seconds after the scenario's epoch, or a UTC instant (ISO 8601)")
      ->capture_default_str();
  render_cmd->add_option("--pose", render_pose, "rover at X,Y (m) heading YAW (deg from east); default: the start");
  render_cmd->add_option("--camera", render_opt.camera, "mast, chase or free (default: render.camera)");
  render_cmd->add_option("--eye", render_eye, "free camera position X,Y,Z (m)");
  render_cmd->add_option("--target", render_target, "free camera target X,Y,Z (m)");
  render_cmd->add_option("--size", render_size, "image size WxH (default: render.width x render.height)");
  render_cmd->add_option("--out", render_opt.out, "image file (.png, .jpg)")->capture_default_str();
  render_cmd->add_option("--radiance", render_opt.radiance_out, "also write the linear radiance (W/m^2/sr, .tiff)");
  render_cmd->add_option("--set", render_opt.overrides, "override a scenario key: --set key=value (repeatable)");
  render_cmd->add_flag("--json", render_opt.json, "print the frame's figures as JSON");

  // bench loop
  auto* bench_cmd = app.add_subcommand("bench", "benchmarks");
  bench_cmd->require_subcommand(1);
  bench::BenchLoopOptions bench;
  bool bench_json = false;
  auto* bench_loop = bench_cmd->add_subcommand("loop", "fixed-rate loop jitter on the wall clock");
  bench_loop->add_option("--rate", bench.rate_hz, "loop rate in Hz")->capture_default_str();
  bench_loop->add_option("--duration", bench.duration_s, "seconds to run")->capture_default_str();
  bench_loop->add_option("--spin-us", bench.spin_us, "busy-wait before each deadline (us)")->capture_default_str();
  bench_loop->add_option("--nap-us", bench.nap_us, "longest single sleep (us, 0: one per cycle)")->capture_default_str();
  bench_loop->add_option("--work-us", bench.work_us, "busy work inside each step (us)")->capture_default_str();
  bench_loop->add_option("--priority", bench.realtime.fifo_priority, "SCHED_FIFO priority (0: none)");
  bench_loop->add_option("--cpu", bench.realtime.cpu, "pin to this CPU (-1: none)");
  bench_loop->add_flag("--lock-memory", bench.realtime.lock_memory, "mlockall before running");
  bench_loop->add_flag("--json", bench_json, "print the figures as JSON");

  auto* bench_terrain = bench_cmd->add_subcommand("terrain", "large-DEM benchmark phases (one process each)");
  bench_terrain->require_subcommand(1);
  int bt_size = 4096;
  double bt_spacing = 1.0, bt_budget_mb = 256;
  std::string bt_file, bt_cache;
  auto* bt_make = bench_terrain->add_subcommand("make", "write an uncompressed Float32 GeoTIFF of a known surface");
  bt_make->add_option("--size", bt_size, "posts per side")->capture_default_str();
  bt_make->add_option("--spacing", bt_spacing, "post spacing (m)")->capture_default_str();
  bt_make->add_option("--out", bt_file, "GeoTIFF to write")->required();
  auto* bt_import = bench_terrain->add_subcommand("import", "import a DEM, report MB/s and peak RSS");
  bt_import->add_option("dem", bt_file, "DEM file")->required();
  bt_import->add_option("--out", bt_cache, "cache directory")->required();
  auto* bt_traverse = bench_terrain->add_subcommand("traverse", "moving query point with a cache budget");
  bt_traverse->add_option("cache", bt_cache, "cache directory (from bench terrain import)")->required();
  bt_traverse->add_option("--budget-mb", bt_budget_mb, "tile cache budget (MB)")->capture_default_str();

  std::string br_vehicle;  // empty: the data folder's LER
  double br_step = 0, br_distance = 100;
  int br_repeats = 3;
  auto* bench_rover = bench_cmd->add_subcommand("rover", "batch real-time factor of the multibody rover on rough terrain");
  bench_rover->add_option("--vehicle", br_vehicle, "vehicle file (default: vehicle/models/ler.yaml of the data folder)");
  bench_rover->add_option("--step", br_step, "physics step in s (default: the validated one)");
  bench_rover->add_option("--distance", br_distance, "metres to drive")->capture_default_str();
  bench_rover->add_option("--repeats", br_repeats, "runs; the median is reported")->capture_default_str();
  std::string br_contact = "both";
  bench_rover->add_option("--contact", br_contact, "rigid, soil or both (side by side)")->capture_default_str();
  auto* bench_soil = bench_cmd->add_subcommand(
      "soil", "wheel-soil model: ns per wheel-step, rolling resistance, stall grade of the vehicle");
  bench_soil->add_option("--vehicle", br_vehicle, "vehicle file (default: vehicle/models/ler.yaml of the data folder)");
  bench_soil->add_option("--repeats", br_repeats, "timing runs; the median is reported")->capture_default_str();

  // validate, bench can
  std::string val_log, val_rules, val_out = "selene-out";
  auto* validate_cmd = app.add_subcommand("validate", "check the commands of a CAN log (candump -l), an MCAP recording or a plan (.csv, run on --scenario) "
      "against the rules");
  validate_cmd->add_option("log", val_log, "candump -l log, or a .mcap recording (its Twist commands)")->required();
  validate_cmd->add_option("--rules", val_rules, "rules file (YAML; default io/can/rules.yaml)");
  validate_cmd->add_option("--out", val_out, "output directory for validation.json")->capture_default_str();
  std::string val_scenario;
  validate_cmd->add_option("--scenario", val_scenario, "for a plan (.csv): the scenario to run it on");
  int bc_frames = 2'000'000, bc_repeats = 5;
  bench::BenchPredictOptions bp;
  bool bp_flat = false;
  auto* bench_predict = bench_cmd->add_subcommand(
      "predict", "predictive-display accuracy: predicted vs true pose when commands arrive over the Earth-Moon link");
  bench_predict->add_option("--minutes", bp.minutes, "simulated drive")->capture_default_str();
  bench_predict->add_option("--speed", bp.speed_m_s, "operator's cruise speed (m/s)")->capture_default_str();
  bench_predict->add_option("--rtt", bp.round_trip_s, "round trip (s), half each way")->capture_default_str();
  bench_predict->add_option("--jitter", bp.jitter_s, "link jitter each way (s, standard deviation)")->capture_default_str();
  bench_predict->add_option("--seed", bp.seed, "terrain and link seed")->capture_default_str();
  bench_predict->add_flag("--flat", bp_flat, "flat ground instead of rough synthetic terrain");
  bench_predict->add_option("--frames", bp.frames, "predicted views rendered and compared with the truth (0: none)")
      ->capture_default_str();
  bench_predict->add_option("--frames-dir", bp.frames_dir, "write each comparison's truth, predicted and delayed views (PNG)");
  std::string brn_sizes = "1280x720,640x480";
  bench::BenchRenderOptions brn;
  bool brn_no_shadows = false, brn_prepass = false;
  auto* bench_render = bench_cmd->add_subcommand(
      "render", "frames per second of a mast-camera view over rough terrain with shadows, and LOS query latency");
  bench_render->add_option("--sizes", brn_sizes, "image sizes WxH, comma-separated (side by side)")->capture_default_str();
  bench_render->add_option("--frames", brn.frames, "timed frames per size")->capture_default_str();
  bench_render->add_option("--los", brn.los_queries, "line-of-sight queries")->capture_default_str();
  bench_render->add_flag("--soft-shadows", brn.soft_shadows, "soft shadows from the Sun's disc");
  bench_render->add_flag("--no-shadows", brn_no_shadows, "no Sun shadows");
  bench_render->add_flag("--prepass", brn_prepass, "lay depth first, then shade each pixel once");
  bench_render->add_flag("--auto-exposure", brn.auto_exposure, "meter every frame as the scenarios' cameras do");
  bench_render->add_option("--lod-tolerance", brn.lod_tolerance_px, "screen-space error allowed (px)");
  bench_render->add_option("--budget", brn.triangle_budget, "terrain triangles per view");
  bench_render->add_option("--rock-range", brn.rock_range_m, "rocks drawn within (m)");
  bench_render->add_option("--reflectance", brn.reflectance, "lambert, lunar_lambert or hapke")->capture_default_str();
  std::string brn_pipeline = "1280x720";
  bench_render->add_option("--pipeline", brn_pipeline,
                           "the predicted-view pipeline (full renders, time-warped frames between) at WxH; none: skip")
      ->capture_default_str();
  bench_render->add_option("--pipeline-seconds", brn.pipeline_seconds, "its real-time run (s)")->capture_default_str();
  bench_render->add_option("--display-hz", brn.display_hz, "its displayed frame rate asked (Hz)")->capture_default_str();
  bench_render->add_option("--warp-samples", brn.warp_samples, "poses whose warps are compared with full renders")
      ->capture_default_str();
  bench_render->add_option("--source-scale", brn.source_scale,
                           "full renders at this fraction of the pipeline's size, warped up to it")
      ->capture_default_str();
  auto* bench_can = bench_cmd->add_subcommand("can", "frames per second of the CAN decoder and validator, one core");
  bench_can->add_option("--frames", bc_frames, "frames per run")->capture_default_str();
  bench_can->add_option("--repeats", bc_repeats, "runs; the median is reported")->capture_default_str();
  bench::BenchDdsOptions bd;
  std::string bd_rates = "100,1000";
  auto* bench_dds = bench_cmd->add_subcommand(
      "dds", "command latency over DDS on loopback: a peer's Twist to the tick that latches it and the odometry "
             "that carries it, and /clock and /tf delivery, at each loop rate");
  bench_dds->add_option("--rates", bd_rates, "loop rates in Hz, comma-separated (one after the other)")
      ->capture_default_str();
  bench_dds->add_option("--seconds", bd.seconds, "seconds of commands per rate")->capture_default_str();
  bench_dds->add_option("--publish-hz", bd.publish_hz, "the peer's mean command rate (random intervals)")
      ->capture_default_str();
  bench_dds->add_option("--spin-us", bd.spin_us, "the loop's busy-wait before each deadline (us)")->capture_default_str();
  bench_dds->add_option("--domain", bd.domain_id, "DDS domain (-1: one of 201..230 from the process id)")
      ->capture_default_str();
  // the peer of bench dds, in a process of its own (not for people: no help entry)
  bench::BenchDdsPeerOptions bdp;
  auto* bench_dds_peer = bench_cmd->add_subcommand("dds-peer", "")->group("");
  bench_dds_peer->add_option("--domain", bdp.domain_id)->required();
  bench_dds_peer->add_option("--ns", bdp.ns)->required();
  bench_dds_peer->add_option("--publish-hz", bdp.publish_hz)->required();
  bench_dds_peer->add_option("--seconds", bdp.seconds)->required();
  bench_dds_peer->add_option("--seed", bdp.seed);

  // ephemeris
  std::string eph_utc, eph_site;
  cli::CanFloodOptions flood;
  auto* can_cmd = app.add_subcommand("can", "CAN tools");
  can_cmd->require_subcommand(1);
  auto* flood_cmd = can_cmd->add_subcommand(
      "flood", "flood a CAN interface at a frame rate (default: a saturated 1 Mbit/s bus) and print what was sent (JSON)");
  flood_cmd->add_option("--iface", flood.interface, "CAN interface")->capture_default_str();
  flood_cmd->add_option("--rate", flood.rate_hz, "frames per second")->capture_default_str();
  flood_cmd->add_option("--seconds", flood.seconds, "how long")->capture_default_str();
  flood_cmd->add_option("--mix", flood.mix,
                        "garbage: valid CMD_VEL with wrong DLC, unknown ids, bad checksums and counters, out-of-range "
                        "values and error frames; valid: CMD_VEL only")
      ->capture_default_str();
  flood_cmd->add_option("--min-batch", flood.min_batch, "frames due before a sendmmsg() goes (1..64)")
      ->capture_default_str();
  auto* eph_cmd = app.add_subcommand("ephemeris", "Sun and Earth seen from the Moon at a UTC instant (JSON)");
  eph_cmd->add_option("--utc", eph_utc, "UTC instant, ISO 8601 (1950..2100)")->required();
  eph_cmd->add_option("--site", eph_site, "LAT,LON[,HEIGHT_M] on the Moon (east longitude)");

  // thermal: the regolith's surface temperature at a site
  std::string th_utc, th_site;
  double th_slope = 0, th_azimuth = 0;
  int th_lunations = vehicle::RegolithSpinUp{}.lunations;
  auto* thermal_cmd = app.add_subcommand(
      "thermal", "regolith surface temperature at a site and UTC instant, 1-D conduction after Hayne et al. 2017 (JSON)");
  thermal_cmd->add_option("--site", th_site, "LAT,LON on the Moon (east longitude, degrees)")->required();
  thermal_cmd->add_option("--utc", th_utc, "UTC instant, ISO 8601 (the spin-up before it must lie after 1950)")
      ->required();
  thermal_cmd->add_option("--slope", th_slope, "surface tilt in degrees [0, 90)")->capture_default_str();
  thermal_cmd->add_option("--azimuth", th_azimuth, "direction the slope faces, degrees from north through east")
      ->capture_default_str();
  thermal_cmd->add_option("--lunations", th_lunations, "spin-up length in synodic months before the instant")
      ->capture_default_str();

  // scenario schema / check
  auto* scen_cmd = app.add_subcommand("scenario", "scenario files");
  scen_cmd->require_subcommand(1);
  auto* schema_cmd = scen_cmd->add_subcommand("schema", "list every scenario key with default, unit and range");
  bool schema_markdown = false;
  schema_cmd->add_flag("--markdown", schema_markdown, "as a Markdown page (docs/scenario-keys.md)");
  std::string check_file;
  std::vector<std::string> check_sets;
  auto* check_cmd = scen_cmd->add_subcommand("check", "validate a scenario file without running it");
  check_cmd->add_option("scenario", check_file, "scenario file (YAML)")->required();
  check_cmd->add_option("--set", check_sets, "override a scenario key: --set key=value");

  // terrain
  auto* terrain_cmd = app.add_subcommand("terrain", "DEM import, terrain caches and maps");
  terrain_cmd->require_subcommand(1);
  cli::TerrainImportOptions import;
  std::string center;
  double half_extent = 0, spacing = 0;
  auto* import_cmd = terrain_cmd->add_subcommand("import", "convert a DEM (any GDAL format) into a tiled cache");
  import_cmd->add_option("input", import.input, "DEM file")->required();
  import_cmd->add_option("--out", import.out, "cache directory to write")->required();
  import_cmd->add_option("--center", center, "LAT,LON of the local frame (geographic DEMs)");
  import_cmd->add_option("--half-extent", half_extent, "half-width in m of the area to cut out (geographic DEMs)");
  import_cmd->add_option("--spacing", spacing, "post spacing in m of a reprojected DEM");
  import_cmd->add_flag("--fill-nodata", import.read.fill_nodata, "fill holes (marked as filled)");
  import_cmd->add_flag("--local-frame", import.read.local_frame,
                       "reproject a projected DEM into the local frame centred on it (true scale at its centre)");
  import_cmd->add_option("--tile-size", import.tile_size, "cells per tile side")->capture_default_str();
  int64_t import_memory_mb = terrain::kDefaultImportMemoryBytes >> 20;
  import_cmd
      ->add_option("--memory-mb", import_memory_mb,
                   "memory budget of the import in MiB: a projected DEM is read in windows and its levels built "
                   "within it, whatever its width (GDAL's 64 MiB block cache comes on top); a DEM held whole "
                   "(reprojected, --fill-nodata) must fit it")
      ->check(CLI::Range(int64_t{1}, int64_t{1} << 30))
      ->capture_default_str();
  std::string info_path;
  auto* info_cmd = terrain_cmd->add_subcommand("info", "describe a cache directory or a DEM file (JSON)");
  info_cmd->add_option("path", info_path, "cache directory or DEM file")->required();
  std::string map_cache, map_png;
  double max_slope = 45, sun_az = 315, sun_el = 30;
  int map_level = -1;
  auto* slope_cmd = terrain_cmd->add_subcommand("slope", "slope map PNG with a legend in degrees");
  slope_cmd->add_option("cache", map_cache, "cache directory")->required();
  slope_cmd->add_option("--png", map_png, "PNG file to write")->required();
  slope_cmd->add_option("--max-deg", max_slope, "slope at the top of the colour scale")->capture_default_str();
  slope_cmd->add_option("--level", map_level, "pyramid level (default: the finest up to 4096 px)");
  std::string refine_center, refine_out;
  double refine_half = 50, refine_spacing = 0.05;
  int64_t refine_seed = 1;
  bool refine_no_detail = false;
  auto* refine_cmd = terrain_cmd->add_subcommand("refine", "procedural detail on demand: refine a window into a new cache");
  refine_cmd->add_option("cache", map_cache, "cache directory")->required();
  refine_cmd->add_option("--center", refine_center, "X,Y of the window centre (m, the cache's frame)")->required();
  refine_cmd->add_option("--half", refine_half, "half-width of the window (m)")->capture_default_str();
  refine_cmd->add_option("--spacing", refine_spacing, "post spacing of the refined grid (m)")->capture_default_str();
  refine_cmd->add_option("--seed", refine_seed, "seed of the detail")->capture_default_str();
  refine_cmd->add_flag("--no-detail", refine_no_detail, "bicubic only, no procedural detail");
  refine_cmd->add_option("--out", refine_out, "cache directory to write")->required();
  cli::TerrainSynthOptions synth;
  std::string synth_site;
  auto* synth_cmd = terrain_cmd->add_subcommand("synth", "synthetic lunar terrain: fBm, craters, rocks (seeded)");
  auto& sp = synth.params;
  synth_cmd->add_option("--size", sp.size, "posts per side (16..8192)")->capture_default_str();
  synth_cmd->add_option("--spacing", sp.spacing_m, "post spacing (m)")->capture_default_str();
  synth_cmd->add_option("--seed", sp.seed, "random seed")->capture_default_str();
  synth_cmd->add_option("--hurst", sp.hurst, "Hurst exponent H of the fBm base (D = 3 - H)")->capture_default_str();
  synth_cmd->add_option("--fbm-rms", sp.fbm_rms_m, "RMS height of the fBm base (m)")->capture_default_str();
  synth_cmd->add_option("--crater-density", sp.crater_density_c, "c in N(>=D) = c D^-b per m^2")->capture_default_str();
  synth_cmd->add_option("--crater-b", sp.crater_b, "b in N(>=D) = c D^-b")->capture_default_str();
  synth_cmd->add_option("--crater-min", sp.crater_min_diameter_m, "smallest crater (m)")->capture_default_str();
  synth_cmd->add_option("--crater-max", sp.crater_max_diameter_m, "largest crater (m)")->capture_default_str();
  synth_cmd->add_option("--rock-density", sp.rock_density_scale, "x the Surveyor 3 counts")->capture_default_str();
  synth_cmd->add_flag("--lava-flow", sp.lava_flow, "add a lava-flow edge (Black Point analog)");
  synth_cmd->add_option("--lava-height", sp.lava_flow_height_m, "flow height above the plain (m)")->capture_default_str();
  synth_cmd->add_option("--site", synth_site, "LAT,LON of the local frame on the Moon (default 0,0)");
  synth_cmd->add_option("--out", synth.geotiff, "GeoTIFF to write (plus .craters.csv, .rocks.csv)");
  synth_cmd->add_option("--cache", synth.cache, "terrain cache directory to write");
  auto* relief_cmd = terrain_cmd->add_subcommand("relief", "shaded-relief PNG");
  relief_cmd->add_option("cache", map_cache, "cache directory")->required();
  relief_cmd->add_option("--png", map_png, "PNG file to write")->required();
  relief_cmd->add_option("--sun-azimuth", sun_az, "deg from north, clockwise")->capture_default_str();
  relief_cmd->add_option("--sun-elevation", sun_el, "deg above the horizon")->capture_default_str();
  relief_cmd->add_option("--level", map_level, "pyramid level (default: the finest up to 4096 px)");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version exit 0; a command line that is wrong exits 2
    // (a usage error, as getopt tools do), with a hint where there is one
    if (app.exit(e) == 0) return 0;
    std::fputs(ParseHint(app, argc, argv).c_str(), stderr);
    return 2;
  }

  try {
    log::SetLevel(log::ParseLevel(log_level));
    if (*run_cmd || *replay_cmd) {
      if (batch) run.batch = true;
      if (realtime) run.batch = false;
      if (duration >= 0 || run_cmd->count("--duration") || replay_cmd->count("--duration")) run.duration_s = duration;
      if (run_cmd->count("--seed")) run.seed = seed;
      run.out_dir = out_dir;
      // an explicit --log-level wins over the scenario's log.level
      if (app.count("--log-level")) run.overrides.push_back("log.level=" + log_level);
      run.stop = &g_stop;
      std::signal(SIGINT, OnSignal);
      std::signal(SIGTERM, OnSignal);
      return session::RunScenario(run);
    }
    if (*sweep_cmd) {
      if (sweep_cmd->count("--backend")) sweep.backend = sweep_backend;
      if (sweep_cmd->count("--workers")) sweep.workers = sweep_workers;
      if (sweep_cmd->count("--task")) sweep.task = sweep_task;
      sweep.stop = &g_stop;
      std::signal(SIGINT, OnSignal);
      std::signal(SIGTERM, OnSignal);
      return sweep::SweepCommand(sweep);
    }
    if (*pilot_cmd) {
      if (pilot_cmd->count("--duration")) run.duration_s = duration;
      run.out_dir = out_dir;
      run.stop = &g_stop;
      std::signal(SIGINT, OnSignal);
      std::signal(SIGTERM, OnSignal);
      return session::RecordPilotTrace(run, pilot_route, pilot_trace, pilot_params);
    }
    if (*drive_cmd) {
      // the multibody rover, driven from the console, in real time; the
      // scenario's own vehicle file when it names one
      if (drive_scenario.empty()) drive_scenario = DataFile("tools/scenarios/default.yaml").string();
      const Config plain = session::LoadScenario(drive_scenario, run.overrides);
      std::vector<std::string> sets = {"rover.model=multibody", "rover.command=external", "loop.mode=realtime"};
      if (plain.GetString("rover.vehicle_file").empty())
        sets.push_back("rover.vehicle_file=" + vehicle::DefaultVehicleFile().string());
      sets.insert(sets.end(), run.overrides.begin(), run.overrides.end());
      run.overrides = sets;
      run.scenario = drive_scenario;
      if (drive_cmd->count("--duration")) run.duration_s = duration;
      run.out_dir = out_dir;
      if (app.count("--log-level")) run.overrides.push_back("log.level=" + log_level);
      run.drive = drive_opt;
      run.stop = &g_stop;
      std::signal(SIGINT, OnSignal);
      std::signal(SIGTERM, OnSignal);
      return session::RunScenario(run);
    }
    if (*bench_loop) {
      const auto j = bench::BenchLoop(bench);
      if (bench_json) {
        std::cout << j.dump(2) << "\n";
      } else {
        const auto& jit = j["jitter_us"];
        const auto& stp = j["step_time_us"];
        std::cout << fmt::format(
            "loop {} Hz for {} s: {} ticks, {} deadline misses ({} overruns)\n"
            "  jitter     p50 {:.1f} us  p99 {:.1f} us  p99.9 {:.1f} us  max {:.1f} us\n"
            "  period err p50 {:.1f} us  p99 {:.1f} us  p99.9 {:.1f} us  max {:.1f} us\n"
            "  step time  p50 {:.1f} us  p99 {:.1f} us  p99.9 {:.1f} us  max {:.1f} us\n",
            j["rate_hz"].get<double>(), j["duration_s"].get<double>(), j["ticks"].get<int64_t>(),
            j["deadline_misses"].get<int64_t>(), j["overruns"].get<int64_t>(), jit["p50"].get<double>(),
            jit["p99"].get<double>(), jit["p999"].get<double>(), jit["max"].get<double>(),
            j["period_error_us"]["p50"].get<double>(), j["period_error_us"]["p99"].get<double>(),
            j["period_error_us"]["p999"].get<double>(), j["period_error_us"]["max"].get<double>(), stp["p50"].get<double>(),
            stp["p99"].get<double>(), stp["p999"].get<double>(), stp["max"].get<double>());
      }
      return 0;
    }
    if (*import_cmd) {
      if (!center.empty()) {
        const auto ll = ParseNumbers(center, 2, 2, "--center", "LAT,LON in degrees");
        import.read.center_lat_deg = ll[0];
        import.read.center_lon_deg = ll[1];
      }
      if (import_cmd->count("--half-extent")) import.read.half_extent_m = half_extent;
      if (import_cmd->count("--spacing")) import.read.spacing_m = spacing;
      import.read.memory_budget_bytes = import_memory_mb << 20;
      std::cout << cli::TerrainImport(import) << "\n";
      return 0;
    }
    if (*info_cmd) {
      std::cout << cli::TerrainInfo(info_path) << "\n";
      return 0;
    }
    if (*synth_cmd) {
      if (!synth_site.empty()) {
        const auto ll = ParseNumbers(synth_site, 2, 2, "--site", "LAT,LON in degrees");
        synth.site_lat_deg = ll[0];
        synth.site_lon_deg = ll[1];
      }
      std::cout << cli::TerrainSynth(synth) << "\n";
      return 0;
    }
    if (*refine_cmd) {
      const auto c = ParseNumbers(refine_center, 2, 2, "--center", "X,Y in metres");
      std::cout << cli::TerrainRefine(map_cache, c[0], c[1], refine_half, refine_spacing,
                                      static_cast<uint64_t>(refine_seed), !refine_no_detail, refine_out)
                << "\n";
      return 0;
    }
    if (*slope_cmd) {
      std::cout << cli::TerrainSlopePng(map_cache, map_png, max_slope,
                                        map_level >= 0 ? std::optional<int>(map_level) : std::nullopt)
                << "\n";
      return 0;
    }
    if (*relief_cmd) {
      std::cout << cli::TerrainReliefPng(map_cache, map_png, sun_az, sun_el,
                                         map_level >= 0 ? std::optional<int>(map_level) : std::nullopt)
                << "\n";
      return 0;
    }
    if (*bench_rover) {
      if (br_vehicle.empty()) br_vehicle = vehicle::DefaultVehicleFile().string();
      const auto j = bench::BenchRover(br_vehicle, br_step, br_distance, br_repeats, br_contact);
      std::cout << j.dump(2) << "\n";
      std::cerr << bench::BenchSummary("rover", j);
      return 0;
    }
    auto parse_size = [](const std::string& text, const char* what) {
      int w = 0, h = 0;
      char x = 0, extra = 0;
      if (std::sscanf(text.c_str(), "%d%c%d%c", &w, &x, &h, &extra) != 3 || x != 'x' || w < 1 || h < 1)
        throw Error(fmt::format("{} '{}': expected WxH, e.g. 1280x720", what, text));
      return std::pair<int, int>(w, h);
    };
    if (*render_cmd) {
      if (!render_pose.empty()) {
        const std::vector<double> v = ParseNumbers(render_pose, 2, 3, "--pose", "X,Y[,YAW_DEG]");
        render_opt.pose = Eigen::Vector3d(v[0], v[1], v.size() > 2 ? v[2] : 0.0);
      }
      if (!render_eye.empty()) {
        const std::vector<double> v = ParseNumbers(render_eye, 3, 3, "--eye", "X,Y,Z");
        render_opt.eye = Eigen::Vector3d(v[0], v[1], v[2]);
      }
      if (!render_target.empty()) {
        const std::vector<double> v = ParseNumbers(render_target, 3, 3, "--target", "X,Y,Z");
        render_opt.target = Eigen::Vector3d(v[0], v[1], v[2]);
      }
      if (!render_size.empty()) render_opt.size = parse_size(render_size, "--size");
      return cli::RenderFrame(render_opt);
    }
    if (*bench_predict) {
      bp.rough = !bp_flat;
      const auto j = bench::BenchPredict(bp);
      std::cout << j.dump(2) << "\n";
      std::cerr << bench::BenchSummary("predict", j);
      return 0;
    }
    if (*bench_render) {
      brn.sizes.clear();
      std::stringstream ss(brn_sizes);
      for (std::string part; std::getline(ss, part, ',');) brn.sizes.push_back(parse_size(part, "--sizes"));
      brn.shadows = !brn_no_shadows;
      brn.depth_prepass = brn_prepass;
      if (brn_pipeline == "none") {
        brn.pipeline_width = brn.pipeline_height = 0;
      } else {
        std::tie(brn.pipeline_width, brn.pipeline_height) = parse_size(brn_pipeline, "--pipeline");
      }
      if (!(brn.pipeline_seconds > 0 && brn.pipeline_seconds <= 600 && brn.display_hz > 0 && brn.display_hz <= 240 &&
            brn.warp_samples >= 1 && brn.source_scale > 0 && brn.source_scale <= 1))
        throw Error("bench render: --pipeline-seconds must lie in (0, 600], --display-hz in (0, 240], "
                    "--warp-samples >= 1 and --source-scale in (0, 1]");
      const auto j = bench::BenchRender(brn);
      std::cout << j.dump(2) << "\n";
      std::cerr << bench::BenchSummary("render", j);
      return 0;
    }
    if (*validate_cmd) return cli::ValidateCommand(val_log, val_rules, val_out, val_scenario);
    if (*bench_can) {
      const auto j = cli::BenchCan(bc_frames, bc_repeats);
      std::cout << j.dump(2) << "\n";
      std::cerr << bench::BenchSummary("can", j);
      return 0;
    }
    if (*bench_dds) {
      bd.rates_hz = ParseNumbers(bd_rates, 1, 8, "--rates", "1 to 8 rates in Hz, comma-separated");
      // the peer is this binary again, in a process of its own
      std::error_code ec;
      const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
      if (ec) throw Error(fmt::format("bench dds: cannot find this binary (/proc/self/exe): {}", ec.message()));
      bd.peer_command = {self.string(), "bench", "dds-peer"};
      const auto j = bench::BenchDds(bd);
      std::cout << j.dump(2) << "\n";
      std::cerr << bench::BenchSummary("dds", j);
      return 0;
    }
    if (*bench_dds_peer) return bench::BenchDdsPeer(bdp);
    if (*flood_cmd) {
      std::cout << cli::CanFlood(flood).dump(2) << "\n";
      return 0;
    }
    if (*bench_soil) {
      if (br_vehicle.empty()) br_vehicle = vehicle::DefaultVehicleFile().string();
      const auto j = bench::BenchSoil(br_vehicle, br_repeats);
      std::cout << j.dump(2) << "\n";
      std::cerr << bench::BenchSummary("soil", j);
      return 0;
    }
    if (*bt_make) {
      std::cout << bench::BenchTerrainMake(bt_size, bt_spacing, bt_file).dump() << "\n";
      return 0;
    }
    if (*bt_import) {
      std::cout << bench::BenchTerrainImport(bt_file, bt_cache).dump() << "\n";
      return 0;
    }
    if (*bt_traverse) {
      std::cout << bench::BenchTerrainTraverse(bt_cache, static_cast<int64_t>(bt_budget_mb * 1e6)).dump() << "\n";
      return 0;
    }
    if (*eph_cmd) {
      const MoonEphemeris e = ComputeMoonEphemeris(ParseUtcIso8601(eph_utc));
      nlohmann::json j = {{"utc", FormatUtcIso8601(ParseUtcIso8601(eph_utc))},
                          {"subsolar_lat_deg", e.subsolar_lat_deg},
                          {"subsolar_lon_deg", e.subsolar_lon_deg},
                          {"subearth_lat_deg", e.subearth_lat_deg},
                          {"subearth_lon_deg", e.subearth_lon_deg},
                          {"sun_distance_km", e.sun_distance_km},
                          {"earth_distance_km", e.earth_distance_km}};
      if (!eph_site.empty()) {
        std::vector<double> v = ParseNumbers(eph_site, 2, 3, "--site", "LAT,LON[,HEIGHT_M] in degrees and metres");
        v.resize(3, 0.0);
        const Horizontal sun = SiteHorizontal(e.sun_km, v[0], v[1], v[2]);
        const Horizontal earth = SiteHorizontal(e.earth_km, v[0], v[1], v[2]);
        j["site"] = {{"lat_deg", v[0]}, {"lon_deg", v[1]}, {"height_m", v[2]}};
        j["sun_azimuth_deg"] = sun.azimuth_deg;
        j["sun_elevation_deg"] = sun.elevation_deg;
        j["earth_azimuth_deg"] = earth.azimuth_deg;
        j["earth_elevation_deg"] = earth.elevation_deg;
      }
      std::cout << j.dump(2) << "\n";
      return 0;
    }
    if (*thermal_cmd) {
      const int64_t tai = ParseUtcIso8601(th_utc);
      const std::vector<double> ll = ParseNumbers(th_site, 2, 2, "--site", "LAT,LON in degrees");
      const vehicle::RegolithSite site{ll[0], ll[1], th_slope, th_azimuth};
      try {
        vehicle::ValidateRegolithSite(site);
      } catch (const Error& e) {
        throw Error(fmt::format("--site {} --slope {} --azimuth {}: {}", th_site, th_slope, th_azimuth, e.what()));
      }
      vehicle::RegolithSpinUp spin;
      spin.lunations = th_lunations;
      const vehicle::RegolithParams rp;
      const vehicle::RegolithAtSite r = vehicle::ComputeRegolithAtSite(rp, site, tai, spin);
      nlohmann::json profile = nlohmann::json::array();
      for (double z : {0.0, 0.01, 0.02, 0.05, 0.1, 0.2, 0.5}) {
        const auto& zs = r.state.z_m;
        const size_t i = static_cast<size_t>(std::upper_bound(zs.begin(), zs.end(), z) - zs.begin());
        double t = r.state.T_K.back();
        if (i == 0) {
          t = r.state.T_K.front();
        } else if (i < zs.size()) {
          const double f = (z - zs[i - 1]) / (zs[i] - zs[i - 1]);
          t = r.state.T_K[i - 1] + f * (r.state.T_K[i] - r.state.T_K[i - 1]);
        }
        profile.push_back({{"depth_m", z}, {"temperature_K", t}});
      }
      nlohmann::json j = {{"utc", FormatUtcIso8601(tai)},
                          {"site", {{"lat_deg", site.lat_deg}, {"lon_deg", site.lon_deg},
                                    {"slope_deg", site.slope_deg}, {"slope_azimuth_deg", site.slope_azimuth_deg}}},
                          {"surface_temperature_K", r.output.surface_temperature_K},
                          {"sun_elevation_deg", r.insolation.sun_elevation_deg},
                          {"sun_azimuth_deg", r.insolation.sun_azimuth_deg},
                          {"solar_disc_visible", r.insolation.disc_visible},
                          {"solar_W_m2", r.insolation.solar_W_m2},
                          {"albedo", r.output.albedo},
                          {"absorbed_W_m2", r.output.absorbed_W_m2},
                          {"emitted_W_m2", r.output.emitted_W_m2},
                          {"conducted_W_m2", r.output.conducted_W_m2},
                          {"profile", profile},
                          {"spinup_lunations", spin.lunations},
                          {"model", "1-D conduction, Hayne et al. (2017) JGR Planets 122 standard regolith; flat "
                                    "horizon (no terrain shadows)"}};
      std::cout << j.dump(2) << "\n";
      return 0;
    }
    if (*schema_cmd) {
      std::cout << (schema_markdown ? DescribeSchemaMarkdown(session::ScenarioSchema())
                                    : DescribeSchema(session::ScenarioSchema()));
      return 0;
    }
    if (*check_cmd) {
      const Config c = session::LoadScenario(check_file, check_sets);
      RuntimeParamsFromConfig(c);
      // the assets' list across its items: names, namespaces, placement, relays
      if (!c.GetList("assets").empty()) session::AssetsFromConfig(c, vehicle::MissionParamsFromConfig(c));
      std::cout << check_file << ": ok\n";
      return 0;
    }
  } catch (const Error& e) {
    std::fprintf(stderr, "selene: error: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "selene: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
