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
//   DdsStampedCommandReader
//                      geometry_msgs/TwistStamped from a lockstep controller,
//                      queued in arrival order for the loop, which waits
//   DdsTelemetrySink   odometry, IMU, joint states, battery, link status,
//                      /clock, /tf and /tf_static: the loop pushes into a
//                      bounded queue, a publisher thread writes; a full
//                      queue drops and counts (or, for lockstep, the loop
//                      writes them itself)
//
// Frames (REP-103 axes, REP-105 names): map and odom coincide (Selene's
// odometry is the simulator's truth: map -> odom is a static identity);
// odom -> base_link is the chassis pose; base_link is the chassis centre of
// mass, x forward, y left, z up. docs/ros2.md lists every frame and topic.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "selene/io/command_validation.h"

namespace selene::io {

// The ROS 2 distribution whose graph layout ros_discovery_info follows: a
// Gid is 24 bytes in Humble, 16 from Iron on (rmw_dds_common). Everything
// else Selene publishes is the same in both.
enum class RosDistro { kHumble, kJazzy };
// "humble" or "jazzy" (Iron and later); throws selene::Error naming the value.
RosDistro RosDistroFromName(const std::string& name);
// Bytes of an rmw_dds_common Gid in a distribution: 24 or 16.
size_t GidBytes(RosDistro distro);

struct DdsConfig {
  uint32_t domain_id = 0;
  // Cyclone XML configuration; empty: io/config/cyclonedds-loopback.xml
  std::filesystem::path config_file;
  std::string ns;  // ROS 2 namespace, e.g. "rover1" (no slashes at the ends); empty: none
  // Humble by default: the LTS most ROS 2 users run (Ubuntu 22.04's, supported
  // to 2027). A peer of the other distribution misreads every Gid, so a
  // Jazzy user sets it once (io.dds.ros_distro).
  RosDistro ros_distro = RosDistro::kHumble;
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

  // Makes this participant a ROS 2 node: rmw_dds_common ParticipantEntitiesInfo
  // on "ros_discovery_info" (reliable, transient local, keep-last 1) names
  // node `name` in the configured namespace with the GIDs of the readers and
  // writers given to AddToNode, so that `ros2 node list` shows /<ns>/<name>.
  // Republished whenever an entity is added. Throws selene::Error on a
  // name that is not a ROS 2 node name ([A-Za-z_][A-Za-z0-9_]*).
  void AnnounceNode(const std::string& name);
  // A reader or writer (its DDS entity handle) of the node; Selene's command
  // source, telemetry sink and camera sink add theirs. Does nothing before
  // AnnounceNode but remember the entity. Both from the thread that builds
  // the node (not thread-safe).
  void AddToNode(int32_t entity, bool is_reader);
  // The GUID of a DDS entity (16 bytes), the first bytes of its ROS 2 Gid.
  static std::array<uint8_t, 16> Guid(int32_t entity);

  // Writers of other participants on the topics this participant writes, by
  // topic, as DDS discovery (DCPSPublication) knows them now: another
  // simulator, or a stale one still running, on the same domain and
  // namespace, whose odometry or /tf_static a subscriber would take for
  // this one's. Empty when none. Any thread.
  std::map<std::string, int> ForeignWriters() const;

 private:
  void PublishGraph();
  DdsConfig config_;
  int32_t domain_ = 0, participant_ = 0;
  int32_t graph_writer_ = 0;
  int32_t publications_ = 0;  // DCPSPublication reader, from the start so discovery has filled it
  std::string node_name_;
  std::vector<std::array<uint8_t, 16>> readers_, writers_;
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

// A geometry_msgs/TwistStamped as it arrived: the header's stamp (as sent,
// unchecked) and the twist (linear x, y, z, angular x, y, z).
struct StampedTwist {
  int32_t sec = 0;
  uint32_t nanosec = 0;
  TwistValues twist{};
  double arrival_s = 0;  // CommandClockSeconds() when it arrived
};

// The commands of a lockstep controller (io.dds.lockstep): every
// geometry_msgs/TwistStamped on the topic (reliable, keep-last 10, as ROS 2
// publishes), in arrival order. Cyclone's listener copies each sample into a
// bounded queue (a full one drops the newest and counts it); the loop takes
// them with Next, which waits. What a stamp means, and which command a tick
// takes, is the caller's (session::LockstepSource).
class DdsStampedCommandReader {
 public:
  // Throws selene::Error naming the topic and Cyclone's reason.
  DdsStampedCommandReader(DdsParticipant& participant, const std::string& topic, size_t capacity = 1024);
  ~DdsStampedCommandReader();
  DdsStampedCommandReader(const DdsStampedCommandReader&) = delete;
  DdsStampedCommandReader& operator=(const DdsStampedCommandReader&) = delete;

