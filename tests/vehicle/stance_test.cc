// Where the rover stands, from its six wheels (stance.h): the plane fit, the
// tyre's envelope over an obstacle, and the fallbacks.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "selene/vehicle/stance.h"

namespace selene::vehicle {
namespace {

// the LER's layout: 3 m wheelbase, 2 m track, 0.5 m wheels
StanceGeometry LerWheels() {
  StanceGeometry g;
  const double xs[3] = {1.5, 0.0, -1.5};
  for (int k = 0; k < 6; ++k) {
    g.wheel_x[k] = xs[k / 2];
    g.wheel_y[k] = k % 2 == 0 ? 1.0 : -1.0;
  }
  g.wheel_radius_m = 0.5;
  return g;
}

// flat ground with a box of height h over |x - cx| <= a, |y - cy| <= a
GroundFn Box(double cx, double cy, double a, double h) {
  return [=](double x, double y, double* z, Eigen::Vector3d* n) {
    *z = std::abs(x - cx) <= a && std::abs(y - cy) <= a ? h : 0.0;
    *n = Eigen::Vector3d::UnitZ();
    return true;
  };
}

TEST(Stance, OnAPlaneItIsThePlane) {
  const double grade = 10 * std::numbers::pi / 180;
  for (const double yaw : {0.0, 0.5 * std::numbers::pi, 2.0}) {
    const Stance s = StanceOnGround(InclinedPlane(grade), LerWheels(), 4.0, -3.0, yaw);
    EXPECT_EQ(s.wheels_on_ground, 6);
    EXPECT_TRUE(s.on_ground);
    EXPECT_NEAR(s.z, 4.0 * std::tan(grade), 1e-9);
    EXPECT_NEAR(s.normal.dot(Eigen::Vector3d(-std::sin(grade), 0, std::cos(grade))), 1.0, 1e-12);
    // heading uphill (+x): nose up, pitch < 0 (RoverState: + nose down); across it: roll
    const double along = std::atan(std::tan(grade) * std::cos(yaw));
    const double across = std::atan(std::tan(grade) * std::sin(yaw) * std::cos(along));
    EXPECT_NEAR(s.pitch, -along, 1e-9) << yaw;
    EXPECT_NEAR(std::abs(s.roll), std::abs(across), 2e-3) << yaw;
  }
}

// A 0.3 m block under the front-left wheel: the chassis tilts by what the
// six-contact plane says (a small angle), where the ground's normal at one
// point under the block's edge would say anything; the block lifts the
// front-left contact by its height.
TEST(Stance, ABumpUnderOneWheelTiltsTheChassisALittle) {
  const Stance s = StanceOnGround(Box(1.5, 1.0, 0.2, 0.3), LerWheels(), 0, 0, 0);
  ASSERT_EQ(s.wheels_on_ground, 6);
  // least squares over the six contacts (0.3 at one corner): roll and pitch
  // of the fitted plane, left up (roll > 0) and nose up (pitch < 0)
  EXPECT_NEAR(s.z, 0.05, 1e-9);                               // mean of the contacts
  EXPECT_NEAR(std::tan(s.roll), 0.3 / 6, 1e-9);  // regression across y = +-1: 0.05 per m
  EXPECT_GT(s.roll, 0.0);
  EXPECT_LT(s.pitch, 0.0);
  EXPECT_LT(std::abs(s.pitch), 0.3 / 3.0);
  EXPECT_LT(std::abs(s.roll), 0.3 / 2.0);
}

// The tyre rides over what is under its circle: a 0.2 m step 0.19 m ahead
// of the front wheels' centres (inside their radius) lifts their contacts,
// though the ground right below the centres is flat.
TEST(Stance, TheTyreEnvelopeRidesOverAStepAhead) {
  const StanceGeometry one = LerWheels();
  // the step covers x >= 1.69: the front tyres' samples at +0.4 r and +0.8 r
  const GroundFn step = [](double x, double, double* z, Eigen::Vector3d* n) {
    *z = x >= 1.69 ? 0.2 : 0.0;
    *n = Eigen::Vector3d::UnitZ();
    return true;
  };
  const Stance s = StanceOnGround(step, one, 0, 0, 0);
  // front wheels (x = 1.5) see the step at d = 0.2 (sample 0.4 r) and 0.4
  // (0.8 r): lift = 0.2 + sqrt(0.25 - 0.04) - 0.5 = 0.158 from the nearer
  const double lift = 0.2 + std::sqrt(0.25 - 0.04) - 0.5;
  // plane through front (lift), middle and rear (0): z at the centre is
  // the mean, slope along x is the regression on (1.5, 0, -1.5)
  EXPECT_NEAR(s.z, lift / 3, 1e-9);
  EXPECT_NEAR(-std::tan(s.pitch), lift / 3.0, 1e-9);
  // with point wheels the step is not seen at all
  StanceGeometry points = LerWheels();
  points.wheel_radius_m = 0;
  EXPECT_NEAR(StanceOnGround(step, points, 0, 0, 0).z, 0.0, 1e-12);
}

TEST(Stance, FallsBackToThePointAndThenToFlat) {
  // wheels over no data except the centre: the ground's own normal there
  const GroundFn island = [](double x, double y, double* z, Eigen::Vector3d* n) {
    if (std::hypot(x, y) > 0.1) return false;
    *z = 2.0;
    *n = Eigen::Vector3d(0, std::sin(0.1), std::cos(0.1));
    return true;
  };
  const Stance s = StanceOnGround(island, LerWheels(), 0, 0, 0);
  EXPECT_EQ(s.wheels_on_ground, 0);
  EXPECT_TRUE(s.on_ground);
  EXPECT_DOUBLE_EQ(s.z, 2.0);
  EXPECT_NEAR(s.roll, std::atan(-std::sin(0.1) / std::cos(0.1)), 1e-12);
  // a zero geometry (all wheels at the centre) is the point normal too
  const Stance p = StanceOnGround(InclinedPlane(0.2), StanceGeometry{}, 3, 0, 0);
  EXPECT_NEAR(p.z, 3 * std::tan(0.2), 1e-12);
  EXPECT_NEAR(p.pitch, -0.2, 1e-12);
  // no ground at all
  const Stance none = StanceOnGround(GroundFn{}, LerWheels(), 0, 0, 0);
  EXPECT_FALSE(none.on_ground);
  EXPECT_EQ(none.z, 0.0);
  EXPECT_EQ(none.pitch, 0.0);
}

}  // namespace
}  // namespace selene::vehicle
