#include "selene/vehicle/hazards.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace selene::vehicle {

HazardParams HazardParamsFor(const VehicleDescription& v) {
  HazardParams p;
  p.roll_tip_rad = std::atan2(0.5 * v.track_m, v.cg_height_m);
  p.pitch_tip_rad = std::atan2(0.5 * v.wheelbase_m, v.cg_height_m);
  p.slope_limit_rad = v.max_slope_rad;
  return p;
}

void StepHazards(const HazardParams& p, const HazardInput& in, HazardState* s) {
  const RoverState& st = *in.rover;
  if (st.body_contact_force > 0) s->body_contact_s += in.dt_s;
  const double margin = std::min(p.roll_tip_rad - std::abs(st.roll), p.pitch_tip_rad - std::abs(st.pitch));
  s->tip_margin_min_deg = std::min(s->tip_margin_min_deg, margin * 180 / std::numbers::pi);
  // a stall: commanded to move, moving at under a fifth of it
  const double speed = st.velocity.head<2>().norm();
  if (in.commanded_speed_m_s > p.stall_min_command_m_s && speed < p.stall_fraction * in.commanded_speed_m_s) {
    s->stall_run_s += in.dt_s;
    s->stall_longest_s = std::max(s->stall_longest_s, s->stall_run_s);
  } else {
    s->stall_run_s = 0;
  }
  // the slope splits into the grade along the heading (up ahead: positive)
  // and across it (left side up: positive)
  if (in.ground_normal) {
    const Eigen::Vector3d& n = *in.ground_normal;
    const double slope = std::acos(std::clamp(n.z(), -1.0, 1.0));
    if (slope > s->slope_max_rad) {
      const double c = std::cos(st.yaw), sn = std::sin(st.yaw);
      s->slope_max_rad = slope;
      s->slope_max_along_rad = std::atan2(-(n.x() * c + n.y() * sn), n.z());
      s->slope_max_across_rad = std::atan2(-(-n.x() * sn + n.y() * c), n.z());
      s->slope_max_at_s = in.t_s;
    }
    if (slope > p.slope_limit_rad) {
      s->slope_over_s += in.dt_s;
      if (!s->slope_over_from_s) s->slope_over_from_s = in.t_s;
    }
  }
  s->slip_now = 0;
  for (int w = 0; w < st.wheels; ++w) {
    s->sinkage_max_m = std::max(s->sinkage_max_m, st.sinkage[w]);
    s->slip_sum += std::abs(st.slip[w]);
    s->slip_now += std::abs(st.slip[w]) / static_cast<double>(st.wheels);
  }
  ++s->slip_samples;
}

}  // namespace selene::vehicle
