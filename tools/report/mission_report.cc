#include "report/mission_report.h"

#include "report/json_file.h"

#include <cmath>
#include <fstream>

#include <fmt/format.h>

#include "selene/runtime/check.h"

namespace selene::report {

void AddReportSchema(Schema* s) {
  s->AddString("report.reference.source", "",
               "what the run is compared with in report.md (e.g. a paper's table); empty: no comparison");
  s->AddDouble("report.reference.time_s", 0, 0, 1e10, "s", "the reference's traverse time (0: not given)");
  s->AddDouble("report.reference.distance_m", 0, 0, 1e10, "m", "the reference's distance (0: not given)");
  s->AddDouble("report.reference.energy_kWh", 0, 0, 1e9, "kWh", "the reference's energy consumed (0: not given)");
  s->AddString("report.reference.notes", "", "what differs between the reference and this scenario, for report.md");
  s->AddBool("report.plots", true,
             "write the PNG plots and series.csv beside report.json (sweeps turn them off in each run unless the "
             "sweep file's keep_run_plots is true)");
}

ReportReference ReportReferenceFromConfig(const Config& c) {
  ReportReference r;
  r.source = c.GetString("report.reference.source");
  r.time_s = c.GetDouble("report.reference.time_s");
  r.distance_m = c.GetDouble("report.reference.distance_m");
  r.energy_kWh = c.GetDouble("report.reference.energy_kWh");
  r.notes = c.GetString("report.reference.notes");
  return r;
}

nlohmann::json ReferenceJson(const ReportReference& r) {
  return {{"source", r.source},
          {"time_s", r.time_s},
          {"distance_m", r.distance_m},
          {"energy_kWh", r.energy_kWh},
          {"notes", r.notes}};
}

namespace {

double Num(const nlohmann::json& j, const char* key) {
  return j.contains(key) && j[key].is_number() ? j[key].get<double>() : NAN;
}

std::string Duration(double s) {
  if (!std::isfinite(s)) return "-";
  if (s >= 7200) return fmt::format("{:.1f} h", s / 3600);
  if (s >= 120) return fmt::format("{:.1f} min", s / 60);
  return fmt::format("{:.1f} s", s);
}

std::string Distance(double m) {
  if (!std::isfinite(m)) return "-";
  return m >= 10000 ? fmt::format("{:.2f} km", m / 1000) : fmt::format("{:.3f} km", m / 1000);
}

std::string Energy(double kwh) { return std::isfinite(kwh) ? fmt::format("{:.3f} kWh", kwh) : "-"; }

std::string Diff(double selene, double reference) {
  if (!(reference > 0) || !std::isfinite(selene)) return "-";
  return fmt::format("{:+.1f} %", 100 * (selene - reference) / reference);
}

}  // namespace

void WriteMissionReport(const std::filesystem::path& md, const nlohmann::json& r, const PlotList& plots,
                        const ReportReference& ref) {
  std::string o;
  const auto line = [&](const std::string& s) { o += s + "\n"; };
  line(fmt::format("# Run report: {}", r.value("scenario", std::string("?"))));
  line("");
  line(fmt::format("Scenario `{}`, {} mode, step {} s, seed {}.  ", r.value("scenario_file", std::string()),
                   r.value("mode", std::string()), Num(r, "step_s"), r.value("seed", 0)));
  line(fmt::format("Simulated {} .. {} UTC ({}); {}.", r.value("epoch_utc", std::string()),
                   r.value("end_utc", std::string()), Duration(Num(r, "sim_time_s")),
                   r.contains("end_reason") && r["end_reason"].is_string()
                       ? "ended by " + r["end_reason"].get<std::string>()
                   : r.value("interrupted", false) ? "interrupted"
                                                   : "ran its full duration"));
  if (r.contains("error") && r["error"].is_string()) line(fmt::format("\n**The run failed:** {}", r["error"].get<std::string>()));
  line("");
  const double sim_s = Num(r, "sim_time_s"), dist = Num(r, "distance_m"), e_kwh = Num(r, "energy_consumed_Wh") / 1000;
  line("## Time, distance, energy");
  line("");
  if (!ref.source.empty()) {
    line(fmt::format("| | {} | Selene | difference |", ref.source));
    line("|---|---|---|---|");
    line(fmt::format("| time | {} | {} | {} |", ref.time_s > 0 ? Duration(ref.time_s) : "-", Duration(sim_s),
                     Diff(sim_s, ref.time_s)));
    line(fmt::format("| distance | {} | {} | {} |", ref.distance_m > 0 ? Distance(ref.distance_m) : "-",
                     Distance(dist), Diff(dist, ref.distance_m)));
    line(fmt::format("| energy consumed (LSOS consumer model) | {} | {} | {} |",
                     ref.energy_kWh > 0 ? Energy(ref.energy_kWh) : "-", Energy(e_kwh), Diff(e_kwh, ref.energy_kWh)));
    if (r.contains("energy_consumed_motor_model_Wh"))
      line(fmt::format("| energy consumed (drive-motor model + hotel) | | {} | {} |",
                       Energy(Num(r, "energy_consumed_motor_model_Wh") / 1000),
                       Diff(Num(r, "energy_consumed_motor_model_Wh") / 1000, ref.energy_kWh)));
    if (r.contains("rover_drive_energy_Wh"))
      line(fmt::format("| multibody rover's motor electrical energy (driving only) | | {} | |",
                       Energy(Num(r, "rover_drive_energy_Wh") / 1000)));
  } else {
    line("| | Selene |");
    line("|---|---|");
    line(fmt::format("| time | {} |", Duration(sim_s)));
    line(fmt::format("| distance | {} |", Distance(dist)));
    line(fmt::format("| energy consumed | {} |", Energy(e_kwh)));
  }
  line("");
  if (!ref.notes.empty()) {
    line("**Differences from the reference.** " + ref.notes);
    line("");
  }
  line("## The run");
  line("");
  line("| | |");
  line("|---|---|");
  line(fmt::format("| wall time | {} |", Duration(Num(r, "wall_time_s"))));
  line(fmt::format("| real-time factor | {:.1f} |", Num(r, "real_time_factor")));
  line(fmt::format("| ticks | {} |", r.value("ticks", 0)));
  line(fmt::format("| rover | {} |", r.value("rover_model", std::string("-"))));
  if (r.value("waypoints_total", 0) > 0) {
    line(fmt::format("| navigation points reached | {} of {} |", r.value("waypoints_reached", 0),
                     r.value("waypoints_total", 0)));
    line(fmt::format("| traverse complete | {} |", r.value("traverse_complete", false) ? "yes" : "no"));
  }
  if (r.contains("replay"))
    line(fmt::format("| driven by | {} velocity commands of `{}` |", r["replay"]["commands"].get<int>(),
                     r["replay"]["file"].get<std::string>()));
  if (r.contains("terrain_cache")) line(fmt::format("| terrain cache | `{}` |", r["terrain_cache"].get<std::string>()));
  if (r.contains("energy_generated_Wh")) {
    line(fmt::format("| energy generated | {} |", Energy(Num(r, "energy_generated_Wh") / 1000)));
    line(fmt::format("| energy spilled (battery full) | {} |", Energy(Num(r, "energy_spilled_Wh") / 1000)));
    line(fmt::format("| energy unmet (battery empty) | {} |", Energy(Num(r, "energy_unmet_Wh") / 1000)));
    line(fmt::format("| battery state of charge at the end | {:.3f} |", Num(r, "battery_soc_final")));
    line(fmt::format("| battery empty at | {} |", r["battery_empty_at_s"].is_number()
                                                     ? Duration(r["battery_empty_at_s"].get<double>())
                                                     : "never"));
    if (r.contains("sun_visible_fraction"))
      line(fmt::format("| Sun above the terrain horizon | {:.1f} % of the time |", 100 * Num(r, "sun_visible_fraction")));
  }
  if (r.contains("los_fraction")) {
    line(fmt::format("| line of sight to the base | {:.1f} % of the time |", 100 * Num(r, "los_fraction")));
    line(fmt::format("| Earth above the terrain horizon | {:.1f} % of the time |",
                     100 * Num(r, "earth_visible_fraction")));
  }
  if (r.contains("path_slope")) {
    const auto& p = r["path_slope"];
    line(fmt::format("| terrain slope under the rover | max {:.1f} deg, 99th percentile {:.1f} deg |",
                     p["max_deg"].get<double>(), p["p99_deg"].get<double>()));
    line(fmt::format("| time over {:.0f} deg while moving | {} |", p["limit_deg"].get<double>(),
                     Duration(p["over_limit_s"].get<double>())));
  }
  if (r.contains("wheel_slip_mean"))
    line(fmt::format("| mean wheel slip | {:.3f} |", Num(r, "wheel_slip_mean")));
  line("");
  if (r.contains("route")) {
    const auto& rt = r["route"];
    line("## Route");
    line("");
    line(fmt::format("{} navigation points over {} planned by A* on {}x{} cells of {:.0f} m avoiding slopes over {} "
                     "deg and missing data ({:.1f} % of the cells); steepest cell on the route {:.1f} deg.",
                     rt["navigation_points"].get<int>(), Distance(rt["planned_length_m"].get<double>()),
                     rt["cells"][0].get<int>(), rt["cells"][1].get<int>(), rt["cell_m"].get<double>(),
                     rt["max_slope_deg"].get<double>(), 100 * rt["blocked_fraction"].get<double>(),
                     rt["max_cell_slope_deg"].get<double>()));
    line("");
    line("| # | stop | lat (deg) | lon (deg) | x (km) | y (km) | dwell | arrival |");
    line("|---|---|---|---|---|---|---|---|");
    int k = 0;
    for (const auto& s : rt["stops"]) {
      line(fmt::format("| {} | {} | {:.3f} | {:.3f} | {:.2f} | {:.2f} | {} | {} |", k++, s["name"].get<std::string>(),
                       s["lat_deg"].get<double>(), s["lon_deg"].get<double>(), s["x_m"].get<double>() / 1000,
                       s["y_m"].get<double>() / 1000, Duration(s["dwell_s"].get<double>()),
                       s["arrival_s"].is_number() ? Duration(s["arrival_s"].get<double>()) : "not reached"));
    }
    line("");
  }
  if (r.contains("drive") && r["drive"].is_object()) {
    // `selene drive`: the operator's commands, the link and the rules that judged them
    const nlohmann::json& d = r["drive"];
    const nlohmann::json link = d.value("link", nlohmann::json::object());
    line("## Driving from the console");
    line("");
    line(fmt::format("Commands sent up the link: {} ({} lost); link {} s up, {} s down; the rover's watchdog stopped it "
                     "{} times; the operator's input went stale {} times.",
                     link.value("commands_sent", 0), link.value("commands_lost", 0), Num(link, "uplink_delay_s"),
                     Num(link, "downlink_delay_s"), d.value("rover_watchdog_stops", 0), d.value("uplink_silences", 0)));
    line("");
    const uint64_t violations = d.value("command_violations", uint64_t{0});
    const nlohmann::json rules = d.value("command_rules", nlohmann::json::object());
    line(fmt::format("Every command that arrived was judged by `{}` (period {} ms, acceleration within {} m/s², jerk "
                     "within {} m/s³; the console ramps what it sends to stay inside them): {}.",
                     rules.value("file", std::string("the console rules")), Num(rules, "period_s") * 1e3,
                     Num(rules, "max_accel_m_s2"), Num(rules, "max_jerk_m_s3"),
                     violations == 0 ? std::string("no violations")
                                     : fmt::format("{} violation{}", violations, violations == 1 ? "" : "s")));
    if (violations > 0 && rules.contains("by_rule")) {
      line("");
      line("| rule | violations |");
      line("|---|---|");
      for (const auto& [rule, n] : rules["by_rule"].items())
        if (n.is_number() && n.get<uint64_t>() > 0) line(fmt::format("| {} | {} |", rule, n.get<uint64_t>()));
      line("");
      line("The first ones (time in s since the console started, rule, what was wrong):");
      line("");
      int k = 0;
      for (const auto& v : rules.value("first_violations", nlohmann::json::array())) {
        if (k++ == 5) break;
        line(fmt::format("- {:.2f} s, {}: {}", Num(v, "time_s"), v.value("rule", std::string("?")),
                         v.value("detail", std::string())));
      }
    }
    line("");
  }
  if (!plots.files.empty() || !plots.not_drawn.empty()) {
    line("## Plots");
    line("");
    for (const std::string& p : plots.files) line(fmt::format("![{}]({})", p, p));
    if (!plots.not_drawn.empty()) {
      line("");
      line("Not drawn, for want of data:");
      line("");
      for (const std::string& n : plots.not_drawn) line("- " + n);
    }
    line("");
  }
  WriteTextFile(md, o);
}

}  // namespace selene::report
