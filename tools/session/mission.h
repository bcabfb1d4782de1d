// The mission of `selene run`, wired for the session: the vehicle's mission
// step (selene/vehicle/mission_step.h: the traverse or the multibody rover,
// power, sky, hazards, line of sight and the 1 Hz series) held with its
// model, world and state, and what the run reports of it (report.json's
// fields, the series, the route and the plots). One Step per tick from the
// sim thread; allocates only in the constructor.
#pragma once

#include <filesystem>

#include <nlohmann/json.hpp>

#include "report/mission_report.h"

#include "selene/runtime/sim_time.h"
#include "selene/vehicle/mission_params.h"
#include "selene/vehicle/mission_step.h"
#include "selene/vehicle/multibody_rover.h"
#include "selene/vehicle/velocity_controller.h"

namespace selene::session {

class Mission {
 public:
  // Throws selene::Error when the terrain cache cannot be opened (or a
  // synthetic one generated), the route cannot be planned or the start is
  // off the terrain.
  Mission(const vehicle::MissionParams& params, const SimClock& clock, int64_t total_ticks);

  bool active() const {
    const vehicle::MissionParams& p = model_.params;
    return p.traverse || p.power || p.comms || world_.rover != nullptr;
  }
  // The multibody rover's state, or null without one.
  const vehicle::RoverState* rover_state() const { return world_.rover ? &world_.rover->state() : nullptr; }
  double battery_soc() const { return state_.power.soc; }
  // The rover's ground point (terrain frame).
  const vehicle::TraverseState& traverse() const { return state_.traverse; }
  // Advances the models one tick; with rover.command external, the
  // multibody rover drives at command (the tick's latched command) in every
  // substep of the tick.
  void Step(int64_t tick, const vehicle::VelocityCommand& command = {});
  // Why the run should end now (traverse.stop_after_m,
  // traverse.end_when_complete), or kNone while it goes on.
  vehicle::MissionEnd finished() const { return state_.end; }
  // The terrain cache in use (a generated synthetic one included); empty: flat.
  const std::filesystem::path& terrain_cache() const { return model_.params.terrain_cache; }
  // The terrain's heights (null: flat ground), for the sim thread only.
  terrain::TerrainQuery* terrain_query() const { return world_.terrain.get(); }
  // The terrain's tiles (null: flat ground).
  const terrain::TileCache* tile_cache() const { return world_.tiles.get(); }
  // The multibody rover (null without one), for the sim thread only.
  vehicle::MultibodyRover* rover() { return world_.rover.get(); }
  // The step's pieces, read-only.
  const vehicle::MissionModel& model() const { return model_; }
  const vehicle::MissionState& state() const { return state_; }

  // report.json fields of the models that ran (absent otherwise).
  void AddReportFields(nlohmann::json* report) const;
  // The time series (series.csv: one row per simulated second), the planned
  // route (route.csv, a waypoints file) and the plots: energy.png and
  // soc.png (power), plan.png (the path over shaded relief), speed.png,
  // slope.png, slip.png (multibody), los.png (comms); a plot without data
  // is left out and listed with the reason. plots false: route.csv only.
  report::PlotList WriteSeriesAndPlots(const std::filesystem::path& dir, bool plots = true) const;

 private:
  // declared before model_, which OpenMission builds while it writes them
  vehicle::MissionWorld world_;
  vehicle::MissionState state_;
  vehicle::MissionModel model_;
};

}  // namespace selene::session
