#include "selene/vehicle/suspension.h"

namespace selene::vehicle {
namespace {
// the restoring force or torque of a stop at +-travel, zero inside
double StopReaction(double q, double travel, double stiffness) {
  if (q > travel) return -stiffness * (q - travel);
  if (q < -travel) return -stiffness * (q + travel);
  return 0;
}
}  // namespace

void StepDoubleWishbone(const DoubleWishboneParams& p, const DoubleWishboneInput& in, DoubleWishboneOutput* out) {
  // preload, spring about the ride height, damper, bump stops
  double f = -p.preload_N - p.stiffness_N_m * (in.position_m - in.target_m) - p.damping_N_s_m * in.rate_m_s;
  if (in.position_m > p.travel_m) f -= p.stop_stiffness_N_m * (in.position_m - p.travel_m);
  if (in.position_m < -p.travel_m) f -= p.stop_stiffness_N_m * (in.position_m + p.travel_m);
  out->force_N = f;
}

void StepRockerBogie(const RockerBogieParams& p, const RockerBogieInput& in, RockerBogieOutput* out) {
  // the differential: a generalised force along the gradient (1, 1) of the
  // constraint q_left + q_right = 0, the same torque on both rockers
  const double diff = -p.differential_stiffness_N_m_rad * (in.rocker[0] + in.rocker[1]) -
                      p.differential_damping_N_m_s_rad * (in.rocker_rate[0] + in.rocker_rate[1]);
  for (int s = 0; s < 2; ++s) {
    out->rocker_torque[s] = diff + StopReaction(in.rocker[s], p.rocker_travel_rad, p.stop_stiffness_N_m_rad) -
                            p.pivot_damping_N_m_s_rad * in.rocker_rate[s];
    out->bogie_torque[s] = StopReaction(in.bogie[s], p.bogie_travel_rad, p.stop_stiffness_N_m_rad) -
                           p.pivot_damping_N_m_s_rad * in.bogie_rate[s];
  }
}

}  // namespace selene::vehicle
