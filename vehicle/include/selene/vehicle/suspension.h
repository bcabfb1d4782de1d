// Suspension templates: what holds each wheel to the chassis, as joint
// forces and torques on the multibody's suspension joints (MultibodyRover
// builds the joints the template names; this is the code that drives them).
// Body frame: x forward, y left, z up.
//
// double_wishbone: each wheel on a planar four-bar with parallel links
//   (seed 000 section III), a prismatic joint along body z (+ the wheel up
//   towards the body) with a spring-damper about the commanded ride height
//   carrying a preload of its share of the chassis, and bump stops.
// rocker_bogie: on each side a rocker pivoted on the body about y carries
//   the front wheel at its front end and a bogie at its rear, pivoted about
//   y, carrying the middle and rear wheels; no springs. The two rockers are
//   joined through a differential (a bar pivoted on the body, linked to a
//   lever on each rocker) so that their angles to the body are opposite:
//   the body pitches by the mean of the two rockers (Lindemann and Voorhees,
//   "Mars Exploration Rover mobility assembly design, test and performance",
//   IEEE SMC 2005). The differential is held here by a stiff
//   spring-damper on the sum of the two rocker angles (a penalty
//   constraint), with stops on the rockers' and bogies' travel and viscous
//   friction in the pivots (it also keeps the light links, which no spring
//   separates from the stiff ground, from ringing at the step rate).
#pragma once

#include <array>

namespace selene::vehicle {

struct DoubleWishboneParams {
  double preload_N = 0;            // the chassis' weight share of the wheel at nominal ride height
  double stiffness_N_m = 0;        // at the wheel: spring rate times its mount fraction
  double damping_N_s_m = 0;
  double travel_m = 0;             // bump stops at +-travel of joint position
  double stop_stiffness_N_m = 2e6;
};

struct DoubleWishboneInput {
  double position_m = 0, rate_m_s = 0;  // the joint, + wheel up towards the body
  double target_m = 0;                  // the joint position of the commanded ride height
};

struct DoubleWishboneOutput {
  double force_N = 0;  // on the joint, + pushing the wheel up
};

void StepDoubleWishbone(const DoubleWishboneParams& p, const DoubleWishboneInput& in, DoubleWishboneOutput* out);

struct RockerBogieParams {
  double differential_stiffness_N_m_rad = 0;  // on the sum of the rocker angles
  double differential_damping_N_m_s_rad = 0;
  double rocker_travel_rad = 0, bogie_travel_rad = 0;  // stops at +- these joint angles
  double stop_stiffness_N_m_rad = 0;
  double pivot_damping_N_m_s_rad = 0;  // viscous friction in each rocker's and bogie's pivot
};

// Side 0 left, 1 right; joint angles relative to the body about body y
// (+ front end down).
struct RockerBogieInput {
  std::array<double, 2> rocker{}, rocker_rate{}, bogie{}, bogie_rate{};
};

struct RockerBogieOutput {
  std::array<double, 2> rocker_torque{}, bogie_torque{};  // N m on the joints
};

void StepRockerBogie(const RockerBogieParams& p, const RockerBogieInput& in, RockerBogieOutput* out);

}  // namespace selene::vehicle
