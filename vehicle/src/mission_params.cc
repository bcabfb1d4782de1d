#include "selene/vehicle/mission_params.h"

#include "selene/runtime/check.h"
#include "selene/terrain/synthetic_cache.h"
#include "selene/vehicle/soil_contact.h"

namespace selene::vehicle {

void AddMissionSchema(Schema* s) {
  s->AddDouble("site.lat_deg", 0.0, -90, 90, "deg", "latitude of the local frame's origin on the Moon");
  s->AddDouble("site.lon_deg", 0.0, -360, 360, "deg", "east longitude of the local frame's origin");
  s->AddDouble("site.height_m", 0.0, -20000, 20000, "m", "height of the site above the 1737.4 km sphere");
  s->AddDouble("site.body_radius_m", 1737400, 0, 1e8, "m",
               "the body's sphere: the local frame of a synthetic terrain, and the curvature that line-of-sight and "
               "horizon rays see (Moon 1737400, Earth 6371000; 0: a flat world)");
  s->AddPath("terrain.cache", PathKind::kInputDirectory, "terrain cache directory (selene terrain import); empty: flat ground");
  s->AddDouble("terrain.budget_mb", 256, 1, 65536, "MB", "tile cache memory budget");
  // A synthetic terrain described by its parameters (terrain/synthetic.h),
  // generated once into a cache keyed by them: a scenario runs from a clean
  // clone with no terrain files.
  s->AddBool("terrain.synthetic.enabled", false,
             "generate a synthetic terrain from terrain.synthetic.* (instead of terrain.cache) when it is not cached");
  s->AddPath("terrain.synthetic.cache_root", PathKind::kOutput, "folder of generated terrain caches; empty: $SELENE_CACHE_DIR, else $XDG_CACHE_HOME/selene, else "
               "~/.cache/selene (each in terrain/synth-<hash>)");
  s->AddInt("terrain.synthetic.seed", 1, 0, INT64_MAX, "", "seed of the terrain's random streams (not the run's seed)");
  s->AddInt("terrain.synthetic.size", 1024, 16, 8192, "posts", "posts per side (square grid centred on the site)");
  s->AddDouble("terrain.synthetic.spacing_m", 0.5, 0.01, 10000, "m", "post spacing");
  s->AddDouble("terrain.synthetic.hurst", 0.8, 0.01, 0.99, "", "fBm Hurst exponent H (fractal dimension 3 - H)");
  s->AddDouble("terrain.synthetic.fbm_rms_m", 1.0, 0, 10000, "m", "RMS height of the fBm base");
  s->AddDouble("terrain.synthetic.crater_density_c", 0.03, 0, 1e6, "1/m^2", "craters >= 1 m per m^2 (N = c D^-b)");
  s->AddDouble("terrain.synthetic.crater_b", 1.8, 0.01, 4, "", "crater size-frequency exponent b");
  s->AddDouble("terrain.synthetic.crater_min_diameter_m", 2, 0.01, 11000, "m", "smallest crater drawn");
  s->AddDouble("terrain.synthetic.crater_max_diameter_m", 100, 0.02, 11000, "m", "largest crater drawn");
  s->AddBool("terrain.synthetic.rocks", true, "place Surveyor 3 rock populations");
  s->AddDouble("terrain.synthetic.rock_density_scale", 1.0, 0, 100, "", "times the Surveyor 3 rock counts");
  s->AddDouble("terrain.synthetic.rock_max_height_m", 2.0, 0.51, 10, "m", "tallest rock");
  s->AddBool("terrain.synthetic.lava_flow", false, "a lava-flow edge: a plateau on one side of a straight line");
  s->AddDouble("terrain.synthetic.lava_flow_height_m", 15, 10, 20, "m", "plateau height above the plain");
  s->AddDouble("terrain.synthetic.lava_flow_edge_slope_deg", 35, 0.1, 80, "deg", "steepest slope of the edge");
  s->AddDouble("terrain.synthetic.lava_flow_azimuth_deg", 90, -360, 360, "deg",
               "direction of the plateau from the edge line, from +x (east) counter-clockwise");
  s->AddDouble("terrain.synthetic.lava_flow_x_fraction", 0.5, 0, 1, "", "the edge line passes through this x fraction");
  s->AddDouble("terrain.synthetic.lava_flow_y_fraction", 0.5, 0, 1, "", "and this y fraction of the grid");
  s->AddPath("traverse.waypoints_file", PathKind::kInputFile, "CSV of x_m,y_m[,dwell_s] navigation points; empty: no traverse");
  s->AddDouble("traverse.speed_m_s", 1.0, 0.01, 20, "m/s", "driving speed between points");
  s->AddDouble("traverse.capture_radius_m", 3.0, 0.1, 1000, "m", "a point counts as reached within this radius");
  s->AddDouble("traverse.start_x_m", 0.0, -1e7, 1e7, "m", "start position, terrain frame");
  s->AddDouble("traverse.start_y_m", 0.0, -1e7, 1e7, "m", "start position, terrain frame");
  s->AddDouble("traverse.stop_after_m", 0.0, 0, 1e9, "m",
               "end the run once the rover has driven this far (0: off; e.g. the first 10 km of a long traverse)");
  s->AddBool("traverse.end_when_complete", false,
             "end the run when the last navigation point is reached and its dwell is over");
  s->AddPath("traverse.stops_file", PathKind::kInputFile, "CSV of lat_deg,lon_deg,dwell_s[,name] science stops; the navigation points between them are planned "
               "over the terrain's slope (traverse.plan.*); the start is the first stop. Excludes waypoints_file");
  s->AddDouble("traverse.plan.max_slope_deg", 20, 1, 60, "deg", "the planner avoids cells steeper than this");
  s->AddDouble("traverse.plan.cell_m", 0, 0, 1e5, "m",
               "planning grid cell (0: the post spacing of the pyramid level nearest 1024 posts a side)");
  s->AddDouble("traverse.plan.slope_weight", 1.0, 0, 100, "",
               "cost of a step: its length times 1 + weight * (slope / max_slope)^2");
  s->AddEnum("rover.model", "kinematic", {"kinematic", "multibody"},
             "kinematic: a point that drives the legs; multibody: the Bullet rover of rover.vehicle_file, "
             "driven by the navigator and the velocity-mode controller");
  s->AddEnum("rover.command", "navigator", {"navigator", "external"},
             "navigator: drive the traverse's points; external: velocity commands from io (io.dds.* or io.can.*), "
             "stopping when none come");
  s->AddPath("rover.command_file", PathKind::kInputFile, "timed velocity commands (CSV t_s,linear_m_s,yaw_rate_rad_s, as `selene replay` reads) for rover.command "
               "external, e.g. a recorded joystick trace");
  s->AddPath("rover.vehicle_file", PathKind::kInputFile, "vehicle file for rover.model multibody (vehicle/models/*.yaml)");
  s->AddDouble("rover.gravity_m_s2", 1.625, 0.01, 30, "m/s^2", "gravity for the multibody rover");
  s->AddEnum("rover.contact", "soil", {"soil", "rigid"},
             "soil: the wheel-soil terramechanics model on soil.*; rigid: a stiff penalty contact on rigid ground");
  s->AddPath("soil.classes_file", PathKind::kInputFile, "soil class table (JSON); empty: the reference sets shipped with Selene "
               "(terrain_cache/soils/reference_sets.json)");
  s->AddString("soil.class", "lunar_classic", "the soil class everywhere, unless soil.map_file maps classes");
  s->AddPath("soil.map_file", PathKind::kInputFile, "raster of soil class ids in the terrain frame (any GDAL format); empty: none");
  s->AddBool("soil.perturb", false,
             "draw every soil parameter once from its class's spread, seeded by the run's seed (Monte Carlo runs)");
  s->AddBool("soil.bulldozing", false,
             "Bekker's bulldozing resistance of the soil pushed ahead of a sunk wheel (vehicle/include/selene/vehicle/soil_contact.h)");
  s->AddDouble("soil.slip_sinkage_n1", 0, 0, 2, "",
               "slip sinkage (Ding et al. 2011): the sinkage exponent is n + n1 |slip|; 0: off");
  s->AddBool("soil.multipass", false,
             "multi-pass: every wheel leaves its rut in a deformation layer and reads the ruts ahead of it (Wong's "
             "repetitive loading), so a rear wheel in a front wheel's rut meets compacted soil");
  s->AddDouble("soil.multipass_cell_m", 0.05, 0.01, 1, "m", "cell size of the deformation layer");
  s->AddDouble("soil.multipass_budget_mb", 16, 1, 4096, "MB",
               "memory for the ruts; the least recently pressed ground past it is virgin again");
  s->AddBool("power.enabled", false, "run the power assembly (panel, battery, consumer)");
  s->AddDouble("power.panel.max_power_w", 2000, 0, 1e6, "W", "panel output at 1 AU, normal incidence");
  s->AddDouble("power.panel.incidence_exponent", 1.0, 0.1, 10, "", "k in cos(incidence)^k (1: cosine law)");
  s->AddBool("power.panel.sun_tracking", false, "two-axis sun-tracking gimbal (else a horizontal panel)");
  s->AddDouble("power.battery.capacity_kWh", 20, 0.001, 1e5, "kWh", "battery capacity");
  s->AddDouble("power.battery.max_level", 1.0, 0.01, 1.0, "", "fraction of capacity never charged beyond");
  s->AddDouble("power.battery.charge_efficiency", 0.95, 0.01, 1.0, "", "fraction of charging power stored");
  s->AddDouble("power.battery.discharge_efficiency", 0.95, 0.01, 1.0, "", "fraction of drawn energy delivered");
  s->AddDouble("power.battery.initial_soc", 1.0, 0.0, 1.0, "", "state of charge at the start");
  s->AddDouble("power.consumer.mass_kg", 3000, 1, 1e6, "kg", "vehicle mass (LER: about 3000 kg)");
  s->AddDouble("power.consumer.gravity_m_s2", 1.625, 0.01, 30, "m/s^2", "surface gravity (Moon 1.625, Earth 9.81)");
  // The default is the wheel-soil model's: the LER on flat lunar_classic at
  // 1 m/s needs 0.19 of its weight (`selene bench soil`, rolling_resistance).
  s->AddDouble("power.consumer.rolling_resistance_fraction", 0.19, 0, 0.99, "",
               "rolling resistance as a fraction of weight (default: the soil model's LER on lunar soil at 1 m/s)");
  s->AddDouble("power.consumer.hotel_load_w", 300, 0, 1e6, "W", "standing-still power (hotel load)");
  s->AddPath("power.vehicle_file", PathKind::kInputFile, "vehicle file (vehicle/models/*.yaml) whose drive motors give the motor-model power beside the "
               "LSOS consumer; empty: none");
  // thermal: the regolith under the rover and the rover's four nodes (mission_thermal.h)
  const RoverThermalParams th = DefaultRoverThermalParams();
  const ThermalNodeParams& bat = th.nodes[kBatteryNode];
  const ThermalNodeParams& av = th.nodes[kAvionicsNode];
  s->AddBool("thermal.enabled", false,
             "run the thermal model (needs power.enabled: the heaters draw from the battery): the regolith's "
             "temperature under the rover and the battery, avionics, radiator and structure nodes");
  s->AddDouble("thermal.battery.heater_w", bat.heater_power_W, 0, 1e5, "W", "the battery's thermostatic heater");
  s->AddDouble("thermal.battery.heater_on_below_K", bat.heater_on_below_K, 1, 1000, "K", "battery heater on below");
  s->AddDouble("thermal.battery.heater_off_above_K", bat.heater_off_above_K, 1, 1000, "K", "battery heater off above");
  s->AddDouble("thermal.battery.min_K", bat.min_K, 0, 1000, "K",
               "battery's minimum operating temperature (a hazard below it)");
  s->AddDouble("thermal.battery.max_K", bat.max_K, 0, 1000, "K",
               "battery's maximum operating temperature (a hazard above it)");
  s->AddDouble("thermal.battery.initial_K", bat.initial_K, 1, 1000, "K", "battery temperature at the start");
  s->AddDouble("thermal.battery.link_W_K", th.conductance_W_K[kBatteryNode][kStructureNode], 0, 1e4, "W/K",
               "conductance from the battery box to the structure (its insulation and mounts)");
  s->AddDouble("thermal.avionics.dissipation_w", av.dissipation_W, 0, 1e5, "W",
               "heat the avionics dissipate (part of power.consumer.hotel_load_w)");
  s->AddDouble("thermal.avionics.heater_w", av.heater_power_W, 0, 1e5, "W", "the avionics' thermostatic heater");
  s->AddDouble("thermal.avionics.min_K", av.min_K, 0, 1000, "K", "avionics' minimum operating temperature");
  s->AddDouble("thermal.avionics.max_K", av.max_K, 0, 1000, "K",
               "avionics' maximum operating temperature (a hazard above it)");
  s->AddDouble("thermal.radiator.area_m2", th.nodes[kRadiatorNode].faces[0].area_m2, 0, 5, "m^2",
               "zenith radiator the avionics reject heat through (taken from the body's 6 m^2 top)");
  s->AddInt("thermal.spinup_lunations", RegolithSpinUp{}.lunations, 1, 1000, "",
            "synodic months the regolith column runs before the start (its steady periodic state)");
  s->AddBool("comms.enabled", false, "line of sight from the rover antenna to the base antenna");
  s->AddDouble("comms.base_x_m", 0, -1e7, 1e7, "m", "base (habitat) position, terrain frame");
  s->AddDouble("comms.base_y_m", 0, -1e7, 1e7, "m", "base (habitat) position, terrain frame");
  s->AddBool("comms.base_at_start", false, "put the base at the traverse's start (instead of comms.base_x_m, base_y_m)");
  s->AddDouble("comms.base_antenna_height_m", 10, 0, 1000, "m", "base antenna above the ground");
  s->AddDouble("comms.rover_antenna_height_m", 2, 0, 100, "m", "rover antenna above the ground");
  s->AddDouble("comms.clearance_m", 0, 0, 100, "m", "terrain must stay this far below the line");
  s->AddDouble("comms.link.frequency_hz", 2.4e9, 1e6, 1e12, "Hz",
               "carrier of the links between assets (free-space loss 20 log10(4 pi d f / c))");
  s->AddDouble("comms.link.tx_power_dbm", 30, -50, 80, "dBm", "transmitter power of every asset's radio");
  s->AddDouble("comms.link.antenna_gain_dbi", 6, -20, 60, "dBi", "antenna gain at each end of a hop");
  s->AddDouble("comms.link.system_loss_db", 3, 0, 100, "dB", "cable, pointing and polarisation losses of a hop");
  s->AddDouble("comms.link.rx_sensitivity_dbm", -95, -200, 0, "dBm", "the weakest signal a receiver decodes");
}

MissionParams MissionParamsFromConfig(const Config& c) {
  MissionParams m;
  // resolved and checked by the loader (relative to the scenario file)
  const auto path = [&](const char* key) { return c.GetPath(key); };
  m.site_lat_deg = c.GetDouble("site.lat_deg");
  m.site_lon_deg = c.GetDouble("site.lon_deg");
  m.site_height_m = c.GetDouble("site.height_m");
  m.body_radius_m = c.GetDouble("site.body_radius_m");
  m.terrain_cache = path("terrain.cache");
  m.terrain_budget_bytes = static_cast<int64_t>(c.GetDouble("terrain.budget_mb") * (1 << 20));
  m.synthetic = c.GetBool("terrain.synthetic.enabled");
  if (m.synthetic) {
    SELENE_THROW_UNLESS(m.terrain_cache.empty(), "{}: keys 'terrain.cache' and 'terrain.synthetic.enabled' exclude "
                        "each other", c.source());
    terrain::SyntheticParams& sp = m.synthetic_params;
    sp.seed = static_cast<uint64_t>(c.GetInt("terrain.synthetic.seed"));
    sp.size = static_cast<int>(c.GetInt("terrain.synthetic.size"));
    sp.spacing_m = c.GetDouble("terrain.synthetic.spacing_m");
    sp.hurst = c.GetDouble("terrain.synthetic.hurst");
    sp.fbm_rms_m = c.GetDouble("terrain.synthetic.fbm_rms_m");
    sp.crater_density_c = c.GetDouble("terrain.synthetic.crater_density_c");
    sp.crater_b = c.GetDouble("terrain.synthetic.crater_b");
    sp.crater_min_diameter_m = c.GetDouble("terrain.synthetic.crater_min_diameter_m");
    sp.crater_max_diameter_m = c.GetDouble("terrain.synthetic.crater_max_diameter_m");
    sp.rocks = c.GetBool("terrain.synthetic.rocks");
    sp.rock_density_scale = c.GetDouble("terrain.synthetic.rock_density_scale");
    sp.rock_max_height_m = c.GetDouble("terrain.synthetic.rock_max_height_m");
    sp.lava_flow = c.GetBool("terrain.synthetic.lava_flow");
    sp.lava_flow_height_m = c.GetDouble("terrain.synthetic.lava_flow_height_m");
    sp.lava_flow_edge_slope_deg = c.GetDouble("terrain.synthetic.lava_flow_edge_slope_deg");
    sp.lava_flow_azimuth_deg = c.GetDouble("terrain.synthetic.lava_flow_azimuth_deg");
    sp.lava_flow_x_fraction = c.GetDouble("terrain.synthetic.lava_flow_x_fraction");
    sp.lava_flow_y_fraction = c.GetDouble("terrain.synthetic.lava_flow_y_fraction");
    try {
      terrain::ValidateSyntheticParams(sp);
    } catch (const Error& e) {
      throw Error(fmt::format("{}: keys 'terrain.synthetic.*': {}", c.source(), e.what()));
    }
    SELENE_THROW_UNLESS(m.body_radius_m > 0, "{}: key 'site.body_radius_m' must be > 0 for a synthetic terrain's frame",
                        c.source());
    m.synthetic_cache_root = path("terrain.synthetic.cache_root");
  }
  const std::filesystem::path wp = path("traverse.waypoints_file");
  m.stops_file = path("traverse.stops_file");
  SELENE_THROW_UNLESS(wp.empty() || m.stops_file.empty(),
                      "{}: keys 'traverse.waypoints_file' and 'traverse.stops_file' exclude each other", c.source());
  SELENE_THROW_UNLESS(m.stops_file.empty() || m.synthetic || !m.terrain_cache.empty(),
                      "{}: key 'traverse.stops_file' plans over a terrain: give terrain.cache or terrain.synthetic.*",
                      c.source());
  m.plan_max_slope_deg = c.GetDouble("traverse.plan.max_slope_deg");
  m.plan_cell_m = c.GetDouble("traverse.plan.cell_m");
  m.plan_slope_weight = c.GetDouble("traverse.plan.slope_weight");
  m.stop_after_m = c.GetDouble("traverse.stop_after_m");
  m.end_when_complete = c.GetBool("traverse.end_when_complete");
  m.traverse = !wp.empty() || !m.stops_file.empty();
  auto& t = m.traverse_params;
  if (!wp.empty()) {
    try {
      t.waypoints = LoadWaypoints(wp);
    } catch (const Error& e) {
      throw Error(fmt::format("key 'traverse.waypoints_file' ({}): {}", c.Origin("traverse.waypoints_file"), e.what()));
    }
  }
  t.speed_m_s = c.GetDouble("traverse.speed_m_s");
  t.capture_radius_m = c.GetDouble("traverse.capture_radius_m");
  t.start_x = c.GetDouble("traverse.start_x_m");
  t.start_y = c.GetDouble("traverse.start_y_m");
  ValidateTraverseParams(t);
  m.multibody = c.GetString("rover.model") == "multibody";
  m.rover_vehicle_file = path("rover.vehicle_file");
  m.rover_gravity_m_s2 = c.GetDouble("rover.gravity_m_s2");
  SELENE_THROW_UNLESS(!m.multibody || !m.rover_vehicle_file.empty(),
                      "{}: key 'rover.model' is multibody but 'rover.vehicle_file' names no vehicle file", c.source());
  m.external_command = c.GetString("rover.command") == "external";
  m.command_file = path("rover.command_file");
  SELENE_THROW_UNLESS(m.command_file.empty() || m.external_command,
                      "{}: key 'rover.command_file' needs rover.command: external", c.source());
  SELENE_THROW_UNLESS(!m.external_command || m.multibody,
                      "{}: key 'rover.command' is external, which needs rover.model multibody", c.source());
  // (a scenario's `assets` list gives each rover its own drive)
  const bool assets = c.schema().FindList("assets") != nullptr && !c.GetList("assets").empty();
  SELENE_THROW_UNLESS(!m.multibody || m.traverse || m.external_command || assets,
                      "{}: key 'rover.model' is multibody but 'traverse.waypoints_file' gives it nowhere to drive (or set "
                      "rover.command: external)",
                      c.source());
  m.soil_contact = c.GetString("rover.contact") == "soil";
  if (m.multibody && m.soil_contact) {
    std::filesystem::path table = path("soil.classes_file");
    if (table.empty()) table = ReferenceSoilSets();
    try {
      m.soil_classes = terrain::LoadSoilClasses(table);
    } catch (const Error& e) {
      throw Error(fmt::format("key 'soil.classes_file' ({}): {}", c.Origin("soil.classes_file"), e.what()));
    }
    m.soil_class = c.GetString("soil.class");
    m.soil_map_file = path("soil.map_file");
    if (m.soil_map_file.empty()) {
      try {
        terrain::FindSoilClass(m.soil_classes, m.soil_class);
      } catch (const Error& e) {
        throw Error(fmt::format("key 'soil.class' ({}): {}", c.Origin("soil.class"), e.what()));
      }
    }
    m.soil_perturb = c.GetBool("soil.perturb");
    m.soil_seed = static_cast<uint64_t>(c.GetInt("seed"));
    m.soil_bulldozing = c.GetBool("soil.bulldozing");
    m.soil_slip_sinkage_n1 = c.GetDouble("soil.slip_sinkage_n1");
    m.soil_multipass = c.GetBool("soil.multipass");
    m.soil_multipass_cell_m = c.GetDouble("soil.multipass_cell_m");
    m.soil_multipass_budget_mb = c.GetDouble("soil.multipass_budget_mb");
  }
  m.power = c.GetBool("power.enabled");
  m.panel.max_power_w = c.GetDouble("power.panel.max_power_w");
  m.panel.incidence_exponent = c.GetDouble("power.panel.incidence_exponent");
  m.panel.sun_tracking = c.GetBool("power.panel.sun_tracking");
  m.battery.capacity_kWh = c.GetDouble("power.battery.capacity_kWh");
  m.battery.max_level = c.GetDouble("power.battery.max_level");
  m.battery.charge_efficiency = c.GetDouble("power.battery.charge_efficiency");
  m.battery.discharge_efficiency = c.GetDouble("power.battery.discharge_efficiency");
  m.battery.initial_soc = c.GetDouble("power.battery.initial_soc");
  m.consumer.mass_kg = c.GetDouble("power.consumer.mass_kg");
  m.consumer.gravity_m_s2 = c.GetDouble("power.consumer.gravity_m_s2");
  m.consumer.rolling_resistance_fraction = c.GetDouble("power.consumer.rolling_resistance_fraction");
  m.consumer.hotel_load_w = c.GetDouble("power.consumer.hotel_load_w");
  try {
    ValidateSolarPanelParams(m.panel);
    ValidateBatteryParams(m.battery);
    ValidateConsumerParams(m.consumer);
  } catch (const Error& e) {
    throw Error(fmt::format("{}: {}", c.source(), e.what()));
  }
  m.vehicle_file = path("power.vehicle_file");
  m.thermal = c.GetBool("thermal.enabled");
  if (m.thermal) {
    SELENE_THROW_UNLESS(m.power, "{}: key 'thermal.enabled' ({}) needs power.enabled: the heaters draw from the battery",
                        c.source(), c.Origin("thermal.enabled"));
    RoverThermalParams& th = m.thermal_params.rover;
    ThermalNodeParams& bat = th.nodes[kBatteryNode];
    ThermalNodeParams& av = th.nodes[kAvionicsNode];
    bat.heater_power_W = c.GetDouble("thermal.battery.heater_w");
    bat.heater_on_below_K = c.GetDouble("thermal.battery.heater_on_below_K");
    bat.heater_off_above_K = c.GetDouble("thermal.battery.heater_off_above_K");
    bat.min_K = c.GetDouble("thermal.battery.min_K");
    bat.max_K = c.GetDouble("thermal.battery.max_K");
    bat.initial_K = c.GetDouble("thermal.battery.initial_K");
    th.conductance_W_K[kBatteryNode][kStructureNode] = c.GetDouble("thermal.battery.link_W_K");
    av.dissipation_W = c.GetDouble("thermal.avionics.dissipation_w");
    av.heater_power_W = c.GetDouble("thermal.avionics.heater_w");
    av.min_K = c.GetDouble("thermal.avionics.min_K");
    av.max_K = c.GetDouble("thermal.avionics.max_K");
    const double area = c.GetDouble("thermal.radiator.area_m2");
    th.nodes[kRadiatorNode].faces[0].area_m2 = area;
    th.nodes[kStructureNode].faces[4].area_m2 = 6.0 - area;  // the body's top, less the radiator
    m.thermal_params.spin.lunations = static_cast<int>(c.GetInt("thermal.spinup_lunations"));
    try {
      ValidateRoverThermalParams(th);
    } catch (const Error& e) {
      throw Error(fmt::format("{}: thermal.*: {}", c.source(), e.what()));
    }
  }
  m.comms = c.GetBool("comms.enabled");
  m.base_x = c.GetDouble("comms.base_x_m");
  m.base_y = c.GetDouble("comms.base_y_m");
  m.base_at_start = c.GetBool("comms.base_at_start");
  m.base_antenna_height_m = c.GetDouble("comms.base_antenna_height_m");
  m.rover_antenna_height_m = c.GetDouble("comms.rover_antenna_height_m");
  m.comms_clearance_m = c.GetDouble("comms.clearance_m");
  m.link.frequency_hz = c.GetDouble("comms.link.frequency_hz");
  m.link.tx_power_dbm = c.GetDouble("comms.link.tx_power_dbm");
  m.link.antenna_gain_dbi = c.GetDouble("comms.link.antenna_gain_dbi");
  m.link.system_loss_db = c.GetDouble("comms.link.system_loss_db");
  m.link.rx_sensitivity_dbm = c.GetDouble("comms.link.rx_sensitivity_dbm");
  return m;
}

std::filesystem::path ScenarioTerrainCache(const MissionParams& m) {
  if (!m.synthetic) return m.terrain_cache;
  return terrain::EnsureSyntheticCache(m.synthetic_params, {m.site_lat_deg, m.site_lon_deg, m.body_radius_m},
                                       m.synthetic_cache_root);
}

}  // namespace selene::vehicle
