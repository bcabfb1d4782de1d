// The io module's part of a scenario. Keys (see `selene scenario schema`):
//   io.can.enabled, io.can.interface, io.can.rules_file, io.can.receive_buffer_kb
//   io.dds.enabled, io.dds.domain_id, io.dds.namespace, io.dds.config_file,
//   io.dds.cmd_topic, io.dds.watchdog_ms, io.dds.{odom,imu,joint_states,battery,link_status,clock}_rate_hz,
//   io.dds.ros_distro,
//   io.dds.record, io.dds.lockstep, io.dds.lockstep_timeout_s, io.dds.lockstep_connect_s, io.dds.max_linear_m_s, io.dds.max_angular_rad_s, io.telemetry_log_hz
// Paths are relative to the scenario file's folder.
#pragma once

#include <array>
#include <filesystem>
#include <string>

#include "selene/io/dds.h"
#include "selene/runtime/config.h"

namespace selene::io {

struct IoParams {
  bool can = false;
  std::string can_interface = "vcan0";
  std::filesystem::path can_rules_file;  // given, else with CAN on DefaultCanRulesFile(), else empty
  int can_receive_buffer_bytes = 2 << 20;  // SO_RCVBUF; 0: the system's default
  bool dds = false;
  DdsConfig dds_config;
  std::string cmd_topic = "cmd_vel";  // under the namespace, with ROS 2's rt/ prefix
  double watchdog_s = 0.25;
  // per telemetry topic, in TelemetryTopic order; 0: not published
  std::array<double, kTelemetryTopics> rates_hz{20, 50, 20, 1, 5};
  double clock_rate_hz = 100;  // /clock, simulated; 0: off
  bool record = false;  // OUT/dds.mcap
  bool lockstep = false;  // one TwistStamped per tick from a controller (docs/hil.md)
  double lockstep_timeout_s = 5;  // a tick's wait for its command
  double lockstep_connect_s = 30;  // the start's wait for the controller
  double telemetry_log_hz = 0;  // OUT/telemetry.csv; 0: none
  std::filesystem::path dds_rules_file;  // empty: no rule checks on DDS commands
  CommandLimits limits;
};

void AddIoSchema(Schema* schema);
IoParams IoParamsFromConfig(const Config& config);

}  // namespace selene::io
