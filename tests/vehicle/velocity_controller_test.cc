#include "selene/vehicle/velocity_controller.h"

#include <cmath>

#include <gtest/gtest.h>

#include "selene/runtime/check.h"

namespace selene::vehicle {
namespace {

// Six wheels: front, middle and rear pairs, 1.6 m apart, track 2.0 m.
VelocityControllerParams Rover() {
  VelocityControllerParams p;
  p.wheel_x = {1.6, 1.6, 0.0, 0.0, -1.6, -1.6};
  p.wheel_y = {1.0, -1.0, 1.0, -1.0, 1.0, -1.0};
  p.wheel_radius = 0.4;
  p.max_steer_rate = 1.0;
  return p;
}

VelocityControllerOutput Settle(const VelocityControllerParams& p, VelocityCommand cmd, VelocityControllerState* s) {
  VelocityControllerOutput out;
  for (int k = 0; k < 20000; ++k) StepVelocityController(p, cmd, 1e-3, s, &out);
  return out;
}

// The body motion the six wheel velocities imply, by least squares over the
// rigid-body field (vx - w y, vy + w x): it must be the command, exactly,
// if no wheel fights another.
void ImpliedMotion(const VelocityControllerParams& p, const VelocityControllerOutput& o, double* vx, double* vy,
                   double* w) {
  // normal equations of the 3-parameter fit
  double a[3][3] = {}, b[3] = {};
  for (int k = 0; k < 6; ++k) {
    const double sx = o.wheel_speed[k] * p.wheel_radius * std::cos(o.steer[k]);
    const double sy = o.wheel_speed[k] * p.wheel_radius * std::sin(o.steer[k]);
    const double rows[2][3] = {{1, 0, -p.wheel_y[k]}, {0, 1, p.wheel_x[k]}};
    const double rhs[2] = {sx, sy};
    for (int r = 0; r < 2; ++r)
      for (int i = 0; i < 3; ++i) {
        b[i] += rows[r][i] * rhs[r];
        for (int j = 0; j < 3; ++j) a[i][j] += rows[r][i] * rows[r][j];
      }
  }
  // solve 3x3 by Cramer's rule
  const auto det = [](const double m[3][3]) {
    return m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
           m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
  };
  const double d = det(a);
  double x[3];
  for (int c = 0; c < 3; ++c) {
    double m[3][3];
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) m[i][j] = j == c ? b[i] : a[i][j];
    x[c] = det(m) / d;
  }
  *vx = x[0];
  *vy = x[1];
  *w = x[2];
}

TEST(VelocityController, StraightAheadAndReverse) {
  const VelocityControllerParams p = Rover();
  ValidateVelocityControllerParams(p);
  VelocityControllerState s;
  VelocityControllerOutput o = Settle(p, {1.0, 0.0}, &s);
  for (int k = 0; k < 6; ++k) {
    EXPECT_NEAR(o.steer[k], 0.0, 1e-12);
    EXPECT_NEAR(o.wheel_speed[k], 1.0 / 0.4, 1e-9);
  }
  o = Settle(p, {-0.5, 0.0}, &s);
  for (int k = 0; k < 6; ++k) {
    EXPECT_NEAR(o.steer[k], 0.0, 1e-9);  // no half-turn of the wheels to reverse
    EXPECT_NEAR(o.wheel_speed[k], -0.5 / 0.4, 1e-9);
  }
}

// An arc about one ICR at y = v / w: every wheel rolls perpendicular to
// its radius from the ICR, at w times that radius.
TEST(VelocityController, ArcAboutOneCentreWithoutWheelFighting) {
  const VelocityControllerParams p = Rover();
  VelocityControllerState s;
  const VelocityControllerOutput o = Settle(p, {1.0, 0.2}, &s);
  const double icr_y = 1.0 / 0.2;
  for (int k = 0; k < 6; ++k) {
    const double rx = p.wheel_x[k], ry = p.wheel_y[k] - icr_y;  // ICR -> wheel
    const double dir_x = std::cos(o.steer[k]), dir_y = std::sin(o.steer[k]);
    EXPECT_NEAR(dir_x * rx + dir_y * ry, 0.0, 1e-9) << k;
    EXPECT_NEAR(std::abs(o.wheel_speed[k]) * p.wheel_radius, 0.2 * std::hypot(rx, ry), 1e-9) << k;
  }
  double vx, vy, w;
  ImpliedMotion(p, o, &vx, &vy, &w);
  EXPECT_NEAR(vx, 1.0, 1e-9);
  EXPECT_NEAR(vy, 0.0, 1e-9);
  EXPECT_NEAR(w, 0.2, 1e-9);
  // the turn radius of the chassis reference point
  EXPECT_NEAR(vx / w, 5.0, 1e-6);
}

TEST(VelocityController, PointTurnAboutTheOrigin) {
  const VelocityControllerParams p = Rover();
  VelocityControllerState s;
  const VelocityControllerOutput o = Settle(p, {0.0, 0.3}, &s);
  double vx, vy, w;
  ImpliedMotion(p, o, &vx, &vy, &w);
  EXPECT_NEAR(vx, 0.0, 1e-9);
  EXPECT_NEAR(vy, 0.0, 1e-9);
  EXPECT_NEAR(w, 0.3, 1e-9);
  // middle wheels roll straight, at w * half track
  EXPECT_NEAR(std::abs(o.steer[2]), 0.0, 1e-9);
  EXPECT_NEAR(std::abs(o.wheel_speed[2]) * p.wheel_radius, 0.3 * 1.0, 1e-9);
  // corner wheels tangent to the circle through them
  EXPECT_NEAR(std::abs(o.wheel_speed[0]) * p.wheel_radius, 0.3 * std::hypot(1.6, 1.0), 1e-9);
  for (int k = 0; k < 6; ++k) EXPECT_LE(std::abs(o.steer[k]), p.max_steer + 1e-12);
}

TEST(VelocityController, SteerRateAccelerationAndJerkLimits) {
  const VelocityControllerParams p = Rover();
  VelocityControllerState s;
  VelocityControllerOutput o;
  std::array<double, 6> prev{};
  double prev_v = 0, prev_a = 0;
  const double dt = 1e-3;
  for (int k = 0; k < 5000; ++k) {
    StepVelocityController(p, {2.0, 0.4}, dt, &s, &o);
    for (int i = 0; i < 6; ++i) {
      EXPECT_LE(std::abs(o.steer[i] - prev[i]), p.max_steer_rate * dt + 1e-12);
      prev[i] = o.steer[i];
    }
    const double a = (o.v - prev_v) / dt;
    EXPECT_LE(std::abs(a), p.max_accel + 1e-9);
    EXPECT_LE(std::abs(a - prev_a), p.max_jerk * dt + 1e-9);
    prev_v = o.v;
    prev_a = a;
  }
  // the fastest wheel at the top speed, not beyond
  double fastest = 0;
  for (int i = 0; i < 6; ++i) fastest = std::max(fastest, std::abs(o.wheel_speed[i]) * p.wheel_radius);
  EXPECT_LE(fastest, p.max_speed + 1e-9);
}

TEST(VelocityController, NonFiniteCommandsStop) {
  const VelocityControllerParams p = Rover();
  VelocityControllerState s;
  const VelocityControllerOutput o = Settle(p, {std::nan(""), INFINITY}, &s);
  for (int k = 0; k < 6; ++k) EXPECT_EQ(o.wheel_speed[k], 0.0);
}

TEST(VelocityController, BadParams) {
  VelocityControllerParams p = Rover();
  p.wheel_x[1] = p.wheel_x[0];
  p.wheel_y[1] = p.wheel_y[0];
  EXPECT_THROW(ValidateVelocityControllerParams(p), Error);
}

// Skid steering: no wheel steers; each rolls at the forward part of its
// contact point's velocity, v - w y (the rest is scrub), so a point turn
// drives the sides in opposite directions.
TEST(VelocityController, UnsteeredWheelsRollStraightAtTheirForwardSpeed) {
  VelocityControllerParams p = Rover();
  for (int k = 0; k < 6; ++k) p.unsteered[k] = true;
  p.max_steer = 0;
  ValidateVelocityControllerParams(p);
  VelocityControllerState s;
  const VelocityControllerOutput o = Settle(p, {0.4, 0.2}, &s);
  for (int k = 0; k < 6; ++k) {
    EXPECT_EQ(o.steer[k], 0.0) << k;
    EXPECT_NEAR(o.wheel_speed[k] * p.wheel_radius, 0.4 - 0.2 * p.wheel_y[k], 1e-9) << k;
  }
  VelocityControllerState t;
  const VelocityControllerOutput turn = Settle(p, {0, 0.2}, &t);
  EXPECT_LT(turn.wheel_speed[0] * turn.wheel_speed[1], 0.0);  // left and right opposite
}

// A linkage-steered vehicle makes no point turns: the yaw rate is held to
// |v| times its tightest curvature, and at rest it does not turn at all.
TEST(VelocityController, MaxCurvatureHoldsTheTurn) {
  VelocityControllerParams p = Rover();
  p.max_curvature = 0.25;  // 4 m
  VelocityControllerState s;
  const VelocityControllerOutput o = Settle(p, {0.8, 0.5}, &s);
  EXPECT_NEAR(o.w, 0.2, 1e-6);
  VelocityControllerState t;
  const VelocityControllerOutput still = Settle(p, {0.0, 0.5}, &t);
  EXPECT_NEAR(still.w, 0.0, 1e-9);
  for (int k = 0; k < 6; ++k) EXPECT_NEAR(still.wheel_speed[k], 0.0, 1e-9) << k;
}

}  // namespace
}  // namespace selene::vehicle
