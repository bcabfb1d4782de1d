// Command validation for hardware-in-the-loop runs: every frame a real
// controller sends is checked against rules from a file (io/can/rules.yaml)
// and every violation is recorded with its time, rule, frame and values.
//
// Dropped (never reach the vehicle): error frames, unknown ids, a wrong
// DLC, a bad checksum, values outside the DBC ranges, stale or future
// timestamps. Flagged but applied: period and jitter, counter gaps,
// acceleration and jerk beyond the limits. The arming state machine --
// disarmed -> armed (only at standstill) -> disarmed, emergency stop from
// anywhere, latched until a disarm -- gates velocity commands, and a
// heartbeat that is late or not "operational" brings a safe stop.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "selene/io/can.h"
#include "selene/runtime/latency_histogram.h"

namespace selene::io {

enum class ValidationRule {
  kMalformed,     // a log line or frame that cannot be read
  kErrorFrame,
  kUnknownId,
  kDlc,
  kChecksum,
  kRange,
  kStale,
  kFuture,
  kCounter,
  kPeriod,
  kAcceleration,
  kJerk,
  kArming,
  kHeartbeat,
  kCount
};
const char* RuleName(ValidationRule r);
// The rules that drop a frame (it never reaches the vehicle): error frame,
// unknown id, DLC, checksum, range, stale, future. A frame is dropped by
// the first it fails and counted under that one only.
bool RuleDropsFrame(ValidationRule r);

struct ValidationRules {
  double cmd_period_s = 0.02;          // CMD_VEL's GenMsgCycleTime
  double period_jitter_s = 0.005;
  double max_accel_m_s2 = 1.0;         // |d linear_velocity / dt|, dt at least half a period
  double max_jerk_m_s3 = 10.0;
  double max_yaw_accel_rad_s2 = 2.0;
  double heartbeat_timeout_s = 0.3;    // three 100 ms heartbeats
  double max_age_s = 0.1;              // receive time older than now by more: stale
  double max_future_s = 0.005;         // receive time ahead of now by more: future
  bool require_armed = true;
};

// Reads validation.* keys from a YAML file; throws naming file:line:col.
ValidationRules LoadValidationRules(const std::filesystem::path& file);
// The shipped CAN rules, io/can/rules.yaml of the data folder
// (selene::DataFile): the default of io.can.rules_file and of selene validate.
std::filesystem::path DefaultCanRulesFile();

struct Violation {
  double time_s = 0;
  ValidationRule rule = ValidationRule::kMalformed;
  uint32_t frame_id = 0;
  std::string frame;   // candump text of the frame
  std::string detail;  // the values and the limit
};

struct ValidatedCommand {
  double linear_velocity = 0, yaw_rate = 0, ride_height = -1;
  bool armed = false, estop = false, safe_stop = true;
  bool fresh = false;  // a valid velocity command is being applied
};

struct ValidationReport;

class CommandValidator {
 public:
  explicit CommandValidator(const ValidationRules& rules, size_t max_kept = 10000);
  // One frame, with the application's clock now (same clock as the frame's
  // timestamp). Never throws; never allocates once the kept list is full.
  void OnFrame(const CanFrame& frame, double now_s);
  // A velocity command from another transport (DDS): the timing rules
  // (stale, future, period), acceleration and jerk, with its sender's stamp
  // and the arrival time now; source_id tags its violations.
  void OnVelocityCommand(double linear_velocity, double yaw_rate, double stamp_s, double now_s, uint32_t source_id);
  // Timeouts: the heartbeat, and a stop when commands stop coming.
  void Tick(double now_s);
  // A line that could not be read (offline validation).
  void OnMalformed(double time_s, const std::string& what);

  const ValidatedCommand& command() const { return command_; }
  uint64_t count(ValidationRule r) const { return counts_[static_cast<int>(r)]; }
  uint64_t total() const { return total_; }
  uint64_t frames() const { return frames_; }
  // Frames (and DDS commands) that passed every dropping rule and were
  // decoded for the command logic; frames() == decoded() + rejected().
  uint64_t decoded() const { return decoded_; }
  uint64_t rejected() const;
  const std::vector<Violation>& violations() const { return kept_; }  // the first max_kept
  ValidationRule last_rule() const { return last_rule_; }
  ValidationReport Report() const;
  // From a frame's arrival (its kernel timestamp) to the application taking
  // it (the now of OnFrame), for every frame.
  const LatencyHistogram& latency() const { return latency_; }

 private:
  void Flag(ValidationRule r, const CanFrame& f, double t, std::string detail);
  void OnCmdVel(const CanFrame& f, double now);
  void OnArm(const CanFrame& f, double now);
  void CheckTimingAndRates(const CanFrame& f, double t, double v, double w);

  ValidationRules r_;
  size_t max_kept_;
  std::vector<Violation> kept_;
  std::array<uint64_t, static_cast<int>(ValidationRule::kCount)> counts_{};
  uint64_t total_ = 0, frames_ = 0, decoded_ = 0;
  ValidationRule last_rule_ = ValidationRule::kMalformed;
  ValidatedCommand command_;
  LatencyHistogram latency_;
  // per command id: last counter; CMD_VEL timing and rates
  int last_counter_[2] = {-1, -1};
  double last_cmd_t_ = -1, last_cmd_v_ = 0, last_cmd_w_ = 0, last_accel_ = 0;
  bool have_accel_ = false;
  double last_heartbeat_t_ = -1;
  bool heartbeat_ok_ = false, heartbeat_late_ = false;
};

struct ValidationReport {
  uint64_t lines = 0, frames = 0, violations = 0;
  uint64_t decoded = 0, rejected = 0;  // frames == decoded + rejected
  std::array<uint64_t, static_cast<int>(ValidationRule::kCount)> counts{};
  std::vector<Violation> kept;
};

// The period of commands sent at a rate of their own (a plan, a recording
// of a DDS sender): the median interval between consecutive times, 0 with
// fewer than two. Such a stream is judged by its own rate, not by CMD_VEL's
// cycle time on the CAN bus; its jitter and kinematic rules still apply.
double NominalPeriod(std::vector<double> times_s);

// Validates a `candump -l` log offline (the application clock is the log's
// own time). Throws selene::Error only when the file cannot be opened.
ValidationReport ValidateCandumpLog(const std::filesystem::path& log, const ValidationRules& rules);

// Validates the velocity commands (geometry_msgs/msg/Twist channels) of an
// MCAP recording with the timing and rate rules: each message's publish
// time is its sender's stamp, its log time its arrival. Arming does not
// apply. Throws selene::Error when the file cannot be read.
ValidationReport ValidateMcapCommands(const std::filesystem::path& recording, const ValidationRules& rules);

}  // namespace selene::io
