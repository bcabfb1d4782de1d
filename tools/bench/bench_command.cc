#include "bench/bench_command.h"

#include <cmath>
#include <thread>

#include <fmt/format.h>

#include "report/loop_summary.h"
#include "selene/runtime/check.h"
#include "selene/runtime/fixed_rate_loop.h"
#include "selene/runtime/log.h"

namespace selene::bench {

nlohmann::json BenchLoop(const BenchLoopOptions& o) {
  SELENE_THROW_UNLESS(std::isfinite(o.rate_hz) && o.rate_hz > 0 && o.rate_hz <= 100'000,
                      "--rate {}: expected 0 < rate <= 100000 Hz", o.rate_hz);
  SELENE_THROW_UNLESS(std::isfinite(o.duration_s) && o.duration_s > 0 && o.duration_s <= 86400,
                      "--duration {}: expected 0 < duration <= 86400 s", o.duration_s);
  SELENE_THROW_UNLESS(o.spin_us >= 0 && o.spin_us <= 5000, "--spin-us {}: expected 0..5000", o.spin_us);
  SELENE_THROW_UNLESS(o.nap_us >= 0 && o.nap_us <= 1e6, "--nap-us {}: expected 0..1000000", o.nap_us);
  SELENE_THROW_UNLESS(o.work_us >= 0 && o.work_us * o.rate_hz < 1e6, "--work-us {}: expected 0 <= work < period",
                      o.work_us);
  const auto period_ns = static_cast<int64_t>(std::llround(1e9 / o.rate_hz));
  const auto ticks = static_cast<int64_t>(std::llround(o.duration_s * o.rate_hz));
  const auto work_ns = static_cast<int64_t>(std::llround(o.work_us * 1e3));

  MonotonicClock clock(static_cast<int64_t>(std::llround(o.spin_us * 1e3)),
                       static_cast<int64_t>(std::llround(o.nap_us * 1e3)));
  FixedRateLoop loop({.period_ns = period_ns, .mode = LoopMode::kRealTime}, &clock);
  RealtimeOutcome rt;
  // The loop runs on its own thread, as in `selene run`.
  std::thread t([&] {
    rt = ApplyRealtimeSettings(o.realtime);
    loop.Run(0, ticks, [&](int64_t) {
      if (work_ns > 0) {
        const int64_t until = clock.NowNs() + work_ns;
        while (clock.NowNs() < until) {
        }
      }
    });
  });
  t.join();

  const LoopStats& s = loop.stats();
  const double wall_s = static_cast<double>(s.wall_ns()) * 1e-9;
  return {
      {"rate_hz", o.rate_hz},
      {"duration_s", o.duration_s},
      {"spin_us", o.spin_us},
      {"nap_us", o.nap_us},
      {"work_us", o.work_us},
      {"ticks", s.ticks},
      {"wall_time_s", wall_s},
      {"deadline_misses", s.missed_cycles},
      {"overruns", s.overruns},
      {"jitter_us", report::HistogramJsonUs(s.lateness_ns)},
      {"period_error_us", report::HistogramJsonUs(s.period_error_ns)},
      {"step_time_us", report::HistogramJsonUs(s.step_ns)},
      {"realtime", {{"fifo", rt.fifo}, {"pinned", rt.pinned}, {"memory_locked", rt.memory_locked}}},
  };
}

}  // namespace selene::bench

