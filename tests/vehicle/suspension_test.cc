#include "selene/vehicle/suspension.h"

#include <gtest/gtest.h>

namespace selene::vehicle {
namespace {

// Preload, spring about the ride height, damper, and the bump stops only
// beyond the travel.
TEST(DoubleWishbone, SpringDamperAboutTheRideHeightWithStops) {
  DoubleWishboneParams p;
  p.preload_N = 800;
  p.stiffness_N_m = 18000;
  p.damping_N_s_m = 3000;
  p.travel_m = 0.4;
  p.stop_stiffness_N_m = 2e6;
  DoubleWishboneOutput out;
  StepDoubleWishbone(p, {0.1, -0.2, 0.05}, &out);
  EXPECT_DOUBLE_EQ(out.force_N, -800 - 18000 * 0.05 + 3000 * 0.2);
  StepDoubleWishbone(p, {0.45, 0, 0}, &out);
  EXPECT_NEAR(out.force_N, -800 - 18000 * 0.45 - 2e6 * 0.05, 1e-6);
  StepDoubleWishbone(p, {-0.45, 0, 0}, &out);
  EXPECT_NEAR(out.force_N, -800 + 18000 * 0.45 + 2e6 * 0.05, 1e-6);
}

// The differential: the same torque on both rockers, against the sum of
// their angles (the body pitched away from their mean), none when they are
// opposite; the stops and pivot friction on each link alone.
TEST(RockerBogie, DifferentialActsOnTheSumOfTheRockers) {
  RockerBogieParams p;
  p.differential_stiffness_N_m_rad = 9000;
  p.differential_damping_N_m_s_rad = 200;
  p.rocker_travel_rad = 0.5;
  p.bogie_travel_rad = 0.8;
  p.stop_stiffness_N_m_rad = 3000;
  p.pivot_damping_N_m_s_rad = 10;
  RockerBogieOutput out;
  RockerBogieInput in;
  in.rocker = {0.1, -0.1};  // opposite: the body at their mean
  StepRockerBogie(p, in, &out);
  EXPECT_DOUBLE_EQ(out.rocker_torque[0], 0.0);
  EXPECT_DOUBLE_EQ(out.rocker_torque[1], 0.0);
  in.rocker = {0.1, 0.02};
  in.rocker_rate = {0.5, 0.1};
  StepRockerBogie(p, in, &out);
  const double diff = -9000 * 0.12 - 200 * 0.6;
  EXPECT_DOUBLE_EQ(out.rocker_torque[0], diff - 10 * 0.5);
  EXPECT_DOUBLE_EQ(out.rocker_torque[1], diff - 10 * 0.1);
  in = {};
  in.bogie = {0.9, -0.1};
  in.bogie_rate = {0, 1};
  StepRockerBogie(p, in, &out);
  EXPECT_NEAR(out.bogie_torque[0], -3000 * 0.1, 1e-9);
  EXPECT_DOUBLE_EQ(out.bogie_torque[1], -10.0);
}

}  // namespace
}  // namespace selene::vehicle
