// The models a scenario configures beyond the loop itself, composed for
// `selene run`: a kinematic traverse over the terrain cache, the power
// assembly under the ephemeris' Sun, and line of sight to the base and to
// the Earth. One Step per tick from the sim thread; allocates only in the
// constructor.
#pragma once

#include <filesystem>
#include <functional>
#include <utility>
#include <memory>
#include <optional>
#include <vector>

#include <nlohmann/json.hpp>

#include "report/mission_report.h"

#include "selene/runtime/sim_time.h"
#include "selene/terrain/dem.h"
#include "selene/terrain/terrain_query.h"
#include "selene/terrain/tile_cache.h"
#include "selene/vehicle/mission_params.h"
#include "selene/vehicle/multibody_rover.h"
#include "selene/vehicle/navigator.h"
#include "selene/vehicle/route_planner.h"
#include "selene/vehicle/vehicle_description.h"
#include "selene/vehicle/velocity_controller.h"

namespace selene::session {

class Mission {
 public:
  // Throws selene::Error when the terrain cache cannot be opened (or a
  // synthetic one generated), the route cannot be planned or the start is
  // off the terrain.
  Mission(const vehicle::MissionParams& params, const SimClock& clock, int64_t total_ticks);

  bool active() const { return p_.traverse || p_.power || p_.comms || rover_ != nullptr; }
  // The multibody rover's state, or null without one.
  const vehicle::RoverState* rover_state() const { return rover_ ? &rover_->state() : nullptr; }
  double battery_soc() const { return soc_; }
  // The kinematic traverse's position (terrain frame, ground height).
  struct Pose {
    double x = 0, y = 0, z = 0;
  };
  Pose pose() const { return {traverse_.x, traverse_.y, traverse_.z}; }
  int64_t current_tick() const { return ticks_run_ - 1; }  // the tick being stepped
  // Advances the models one tick; with rover.command external, the
  // multibody rover drives at command (the tick's latched command) in every
  // substep of the tick.
  void Step(int64_t tick, const vehicle::VelocityCommand& command = {});
  // Why the run should end now (traverse.stop_after_m, traverse.end_when_complete),
  // or null while it goes on.
  const char* finished() const { return finished_; }
  // The terrain cache in use (a generated synthetic one included); empty: flat.
  const std::filesystem::path& terrain_cache() const { return p_.terrain_cache; }

  // report.json fields of the models that ran (absent otherwise).
  void AddReportFields(nlohmann::json* report) const;
  // The time series (series.csv: one row per simulated second), the planned
  // route (route.csv, a waypoints file) and the plots: energy.png and
  // soc.png (power), plan.png (the path over shaded relief), speed.png,
  // slope.png, slip.png (multibody), los.png (comms); a plot without data
  // is left out and listed with the reason. plots false: route.csv only.
  report::PlotList WriteSeriesAndPlots(const std::filesystem::path& dir, bool plots = true) const;

 private:
  void UpdateSky(int64_t tick);
  void PlanStops();
  void Sample(int64_t tick, const vehicle::TraverseOutput& motion);

  vehicle::MissionParams p_;
  SimClock clock_;
  std::unique_ptr<terrain::TileCache> tiles_;
  std::unique_ptr<terrain::TerrainQuery> terrain_;
  // the terrain frame's latitude and longitude: the sky is computed where the
  // rover is (null: at the site, for a terrain without a projected frame)
  std::unique_ptr<terrain::FrameGeography> geo_;
  vehicle::TraverseState traverse_;
  vehicle::BatteryState battery_;
  double soc_ = 0;
  double generated_Wh_ = 0, consumed_Wh_ = 0;
  // the motor-model power beside the LSOS consumer (power.vehicle_file)
  std::optional<vehicle::VehicleDescription> vehicle_;
  double motor_Wh_ = 0, wheel_work_Wh_ = 0, over_limit_s_ = 0;
  int64_t ticks_run_ = 0;
  // the multibody rover (rover.model multibody), stepped in substeps
  std::unique_ptr<terrain::SoilMap> soil_;  // outlives the rover's contacts
  std::unique_ptr<vehicle::MultibodyRover> rover_;
  vehicle::VelocityCommand external_;  // this tick's
  // hazards of the run: least tip-over margin, longest stall
  double nav_cmd_v_ = 0;  // the latest commanded speed
  double roll_tip_ = 0, pitch_tip_ = 0;  // static tip-over angles of the wheel layout, rad
  double tip_margin_min_deg_ = 1e9, stall_run_s_ = 0, stall_longest_s_ = 0;
  // the terrain's slope under the rover against the vehicle's limit: the
  // steepest (with its parts along and across the heading, and when), the
  // first time past the limit and the time spent past it
  double slope_limit_rad_ = 0, slope_max_rad_ = 0, slope_max_along_rad_ = 0, slope_max_across_rad_ = 0;
  double slope_max_at_s_ = 0, slope_over_s_ = 0;
  std::optional<double> slope_over_from_s_;
  void TrackSlope(const vehicle::RoverState& st, double t_s);
  double max_sinkage_m_ = 0, slip_sum_ = 0, body_contact_s_ = 0;
  int64_t slip_samples_ = 0;
  vehicle::NavigatorParams nav_params_;
  vehicle::NavigatorState nav_;
  vehicle::VelocityControllerParams ctl_params_;
  vehicle::VelocityControllerState ctl_;
  int substeps_ = 1;
  void StepMultibody(vehicle::TraverseOutput* motion);
  std::optional<double> empty_at_s_;
  // sky, refreshed every kSkyPeriod ticks
  std::array<double, 3> sun_enu_{0, 0, -1}, earth_enu_{0, 0, -1};
  double sun_distance_km_ = 0, sun_visible_ = 0;
  bool earth_visible_ = false;
  int64_t sky_period_ticks_ = 1, sample_period_ticks_ = 1;
  int64_t sky_samples_ = 0, sun_visible_samples_ = 0, earth_visible_samples_ = 0;
  int64_t los_samples_ = 0, los_visible_samples_ = 0;
  // time series at one sample per simulated second (reserved up front)
  std::vector<double> t_h_, consumed_series_, soc_series_;
  std::vector<float> x_series_, y_series_, z_series_, dist_series_, speed_series_, slope_series_, slip_series_;
  std::vector<int8_t> los_series_;  // 1 visible, 0 blocked, -1 not computed
  bool los_now_ = false;
  double slip_now_ = 0;
  // traverse.stops_file: the stops and the planned route
  std::vector<vehicle::ScienceStop> stops_;
  std::optional<vehicle::PlannedRoute> route_;
  std::vector<double> stop_arrival_s_;  // simulated time of arrival at stops 1..n-1
  // kinematic rover: the terrain's slope under it, sampled
  double path_slope_max_deg_ = 0, path_over_limit_s_ = 0;
  const char* finished_ = nullptr;
};

}  // namespace selene::session
