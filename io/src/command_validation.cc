#include "selene/io/command_validation.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>

#include <fmt/format.h>

#include "selene/io/mcap.h"
#include "selene/runtime/check.h"
#include "selene/runtime/config.h"
#include "selene/runtime/data_dir.h"

namespace selene::io {

const char* RuleName(ValidationRule r) {
  static const char* kNames[] = {"malformed", "error_frame", "unknown_id",   "dlc",  "checksum",
                                 "range",     "stale",       "future",       "counter", "period",
                                 "acceleration", "jerk",     "arming",       "heartbeat"};
  return kNames[static_cast<int>(r)];
}

bool RuleDropsFrame(ValidationRule r) {
  switch (r) {
    case ValidationRule::kErrorFrame:
    case ValidationRule::kUnknownId:
    case ValidationRule::kDlc:
    case ValidationRule::kChecksum:
    case ValidationRule::kRange:
    case ValidationRule::kStale:
    case ValidationRule::kFuture:
      return true;
    default:
      return false;
  }
}

std::filesystem::path DefaultCanRulesFile() { return DataFile("io/can/rules.yaml"); }

ValidationRules LoadValidationRules(const std::filesystem::path& file) {
  Schema s;
  ValidationRules d;
  s.AddDouble("validation.cmd_period_s", d.cmd_period_s, 1e-4, 10, "s", "expected CMD_VEL period");
  s.AddDouble("validation.period_jitter_s", d.period_jitter_s, 0, 10, "s", "allowed deviation from the period");
  s.AddDouble("validation.max_accel_m_s2", d.max_accel_m_s2, 0, 100, "m/s^2", "linear acceleration limit");
  s.AddDouble("validation.max_jerk_m_s3", d.max_jerk_m_s3, 0, 10000, "m/s^3", "linear jerk limit");
  s.AddDouble("validation.max_yaw_accel_rad_s2", d.max_yaw_accel_rad_s2, 0, 100, "rad/s^2", "yaw acceleration limit");
  s.AddDouble("validation.heartbeat_timeout_s", d.heartbeat_timeout_s, 1e-3, 60, "s", "heartbeat silence -> safe stop");
  s.AddDouble("validation.max_age_s", d.max_age_s, 0, 60, "s", "frames older than this are stale");
  s.AddDouble("validation.max_future_s", d.max_future_s, 0, 60, "s", "frames ahead of the clock by more are future");
  s.AddBool("validation.require_armed", d.require_armed, "velocity commands need the armed state");
  const Config c = LoadConfig(s, file, {});
  ValidationRules r;
  r.cmd_period_s = c.GetDouble("validation.cmd_period_s");
  r.period_jitter_s = c.GetDouble("validation.period_jitter_s");
  r.max_accel_m_s2 = c.GetDouble("validation.max_accel_m_s2");
  r.max_jerk_m_s3 = c.GetDouble("validation.max_jerk_m_s3");
  r.max_yaw_accel_rad_s2 = c.GetDouble("validation.max_yaw_accel_rad_s2");
  r.heartbeat_timeout_s = c.GetDouble("validation.heartbeat_timeout_s");
  r.max_age_s = c.GetDouble("validation.max_age_s");
  r.max_future_s = c.GetDouble("validation.max_future_s");
  r.require_armed = c.GetBool("validation.require_armed");
  return r;
}

CommandValidator::CommandValidator(const ValidationRules& rules, size_t max_kept) : r_(rules), max_kept_(max_kept) {
  kept_.reserve(std::min<size_t>(max_kept, 1024));
}

namespace {
// From a stamp to now in ns, saturated: a log's or a recording's stamps may
// be anything (a double beyond int64's range must not be converted).
int64_t LatencyNs(double now_s, double stamp_s) {
  const double ns = (now_s - stamp_s) * 1e9;
  if (std::isnan(ns)) return std::numeric_limits<int64_t>::max();
  return ns >= 0x1p63 ? std::numeric_limits<int64_t>::max()
         : ns <= -0x1p63 ? std::numeric_limits<int64_t>::min()
                         : static_cast<int64_t>(ns);
}
}  // namespace

void CommandValidator::Flag(ValidationRule r, const CanFrame& f, double t, std::string detail) {
  ++counts_[static_cast<int>(r)];
  ++total_;
  last_rule_ = r;
  if (kept_.size() < max_kept_) kept_.push_back({t, r, f.id, FormatCandumpLine(f, "can"), std::move(detail)});
}

void CommandValidator::OnMalformed(double t, const std::string& what) {
  ++counts_[static_cast<int>(ValidationRule::kMalformed)];
  ++total_;
  last_rule_ = ValidationRule::kMalformed;
  if (kept_.size() < max_kept_) kept_.push_back({t, ValidationRule::kMalformed, 0, "", what});
}

void CommandValidator::OnFrame(const CanFrame& f, double now) {
  ++frames_;
  latency_.Record(LatencyNs(now, f.timestamp_s));
  const double t = f.timestamp_s;
  if (f.error) return Flag(ValidationRule::kErrorFrame, f, t, "error frame");
  const CanMessageSpec* spec = f.extended || f.remote ? nullptr : FindCanMessage(f.id);
  if (!spec) return Flag(ValidationRule::kUnknownId, f, t, fmt::format("id 0x{:X} is not in selene.dbc", f.id));
  if (f.dlc != spec->dlc)
    return Flag(ValidationRule::kDlc, f, t, fmt::format("{}: DLC {}, expected {}", spec->name, f.dlc, spec->dlc));
  if (!(now - t <= r_.max_age_s))  // a stamp that is not a number is stale too
    return Flag(ValidationRule::kStale, f, t, fmt::format("received {:.6f} s before now", now - t));
  if (t - now > r_.max_future_s)
    return Flag(ValidationRule::kFuture, f, t, fmt::format("stamped {:.6f} s in the future", t - now));
  if (f.id == kCanHeartbeat) {
    ++decoded_;
    last_heartbeat_t_ = t;
    heartbeat_ok_ = f.data[0] == 0x05;
    heartbeat_late_ = false;
    if (!heartbeat_ok_) {
      Flag(ValidationRule::kHeartbeat, f, t, fmt::format("controller state 0x{:02X}, not operational", f.data[0]));
      command_.safe_stop = true;
    }
    return;
  }
  if (f.id == kCanCmdVel || f.id == kCanArm) {
    const uint8_t crc = Crc8SaeJ1850(f.data.data(), 7);
    if (crc != f.data[7])
      return Flag(ValidationRule::kChecksum, f, t, fmt::format("checksum 0x{:02X}, computed 0x{:02X}", f.data[7], crc));
    const int slot = f.id == kCanCmdVel ? 0 : 1;
    const int counter = static_cast<int>(GetRawSignal(f.data.data(), 44, 4));
    if (last_counter_[slot] >= 0 && counter != ((last_counter_[slot] + 1) & 15))
      Flag(ValidationRule::kCounter, f, t, fmt::format("counter {} after {}", counter, last_counter_[slot]));
    last_counter_[slot] = counter;
    if (f.id == kCanCmdVel) {
      OnCmdVel(f, now);
    } else {
      OnArm(f, now);
    }
    return;
  }
  // the simulator's own telemetry ids: known, nothing to check
  ++decoded_;
}

void CommandValidator::OnCmdVel(const CanFrame& f, double) {
  const double t = f.timestamp_s;
  const CanMessageSpec& m = *FindCanMessage(kCanCmdVel);
  // ranges in physical units (a raw value can exceed the DBC's range)
  for (const CanSignal& s : m.signals) {
    if (std::string(s.name) == "counter" || std::string(s.name) == "checksum") continue;
    const double v = DecodeSignal(s, f.data.data());
    if (v < s.min - 1e-9 || v > s.max + 1e-9)
      return Flag(ValidationRule::kRange, f, t, fmt::format("{} = {} {} outside [{}, {}]", s.name, v, s.unit, s.min, s.max));
  }
  ++decoded_;
  const CmdVel c = DecodeCmdVel(f);
  CheckTimingAndRates(f, t, c.linear_velocity, c.yaw_rate);
  const bool moving = c.mode == 1 && (std::abs(c.linear_velocity) > 1e-9 || std::abs(c.yaw_rate) > 1e-9);
  if (r_.require_armed && moving && (!command_.armed || command_.estop)) {
    Flag(ValidationRule::kArming, f, t, command_.estop ? "velocity command during an emergency stop"
                                                       : "velocity command while disarmed");
    command_.fresh = false;
    command_.linear_velocity = command_.yaw_rate = 0;
    return;
  }
  command_.fresh = true;
  command_.linear_velocity = c.mode == 1 ? c.linear_velocity : 0;
  command_.yaw_rate = c.mode == 1 ? c.yaw_rate : 0;
  command_.ride_height = c.ride_height;
  if (!heartbeat_ok_) {
    command_.linear_velocity = command_.yaw_rate = 0;  // safe stop until the heartbeat is good
  }
}

void CommandValidator::CheckTimingAndRates(const CanFrame& f, double t, double v, double w) {
  if (last_cmd_t_ >= 0) {
    const double dt = t - last_cmd_t_;
    if (std::abs(dt - r_.cmd_period_s) > r_.period_jitter_s)
      Flag(ValidationRule::kPeriod, f, t,
           fmt::format("{:.2f} ms since the last, expected {:.2f} +- {:.2f} ms", dt * 1e3, r_.cmd_period_s * 1e3,
                       r_.period_jitter_s * 1e3));
    // rates over at least half a period: a burst of commands (the period
    // rule flags it) must not read as an infinite acceleration
    const double dt_rate = std::max(dt, 0.5 * r_.cmd_period_s);
    const double a = (v - last_cmd_v_) / dt_rate, ay = (w - last_cmd_w_) / dt_rate;
    if (std::abs(a) > r_.max_accel_m_s2 + 1e-9)
      Flag(ValidationRule::kAcceleration, f, t, fmt::format("{:.3f} m/s^2 beyond {}", a, r_.max_accel_m_s2));
    if (std::abs(ay) > r_.max_yaw_accel_rad_s2 + 1e-9)
      Flag(ValidationRule::kAcceleration, f, t, fmt::format("yaw {:.3f} rad/s^2 beyond {}", ay, r_.max_yaw_accel_rad_s2));
    if (have_accel_ && std::abs(a - last_accel_) / dt_rate > r_.max_jerk_m_s3 + 1e-9)
      Flag(ValidationRule::kJerk, f, t, fmt::format("{:.3f} m/s^3 beyond {}", (a - last_accel_) / dt_rate, r_.max_jerk_m_s3));
    last_accel_ = a;
    have_accel_ = true;
  }
  last_cmd_t_ = t;
  last_cmd_v_ = v;
  last_cmd_w_ = w;
}

void CommandValidator::OnVelocityCommand(double v, double w, double stamp_s, double now_s, uint32_t source_id) {
  ++frames_;
  latency_.Record(LatencyNs(now_s, stamp_s));
  CanFrame tag;  // the violation list names the source by id, with no frame bytes
  tag.id = source_id;
  tag.timestamp_s = stamp_s;
  if (!(now_s - stamp_s <= r_.max_age_s))
    return Flag(ValidationRule::kStale, tag, stamp_s, fmt::format("sent {:.6f} s before now", now_s - stamp_s));
  if (stamp_s - now_s > r_.max_future_s)
    return Flag(ValidationRule::kFuture, tag, stamp_s, fmt::format("stamped {:.6f} s in the future", stamp_s - now_s));
  ++decoded_;
  CheckTimingAndRates(tag, stamp_s, v, w);
  command_.fresh = true;
  command_.linear_velocity = v;
  command_.yaw_rate = w;
}

void CommandValidator::OnArm(const CanFrame& f, double) {
  const double t = f.timestamp_s;
  const auto req = static_cast<int>(GetRawSignal(f.data.data(), 0, 2));
  if (req > 2) return Flag(ValidationRule::kRange, f, t, fmt::format("arm_request = {} outside [0, 2]", req));
  ++decoded_;
  if (req == static_cast<int>(ArmRequest::kEstop)) {
    command_.estop = true;
    command_.armed = false;
    command_.linear_velocity = command_.yaw_rate = 0;
    return;
  }
  if (req == static_cast<int>(ArmRequest::kDisarm)) {
    command_.armed = false;
    command_.estop = false;
    return;
  }
  // arm: only from disarmed, at standstill, never out of an emergency stop
  if (command_.estop) return Flag(ValidationRule::kArming, f, t, "arm during an emergency stop (disarm first)");
  if (std::abs(last_cmd_v_) > 1e-9 || std::abs(last_cmd_w_) > 1e-9)
    return Flag(ValidationRule::kArming, f, t, fmt::format("arm while commanding {} m/s", last_cmd_v_));
  command_.armed = true;
}

void CommandValidator::Tick(double now) {
  const bool late = last_heartbeat_t_ < 0 || now - last_heartbeat_t_ > r_.heartbeat_timeout_s;
  if (late && !heartbeat_late_ && last_heartbeat_t_ >= 0) {
    CanFrame none;
    none.id = kCanHeartbeat;
    Flag(ValidationRule::kHeartbeat, none, now,
         fmt::format("no heartbeat for {:.3f} s (timeout {} s): safe stop", now - last_heartbeat_t_,
                     r_.heartbeat_timeout_s));
  }
  heartbeat_late_ = late;
  command_.safe_stop = late || !heartbeat_ok_ || command_.estop;
  if (command_.safe_stop) command_.linear_velocity = command_.yaw_rate = 0;
  // commands that stopped coming: stop too (three periods)
  if (last_cmd_t_ < 0 || now - last_cmd_t_ > 3 * r_.cmd_period_s + r_.period_jitter_s) {
    command_.fresh = false;
    command_.linear_velocity = command_.yaw_rate = 0;
  }
}

uint64_t CommandValidator::rejected() const {
  uint64_t n = 0;
  for (int k = 0; k < static_cast<int>(ValidationRule::kCount); ++k)
    if (RuleDropsFrame(static_cast<ValidationRule>(k))) n += counts_[k];
  return n;
}

ValidationReport CommandValidator::Report() const {
  ValidationReport rep;
  rep.frames = frames_;
  rep.decoded = decoded_;
  rep.rejected = rejected();
  rep.violations = total_;
  rep.counts = counts_;
  rep.kept = kept_;
  return rep;
}

ValidationReport ValidateCandumpLog(const std::filesystem::path& log, const ValidationRules& rules) {
  std::ifstream in(log);
  SELENE_THROW_UNLESS(static_cast<bool>(in), "{}: CAN log not found", log.string());
  CommandValidator v(rules);
  ValidationReport rep;
  std::string line, error;
  double now = -1e300;
  while (std::getline(in, line)) {
    ++rep.lines;
    if (line.empty() || line[0] == '#') continue;
    const auto f = ParseCandumpLine(line, &error);
    if (!f) {
      v.OnMalformed(now, fmt::format("{}:{}: {}", log.string(), rep.lines, error));
      continue;
    }
    now = std::max(now, f->timestamp_s);  // the log's own clock
    v.Tick(now);
    v.OnFrame(*f, now);
  }
  const uint64_t lines = rep.lines;
  rep = v.Report();
  rep.lines = lines;
  return rep;
}

double NominalPeriod(std::vector<double> times_s) {
  if (times_s.size() < 2) return 0;
  std::vector<double> dt;
  dt.reserve(times_s.size() - 1);
  for (size_t i = 1; i < times_s.size(); ++i) dt.push_back(times_s[i] - times_s[i - 1]);
  std::nth_element(dt.begin(), dt.begin() + static_cast<std::ptrdiff_t>(dt.size() / 2), dt.end());
  return dt[dt.size() / 2];
}

ValidationReport ValidateMcapCommands(const std::filesystem::path& recording, const ValidationRules& rules) {
  ValidationRules r = rules;
  r.require_armed = false;
  CommandValidator v(r);
  const std::vector<RecordedTwist> twists = ReadMcapTwists(recording);
  for (const RecordedTwist& t : twists) {
    if (!t.error.empty()) {
      v.OnMalformed(t.log_time_s, t.error);
      continue;
    }
    v.OnVelocityCommand(t.linear_x, t.angular_z, t.publish_time_s, t.log_time_s, t.channel_id);
  }
  ValidationReport rep = v.Report();
  rep.lines = twists.size();
  return rep;
}

}  // namespace selene::io
