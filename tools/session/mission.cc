#include "session/mission.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <fstream>

#include <fmt/format.h>

#include "report/plot.h"
#include "selene/terrain/terrain_maps.h"

namespace selene::session {

Mission::Mission(const vehicle::MissionParams& params, const SimClock& clock, int64_t total_ticks)
    : model_(vehicle::OpenMission(params, clock, total_ticks, &world_, &state_)) {}

void Mission::Step(int64_t tick, const vehicle::VelocityCommand& command) {
  vehicle::MissionOutput out;
  vehicle::StepMission(model_, {tick, command}, &world_, &state_, &out);
}

void Mission::AddReportFields(nlohmann::json* r) const {
  const vehicle::MissionParams& p = model_.params;
  const vehicle::TraverseState& tr = state_.traverse;
  const vehicle::MissionPower& pw = state_.power;
  const vehicle::HazardState& hs = state_.hazards;
  const vehicle::MultibodyRover* rover = world_.rover.get();
  const std::optional<vehicle::PlannedRoute>& route = model_.route;
  if (p.traverse || rover) {
    (*r)["distance_m"] = tr.distance_m;
    (*r)["waypoints_reached"] = tr.reached;
    (*r)["waypoints_total"] = p.traverse_params.waypoints.size();
    (*r)["traverse_complete"] = tr.done;
    (*r)["final_position_m"] = {tr.x, tr.y, tr.z};
    (*r)["rover_model"] = rover ? "multibody" : "kinematic";
    (*r)["end_reason"] = state_.end != vehicle::MissionEnd::kNone ? nlohmann::json(vehicle::MissionEndName(state_.end))
                                                                : nlohmann::json(nullptr);
    if (!p.terrain_cache.empty()) (*r)["terrain_cache"] = p.terrain_cache.string();
    if (world_.terrain) {
      // the terrain's slope under the rover, sampled once a simulated second
      std::vector<float> sl;
      for (const float v : state_.series.slope_deg)
        if (std::isfinite(v)) sl.push_back(v);
      std::sort(sl.begin(), sl.end());
      (*r)["path_slope"] = {{"max_deg", state_.path_slope_max_deg},
                            {"p99_deg", sl.empty() ? 0.0 : sl[static_cast<size_t>(0.99 * (sl.size() - 1))]},
                            {"limit_deg", p.plan_max_slope_deg},
                            {"over_limit_s", state_.path_over_limit_s}};
    }
    if (route) {
      nlohmann::json stops = nlohmann::json::array();
      for (size_t k = 0; k < model_.stops.size(); ++k) {
        nlohmann::json s = {{"name", model_.stops[k].name},     {"lat_deg", model_.stops[k].lat_deg},
                            {"lon_deg", model_.stops[k].lon_deg}, {"dwell_s", model_.stops[k].dwell_s},
                            {"x_m", route->stops_xy[k][0]}, {"y_m", route->stops_xy[k][1]},
                            {"snapped_m", route->snapped_m[k]}};
        s["arrival_s"] = k == 0 ? nlohmann::json(0.0)
                         : k - 1 < state_.stop_arrival_s.size() ? nlohmann::json(state_.stop_arrival_s[k - 1])
                                                          : nlohmann::json(nullptr);
        stops.push_back(s);
      }
      (*r)["route"] = {{"stops", stops},
                       {"stops_reached", state_.stop_arrival_s.size()},
                       {"navigation_points", route->points.size()},
                       {"planned_length_m", route->length_m},
                       {"cell_m", route->cell_m},
                       {"cells", {route->cells_x, route->cells_y}},
                       {"blocked_fraction", route->blocked_fraction},
                       {"max_cell_slope_deg", route->max_cell_slope_deg},
                       {"max_slope_deg", p.plan_max_slope_deg}};
    }
    if (rover) {
      (*r)["rover_vehicle"] = rover->vehicle().name;
      (*r)["rover_drive_energy_Wh"] = rover->state().electrical_energy_J / 3600.0;
      (*r)["rover_contact"] = p.soil_contact ? "soil" : "rigid";
      (*r)["wheel_sinkage_max_m"] = hs.sinkage_max_m;
      (*r)["wheel_slip_mean"] = hs.slip_samples ? hs.slip_sum / (static_cast<double>(rover->wheel_count()) * static_cast<double>(hs.slip_samples)) : 0.0;
      (*r)["body_contact_s"] = hs.body_contact_s;
      nlohmann::json hz = {{"tip_margin_min_deg", hs.tip_margin_min_deg},
                           {"tip_over", hs.tip_margin_min_deg < 0},
                           {"stall_longest_s", hs.stall_longest_s},
                           {"stalled", hs.stall_longest_s > 2.0}};
      const double deg = 180 / std::numbers::pi;
      hz["slope_limit_deg"] = model_.hazards.slope_limit_rad * deg;
      hz["slope_max_deg"] = hs.slope_max_rad * deg;
      hz["slope_max_at_s"] = hs.slope_max_at_s;
      hz["slope_max_along_deg"] = hs.slope_max_along_rad * deg;
      hz["slope_max_across_deg"] = hs.slope_max_across_rad * deg;
      hz["slope_limit_exceeded"] = hs.slope_over_from_s.has_value();
      hz["slope_exceeded_at_s"] = hs.slope_over_from_s ? nlohmann::json(*hs.slope_over_from_s) : nlohmann::json(nullptr);
      hz["slope_over_limit_s"] = hs.slope_over_s;
      if (p.power) hz["battery_empty"] = pw.battery.empty;
      if (p.comms) hz["line_of_sight_lost"] = state_.los_samples > state_.los_visible_samples;
      (*r)["hazards"] = hz;
    }
  }
  if (p.power) {
    (*r)["energy_consumed_Wh"] = pw.consumed_Wh;
    (*r)["energy_generated_Wh"] = pw.generated_Wh;
    (*r)["energy_spilled_Wh"] = pw.battery.spilled_Wh;
    (*r)["energy_unmet_Wh"] = pw.battery.unmet_Wh;
    (*r)["battery_soc_final"] = pw.soc;
    (*r)["battery_empty_at_s"] = pw.empty_at_s ? nlohmann::json(*pw.empty_at_s) : nlohmann::json(nullptr);
    if (model_.power_vehicle) {
      // the same traverse through the vehicle's drive motors, plus the hotel load
      (*r)["energy_consumed_motor_model_Wh"] =
          pw.motor_Wh + p.consumer.hotel_load_w * model_.clock.ElapsedS(state_.ticks_run) / 3600.0;
      (*r)["drive_motor_energy_Wh"] = pw.motor_Wh;
      (*r)["drive_wheel_work_Wh"] = pw.wheel_work_Wh;
      (*r)["drive_over_limit_s"] = pw.over_limit_s;
      (*r)["vehicle"] = model_.power_vehicle->name;
    }
    // (no panel, no Sun to speak of: a field trial on Earth)
    (*r)["sky_at"] = world_.geo ? "rover" : "site";
    if (p.panel.max_power_w > 0)
      (*r)["sun_visible_fraction"] = state_.sky.samples ? static_cast<double>(state_.sky.sun_visible_samples) /
                                                              static_cast<double>(state_.sky.samples)
                                                        : 0.0;
  }
  if (p.thermal) {
    // the rover's nodes (min, max, final), the heaters' energy (part of
    // energy_consumed_Wh), the ground under the rover, and the limits
    const vehicle::RoverThermalState& ts = state_.thermal.rover;
    const vehicle::RoverThermalParams& tp = p.thermal_params.rover;
    nlohmann::json th;
    for (int i = 0; i < vehicle::kThermalNodes; ++i) {
      th[vehicle::ThermalNodeName(i)] = {{"min_K", ts.min_seen_K[i]},
                                         {"max_K", ts.max_seen_K[i]},
                                         {"final_K", ts.T_K[i]},
                                         {"limits_K", {tp.nodes[i].min_K, tp.nodes[i].max_K}},
                                         {"below_min_s", ts.below_min_s[i]},
                                         {"above_max_s", ts.above_max_s[i]},
                                         {"heater_energy_Wh", ts.heater_node_energy_J[i] / 3600.0}};
    }
    th["heater_energy_Wh"] = ts.heater_energy_J / 3600.0;
    th["ground_surface_final_K"] = state_.thermal_now.ground.surface_temperature_K;
    const auto at = [](const std::optional<double>& t) { return t ? nlohmann::json(*t) : nlohmann::json(nullptr); };
    th["hazards"] = {{"battery_below_min", state_.battery_cold_at_s.has_value()},
                     {"battery_below_min_at_s", at(state_.battery_cold_at_s)},
                     {"avionics_above_max", state_.avionics_hot_at_s.has_value()},
                     {"avionics_above_max_at_s", at(state_.avionics_hot_at_s)}};
    th["nonfinite_steps"] = ts.nonfinite_steps + state_.thermal.ground.nonfinite_steps;
    (*r)["thermal"] = th;
    (*r)["battery_temperature_min_K"] = ts.min_seen_K[vehicle::kBatteryNode];
    (*r)["heater_energy_Wh"] = ts.heater_energy_J / 3600.0;
    (*r)["hazards"]["battery_below_min_temperature"] = state_.battery_cold_at_s.has_value();
    (*r)["hazards"]["avionics_above_max_temperature"] = state_.avionics_hot_at_s.has_value();
  }
  if (p.comms) {
    const vehicle::MissionState& s = state_;
    (*r)["los_fraction"] =
        s.los_samples ? static_cast<double>(s.los_visible_samples) / static_cast<double>(s.los_samples) : 0.0;
    (*r)["earth_visible_fraction"] =
        s.sky.samples ? static_cast<double>(s.sky.earth_visible_samples) / static_cast<double>(s.sky.samples) : 0.0;
  }
}

report::PlotList Mission::WriteSeriesAndPlots(const std::filesystem::path& dir, bool plots) const {
  const vehicle::MissionParams& p = model_.params;
  const vehicle::MissionSeries& se = state_.series;
  const std::optional<vehicle::PlannedRoute>& route = model_.route;
  const vehicle::MultibodyRover* rover = world_.rover.get();
  report::PlotList written;
  if (route) {
    std::ofstream out(dir / "route.csv");
    out << "# navigation points planned over the terrain's slope (usable as traverse.waypoints_file)\nx_m,y_m,dwell_s\n";
    for (const vehicle::Waypoint& w : route->points) out << fmt::format("{:.2f},{:.2f},{}\n", w.x, w.y, w.dwell_s);
  }
  const size_t n = se.t_h.size();
  if (!plots) return written;
  if (n > 0) {
    // at most ~100k rows
    const size_t every = std::max<size_t>(1, n / 100000);
    std::ofstream out(dir / "series.csv");
    out << "t_h,x_m,y_m,z_m,distance_m,speed_m_s,slope_deg,slip,los,energy_kWh,soc"
        << (p.thermal ? ",battery_K,avionics_K,heater_W,ground_K\n" : "\n");
    for (size_t k = 0; k < n; k += every) {
      out << fmt::format("{:.6f},{:.2f},{:.2f},{:.2f},{:.2f},{:.3f},{:.2f},{:.4f},{},{:.5f},{:.5f}", se.t_h[k],
                         se.x_m[k], se.y_m[k], se.z_m[k], se.distance_m[k], se.speed_m_s[k], se.slope_deg[k],
                         se.slip[k], se.los[k], se.consumed_kWh[k], se.soc[k]);
      if (p.thermal)
        out << fmt::format(",{:.2f},{:.2f},{:.1f},{:.2f}", se.battery_K[k], se.avionics_K[k], se.heater_W[k],
                           se.ground_K[k]);
      out << "\n";
    }
  }
  const auto plot = [&](const char* name) {
    written.files.push_back(name);
    return dir / name;
  };
  const auto skip = [&](const char* name, const char* why) { written.not_drawn.push_back(fmt::format("{}: {}", name, why)); };
  if (p.power) {
    report::WriteLinePlot(plot("energy.png"), "Energy consumed", "time (h)", "energy (kWh)", se.t_h, se.consumed_kWh);
    report::WriteLinePlot(plot("soc.png"), "Battery state of charge", "time (h)", "state of charge", se.t_h, se.soc);
  }
  if (p.thermal && n > 0) {
    const auto doubles = [](const std::vector<float>& v) { return std::vector<double>(v.begin(), v.end()); };
    report::WriteLinePlot(plot("battery_temperature.png"), "Battery temperature", "time (h)", "temperature (K)", se.t_h,
                          doubles(se.battery_K));
    report::WriteLinePlot(plot("heater.png"), "Heater power (battery and avionics)", "time (h)", "power (W)", se.t_h,
                          doubles(se.heater_W));
  }
  if (!(p.traverse || rover) || n == 0) return written;
  const auto doubles = [](const std::vector<float>& v) { return std::vector<double>(v.begin(), v.end()); };
  {
    // moving samples only: a rover standing at a science stop is not a speed
    std::vector<double> moving;
    for (const float v : se.speed_m_s)
      if (v > 1e-3) moving.push_back(v);
    if (moving.empty()) skip("speed.png", "the rover never moved");
    else report::WriteHistogram(plot("speed.png"), "Speed while moving", "horizontal speed (m/s)", moving, 40);
  }
  if (world_.terrain) {
    std::vector<double> sl;
    for (size_t k = 0; k < n; ++k)
      if (std::isfinite(se.slope_deg[k]) && se.speed_m_s[k] > 1e-3) sl.push_back(se.slope_deg[k]);
    if (sl.empty()) skip("slope.png", "no slope under the rover while it moved");
    else report::WriteHistogram(plot("slope.png"), "Terrain slope under the rover while moving", "slope (deg)", sl, 40);
  }
  if (rover) {
    std::vector<double> sp;
    for (size_t k = 0; k < n; ++k)
      if (se.speed_m_s[k] > 1e-3) sp.push_back(se.slip[k]);
    if (sp.empty()) skip("slip.png", "the rover never moved");
    else report::WriteHistogram(plot("slip.png"), "Wheel slip while moving (mean |slip|, six wheels)", "slip", sp, 40);
  }
  if (p.comms) {
    std::vector<double> d_km(n), los(n);
    for (size_t k = 0; k < n; ++k) {
      d_km[k] = se.distance_m[k] / 1000.0;
      los[k] = se.los[k] > 0 ? 1.0 : 0.0;
    }
    report::WriteLinePlot(plot("los.png"), "Line of sight to the base along the path (1: visible)", "distance driven (km)",
                  "line of sight", d_km, los);
  }
  {
    report::PlanView view;
    view.title = world_.terrain ? "Path in plan view over shaded relief" : "Path in plan view (flat ground: no terrain)";
    view.x = doubles(se.x_m);
    view.y = doubles(se.y_m);
    if (p.comms) {
      view.ok.resize(n);
      for (size_t k = 0; k < n; ++k) view.ok[k] = se.los[k] > 0;
      view.ok_legend = "line of sight to the base";
      view.not_ok_legend = "no line of sight";
      view.marks.push_back({p.base_x, p.base_y, "base"});
    }
    if (route)
      for (size_t k = 0; k < model_.stops.size(); ++k)
        view.marks.push_back({route->stops_xy[k][0], route->stops_xy[k][1], std::to_string(k)});
    if (world_.terrain) {
      // the finest level that fits about 1000 pixels, lit from the north-west
      const int level = terrain::LevelForSide(world_.tiles->index(), 1024);
      const terrain::RgbImage relief = terrain::ShadedRelief(world_.terrain.get(), level, 315, 30);
      view.background = relief.rgb;
      view.background_width = relief.width;
      view.background_height = relief.height;
      view.geometry = world_.tiles->index().levels[level].geometry;
    }
    report::WritePlanView(plot("plan.png"), view);
  }
  return written;
}

}  // namespace selene::session
