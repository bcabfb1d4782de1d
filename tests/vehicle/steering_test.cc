#include "selene/vehicle/steering.h"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

namespace selene::vehicle {
namespace {

SteeringParams Lrv(SteeringKind kind) {
  SteeringParams p;
  p.kind = kind;
  p.wheels = 4;
  const double x = 0.5 * 2.29, y = 0.5 * 1.83;
  p.wheel_x = {x, x, -x, -x};
  p.wheel_y = {y, -y, y, -y};
  p.steered = {true, true, true, true};
  p.max_angle_rad = 0.6;
  return p;
}

// Double Ackermann: whatever the four commands, the wheels turn about one
// centre on the body y axis (each wheel's rolling direction perpendicular
// to the line from that centre), the rear mirroring the front; the turn is
// the mean curvature the commands ask for.
TEST(Steering, DoubleAckermannTurnsEveryWheelAboutOneCentre) {
  const SteeringParams p = Lrv(SteeringKind::kDoubleAckermann);
  const double radius = 4.0;  // m, the centre at (0, 4) to the left
  SteeringInput in;
  for (int k = 0; k < 4; ++k) in.command[k] = std::atan2(p.wheel_x[k], radius - p.wheel_y[k]);
  in.command[0] += 0.02;  // an inconsistent command: one mean curvature still
  SteeringOutput out;
  StepSteering(p, in, &out);
  double kappa = 0;
  for (int k = 0; k < 4; ++k) {
    const double t = std::tan(in.command[k]);
    kappa += t / (p.wheel_x[k] + p.wheel_y[k] * t) / 4;
  }
  for (int k = 0; k < 4; ++k) {
    // the rolling direction (cos, sin) is perpendicular to the wheel's line to (0, 1 / kappa)
    const double dx = p.wheel_x[k], dy = p.wheel_y[k] - 1 / kappa;
    EXPECT_NEAR(std::cos(out.target[k]) * dx + std::sin(out.target[k]) * dy, 0.0, 1e-12) << k;
  }
  EXPECT_NEAR(out.target[0], -out.target[2], 1e-12);  // mirrored
  EXPECT_GT(out.target[0], out.target[1]);            // the inner wheel turns more
  // the servo torques drive each joint towards its target
  for (int k = 0; k < 4; ++k) EXPECT_DOUBLE_EQ(out.torque[k], p.servo_stiffness_N_m_rad * out.target[k]);
}

TEST(Steering, CornerRevoluteFollowsEachCommandWithinTheLimit) {
  const SteeringParams p = Lrv(SteeringKind::kCornerRevolute);
  SteeringInput in;
  in.command = {0.1, -0.2, 1.0, -0.3};
  in.angle = {0.05, 0, 0, 0};
  in.rate = {0.1, 0, 0, 0};
  SteeringOutput out;
  StepSteering(p, in, &out);
  EXPECT_DOUBLE_EQ(out.target[0], 0.1);
  EXPECT_DOUBLE_EQ(out.target[2], 0.6);  // clamped
  EXPECT_DOUBLE_EQ(out.torque[0], p.servo_stiffness_N_m_rad * 0.05 - p.servo_damping_N_m_s_rad * 0.1);
}

TEST(Steering, SkidAndUnsteeredWheelsGetNoTorque) {
  SteeringParams p = Lrv(SteeringKind::kSkid);
  p.steered = {};
  SteeringInput in;
  in.command = {0.3, 0.3, 0.3, 0.3};
  SteeringOutput out;
  StepSteering(p, in, &out);
  for (int k = 0; k < 4; ++k) {
    EXPECT_EQ(out.target[k], 0.0);
    EXPECT_EQ(out.torque[k], 0.0);
  }
}

}  // namespace
}  // namespace selene::vehicle
