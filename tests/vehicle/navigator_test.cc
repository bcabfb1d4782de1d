#include "selene/vehicle/navigator.h"

#include <cmath>

#include <gtest/gtest.h>

#include "selene/runtime/check.h"

namespace selene::vehicle {
namespace {

// A unicycle follows the navigator's commands: every point is reached
// within the capture radius, and each science stop lasts its dwell.
TEST(Navigator, FollowsAPathReachingEveryPointWithin3m) {
  NavigatorParams p;
  p.points = {{50, 0, 0}, {50, 40, 120}, {-20, 60, 0}, {-30, -30, 60}, {0, 0, 0}};
  ValidateNavigatorParams(p);
  NavigatorState s;
  Pose2 pose{0, 0, 1.0};  // starts pointing away from the first point
  const double dt = 0.05;
  double time = 0, stopped_at_2 = 0;
  std::vector<double> closest(p.points.size(), 1e9);
  while (!s.done && time < 3600) {
    NavigatorOutput o;
    const size_t before = s.next;
    StepNavigator(p, pose, dt, &s, &o);
    if (before < p.points.size())
      closest[before] = std::min(closest[before], std::hypot(p.points[before].x - pose.x, p.points[before].y - pose.y));
    if (s.dwelling && before == 1) stopped_at_2 += dt;
    pose.x += o.v * std::cos(pose.heading) * dt;
    pose.y += o.v * std::sin(pose.heading) * dt;
    pose.heading += o.w * dt;
    time += dt;
  }
  ASSERT_TRUE(s.done);
  EXPECT_EQ(s.reached, 5);
  for (size_t k = 0; k < p.points.size(); ++k) EXPECT_LE(closest[k], 3.0) << "point " << k;
  EXPECT_NEAR(stopped_at_2, 120.0, 2 * dt);
}

TEST(Navigator, TurnsInPlaceWhenPointingAway) {
  NavigatorParams p;
  p.points = {{-10, 0, 0}};
  NavigatorState s;
  NavigatorOutput o;
  StepNavigator(p, {0, 0, 0}, 0.1, &s, &o);
  EXPECT_EQ(o.v, 0.0);
  EXPECT_NEAR(std::abs(o.w), p.max_yaw_rate, 1e-12);
}

TEST(Navigator, BadParams) {
  NavigatorParams p;
  p.capture_radius = 0;
  EXPECT_THROW(ValidateNavigatorParams(p), Error);
  p.capture_radius = 3;
  p.points = {{0, 0, -5}};
  EXPECT_THROW(ValidateNavigatorParams(p), Error);
}

}  // namespace
}  // namespace selene::vehicle
