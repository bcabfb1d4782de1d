// The operator's command shaped before it goes up the link (selene drive):
// the keyboard's or the stick's target (a step from 0 to 0.6 m/s when a key
// goes down) ramps toward it within a margin of the console's own command
// rules (hmi_bridge/config/console_rules.yaml: acceleration, jerk, yaw
// acceleration), so that ordinary driving breaks none of them; the rules
// still judge every command that arrives, and every external controller.
#pragma once

#include "selene/io/command_validation.h"
#include "selene/vehicle/velocity_controller.h"

namespace selene::session {

struct CommandRampState {
  double v = 0, a = 0, w = 0;  // the last command sent and its acceleration
};

// One step of dt seconds toward target: the linear acceleration stays within
// margin x max_accel and changes by at most margin x max_jerk x dt per step,
// and never overshoots the target (it starts easing off in time); the yaw
// rate changes by at most margin x max_yaw_accel x dt. A limit of 0 (no
// rule) leaves that quantity free. Returns the command to send.
vehicle::VelocityCommand StepCommandRamp(const io::ValidationRules& rules, double dt,
                                         const vehicle::VelocityCommand& target, CommandRampState* state,
                                         double margin = 0.95);

}  // namespace selene::session
