// The multibody rover's hazards over a run, tick by tick: the least margin
// to tipping over (static tip-over angles of the wheel layout against roll
// and pitch), the longest stall (commanded to move, moving at under a fifth
// of it), the terrain's slope under the chassis against the vehicle's limit
// (the steepest, its grade along and across the heading, when; the first
// time past the limit and the time spent past it), wheel sinkage and slip,
// and the time the body touched the ground. Angles in rad unless _deg;
// times in simulated seconds; the terrain frame (x east, y north, z up).
#pragma once

#include <cstdint>
#include <optional>

#include <Eigen/Core>

#include "selene/vehicle/multibody_rover.h"
#include "selene/vehicle/vehicle_description.h"

namespace selene::vehicle {

struct HazardParams {
  double roll_tip_rad = 0, pitch_tip_rad = 0;  // static tip-over angles
  double slope_limit_rad = 0;                  // the vehicle's slope limit
  double stall_fraction = 0.2;                 // a stall: speed under this fraction of the command
  double stall_min_command_m_s = 0.05;         // commands below it do not stall
};

// The tip-over angles from the track, the wheelbase and the height of the
// centre of mass; the vehicle's slope limit.
HazardParams HazardParamsFor(const VehicleDescription& v);

struct HazardInput {
  const RoverState* rover = nullptr;  // after the tick's substeps; not null
  double commanded_speed_m_s = 0;     // |v| of the tick's command
  double dt_s = 0;                    // the tick
  double t_s = 0;                     // simulated time at the end of the tick
  // the ground's unit normal under the chassis centre; empty off the terrain
  // or over a hole (the slope is then not judged)
  std::optional<Eigen::Vector3d> ground_normal;
};

struct HazardState {
  double tip_margin_min_deg = 1e9;
  double stall_run_s = 0, stall_longest_s = 0;
  double slope_max_rad = 0, slope_max_along_rad = 0, slope_max_across_rad = 0, slope_max_at_s = 0;
  double slope_over_s = 0;
  std::optional<double> slope_over_from_s;
  double body_contact_s = 0;
  double sinkage_max_m = 0;
  double slip_sum = 0;  // |slip| summed over wheels and ticks
  int64_t slip_samples = 0;  // ticks
  double slip_now = 0;  // this tick's mean |slip| over the six wheels
};

void StepHazards(const HazardParams& p, const HazardInput& in, HazardState* s);

}  // namespace selene::vehicle