  // The oldest command not taken yet, waiting up to timeout_s (s) for one;
  // false when none came. From one thread.
  bool Next(double timeout_s, StampedTwist* out);
  // Writers on the topic matched now (the controller's).
  uint32_t writers() const;
  uint64_t received() const;  // samples taken from Cyclone
  uint64_t dropped() const;   // of them, lost to a full queue

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The telemetry topics, each with its own rate; /tf goes with odometry
// (and /clock has its own path: DdsTelemetrySink::SetClock).
enum TelemetryTopic { kOdom, kImu, kJointStates, kBattery, kLinkStatus, kTelemetryTopics };

// One transform of /tf or /tf_static: child's pose in parent.
struct FrameTransform {
  std::string parent, child;
  double translation[3] = {0, 0, 0};  // m, in the parent frame
  double rotation[4] = {0, 0, 0, 1};  // unit quaternion x, y, z, w
};

// The rover's geometry for /tf and /tf_static, as plain numbers from the
// vehicle and camera descriptions (io does not know their types).
struct RosFrames {
  // the wheels, fl, fr, ml, mr, rl, rr (joint_states order): on /tf,
  // base_link -> steer_<w>_link at the hub (rotated by the steer angle about
  // z) -> wheel_<w>_link (rotated by the wheel angle about y)
  bool wheels = false;
  std::array<std::array<double, 3>, 6> hub{};  // m, base_link frame
  // the mast camera: base_link -> <camera_name> (x forward, after pan about
  // z, + left, and tilt, + up) -> <camera_name>_optical_frame (REP-103
  // optical: x right, y down, z forward)
  bool camera = false;
  std::string camera_name = "mast_camera";
  double camera_position[3] = {0, 0, 0};  // m, base_link frame
  double pan_rad = 0, tilt_rad = 0;
  // put before every frame but map ("rover1/": rover1/odom, rover1/base_link,
  // ...): one /tf subtree per rover when several share the world; "": none
  std::string frame_prefix;
};

// The /tf_static transforms of a rover: map -> odom (identity),
// base_link -> imu_link (identity: the IMU reads in the body frame), and
// the camera's two frames when it has one.
std::vector<FrameTransform> StaticTransforms(const RosFrames& frames);
// The wheel names of joint_states and the frames: fl, fr, ml, mr, rl, rr.
extern const char* const kWheelNames[6];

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
  uint64_t clock_published = 0;  // /clock messages
};

class DdsTelemetrySink {
 public:
  // Publishes on rt/<ns>/odom, imu, joint_states, battery_state and
  // selene/link_status, and on the global rt/clock (best effort, keep-last
  // 1), rt/tf (reliable, keep-last 100, odom -> base_link and the wheels)
  // and rt/tf_static (reliable, transient local, keep-last 1: written once,
  // here, so that a subscriber joining later still gets it), with ROS 2's
  // tf2 QoS. queue_capacity samples wait at most.
  // kCaller: Push and SetClock write at once, on the caller's thread, in
  // the order called (lockstep: a tick's telemetry is on the wire when the
  // tick ends); no publisher thread, no queue.
  enum class Delivery { kPublisherThread, kCaller };
  DdsTelemetrySink(DdsParticipant& participant, size_t queue_capacity = 64, const RosFrames& frames = {},
                   Delivery delivery = Delivery::kPublisherThread);
  ~DdsTelemetrySink();
  DdsTelemetrySink(const DdsTelemetrySink&) = delete;
  DdsTelemetrySink& operator=(const DdsTelemetrySink&) = delete;

  // From the loop; never blocks: false (and counted) when the queue is full.
  bool Push(const TelemetrySample& sample);
  // From the loop: the simulated time now (s), for /clock. The publisher
  // thread writes the newest time it has not written yet: /clock is a
  // latest value (keep-last 1), so a loop faster than the publisher skips
  // times rather than filling the telemetry queue. Never blocks.
  void SetClock(double stamp_s);
  TelemetryStats stats() const;
  // Readers of odometry matched now in other participants (a recorder of
  // this one does not count).
  uint32_t remote_odometry_readers() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// A camera's pinhole model (no distortion), in pixels, image row 0 at the
// top, in ROS's convention (CameraInfo): pixel centres at integer
// coordinates, so a centred principal point of a 640-wide image is 319.5.
struct CameraModel {
  std::string name = "mast_camera";  // topics <name>/..., frame <name>_optical_frame
  int width = 0, height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;
};

struct CameraStats {
  uint64_t queued = 0, published = 0, dropped = 0;
};

// One camera's images for ROS 2, as image_transport names them:
// sensor_msgs/CompressedImage on rt/<ns>/<camera>/image_raw/compressed and
// sensor_msgs/CameraInfo on rt/<ns>/<camera>/camera_info, both stamped with
// the simulated time of the rendered state and in the frame
// <camera>_optical_frame that /tf_static places. QoS as image_transport's
// default (reliable, keep-last 10), which best-effort subscribers match too.
// The renderer pushes into a small bounded queue, a publisher thread
// writes; a full queue drops and counts.
class DdsCameraSink {
 public:
  // Throws selene::Error on a model without a size or focal length.
  DdsCameraSink(DdsParticipant& participant, const CameraModel& model, size_t queue_capacity = 4);
  ~DdsCameraSink();
  DdsCameraSink(const DdsCameraSink&) = delete;
  DdsCameraSink& operator=(const DdsCameraSink&) = delete;

  // From one thread (the render thread, or the sim thread in batch); never
  // blocks: false (and counted) when the queue is full. format as
  // CompressedImage has it ("jpeg", "png").
  bool Push(double stamp_s, const std::string& format, const std::vector<uint8_t>& data);
  CameraStats stats() const;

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
  // The writer must outlive the recorder. camera: also the images and
  // camera info of the DdsCameraSink of that name (empty: none).
  // stamped_commands: the command topic carries geometry_msgs/TwistStamped
  // (a lockstep controller's) rather than Twist.
  DdsRecorder(DdsParticipant& participant, McapWriter* writer, const std::string& cmd_topic,
              const std::string& camera = "", bool stamped_commands = false);
  ~DdsRecorder();
  DdsRecorder(const DdsRecorder&) = delete;
  DdsRecorder& operator=(const DdsRecorder&) = delete;
  uint64_t recorded() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace selene::io
