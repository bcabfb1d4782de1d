// The operator's command ramp (session/command_ramp.h): keys mashed at
// random go up the link within the console's own rules.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "selene/io/command_validation.h"
#include "session/command_ramp.h"
#include "support.h"

namespace selene::session {
namespace {

io::ValidationRules ConsoleRules() {
  return io::LoadValidationRules(selene_test::SourceDir() + "/hmi_bridge/config/console_rules.yaml");
}

TEST(CommandRamp, AKeyStepRampsWithoutOvershootWithinTheRules) {
  const io::ValidationRules rules = ConsoleRules();
  io::CommandValidator validator(rules);
  CommandRampState s;
  double t = 0, top = 0;
  int steps_to_full = -1;
  for (int k = 0; k < 40; ++k, t += 0.1) {
    const auto c = StepCommandRamp(rules, 0.1, {0.6, 0.3}, &s);
    validator.OnVelocityCommand(c.v, c.w, t, t, 1);
    top = std::max(top, c.v);
    if (steps_to_full < 0 && c.v == 0.6) steps_to_full = k + 1;
  }
  EXPECT_LE(top, 0.6);  // never past the target
  // 0.95 x 1 m/s^2 with the jerk ramps at each end: under a second
  EXPECT_GT(steps_to_full, 5);
  EXPECT_LE(steps_to_full, 10);
  EXPECT_DOUBLE_EQ(s.w, 0.3);
  // and back to a stop, exactly
  double low = 1;
  for (int k = 0; k < 40; ++k, t += 0.1) {
    const auto c = StepCommandRamp(rules, 0.1, {0.0, 0.0}, &s);
    validator.OnVelocityCommand(c.v, c.w, t, t, 1);
    low = std::min(low, c.v);
  }
  EXPECT_EQ(s.v, 0.0);
  EXPECT_GE(low, 0.0);
  EXPECT_EQ(validator.total(), 0u);
}

// Random key presses and releases, forward and back, turning, at the
// operator's 10 Hz with up to 10 ms of lateness: no command breaks a rule.
// Without the ramp the same keys break them.
TEST(CommandRamp, RandomDrivingBreaksNoRule) {
  const io::ValidationRules rules = ConsoleRules();
  io::CommandValidator shaped(rules), raw(rules);
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> key(0, 8);
  std::uniform_real_distribution<double> late(0, 0.01);
  CommandRampState s;
  vehicle::VelocityCommand target;
  double t = 0;
  for (int k = 0; k < 3000; ++k) {
    if (k % 7 == 0) target = {0.6 * (key(rng) % 3 - 1), 0.3 * (key(rng) % 3 - 1)};
    const double dt = 0.1 + late(rng);
    t += dt;
    const auto c = StepCommandRamp(rules, dt, target, &s);
    shaped.OnVelocityCommand(c.v, c.w, t, t, 1);
    raw.OnVelocityCommand(target.v, target.w, t, t, 1);
  }
  EXPECT_EQ(shaped.total(), 0u);
  EXPECT_GT(raw.total(), 100u);
}

}  // namespace
}  // namespace selene::session
