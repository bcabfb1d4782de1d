// The predictive display's predictor.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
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

// The jerk-limited ramp ("S-curve") from rest to V under acceleration
// limit A and jerk limit J, with V >= A^2 / J so the acceleration reaches
// A: jerk J for tj = A / J, constant A, jerk -J for tj, done at
// T = V / A + A / J. Speed and distance at t (closed forms; the profile is
// point-symmetric about T / 2, so x(T) = V T / 2).
struct Ramp {
  double v, x;
};
Ramp SCurve(double V, double A, double J, double t) {
  const double tj = A / J, T = V / A + tj;
  if (t <= tj) return {J * t * t / 2, J * t * t * t / 6};
  if (t <= T - tj) {
    const double v1 = A * tj / 2, x1 = J * tj * tj * tj / 6, u = t - tj;
    return {v1 + A * u, x1 + v1 * u + A * u * u / 2};
  }
  if (t <= T) {
    const double u = T - t;
    return {V - J * u * u / 2, V * T / 2 - V * u + J * u * u * u / 6};
  }
  return {V, V * T / 2 + V * (t - T)};
}

// From rest, a 1 m/s command: the prediction follows the controller's
// acceleration (0.5 m/s^2) and jerk limits along the analytic S-curve. At
// the vehicle's 2 m/s^3, 1 m/s after T = 1 / 0.5 + 0.5 / 2 = 2.25 s and
// 3.875 m at 5 s; at a soft 0.5 m/s^3, T = 3 s and 3.5 m. Without the jerk
// limit the ramp ends at 2 s, 4.0 m at 5 s, and 0.0625 m/s (0.25 m/s)
// faster a jerk phase in; without the acceleration limit (2 m/s^3 only)
// 4.29 m: each many times the tolerances below. The discrete controller
// sets each step's rate before moving by it, and the predictor advances by
// the end-of-step speed: speed leads the closed form by half a 20 ms step,
// distance by a whole one (1 m/s x 20 ms = 2 cm at 5 s), so each is read
// off the curve that much later.
TEST(Predictor, FollowsTheControllerLimits) {
  for (const double jerk : {2.0, 0.5}) {
    PredictorParams params = Params();
    params.controller.max_jerk = jerk;
    const double A = params.controller.max_accel, h = params.step_s;
    Predictor p(params, nullptr);
    p.OnCommand(0.0, 1.0, 0.0);
    p.OnTelemetry({0.0, 0, 0, 0, 0, 0, 0});
    std::vector<PredictedPose> path;
    const PredictedPose at = p.Predict(5.0, &path, 0.05);
    ASSERT_EQ(path.size(), 101u);
    double worst_v = 0, worst_x = 0;
    for (const PredictedPose& q : path) {
      if (q.t_s == 0) continue;  // the telemetry itself
      worst_v = std::max(worst_v, std::abs(q.v - SCurve(1.0, A, jerk, q.t_s + h / 2).v));
      worst_x = std::max(worst_x, std::abs(q.x - SCurve(1.0, A, jerk, q.t_s + h).x));
    }
    std::printf("jerk %.1f m/s^3: speed within %.4f m/s, distance within %.4f m of the S-curve; at 5 s %.4f m "
                "(S-curve %.4f m, a step later %.4f m)\n",
                jerk, worst_v, worst_x, at.x, SCurve(1.0, A, jerk, 5.0).x, SCurve(1.0, A, jerk, 5.0 + h).x);
    EXPECT_NEAR(SCurve(1.0, A, jerk, 5.0).x, jerk == 2.0 ? 3.875 : 3.5, 1e-12);  // the figures above
    EXPECT_LT(worst_v, 0.01) << "jerk " << jerk;   // measured 0.0050
    EXPECT_LT(worst_x, 0.01) << "jerk " << jerk;   // measured 0.0006 (2 m/s^3), 0.0030 (0.5 m/s^3)
    EXPECT_NEAR(at.v, 1.0, 1e-6);
    EXPECT_NEAR(at.y, 0.0, 1e-12);
    for (size_t k = 1; k < path.size(); ++k) EXPECT_GE(path[k].x, path[k - 1].x);
  }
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
  // with the vehicle's centre of mass height, z is the centre of mass's (as
  // the telemetry's): cg_height along the ground's normal above it
  PredictorParams pc = Params();
  pc.cg_height_m = 1.2;
  Predictor c(pc, ramp);
  c.OnCommand(0.0, 1.0, 0.0);
  c.OnTelemetry({5.0, 0, 0, 1.2, 0, 1.0, 0});
  const PredictedPose d = c.Predict(15.0);
  EXPECT_NEAR(d.z, grade * d.x + 1.2 / std::sqrt(1 + grade * grade), 1e-9);
}

TEST(Predictor, NeedsTelemetryAndOrderedCommands) {
  Predictor p(Params(), nullptr);
  EXPECT_THROW(p.Predict(1.0), Error);
  p.OnCommand(2.0, 1, 0);
  EXPECT_THROW(p.OnCommand(1.0, 1, 0), Error);
}

}  // namespace
}  // namespace selene::vehicle
