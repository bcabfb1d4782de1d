// DDS transport on Cyclone DDS, wire-compatible with ROS 2: topics
// "rt/<namespace>/<name>", types <pkg>::msg::dds_::<Type>_ (io/idl/), the
// QoS ROS 2's teleop tools use (reliable, keep-last). Cyclone types stay
// in the implementation.
//
//   DdsParticipant     one domain participant, pinned to loopback by the
//                      shipped configuration unless told otherwise
//   DdsCommandSource   geometry_msgs/Twist on rt/<ns>/cmd_vel: Cyclone's
//                      listener validates each sample and hands the newest
//                      valid one to the loop, which latches it once per
//                      tick; a watchdog turns silence into a stop
//   DdsTelemetrySink   odometry, IMU, joint states, battery, link status:
//                      the loop pushes into a bounded queue, a publisher
//                      thread writes; a full queue drops and counts
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "selene/io/command_validation.h"

namespace selene::io {

struct DdsConfig {
  uint32_t domain_id = 0;
  // Cyclone XML configuration; empty: io/config/cyclonedds-loopback.xml
  std::filesystem::path config_file;
  std::string ns;  // ROS 2 namespace, e.g. "rover1" (no slashes at the ends); empty: none
};

// The shipped loopback configuration.
std::filesystem::path LoopbackConfigFile();

// "rt/<ns>/<name>" or "rt/<name>".
std::string RosTopic(const std::string& ns, const std::string& name);

class DdsParticipant {
 public:
  // Throws selene::Error naming the domain and Cyclone's reason.
  explicit DdsParticipant(const DdsConfig& config);
  ~DdsParticipant();
  DdsParticipant(const DdsParticipant&) = delete;
  DdsParticipant& operator=(const DdsParticipant&) = delete;
  int32_t handle() const { return participant_; }
  const DdsConfig& config() const { return config_; }

 private:
  DdsConfig config_;
  int32_t domain_ = 0, participant_ = 0;
};

struct CommandLimits {
  double max_linear_m_s = 3.0;     // |linear.x|, |linear.y|
  double max_angular_rad_s = 1.0;  // |angular.z|
};

// A received geometry_msgs/Twist: linear x, y, z, angular x, y, z.
using TwistValues = std::array<double, 6>;
// Why a received Twist is not a command: a value that is not finite, or
// |linear.x|, |linear.y| or |angular.z| beyond the limits; empty when it is
// one. DdsCommandSource's listener checks every sample Cyclone decodes.
std::string TwistRejection(const TwistValues& twist, const CommandLimits& limits);

struct LatchedCommand {
  double v = 0, w = 0;      // chassis linear (x) and angular (z) velocity to use this tick
  bool fresh = false;       // a valid command arrived within the watchdog time
  double age_s = -1;        // since the newest valid command (-1: none yet)
};

struct CommandSourceStats {
  uint64_t received = 0;       // samples taken
  uint64_t rejected = 0;       // not finite or out of range
  uint64_t watchdog_stops = 0; // times the watchdog brought a stop
};

// The clock commands are stamped with on arrival (steady, seconds).
double CommandClockSeconds();

class DdsCommandSource {
 public:
  // rules: also check every command against these timing and rate rules
  // (io/can/rules.yaml; the same as for CAN, arming aside); null: none.
  DdsCommandSource(DdsParticipant& participant, const std::string& topic, const CommandLimits& limits,
                   double watchdog_s, const ValidationRules* rules = nullptr);
  ~DdsCommandSource();
  DdsCommandSource(const DdsCommandSource&) = delete;
  DdsCommandSource& operator=(const DdsCommandSource&) = delete;

  // Once per tick, from the loop, with now_s = CommandClockSeconds(): the
  // newest valid command, or a stop once none has come for the watchdog
  // time. Never blocks.
  LatchedCommand Latch(double now_s);
  CommandSourceStats stats() const;
  // The reason of the last rejection ("linear.x = nan", ...), for logs.
  std::string last_rejection() const;
  // The rule checks so far (empty without rules).
  ValidationReport validation() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The telemetry topics, each with its own rate.
enum TelemetryTopic { kOdom, kImu, kJointStates, kBattery, kLinkStatus, kTelemetryTopics };

// Plain telemetry, in SI units and the world frame (x east, y north, z up).
struct TelemetrySample {
  uint32_t topics = ~0u;  // bit k: publish TelemetryTopic k from this sample
  double stamp_s = 0;  // simulation time
  double x = 0, y = 0, z = 0, yaw = 0, pitch = 0, roll = 0;
  double vx = 0, vy = 0, vz = 0, wx = 0, wy = 0, wz = 0;       // world frame
  double gyro[3] = {0, 0, 0}, accel[3] = {0, 0, 0};            // body frame
  double steer[6] = {}, wheel_speed[6] = {}, wheel_angle[6] = {};
  bool battery = false;
  double battery_voltage = 0, battery_current = 0, battery_soc = 0;
  bool command_fresh = false;
  double command_age_s = -1;
  uint64_t commands_received = 0, commands_rejected = 0;
};

struct TelemetryStats {
  uint64_t queued = 0, published = 0, dropped = 0;
};

class DdsTelemetrySink {
 public:
  // Publishes on rt/<ns>/odom, imu, joint_states, battery_state and
  // selene/link_status. queue_capacity samples wait at most.
  DdsTelemetrySink(DdsParticipant& participant, size_t queue_capacity = 64);
  ~DdsTelemetrySink();
  DdsTelemetrySink(const DdsTelemetrySink&) = delete;
  DdsTelemetrySink& operator=(const DdsTelemetrySink&) = delete;

  // From the loop; never blocks: false (and counted) when the queue is full.
  bool Push(const TelemetrySample& sample);
  TelemetryStats stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

class McapWriter;

// Records DDS traffic into an MCAP file (ros2 profile, cdr messages,
// ros2msg schemas): every command on the command topic and every telemetry
// message, as the CDR bytes that crossed the wire, with their arrival (log
// time) and source timestamps (publish time), in ns since the Unix epoch.
// It is a subscriber of its own on the participant, as `ros2 bag record`
// is; Cyclone's listener threads write, never the loop.
class DdsRecorder {
 public:
  // The writer must outlive the recorder.
  DdsRecorder(DdsParticipant& participant, McapWriter* writer, const std::string& cmd_topic);
  ~DdsRecorder();
  DdsRecorder(const DdsRecorder&) = delete;
  DdsRecorder& operator=(const DdsRecorder&) = delete;
  uint64_t recorded() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// A geometry_msgs/Twist from its CDR bytes (with the 4-byte encapsulation
// header): linear.x and angular.z. Throws selene::Error on a short or
// non-CDR buffer.
void DecodeTwistCdr(const std::vector<uint8_t>& bytes, double* linear_x, double* angular_z);

// The velocity commands of an MCAP recording: every message on a
// geometry_msgs/msg/Twist channel, in file order, decoded; one that does not
// decode keeps its place with `error` naming file, topic and message.
struct RecordedTwist {
  double log_time_s = 0, publish_time_s = 0;
  double linear_x = 0, angular_z = 0;
  uint16_t channel_id = 0;
  std::string error;  // empty: decoded
};
std::vector<RecordedTwist> ReadMcapTwists(const std::filesystem::path& recording);

}  // namespace selene::io
