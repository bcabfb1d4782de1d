#include "selene/io/io_params.h"

#include "selene/io/command_validation.h"
#include "selene/runtime/check.h"

namespace selene::io {

void AddIoSchema(Schema* s) {
  s->AddBool("io.can.enabled", false, "SocketCAN command input and telemetry (io/can/selene.dbc)");
  s->AddString("io.can.interface", "vcan0", "CAN interface");
  s->AddPath("io.can.rules_file", PathKind::kInputFile, "command validation rules (YAML); empty: io/can/rules.yaml");
  s->AddInt("io.can.receive_buffer_kb", 2048, 0, 1 << 20, "KiB",
            "socket receive buffer (SO_RCVBUF, which the kernel doubles; past net.core.rmem_max only with "
            "CAP_NET_ADMIN); a queued frame takes ~768 bytes of it (Linux 6.1), so 2 MiB holds ~0.6 s of a "
            "saturated 1 Mbit/s bus; 0: the system default");
  s->AddBool("io.dds.enabled", false, "DDS command input and telemetry (Cyclone DDS, ROS 2 names and types)");
  s->AddInt("io.dds.domain_id", 0, 0, 230, "", "DDS domain (ROS_DOMAIN_ID)");
  s->AddString("io.dds.namespace", "", "ROS 2 namespace of the topics, e.g. rover1; empty: none");
  s->AddPath("io.dds.config_file", PathKind::kInputFile, "Cyclone DDS XML configuration; empty: io/config/cyclonedds-loopback.xml (loopback only)");
  s->AddString("io.dds.cmd_topic", "cmd_vel",
               "command topic (rt/<namespace>/<topic>): geometry_msgs/Twist, or TwistStamped with io.dds.lockstep");
  s->AddDouble("io.dds.watchdog_ms", 250, 1, 60000, "ms", "no valid command for this long brings a controlled stop");
  s->AddDouble("io.dds.odom_rate_hz", 20, 0, 1000, "Hz", "nav_msgs/Odometry on odom (0: off)");
  s->AddDouble("io.dds.imu_rate_hz", 50, 0, 1000, "Hz", "sensor_msgs/Imu on imu (0: off)");
  s->AddDouble("io.dds.joint_states_rate_hz", 20, 0, 1000, "Hz", "sensor_msgs/JointState on joint_states (0: off)");
  s->AddDouble("io.dds.battery_rate_hz", 1, 0, 1000, "Hz", "sensor_msgs/BatteryState on battery_state (0: off)");
  s->AddDouble("io.dds.link_status_rate_hz", 5, 0, 1000, "Hz", "selene_msgs/LinkStatus on selene/link_status (0: off)");
  s->AddDouble("io.dds.clock_rate_hz", 100, 0, 10000, "Hz",
               "rosgraph_msgs/Clock on /clock from the simulated time, for ROS 2 nodes with use_sim_time (at most "
               "every tick; 0: off); /tf follows io.dds.odom_rate_hz");
  s->AddString("io.dds.ros_distro", "humble",
               "ROS 2 distribution of the graph topic ros_discovery_info: humble (24-byte Gids) or jazzy (16-byte "
               "Gids: Iron, Jazzy and later)");
  s->AddPath("io.dds.rules_file", PathKind::kInputFile, "also check DDS commands against these validation rules (YAML, e.g. io/can/rules.yaml); empty: none");
  s->AddBool("io.dds.lockstep", false,
             "lockstep co-simulation: each tick waits for the controller's geometry_msgs/TwistStamped on "
             "io.dds.cmd_topic stamped with the tick's simulated time, then advances and writes its odometry; "
             "the loop runs as fast as the controller answers (docs/hil.md)");
  s->AddDouble("io.dds.lockstep_timeout_s", 5, 0.001, 3600, "s",
               "lockstep: no command for a tick within this long ends the run with an error");
  s->AddDouble("io.dds.lockstep_connect_s", 30, 0.001, 3600, "s",
               "lockstep: no controller (a command writer and an odometry reader matched) within this long after "
               "the start ends the run with an error");
  s->AddBool("io.dds.record", false,
             "record every command received and every telemetry message to OUT/dds.mcap (MCAP, ros2 profile)");
  s->AddDouble("io.telemetry_log_hz", 0, 0, 10000, "Hz",
               "write the rover's state to OUT/telemetry.csv at this simulated rate (0: off); exact to the bit, "
               "and in batch every sample");
  s->AddDouble("io.dds.max_linear_m_s", 3.0, 0.01, 100, "m/s", "commands beyond this linear speed are rejected");
  s->AddDouble("io.dds.max_angular_rad_s", 1.0, 0.01, 100, "rad/s", "commands beyond this yaw rate are rejected");
}

IoParams IoParamsFromConfig(const Config& c) {
  IoParams p;
  p.can = c.GetBool("io.can.enabled");
  p.can_interface = c.GetString("io.can.interface");
  const std::string& rules = c.GetString("io.can.rules_file");
  // the shipped rules only where CAN runs: a scenario without CAN needs no data folder for them
  p.can_rules_file = rules.empty() ? (p.can ? DefaultCanRulesFile() : std::filesystem::path())
                     : std::filesystem::path(rules).is_absolute()
                         ? std::filesystem::path(rules)
                         : std::filesystem::path(c.source()).parent_path() / rules;
  p.can_receive_buffer_bytes = static_cast<int>(c.GetInt("io.can.receive_buffer_kb") * 1024);
  p.dds = c.GetBool("io.dds.enabled");
  p.dds_config.domain_id = static_cast<uint32_t>(c.GetInt("io.dds.domain_id"));
  p.dds_config.ns = c.GetString("io.dds.namespace");
  try {
    p.dds_config.ros_distro = RosDistroFromName(c.GetString("io.dds.ros_distro"));
  } catch (const Error& e) {
    throw Error(fmt::format("key 'io.dds.ros_distro' ({}): {}", c.Origin("io.dds.ros_distro"), e.what()));
  }
  SELENE_THROW_UNLESS(p.dds_config.ns.empty() || (p.dds_config.ns.front() != '/' && p.dds_config.ns.back() != '/'),
                      "key 'io.dds.namespace' ({}): '{}' must not start or end with a slash",
                      c.Origin("io.dds.namespace"), p.dds_config.ns);
  const std::string& file = c.GetString("io.dds.config_file");
  if (!file.empty()) {
    const std::filesystem::path f(file);
    p.dds_config.config_file = f.is_absolute() ? f : std::filesystem::path(c.source()).parent_path() / f;
  }
  p.cmd_topic = c.GetString("io.dds.cmd_topic");
  SELENE_THROW_UNLESS(!p.cmd_topic.empty(), "key 'io.dds.cmd_topic' ({}) must name a topic",
                      c.Origin("io.dds.cmd_topic"));
  p.watchdog_s = c.GetDouble("io.dds.watchdog_ms") * 1e-3;
  p.record = c.GetBool("io.dds.record");
  p.lockstep = c.GetBool("io.dds.lockstep");
  p.lockstep_timeout_s = c.GetDouble("io.dds.lockstep_timeout_s");
  p.lockstep_connect_s = c.GetDouble("io.dds.lockstep_connect_s");
  SELENE_THROW_UNLESS(!p.lockstep || p.dds, "key 'io.dds.lockstep' ({}): lockstep needs io.dds.enabled: true",
                      c.Origin("io.dds.lockstep"));
  p.telemetry_log_hz = c.GetDouble("io.telemetry_log_hz");
  const std::string& dds_rules = c.GetString("io.dds.rules_file");
  if (!dds_rules.empty()) {
    const std::filesystem::path f(dds_rules);
    p.dds_rules_file = f.is_absolute() ? f : std::filesystem::path(c.source()).parent_path() / f;
  }
  p.rates_hz = {c.GetDouble("io.dds.odom_rate_hz"), c.GetDouble("io.dds.imu_rate_hz"),
                c.GetDouble("io.dds.joint_states_rate_hz"), c.GetDouble("io.dds.battery_rate_hz"),
                c.GetDouble("io.dds.link_status_rate_hz")};
  p.clock_rate_hz = c.GetDouble("io.dds.clock_rate_hz");
  p.limits.max_linear_m_s = c.GetDouble("io.dds.max_linear_m_s");
  p.limits.max_angular_rad_s = c.GetDouble("io.dds.max_angular_rad_s");
  return p;
}

}  // namespace selene::io
