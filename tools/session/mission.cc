#include "session/mission.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <fstream>

#include <fmt/format.h>

#include "report/plot.h"
#include "selene/runtime/check.h"
#include "selene/runtime/ephemeris.h"
#include "selene/runtime/log.h"
#include "selene/terrain/dem.h"
#include "selene/terrain/terrain_maps.h"
#include "selene/vehicle/drive_power.h"
#include "selene/vehicle/soil_contact.h"
#include "selene/vehicle/sight.h"

namespace selene::session {
namespace {
constexpr double kSkyPeriodS = 10.0;    // the Sun moves 0.005 deg in this time
constexpr double kSamplePeriodS = 1.0;  // line of sight and time series
constexpr double kHorizonRangeM = 50'000.0;
constexpr double kPrefetchRadiusM = 150.0;
}  // namespace

Mission::Mission(const vehicle::MissionParams& params, const SimClock& clock, int64_t total_ticks)
    : p_(params), clock_(clock) {
  p_.terrain_cache = vehicle::ScenarioTerrainCache(p_);
  if (!p_.terrain_cache.empty()) {
    tiles_ = std::make_unique<terrain::TileCache>(p_.terrain_cache, p_.terrain_budget_bytes);
    terrain_ = std::make_unique<terrain::TerrainQuery>(tiles_.get());
    if (!tiles_->index().crs_wkt.empty()) {
      try {
        geo_ = std::make_unique<terrain::FrameGeography>(tiles_->index().crs_wkt);
      } catch (const Error& e) {
        log::Warn("{}: {}; the Sun and the Earth are computed at the site for the whole run", p_.terrain_cache.string(),
                  e.what());
      }
    }
  }
  if (!p_.stops_file.empty()) PlanStops();
  if (p_.base_at_start) {
    p_.base_x = p_.traverse_params.start_x;
    p_.base_y = p_.traverse_params.start_y;
  }
  traverse_ = vehicle::InitialTraverseState(p_.traverse_params, terrain_.get());
  if (p_.power && !p_.vehicle_file.empty()) vehicle_ = vehicle::LoadVehicle(p_.vehicle_file);
  if (p_.multibody) {
    const vehicle::VehicleDescription v = vehicle::LoadVehicle(p_.rover_vehicle_file);
    const vehicle::GroundFn ground = vehicle::TerrainGround(terrain_.get());
    std::array<std::unique_ptr<vehicle::WheelContact>, 6> contacts;
    if (p_.soil_contact) {
      terrain::SoilMap map =
          p_.soil_map_file.empty()
              ? terrain::SoilMap::Uniform(terrain::FindSoilClass(p_.soil_classes, p_.soil_class))
              : terrain::LoadSoilMap(p_.soil_map_file, p_.soil_classes);
      soil_ = std::make_unique<terrain::SoilMap>(p_.soil_perturb ? map.Perturbed(p_.soil_seed) : std::move(map));
      contacts = vehicle::SoilContacts(ground, vehicle::MapSoil(soil_.get()));
    } else {
      contacts = vehicle::RigidContacts(ground);
    }
    // physics substeps of at most the contacts' validated step
    double validated = contacts[0]->ValidatedStep();
    for (const auto& c : contacts) validated = std::min(validated, c->ValidatedStep());
    vehicle::MultibodyRoverOptions o;
    substeps_ = std::max(1, static_cast<int>(std::ceil(clock.dt_s() / validated - 1e-9)));
    o.step_s = clock.dt_s() / substeps_;
    o.gravity = p_.rover_gravity_m_s2;
    o.collision.ground = ground;  // the body against the terrain, in a window streamed around it
    // standing on the terrain, heading east: wheels and body clear of the
    // ground (the terrain height under the centre alone can put them metres
    // into rough ground)
    vehicle::PlaceOnGround(v, ground, traverse_.x, traverse_.y, 0.0, &o);
    rover_ = std::make_unique<vehicle::MultibodyRover>(v, o, std::move(contacts));
    nav_params_.points = p_.traverse_params.waypoints;
    nav_params_.capture_radius = p_.traverse_params.capture_radius_m;
    nav_params_.max_speed = std::min(p_.traverse_params.speed_m_s, v.max_speed_m_s);
    if (!p_.external_command) vehicle::ValidateNavigatorParams(nav_params_);
    ctl_params_ = vehicle::ControllerParamsFor(*rover_);
    // static tip-over angles of the wheel layout, against roll and pitch
    roll_tip_ = std::atan2(0.5 * v.track_m, v.cg_height_m);
    pitch_tip_ = std::atan2(0.5 * v.wheelbase_m, v.cg_height_m);
    slope_limit_rad_ = v.max_slope_rad;
    vehicle::ValidateVelocityControllerParams(ctl_params_);
  }
  battery_ = vehicle::InitialBatteryState(p_.battery);
  soc_ = p_.battery.initial_soc;
  sky_period_ticks_ = std::max<int64_t>(1, clock.TicksIn(kSkyPeriodS));
  sample_period_ticks_ = std::max<int64_t>(1, clock.TicksIn(kSamplePeriodS));
  const size_t samples = static_cast<size_t>(total_ticks / sample_period_ticks_ + 2);
  t_h_.reserve(samples);
  consumed_series_.reserve(samples);
  soc_series_.reserve(samples);
  for (auto* v : {&x_series_, &y_series_, &z_series_, &dist_series_, &speed_series_, &slope_series_, &slip_series_})
    v->reserve(samples);
  los_series_.reserve(samples);
}

void Mission::PlanStops() {
  try {
    stops_ = vehicle::LoadStops(p_.stops_file);
  } catch (const Error& e) {
    throw Error(fmt::format("key 'traverse.stops_file': {}", e.what()));
  }
  std::vector<std::array<double, 2>> xy;
  std::vector<double> dwell;
  for (const vehicle::ScienceStop& s : stops_) {
    xy.push_back(terrain::GeographicToFrame(tiles_->index().crs_wkt, s.lat_deg, s.lon_deg));
    dwell.push_back(s.dwell_s);
  }
  try {
    route_ = vehicle::PlanRoute(terrain_.get(), xy, dwell,
                                {.max_slope_deg = p_.plan_max_slope_deg, .cell_m = p_.plan_cell_m,
                                 .slope_weight = p_.plan_slope_weight});
  } catch (const Error& e) {
    throw Error(fmt::format("{}: {}", p_.stops_file.string(), e.what()));
  }
  p_.traverse_params.waypoints = route_->points;
  p_.traverse_params.start_x = route_->stops_xy[0][0];
  p_.traverse_params.start_y = route_->stops_xy[0][1];
  const auto science = std::count_if(stops_.begin(), stops_.end(), [](const vehicle::ScienceStop& s) {
    return s.dwell_s > 0;
  });
  log::Info("route: {} stops ({} of them science stops with a dwell, the rest start, end or way points), {} "
            "navigation points over {:.1f} km planned on {}x{} cells of {:.0f} m ({:.1f} % blocked: slope > {} deg "
            "or no data)",
            stops_.size(), science, route_->points.size(), route_->length_m / 1000, route_->cells_x, route_->cells_y,
            route_->cell_m, 100 * route_->blocked_fraction, p_.plan_max_slope_deg);
}

void Mission::UpdateSky(int64_t tick) {
  const MoonEphemeris e = ComputeMoonEphemeris(clock_.TaiNs(tick));
  // the sky where the rover is: over a long traverse near a pole the Sun's
  // elevation changes by degrees between the ends (85 S .. 90 S)
  double lat = p_.site_lat_deg, lon = p_.site_lon_deg, convergence = 0;
  if (geo_) {
    const auto ll = geo_->ToGeographic(traverse_.x, traverse_.y);
    const double g = geo_->ConvergenceRad(traverse_.x, traverse_.y);
    if (std::isfinite(ll[0]) && std::isfinite(ll[1]) && std::isfinite(g)) {
      lat = ll[0];
      lon = ll[1];
      convergence = g;
    }
  }
  sun_enu_ = SiteEnuDirection(e.sun_km, lat, lon, p_.site_height_m);
  earth_enu_ = SiteEnuDirection(e.earth_km, lat, lon, p_.site_height_m);
  sun_distance_km_ = e.sun_distance_km;
  const Vec3 site = SitePosition(lat, lon, p_.site_height_m);
  const double unclipped = SunFractionNotEclipsed(site, e.sun_km, e.earth_km);
  const Eigen::Vector3d at(traverse_.x, traverse_.y, traverse_.z + p_.rover_antenna_height_m);
  // east/north/up into the terrain frame (grid convergence, dem.h)
  const double cg = std::cos(convergence), sg = std::sin(convergence);
  const auto clear = [&](const std::array<double, 3>& enu) {
    if (enu[2] <= 0) return false;
    const std::array<double, 3> dir{enu[0] * cg + enu[1] * sg, -enu[0] * sg + enu[1] * cg, enu[2]};
    return terrain_ ? vehicle::AboveTerrainHorizon(terrain_.get(), at, dir, kHorizonRangeM, p_.body_radius_m) : true;
  };
  sun_visible_ = clear(sun_enu_) ? unclipped : 0.0;
  earth_visible_ = clear(earth_enu_);
  ++sky_samples_;
  sun_visible_samples_ += sun_visible_ > 0;
  earth_visible_samples_ += earth_visible_;
}

void Mission::StepMultibody(vehicle::TraverseOutput* motion) {
  // navigator -> velocity-mode controller -> multibody rover, per substep;
  // a flat battery commands a stop
  const bool can_drive = !(p_.power && battery_.empty);
  const double h = clock_.dt_s() / substeps_;
  const Eigen::Vector3d before = rover_->state().position;
  // the external command latched for this tick, for all substeps
  const vehicle::VelocityCommand external = p_.external_command && can_drive ? external_ : vehicle::VelocityCommand{};
  for (int k = 0; k < substeps_; ++k) {
    const vehicle::RoverState& st = rover_->state();
    vehicle::NavigatorOutput nav;
    if (p_.external_command) {
      nav.v = external.v;
      nav.w = external.w;
    } else if (can_drive) {
      vehicle::StepNavigator(nav_params_, {st.position.x(), st.position.y(), st.yaw}, h, &nav_, &nav);
    }
    nav_cmd_v_ = nav.v;
    vehicle::VelocityControllerOutput out;
    vehicle::StepVelocityController(ctl_params_, {nav.v, nav.w}, h, &ctl_, &out);
    rover_->Step({out.steer, out.wheel_speed, -1});
  }
  if (rover_->state().body_contact_force > 0) body_contact_s_ += clock_.dt_s();
  {
    const vehicle::RoverState& st = rover_->state();
    const double margin = std::min(roll_tip_ - std::abs(st.roll), pitch_tip_ - std::abs(st.pitch));
    tip_margin_min_deg_ = std::min(tip_margin_min_deg_, margin * 180 / std::numbers::pi);
    // a stall: commanded to move, moving at under a fifth of it
    const double commanded = p_.external_command ? std::abs(external.v) : std::abs(nav_cmd_v_);
    const double speed = st.velocity.head<2>().norm();
    if (commanded > 0.05 && speed < 0.2 * commanded) {
      stall_run_s_ += clock_.dt_s();
      stall_longest_s_ = std::max(stall_longest_s_, stall_run_s_);
    } else {
      stall_run_s_ = 0;
    }
    TrackSlope(st, clock_.ElapsedS(ticks_run_));
  }
  slip_now_ = 0;
  for (int w = 0; w < 6; ++w) {
    max_sinkage_m_ = std::max(max_sinkage_m_, rover_->state().sinkage[w]);
    slip_sum_ += std::abs(rover_->state().slip[w]);
    slip_now_ += std::abs(rover_->state().slip[w]) / 6;
  }
  ++slip_samples_;
  const Eigen::Vector3d after = rover_->state().position;
  const Eigen::Vector3d d = after - before;
  motion->horizontal_speed_m_s = d.head<2>().norm() / clock_.dt_s();
  motion->vertical_speed_m_s = d.z() / clock_.dt_s();
  traverse_.distance_m += d.norm();
  traverse_.x = after.x();
  traverse_.y = after.y();
  traverse_.z = after.z() - rover_->vehicle().cg_height_m;  // the ground under the chassis, about
  traverse_.reached = nav_.reached;
  traverse_.done = nav_.done;
}

void Mission::TrackSlope(const vehicle::RoverState& st, double t) {
  // the ground normal under the chassis centre (flat without a terrain);
  // the slope splits into the grade along the heading (up ahead: positive)
  // and across it (left side up: positive)
  Eigen::Vector3d n(0, 0, 1);
  if (terrain_) {
    const auto q = terrain_->Normal(st.position.x(), st.position.y());
    if (!q) return;  // off the terrain or no data: nothing to say
    n = *q;
  }
  const double slope = std::acos(std::clamp(n.z(), -1.0, 1.0));
  if (slope > slope_max_rad_) {
    const double c = std::cos(st.yaw), s = std::sin(st.yaw);
    slope_max_rad_ = slope;
    slope_max_along_rad_ = std::atan2(-(n.x() * c + n.y() * s), n.z());
    slope_max_across_rad_ = std::atan2(-(-n.x() * s + n.y() * c), n.z());
    slope_max_at_s_ = t;
  }
  if (slope > slope_limit_rad_) {
    slope_over_s_ += clock_.dt_s();
    if (!slope_over_from_s_) slope_over_from_s_ = t;
  }
}

void Mission::Step(int64_t tick, const vehicle::VelocityCommand& command) {
  const double dt = clock_.dt_s();
  ticks_run_ = tick + 1;
  external_ = command;
  if ((p_.power || p_.comms) && tick % sky_period_ticks_ == 0) UpdateSky(tick);

  // A flat battery stops the rover: it waits (hotel load only) for sunlight.
  vehicle::TraverseOutput motion;
  const bool can_drive = !(p_.power && battery_.empty);
  if (rover_) {
    StepMultibody(&motion);
  } else if (p_.traverse && can_drive) {
    vehicle::StepTraverse(p_.traverse_params, dt, terrain_.get(), &traverse_, &motion);
  }

  if (p_.power) {
    vehicle::SolarPanelOutput panel;
    vehicle::SolarPanelInput in;
    in.sun_dir_body = sun_enu_;  // the kinematic rover keeps its panel level
    in.sun_distance_km = sun_distance_km_;
    in.visible_fraction = sun_visible_;
    vehicle::StepSolarPanel(p_.panel, in, &panel);
    vehicle::ConsumerOutput load;
    vehicle::StepConsumer(p_.consumer, {motion.horizontal_speed_m_s, motion.vertical_speed_m_s}, &load);
    vehicle::BatteryOutput bat;
    vehicle::StepBattery(p_.battery, {panel.power_w, load.power_w, dt}, &battery_, &bat);
    generated_Wh_ += panel.power_w * dt / 3600.0;
    consumed_Wh_ += load.power_w * dt / 3600.0;
    if (vehicle_) {
      vehicle::DrivePowerOutput drive;
      vehicle::DrivePower(vehicle_->drive_motor,
                          {std::hypot(motion.horizontal_speed_m_s, motion.vertical_speed_m_s),
                           std::atan2(motion.vertical_speed_m_s, std::max(1e-9, motion.horizontal_speed_m_s)),
                           p_.consumer.mass_kg, p_.consumer.gravity_m_s2, p_.consumer.rolling_resistance_fraction,
                           vehicle_->wheel_radius_m},
                          &drive);
      motor_Wh_ += drive.electrical_w * dt / 3600.0;
      wheel_work_Wh_ += drive.mechanical_w * dt / 3600.0;
      over_limit_s_ += drive.over_limit ? dt : 0.0;
    }
    soc_ = bat.soc;
    if (bat.empty && !empty_at_s_) empty_at_s_ = clock_.ElapsedS(tick + 1);
  }

  if (!finished_) {
    if (p_.stop_after_m > 0 && traverse_.distance_m >= p_.stop_after_m) {
      finished_ = "stop_after_m";
    } else if (p_.end_when_complete && traverse_.done) {
      finished_ = "traverse_complete";
    }
  }
  if (route_) {
    // arrival at each science stop
    while (stop_arrival_s_.size() < route_->stop_points.size() &&
           static_cast<size_t>(traverse_.reached) > route_->stop_points[stop_arrival_s_.size()])
      stop_arrival_s_.push_back(clock_.ElapsedS(tick + 1));
  }
  if (tick % sample_period_ticks_ == 0) Sample(tick, motion);
}

void Mission::Sample(int64_t tick, const vehicle::TraverseOutput& motion) {
  // keep the tiles around the rover resident before it needs them
  if (tiles_) tiles_->Prefetch(traverse_.x, traverse_.y, kPrefetchRadiusM);
  int8_t los = -1;
  if (p_.comms) {
    const double base_ground = terrain_ ? terrain_->Height(p_.base_x, p_.base_y).value_or(NAN) : 0.0;
    const Eigen::Vector3d rover(traverse_.x, traverse_.y, traverse_.z + p_.rover_antenna_height_m);
    const Eigen::Vector3d base(p_.base_x, p_.base_y, base_ground + p_.base_antenna_height_m);
    const bool visible = std::isfinite(base_ground) &&
                         (!terrain_ || vehicle::AntennaLineOfSight(terrain_.get(), rover, base, p_.comms_clearance_m, p_.body_radius_m) ==
                                           terrain::Visibility::kVisible);
    ++los_samples_;
    los_visible_samples_ += visible;
    los = visible ? 1 : 0;
  }
  // the terrain's slope under the rover (the kinematic rover has no other
  // measure of it); NaN off the terrain or over a hole
  double slope_deg = 0;
  if (terrain_) {
    const auto n = terrain_->Normal(traverse_.x, traverse_.y);
    slope_deg = n ? std::acos(std::clamp(n->z(), -1.0, 1.0)) * 180 / std::numbers::pi : NAN;
  }
  if (std::isfinite(slope_deg)) {
    path_slope_max_deg_ = std::max(path_slope_max_deg_, slope_deg);
    if (slope_deg > p_.plan_max_slope_deg && motion.horizontal_speed_m_s > 0)
      path_over_limit_s_ += clock_.ElapsedS(sample_period_ticks_);
  }
  if (t_h_.size() < t_h_.capacity()) {
    t_h_.push_back(clock_.ElapsedS(tick) / 3600.0);
    consumed_series_.push_back(consumed_Wh_ / 1000.0);
    soc_series_.push_back(soc_);
    x_series_.push_back(static_cast<float>(traverse_.x));
    y_series_.push_back(static_cast<float>(traverse_.y));
    z_series_.push_back(static_cast<float>(traverse_.z));
    dist_series_.push_back(static_cast<float>(traverse_.distance_m));
    speed_series_.push_back(static_cast<float>(motion.horizontal_speed_m_s));
    slope_series_.push_back(static_cast<float>(slope_deg));
    slip_series_.push_back(static_cast<float>(slip_now_));
    los_series_.push_back(los);
  }
}

void Mission::AddReportFields(nlohmann::json* r) const {
  if (p_.traverse || rover_) {
    (*r)["distance_m"] = traverse_.distance_m;
    (*r)["waypoints_reached"] = traverse_.reached;
    (*r)["waypoints_total"] = p_.traverse_params.waypoints.size();
    (*r)["traverse_complete"] = traverse_.done;
    (*r)["final_position_m"] = {traverse_.x, traverse_.y, traverse_.z};
    (*r)["rover_model"] = rover_ ? "multibody" : "kinematic";
    (*r)["end_reason"] = finished_ ? nlohmann::json(finished_) : nlohmann::json(nullptr);
    if (!p_.terrain_cache.empty()) (*r)["terrain_cache"] = p_.terrain_cache.string();
    if (terrain_) {
      // the terrain's slope under the rover, sampled once a simulated second
      std::vector<float> sl;
      for (const float v : slope_series_)
        if (std::isfinite(v)) sl.push_back(v);
      std::sort(sl.begin(), sl.end());
      (*r)["path_slope"] = {{"max_deg", path_slope_max_deg_},
                            {"p99_deg", sl.empty() ? 0.0 : sl[static_cast<size_t>(0.99 * (sl.size() - 1))]},
                            {"limit_deg", p_.plan_max_slope_deg},
                            {"over_limit_s", path_over_limit_s_}};
    }
    if (route_) {
      nlohmann::json stops = nlohmann::json::array();
      for (size_t k = 0; k < stops_.size(); ++k) {
        nlohmann::json s = {{"name", stops_[k].name},     {"lat_deg", stops_[k].lat_deg},
                            {"lon_deg", stops_[k].lon_deg}, {"dwell_s", stops_[k].dwell_s},
                            {"x_m", route_->stops_xy[k][0]}, {"y_m", route_->stops_xy[k][1]},
                            {"snapped_m", route_->snapped_m[k]}};
        s["arrival_s"] = k == 0 ? nlohmann::json(0.0)
                         : k - 1 < stop_arrival_s_.size() ? nlohmann::json(stop_arrival_s_[k - 1])
                                                          : nlohmann::json(nullptr);
        stops.push_back(s);
      }
      (*r)["route"] = {{"stops", stops},
                       {"stops_reached", stop_arrival_s_.size()},
                       {"navigation_points", route_->points.size()},
                       {"planned_length_m", route_->length_m},
                       {"cell_m", route_->cell_m},
                       {"cells", {route_->cells_x, route_->cells_y}},
                       {"blocked_fraction", route_->blocked_fraction},
                       {"max_cell_slope_deg", route_->max_cell_slope_deg},
                       {"max_slope_deg", p_.plan_max_slope_deg}};
    }
    if (rover_) {
      (*r)["rover_vehicle"] = rover_->vehicle().name;
      (*r)["rover_drive_energy_Wh"] = rover_->state().electrical_energy_J / 3600.0;
      (*r)["rover_contact"] = p_.soil_contact ? "soil" : "rigid";
      (*r)["wheel_sinkage_max_m"] = max_sinkage_m_;
      (*r)["wheel_slip_mean"] = slip_samples_ ? slip_sum_ / (6.0 * static_cast<double>(slip_samples_)) : 0.0;
      (*r)["body_contact_s"] = body_contact_s_;
      nlohmann::json hz = {{"tip_margin_min_deg", tip_margin_min_deg_},
                           {"tip_over", tip_margin_min_deg_ < 0},
                           {"stall_longest_s", stall_longest_s_},
                           {"stalled", stall_longest_s_ > 2.0}};
      const double deg = 180 / std::numbers::pi;
      hz["slope_limit_deg"] = slope_limit_rad_ * deg;
      hz["slope_max_deg"] = slope_max_rad_ * deg;
      hz["slope_max_at_s"] = slope_max_at_s_;
      hz["slope_max_along_deg"] = slope_max_along_rad_ * deg;
      hz["slope_max_across_deg"] = slope_max_across_rad_ * deg;
      hz["slope_limit_exceeded"] = slope_over_from_s_.has_value();
      hz["slope_exceeded_at_s"] = slope_over_from_s_ ? nlohmann::json(*slope_over_from_s_) : nlohmann::json(nullptr);
      hz["slope_over_limit_s"] = slope_over_s_;
      if (p_.power) hz["battery_empty"] = battery_.empty;
      if (p_.comms) hz["line_of_sight_lost"] = los_samples_ > los_visible_samples_;
      (*r)["hazards"] = hz;
    }
  }
  if (p_.power) {
    (*r)["energy_consumed_Wh"] = consumed_Wh_;
    (*r)["energy_generated_Wh"] = generated_Wh_;
    (*r)["energy_spilled_Wh"] = battery_.spilled_Wh;
    (*r)["energy_unmet_Wh"] = battery_.unmet_Wh;
    (*r)["battery_soc_final"] = soc_;
    (*r)["battery_empty_at_s"] = empty_at_s_ ? nlohmann::json(*empty_at_s_) : nlohmann::json(nullptr);
    if (vehicle_) {
      // the same traverse through the vehicle's drive motors, plus the hotel load
      (*r)["energy_consumed_motor_model_Wh"] = motor_Wh_ + p_.consumer.hotel_load_w * clock_.ElapsedS(ticks_run_) / 3600.0;
      (*r)["drive_motor_energy_Wh"] = motor_Wh_;
      (*r)["drive_wheel_work_Wh"] = wheel_work_Wh_;
      (*r)["drive_over_limit_s"] = over_limit_s_;
      (*r)["vehicle"] = vehicle_->name;
    }
    // (no panel, no Sun to speak of: a field trial on Earth)
    (*r)["sky_at"] = geo_ ? "rover" : "site";
    if (p_.panel.max_power_w > 0)
      (*r)["sun_visible_fraction"] =
          sky_samples_ ? static_cast<double>(sun_visible_samples_) / static_cast<double>(sky_samples_) : 0.0;
  }
  if (p_.comms) {
    (*r)["los_fraction"] =
        los_samples_ ? static_cast<double>(los_visible_samples_) / static_cast<double>(los_samples_) : 0.0;
    (*r)["earth_visible_fraction"] =
        sky_samples_ ? static_cast<double>(earth_visible_samples_) / static_cast<double>(sky_samples_) : 0.0;
  }
}

report::PlotList Mission::WriteSeriesAndPlots(const std::filesystem::path& dir, bool plots) const {
  report::PlotList written;
  if (route_) {
    std::ofstream out(dir / "route.csv");
    out << "# navigation points planned over the terrain's slope (usable as traverse.waypoints_file)\nx_m,y_m,dwell_s\n";
    for (const vehicle::Waypoint& w : route_->points) out << fmt::format("{:.2f},{:.2f},{}\n", w.x, w.y, w.dwell_s);
  }
  const size_t n = t_h_.size();
  if (!plots) return written;
  if (n > 0) {
    // at most ~100k rows
    const size_t every = std::max<size_t>(1, n / 100000);
    std::ofstream out(dir / "series.csv");
    out << "t_h,x_m,y_m,z_m,distance_m,speed_m_s,slope_deg,slip,los,energy_kWh,soc\n";
    for (size_t k = 0; k < n; k += every)
      out << fmt::format("{:.6f},{:.2f},{:.2f},{:.2f},{:.2f},{:.3f},{:.2f},{:.4f},{},{:.5f},{:.5f}\n", t_h_[k],
                         x_series_[k], y_series_[k], z_series_[k], dist_series_[k], speed_series_[k], slope_series_[k],
                         slip_series_[k], los_series_[k], consumed_series_[k], soc_series_[k]);
  }
  const auto plot = [&](const char* name) {
    written.files.push_back(name);
    return dir / name;
  };
  const auto skip = [&](const char* name, const char* why) { written.not_drawn.push_back(fmt::format("{}: {}", name, why)); };
  if (p_.power) {
    report::WriteLinePlot(plot("energy.png"), "Energy consumed", "time (h)", "energy (kWh)", t_h_, consumed_series_);
    report::WriteLinePlot(plot("soc.png"), "Battery state of charge", "time (h)", "state of charge", t_h_, soc_series_);
  }
  if (!(p_.traverse || rover_) || n == 0) return written;
  const auto doubles = [](const std::vector<float>& v) { return std::vector<double>(v.begin(), v.end()); };
  {
    // moving samples only: a rover standing at a science stop is not a speed
    std::vector<double> moving;
    for (const float v : speed_series_)
      if (v > 1e-3) moving.push_back(v);
    if (moving.empty()) skip("speed.png", "the rover never moved");
    else report::WriteHistogram(plot("speed.png"), "Speed while moving", "horizontal speed (m/s)", moving, 40);
  }
  if (terrain_) {
    std::vector<double> sl;
    for (size_t k = 0; k < n; ++k)
      if (std::isfinite(slope_series_[k]) && speed_series_[k] > 1e-3) sl.push_back(slope_series_[k]);
    if (sl.empty()) skip("slope.png", "no slope under the rover while it moved");
    else report::WriteHistogram(plot("slope.png"), "Terrain slope under the rover while moving", "slope (deg)", sl, 40);
  }
  if (rover_) {
    std::vector<double> sp;
    for (size_t k = 0; k < n; ++k)
      if (speed_series_[k] > 1e-3) sp.push_back(slip_series_[k]);
    if (sp.empty()) skip("slip.png", "the rover never moved");
    else report::WriteHistogram(plot("slip.png"), "Wheel slip while moving (mean |slip|, six wheels)", "slip", sp, 40);
  }
  if (p_.comms) {
    std::vector<double> d_km(n), los(n);
    for (size_t k = 0; k < n; ++k) {
      d_km[k] = dist_series_[k] / 1000.0;
      los[k] = los_series_[k] > 0 ? 1.0 : 0.0;
    }
    report::WriteLinePlot(plot("los.png"), "Line of sight to the base along the path (1: visible)", "distance driven (km)",
                  "line of sight", d_km, los);
  }
  {
    report::PlanView view;
    view.title = terrain_ ? "Path in plan view over shaded relief" : "Path in plan view (flat ground: no terrain)";
    view.x = doubles(x_series_);
    view.y = doubles(y_series_);
    if (p_.comms) {
      view.ok.resize(n);
      for (size_t k = 0; k < n; ++k) view.ok[k] = los_series_[k] > 0;
      view.ok_legend = "line of sight to the base";
      view.not_ok_legend = "no line of sight";
      view.marks.push_back({p_.base_x, p_.base_y, "base"});
    }
    if (route_)
      for (size_t k = 0; k < stops_.size(); ++k)
        view.marks.push_back({route_->stops_xy[k][0], route_->stops_xy[k][1], std::to_string(k)});
    if (terrain_) {
      // the finest level that fits about 1000 pixels, lit from the north-west
      const int level = terrain::LevelForSide(tiles_->index(), 1024);
      const terrain::RgbImage relief = terrain::ShadedRelief(terrain_.get(), level, 315, 30);
      view.background = relief.rgb;
      view.background_width = relief.width;
      view.background_height = relief.height;
      view.geometry = tiles_->index().levels[level].geometry;
    }
    report::WritePlanView(plot("plan.png"), view);
  }
  return written;
}

}  // namespace selene::session