namespace selene::bench {
namespace {

double Num(const nlohmann::json& j, std::initializer_list<const char*> path) {
  const nlohmann::json* at = &j;
  for (const char* k : path) {
    if (!at->is_object() || !at->contains(k)) return std::nan("");
    at = &(*at)[k];
  }
  return at->is_number() ? at->get<double>() : std::nan("");
}

}  // namespace

std::string BenchSummary(const std::string& which, const nlohmann::json& j) {
  std::string out;
  if (which == "rover") {
    for (const char* c : {"rigid", "soil"})
      if (j.contains(c))
        out += fmt::format("{} contact: {:.0f}x real time (median of {}; min {:.0f}x, max {:.0f}x), step {} ms\n", c,
                           Num(j, {c, "real_time_factor_median"}), j.value("repeats", 0),
                           Num(j, {c, "real_time_factor_min"}), Num(j, {c, "real_time_factor_max"}),
                           Num(j, {c, "step_s"}) * 1e3);
  } else if (which == "soil") {
    out += fmt::format("wheel step: {:.0f} ns on soil, {:.0f} ns rigid (medians); rolling resistance {:.3f} of the "
                       "weight on {}\n",
                       Num(j, {"wheel_step_ns", "soil_median"}), Num(j, {"wheel_step_ns", "rigid_median"}),
                       Num(j, {"rolling_resistance", "fraction_of_weight"}),
                       j.contains("rolling_resistance") ? j["rolling_resistance"].value("soil", "?") : "?");
    if (j.contains("gradeability"))
      for (const auto& g : j["gradeability"])
        out += fmt::format("  stalls on {} between {:.1f} and {:.1f} deg\n", g.value("soil", "?"),
                           Num(g, {"stall_grade_deg_low"}), Num(g, {"stall_grade_deg_high"}));
  } else if (which == "predict") {
    out += fmt::format("predicted pose {:.1f} s ahead, {} predictions over {:.0f} m: position RMS {:.3f} m (p95 {:.3f}), "
                       "heading RMS {:.2f} deg, pitch {:.2f} deg, roll {:.2f} deg; without prediction {:.3f} m\n",
                       Num(j, {"round_trip_s"}), j.value("predictions", 0), Num(j, {"distance_m"}),
                       Num(j, {"position_error_m", "rms"}), Num(j, {"position_error_m", "p95"}),
                       Num(j, {"heading_error_deg", "rms"}), Num(j, {"pitch_error_deg", "rms"}),
                       Num(j, {"roll_error_deg", "rms"}), Num(j, {"unpredicted_position_error_m", "rms"}));
    if (j.contains("views") && j["views"].is_object())
      out += fmt::format("views ({} frames): SSIM with the truth, median {:.3f} predicted, {:.3f} delayed (goal 0.85); "
                         "horizon error median {:.2f} deg predicted, {:.2f} delayed\n",
                         j["views"].value("frames", 0), Num(j, {"views", "ssim_predicted_vs_truth", "median"}),
                         Num(j, {"views", "ssim_delayed_vs_truth", "median"}),
                         Num(j, {"views", "horizon_error_deg_predicted", "median"}),
                         Num(j, {"views", "horizon_error_deg_delayed", "median"}));
  } else if (which == "render") {
    out += fmt::format("{} ({}), shadows {}:\n", j.value("renderer", "?"), j.value("platform", "?"),
                       j.value("shadows", "?"));
    if (j.contains("views"))
      for (const auto& v : j["views"])
        out += fmt::format("  {}x{}: {:.1f} fps (median frame {:.1f} ms, p90 {:.1f} ms), {:.0f} terrain triangles\n",
                           v.value("width", 0), v.value("height", 0), Num(v, {"fps_median"}),
                           Num(v, {"frame_ms_median"}), Num(v, {"frame_ms_p90"}), Num(v, {"terrain_triangles_median"}));
    if (j.contains("predicted_view")) {
      const auto& p = j["predicted_view"];
      out += fmt::format("  predicted view at {}x{} (full renders {}x{} with depth, time-warped between):\n",
                         p.value("width", 0), p.value("height", 0), p.value("source_width", 0), p.value("source_height", 0));
      out += fmt::format("    real time: {:.1f} displayed fps (asked {:.0f}) over {:.1f} Hz of full renders; "
                         "a displayed frame {:.1f} ms (warp {:.1f}, JPEG {:.1f}), its render {:.0f} ms old\n",
                         Num(p, {"realtime", "displayed_fps"}), Num(p, {"display_hz_asked"}),
                         Num(p, {"realtime", "full_render_hz"}), Num(p, {"realtime", "display_frame_ms_median"}),
                         Num(p, {"warp_ms_median"}), Num(p, {"jpeg_ms_median"}),
                         Num(p, {"realtime", "source_age_ms_median"}));
      out += fmt::format("    CPU time: a full render {:.0f} ms, a warp {:.1f} ms, its JPEG {:.1f} ms; full renders at 10 Hz "
                         "take {:.2f} cores, displayed frames at {:.0f} Hz {:.2f}\n",
                         Num(p, {"full_render_with_depth_cpu_ms_median"}), Num(p, {"warp_cpu_ms_median"}),
                         Num(p, {"jpeg_cpu_ms_median"}), Num(p, {"cpu_cores_full_10hz"}), Num(p, {"display_hz_asked"}),
                         Num(p, {"cpu_cores_display"}));
      if (p.contains("quality"))
        for (const auto& q : p["quality"])
          out += fmt::format("    warped {:.0f} ms ahead: SSIM with the full render there {:.3f} (unwarped {:.3f})\n",
                             Num(q, {"warp_ahead_ms"}), Num(q, {"ssim_warped_median"}),
                             Num(q, {"ssim_unwarped_median"}));
    }
    if (j.contains("line_of_sight"))
      out += fmt::format("  line of sight: {:.0f} us median, {:.0f} us p95 per 32x32 query\n",
                         Num(j, {"line_of_sight", "latency_us_median"}), Num(j, {"line_of_sight", "latency_us_p95"}));
  } else if (which == "dds") {
    out += fmt::format("DDS on loopback, a peer process publishing {:.0f} Hz of Twists for {:.0f} s per rate:\n",
                       Num(j, {"publish_hz"}), Num(j, {"seconds"}));
    const auto dist = [](const nlohmann::json& r, const char* k) {
      return fmt::format("p50 {:.0f} us, p99 {:.0f} us, max {:.0f} us", Num(r, {k, "p50"}), Num(r, {k, "p99"}),
                         Num(r, {k, "max"}));
    };
    if (j.contains("rates"))
      for (const auto& r : j["rates"]) {
        out += fmt::format("  {:.0f} Hz: latched {} ({} of {} commands; goal p99 <= {:.0f} us: {})\n",
                           Num(r, {"rate_hz"}), dist(r, "publish_to_latch_us"), r.value("commands_latched", 0),
                           r.value("commands_published", 0), Num(r, {"goal_latch_p99_us"}),
                           r.value("goal_met", false) ? "met" : "not met");
        out += fmt::format("    arrival {}; odometry carrying it {}\n", dist(r, "publish_to_arrival_us"),
                           dist(r, "publish_to_odometry_us"));
        out += fmt::format("    delivery: odom {}; /clock {}; /tf {}; {} deadline misses\n",
                           dist(r, "odometry_delivery_us"), dist(r, "clock_delivery_us"), dist(r, "tf_delivery_us"),
                           r.value("deadline_misses", 0));
      }
  } else if (which == "can") {
    out += fmt::format("CAN decoder and validator: {:.2f} M frames/s ({:.0f} ns per frame, median of {})\n",
                       Num(j, {"frames_per_s_median"}) * 1e-6, Num(j, {"ns_per_frame_median"}), j.value("repeats", 0));
  }
  return out;
}

}  // namespace selene::bench
