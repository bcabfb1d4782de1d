#include "selene/vehicle/mission_step.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <fmt/format.h>

#include "selene/runtime/check.h"
#include "selene/runtime/log.h"
#include "selene/vehicle/drive_power.h"
#include "selene/vehicle/sight.h"
#include "selene/vehicle/soil_contact.h"

namespace selene::vehicle {
namespace {
constexpr double kSkyPeriodS = 10.0;    // the Sun moves 0.005 deg in this time
constexpr double kSamplePeriodS = 1.0;  // line of sight and time series

void PlanStops(const terrain::TileCache& tiles, terrain::TerrainQuery* terrain, MissionModel* m) {
  MissionParams& p = m->params;
  try {
    m->stops = LoadStops(p.stops_file);
  } catch (const Error& e) {
    throw Error(fmt::format("key 'traverse.stops_file': {}", e.what()));
  }
  std::vector<std::array<double, 2>> xy;
  std::vector<double> dwell;
  for (const ScienceStop& s : m->stops) {
    xy.push_back(terrain::GeographicToFrame(tiles.index().crs_wkt, s.lat_deg, s.lon_deg));
    dwell.push_back(s.dwell_s);
  }
  try {
    m->route = PlanRoute(terrain, xy, dwell,
                         {.max_slope_deg = p.plan_max_slope_deg, .cell_m = p.plan_cell_m,
                          .slope_weight = p.plan_slope_weight});
  } catch (const Error& e) {
    throw Error(fmt::format("{}: {}", p.stops_file.string(), e.what()));
  }
  const PlannedRoute& route = *m->route;
  p.traverse_params.waypoints = route.points;
  p.traverse_params.start_x = route.stops_xy[0][0];
  p.traverse_params.start_y = route.stops_xy[0][1];
  const auto science =
      std::count_if(m->stops.begin(), m->stops.end(), [](const ScienceStop& s) { return s.dwell_s > 0; });
  log::Info("route: {} stops ({} of them science stops with a dwell, the rest start, end or way points), {} "
            "navigation points over {:.1f} km planned on {}x{} cells of {:.0f} m ({:.1f} % blocked: slope > {} deg "
            "or no data)",
            m->stops.size(), science, route.points.size(), route.length_m / 1000, route.cells_x, route.cells_y,
            route.cell_m, 100 * route.blocked_fraction, p.plan_max_slope_deg);
}

// The multibody rover on the terrain at the traverse's start, with its
// navigator and controller parameters and its hazards' limits.
void OpenRover(MissionModel* m, MissionWorld* w, const TraverseState& start) {
  const MissionParams& p = m->params;
  const VehicleDescription v = LoadVehicle(p.rover_vehicle_file);
  const GroundFn ground = TerrainGround(w->terrain.get());
  WheelContacts contacts;
  if (p.soil_contact) {
    terrain::SoilMap map = p.soil_map_file.empty()
                               ? terrain::SoilMap::Uniform(terrain::FindSoilClass(p.soil_classes, p.soil_class))
                               : terrain::LoadSoilMap(p.soil_map_file, p.soil_classes);
    w->soil = std::make_unique<terrain::SoilMap>(p.soil_perturb ? map.Perturbed(p.soil_seed) : std::move(map));
    SoilModelParams soil_model;
    soil_model.bulldozing = p.soil_bulldozing;
    soil_model.gravity_m_s2 = p.rover_gravity_m_s2;
    soil_model.slip_sinkage_n1 = p.soil_slip_sinkage_n1;
    if (p.soil_multipass) {
      terrain::DeformationLayerParams layer;
      layer.cell_m = p.soil_multipass_cell_m;
      layer.budget_bytes = static_cast<int64_t>(p.soil_multipass_budget_mb * (1 << 20));
      try {
        w->deformation = std::make_unique<terrain::DeformationLayer>(layer);
        w->deformation->Reserve(start.x, start.y, v.wheelbase_m + v.track_m);  // the rover's ruts at once
      } catch (const Error& e) {
        throw Error(fmt::format("keys 'soil.multipass_cell_m' and 'soil.multipass_budget_mb': {}", e.what()));
      }
    }
    contacts = SoilContacts(v.wheel_count(), ground, MapSoil(w->soil.get()), soil_model, w->deformation.get());
  } else {
    contacts = RigidContacts(v.wheel_count(), ground);
  }
  // physics substeps of at most the contacts' validated step
  double validated = contacts[0]->ValidatedStep();
  for (const auto& c : contacts) validated = std::min(validated, c->ValidatedStep());
  MultibodyRoverOptions o;
  m->substeps = std::max(1, static_cast<int>(std::ceil(m->clock.dt_s() / validated - 1e-9)));
  o.step_s = m->clock.dt_s() / m->substeps;
  o.gravity = p.rover_gravity_m_s2;
  o.collision.ground = ground;  // the body against the terrain, in a window streamed around it
  // standing on the terrain, heading east (or rover_start_yaw_rad): wheels and body clear of the
  // ground (the terrain height under the centre alone can put them metres
  // into rough ground)
  PlaceOnGround(v, ground, start.x, start.y, p.rover_start_yaw_rad, &o);
  w->rover = std::make_unique<MultibodyRover>(v, o, std::move(contacts));
  m->navigator.points = p.traverse_params.waypoints;
  m->navigator.capture_radius = p.traverse_params.capture_radius_m;
  m->navigator.max_speed = std::min(p.traverse_params.speed_m_s, v.max_speed_m_s);
  if (!p.external_command) ValidateNavigatorParams(m->navigator);
  m->controller = ControllerParamsFor(*w->rover);
  m->hazards = HazardParamsFor(v);
  ValidateVelocityControllerParams(m->controller);
}

// navigator -> velocity-mode controller -> multibody rover, per substep; a
// flat battery commands a stop. The traverse state follows the rover.
void StepMultibody(const MissionModel& m, const VelocityCommand& command, MissionWorld* w, MissionState* s,
                   TraverseOutput* motion) {
  const MissionParams& p = m.params;
  MultibodyRover& rover = *w->rover;
  const double dt = m.clock.dt_s();
  const bool can_drive = !(p.power && s->power.battery.empty);
  const double h = dt / m.substeps;
  const Eigen::Vector3d before = rover.state().position;
  // the external command latched for this tick, for all substeps
  const VelocityCommand external = p.external_command && can_drive ? command : VelocityCommand{};
  for (int k = 0; k < m.substeps; ++k) {
    const RoverState& st = rover.state();
    NavigatorOutput nav;
    if (p.external_command) {
      nav.v = external.v;
      nav.w = external.w;
    } else if (can_drive) {
      StepNavigator(m.navigator, {st.position.x(), st.position.y(), st.yaw}, h, &s->navigator, &nav);
    }
    s->commanded_v = nav.v;
    VelocityControllerOutput out;
    StepVelocityController(m.controller, {nav.v, nav.w}, h, &s->controller, &out);
    rover.Step({out.steer, out.wheel_speed, -1});
  }
  const RoverState& st = rover.state();
  HazardInput hz;
  hz.rover = &st;
  hz.commanded_speed_m_s = p.external_command ? std::abs(external.v) : std::abs(s->commanded_v);
  hz.dt_s = dt;
  hz.t_s = m.clock.ElapsedS(s->ticks_run);
  // the ground normal under the chassis centre (flat without a terrain)
  hz.ground_normal = w->terrain ? w->terrain->Normal(st.position.x(), st.position.y())
                                : std::optional<Eigen::Vector3d>(Eigen::Vector3d(0, 0, 1));
  StepHazards(m.hazards, hz, &s->hazards);
  const Eigen::Vector3d d = st.position - before;
  motion->horizontal_speed_m_s = d.head<2>().norm() / dt;
  motion->vertical_speed_m_s = d.z() / dt;
  TraverseState& tr = s->traverse;
  tr.distance_m += d.norm();
  tr.x = st.position.x();
  tr.y = st.position.y();
  tr.z = st.position.z() - rover.vehicle().cg_height_m;  // the ground under the chassis, about
  tr.reached = s->navigator.reached;
  tr.done = s->navigator.done;
}

// Solar panel, consumer, the thermal model (thermal.enabled: its heaters add
// to the consumer's load) and battery over the tick; the drive motors' power
// beside them (power.vehicle_file).
void StepPower(const MissionModel& m, const TraverseOutput& motion, int64_t tick, MissionState* s) {
  const MissionParams& p = m.params;
  const double dt = m.clock.dt_s();
  MissionPower& pw = s->power;
  SolarPanelOutput panel;
  SolarPanelInput in;
  in.sun_dir_body = s->sky.sun_enu;  // the kinematic rover keeps its panel level
  in.sun_distance_km = s->sky.sun_distance_km;
  in.visible_fraction = s->sky.sun_visible;
  StepSolarPanel(p.panel, in, &panel);
  ConsumerOutput load;
  StepConsumer(p.consumer, {motion.horizontal_speed_m_s, motion.vertical_speed_m_s}, &load);
  if (p.thermal) {
    // the heaters are part of the load, powered while the battery is not empty
    MissionThermalInput th;
    th.dt_s = dt;
    th.sun_enu = s->sky.sun_enu;
    th.sun_distance_km = s->sky.sun_distance_km;
    th.sun_visible = s->sky.sun_visible;
    th.earth_enu = s->sky.earth_enu;
    th.earth_visible = s->sky.earth_visible;
    th.battery_loss_W = s->battery_loss_W;
    th.heater_power_available = !pw.battery.empty;
    StepMissionThermal(p.thermal_params, th, &s->thermal, &s->thermal_now);
    load.power_w += s->thermal_now.rover.heater_power_W;
    const double t = m.clock.ElapsedS(tick + 1);
    if (s->thermal_now.rover.below_min[kBatteryNode] && !s->battery_cold_at_s) s->battery_cold_at_s = t;
    if (s->thermal_now.rover.above_max[kAvionicsNode] && !s->avionics_hot_at_s) s->avionics_hot_at_s = t;
  }
  BatteryOutput bat;
  StepBattery(p.battery, {panel.power_w, load.power_w, dt}, &pw.battery, &bat);
  if (p.thermal) s->battery_loss_W = BatteryLossW(p.battery, panel.power_w, load.power_w);
  pw.generated_Wh += panel.power_w * dt / 3600.0;
  pw.consumed_Wh += load.power_w * dt / 3600.0;
  if (m.power_vehicle) {
    const VehicleDescription& v = *m.power_vehicle;
    DrivePowerOutput drive;
    DrivePower(v.drive_motor,
               {std::hypot(motion.horizontal_speed_m_s, motion.vertical_speed_m_s),
                std::atan2(motion.vertical_speed_m_s, std::max(1e-9, motion.horizontal_speed_m_s)),
                p.consumer.mass_kg, p.consumer.gravity_m_s2, p.consumer.rolling_resistance_fraction,
                v.wheel_radius_m, v.wheel_count()},
               &drive);
    pw.motor_Wh += drive.electrical_w * dt / 3600.0;
    pw.wheel_work_Wh += drive.mechanical_w * dt / 3600.0;
    pw.over_limit_s += drive.over_limit ? dt : 0.0;
  }
  pw.soc = bat.soc;
  if (bat.empty && !pw.empty_at_s) pw.empty_at_s = m.clock.ElapsedS(tick + 1);
}

// Once a sample period: the tiles around the rover, line of sight to the
// base, the terrain's slope under the rover and a row of the series.
void Sample(const MissionModel& m, int64_t tick, const TraverseOutput& motion, MissionWorld* w, MissionState* s) {
  const MissionParams& p = m.params;
  const TraverseState& tr = s->traverse;
  terrain::TerrainQuery* terrain = w->terrain.get();
  // keep the tiles around the rover resident before it needs them
  if (w->tiles) w->tiles->Prefetch(tr.x, tr.y, m.prefetch_radius_m);
  int8_t los = -1;
  if (p.comms) {
    const double base_ground = terrain ? terrain->Height(p.base_x, p.base_y).value_or(NAN) : 0.0;
    const Eigen::Vector3d rover(tr.x, tr.y, tr.z + p.rover_antenna_height_m);
    const Eigen::Vector3d base(p.base_x, p.base_y, base_ground + p.base_antenna_height_m);
    const bool visible =
        std::isfinite(base_ground) &&
        (!terrain || AntennaLineOfSight(terrain, rover, base, p.comms_clearance_m, p.body_radius_m) ==
                         terrain::Visibility::kVisible);
    ++s->los_samples;
    s->los_visible_samples += visible;
    los = visible ? 1 : 0;
  }
  // the terrain's slope under the rover (the kinematic rover has no other
  // measure of it); NaN off the terrain or over a hole
  double slope_deg = 0;
  if (terrain) {
    const auto n = terrain->Normal(tr.x, tr.y);
    slope_deg = n ? std::acos(std::clamp(n->z(), -1.0, 1.0)) * 180 / std::numbers::pi : NAN;
  }
  if (std::isfinite(slope_deg)) {
    s->path_slope_max_deg = std::max(s->path_slope_max_deg, slope_deg);
    if (slope_deg > p.plan_max_slope_deg && motion.horizontal_speed_m_s > 0)
      s->path_over_limit_s += m.clock.ElapsedS(m.sample_period_ticks);
  }
  s->series.Append({.t_h = m.clock.ElapsedS(tick) / 3600.0,
                    .consumed_kWh = s->power.consumed_Wh / 1000.0,
                    .soc = s->power.soc,
                    .x_m = static_cast<float>(tr.x),
                    .y_m = static_cast<float>(tr.y),
                    .z_m = static_cast<float>(tr.z),
                    .distance_m = static_cast<float>(tr.distance_m),
                    .speed_m_s = static_cast<float>(motion.horizontal_speed_m_s),
                    .slope_deg = static_cast<float>(slope_deg),
                    .slip = static_cast<float>(s->hazards.slip_now),
                    .los = los,
                    .battery_K = static_cast<float>(s->thermal_now.rover.T_K[kBatteryNode]),
                    .avionics_K = static_cast<float>(s->thermal_now.rover.T_K[kAvionicsNode]),
                    .heater_W = static_cast<float>(s->thermal_now.rover.heater_power_W),
                    .ground_K = static_cast<float>(s->thermal_now.ground.surface_temperature_K)});
}

}  // namespace

std::string_view MissionEndName(MissionEnd end) {
  switch (end) {
    case MissionEnd::kNone: return "";
    case MissionEnd::kStopAfterDistance: return "stop_after_m";
    case MissionEnd::kTraverseComplete: return "traverse_complete";
  }
  return "";
}

MissionModel OpenMission(const MissionParams& params, const SimClock& clock, int64_t total_ticks,
                         MissionWorld* w, MissionState* s) {
  MissionModel m(params, clock);
  MissionParams& p = m.params;
  p.terrain_cache = ScenarioTerrainCache(p);
  if (!p.terrain_cache.empty()) {
    w->tiles = std::make_unique<terrain::TileCache>(p.terrain_cache, p.terrain_budget_bytes);
    w->terrain = std::make_unique<terrain::TerrainQuery>(w->tiles.get());
    if (!w->tiles->index().crs_wkt.empty()) {
      try {
        w->geo = std::make_unique<terrain::FrameGeography>(w->tiles->index().crs_wkt);
      } catch (const Error& e) {
        log::Warn("{}: {}; the Sun and the Earth are computed at the site for the whole run", p.terrain_cache.string(),
                  e.what());
      }
    }
  }
  if (!p.stops_file.empty()) PlanStops(*w->tiles, w->terrain.get(), &m);
  if (p.base_at_start) {
    p.base_x = p.traverse_params.start_x;
    p.base_y = p.traverse_params.start_y;
  }
  s->traverse = InitialTraverseState(p.traverse_params, w->terrain.get());
  if (p.power && !p.vehicle_file.empty()) m.power_vehicle = LoadVehicle(p.vehicle_file);
  if (p.multibody) OpenRover(&m, w, s->traverse);
  m.sky.site_lat_deg = p.site_lat_deg;
  m.sky.site_lon_deg = p.site_lon_deg;
  m.sky.site_height_m = p.site_height_m;
  m.sky.body_radius_m = p.body_radius_m;
  m.sky.antenna_height_m = p.rover_antenna_height_m;
  s->power.battery = InitialBatteryState(p.battery);
  s->power.soc = p.battery.initial_soc;
  if (p.thermal) {
    try {
      s->thermal = InitialMissionThermalState(p.thermal_params, p.site_lat_deg, p.site_lon_deg, clock.TaiNs(0));
    } catch (const Error& e) {
      throw Error(fmt::format("keys 'thermal.spinup_lunations', 'time.epoch_utc' and 'site.*': {}", e.what()));
    }
  }
  m.sky_period_ticks = std::max<int64_t>(1, clock.TicksIn(kSkyPeriodS));
  m.sample_period_ticks = std::max<int64_t>(1, clock.TicksIn(kSamplePeriodS));
  s->series.Reserve(static_cast<size_t>(total_ticks / m.sample_period_ticks + 2));
  return m;
}

void StepMission(const MissionModel& m, const MissionInput& in, MissionWorld* w, MissionState* s,
                 MissionOutput* out) {
  const MissionParams& p = m.params;
  const int64_t tick = in.tick;
  s->ticks_run = tick + 1;
  // sky: every sky period, where the rover is
  if ((p.power || p.comms) && tick % m.sky_period_ticks == 0) {
    StepSky(m.sky,
            {.tai_ns = m.clock.TaiNs(tick), .x = s->traverse.x, .y = s->traverse.y, .z = s->traverse.z,
             .geo = w->geo.get(), .terrain = w->terrain.get()},
            &s->sky);
  }

  // motion: a flat battery stops the rover; it waits (hotel load only) for sunlight
  TraverseOutput motion;
  const bool can_drive = !(p.power && s->power.battery.empty);
  if (w->rover) {
    StepMultibody(m, in.command, w, s, &motion);
  } else if (p.traverse && can_drive) {
    StepTraverse(p.traverse_params, m.clock.dt_s(), w->terrain.get(), &s->traverse, &motion);
  }

  if (p.power) StepPower(m, motion, tick, s);

  // the end: traverse.stop_after_m, traverse.end_when_complete
  if (s->end == MissionEnd::kNone) {
    if (p.stop_after_m > 0 && s->traverse.distance_m >= p.stop_after_m) {
      s->end = MissionEnd::kStopAfterDistance;
    } else if (p.end_when_complete && s->traverse.done) {
      s->end = MissionEnd::kTraverseComplete;
    }
  }
  // arrival at each science stop
  if (m.route) {
    while (s->stop_arrival_s.size() < m.route->stop_points.size() &&
           static_cast<size_t>(s->traverse.reached) > m.route->stop_points[s->stop_arrival_s.size()])
      s->stop_arrival_s.push_back(m.clock.ElapsedS(tick + 1));
  }
  if (tick % m.sample_period_ticks == 0) Sample(m, tick, motion, w, s);
  out->motion = motion;
}

}  // namespace selene::vehicle
