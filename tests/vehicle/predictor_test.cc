// The predictive display's predictor.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "selene/runtime/check.h"
#include "selene/vehicle/predictor.h"

namespace selene::vehicle {
namespace {

PredictorParams Params() {
  PredictorParams p;
  p.controller.wheel_x = {1.7, 1.7, 0, 0, -1.7, -1.7};
  p.controller.wheel_y = {1.4, -1.4, 1.4, -1.4, 1.4, -1.4};
  p.controller.max_accel = 0.5;
  p.controller.max_jerk = 2.0;
  return p;
}

// From rest, a 1 m/s command: the prediction follows the controller's
// acceleration and jerk limits (not a jump to 1 m/s) and reaches the
// distance a limited ramp covers.
TEST(Predictor, FollowsTheControllerLimits) {
  Predictor p(Params(), nullptr);
  p.OnCommand(0.0, 1.0, 0.0);
  p.OnTelemetry({0.0, 0, 0, 0, 0, 0, 0});
  std::vector<PredictedPose> path;
  const PredictedPose at = p.Predict(5.0, &path, 0.5);
  ASSERT_EQ(path.size(), 11u);
  EXPECT_GT(at.x, 3.0);   // 1 m/s reached after ~2 s of 0.5 m/s^2 ramps
  EXPECT_LT(at.x, 4.2);   // well short of 5 m
  EXPECT_NEAR(at.v, 1.0, 1e-6);
  EXPECT_NEAR(at.y, 0.0, 1e-12);
  for (size_t k = 1; k < path.size(); ++k) EXPECT_GE(path[k].x, path[k - 1].x);
}

// A turn: heading grows with the yaw rate; commands in flight take effect
// at their own times.
TEST(Predictor, AppliesCommandsInFlightAtTheirTimes) {
  Predictor p(Params(), nullptr);
  p.OnCommand(0.0, 0.5, 0.0);
  p.OnTelemetry({10.0, 5, 0, 0, 0, 0.5, 0});
  p.OnCommand(11.0, 0.5, 0.1);  // arrives in 1 s
  const PredictedPose before = p.Predict(11.0);
  EXPECT_NEAR(before.yaw, 0.0, 1e-9);
  EXPECT_NEAR(before.x, 5.5, 1e-6);
  const PredictedPose after = p.Predict(16.0);
  EXPECT_GT(after.yaw, 0.3);  // ~0.1 rad/s for ~5 s, after the yaw ramp
  EXPECT_LT(after.yaw, 0.5);
  EXPECT_GT(after.y, 0.2);
}

// Slip: a rover that makes 80 % of the commanded speed teaches the
// predictor a gain of 0.8, and the predictions shrink accordingly.
TEST(Predictor, LearnsTheRoversSlip) {
  Predictor p(Params(), nullptr);
  p.OnCommand(0.0, 1.0, 0.0);
  double x = 0;
  for (int k = 0; k <= 600; ++k) {
    const double t = 0.1 * k;
    const double v = 0.8 * std::min(1.0, t / 2.0);  // about the limited ramp, slipping 20 %
    p.OnTelemetry({t, x, 0, 0, 0, v, 0});
    x += v * 0.1;
  }
  EXPECT_NEAR(p.speed_gain(), 0.8, 0.03);
  const PredictedPose at = p.Predict(62.0);
  EXPECT_NEAR(at.x - x, 0.8 * 2.0, 0.1);
}

// The ground: on a 10 % grade the horizontal advance is the speed times
// cos(atan 0.1), and the height follows the ground.
TEST(Predictor, FollowsTheGround) {
  const double grade = 0.1;
  GroundFn ramp = [grade](double x, double, double* z, Eigen::Vector3d* n) {
    *z = grade * x;
    *n = Eigen::Vector3d(-grade, 0, 1).normalized();
    return true;
  };
  Predictor p(Params(), ramp);
  p.OnCommand(0.0, 1.0, 0.0);
  p.OnTelemetry({5.0, 0, 0, 0, 0, 1.0, 0});  // one sample: nothing to learn from
  const PredictedPose a = p.Predict(5.0), b = p.Predict(15.0);
  EXPECT_NEAR((b.x - a.x) / 10.0, 1.0 / std::sqrt(1 + grade * grade), 1e-3);
  EXPECT_NEAR(b.z, grade * b.x, 1e-9);
  EXPECT_NEAR(b.pitch, -std::atan(grade), 1e-9);  // nose up: negative pitch, as RoverState
}

TEST(Predictor, NeedsTelemetryAndOrderedCommands) {
  Predictor p(Params(), nullptr);
  EXPECT_THROW(p.Predict(1.0), Error);
  p.OnCommand(2.0, 1, 0);
  EXPECT_THROW(p.OnCommand(1.0, 1, 0), Error);
}

}  // namespace
}  // namespace selene::vehicle
