#include "selene/io/can.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include <fmt/format.h>

#include "selene/runtime/check.h"

namespace selene::io {

// The codec's own table; tests/io/can_test.cc checks it against the DBC.
const std::vector<CanMessageSpec>& SeleneCanMessages() {
  static const std::vector<CanMessageSpec> messages = {
      {kCanCmdVel, "CMD_VEL", 8, 20,
       {{"linear_velocity", 0, 16, true, 0.001, 0, -5, 5, "m/s"},
        {"yaw_rate", 16, 16, true, 0.0001, 0, -1.5, 1.5, "rad/s"},
        {"ride_height", 32, 8, false, 0.005, 0, 0, 1.2, "m"},
        {"mode", 40, 4, false, 1, 0, 0, 2, ""},
        {"counter", 44, 4, false, 1, 0, 0, 15, ""},
        {"checksum", 56, 8, false, 1, 0, 0, 255, ""}}},
      {kCanArm, "ARM", 8, 0,
       {{"arm_request", 0, 2, false, 1, 0, 0, 2, ""},
        {"counter", 44, 4, false, 1, 0, 0, 15, ""},
        {"checksum", 56, 8, false, 1, 0, 0, 255, ""}}},
      {kCanHeartbeat, "CONTROLLER_HEARTBEAT", 1, 100, {{"nmt_state", 0, 7, false, 1, 0, 0, 127, ""}}},
      {kCanMotion, "MOTION", 8, 20,
       {{"speed", 0, 16, true, 0.001, 0, -5, 5, "m/s"},
        {"yaw_rate", 16, 16, true, 0.0001, 0, -1.5, 1.5, "rad/s"},
        {"counter", 32, 4, false, 1, 0, 0, 15, ""},
        {"fault_flags", 40, 16, false, 1, 0, 0, 65535, ""}}},
      {kCanPoseIncrement, "POSE_INCREMENT", 8, 20,
       {{"dx", 0, 16, true, 0.0001, 0, -3.2768, 3.2767, "m"},
        {"dy", 16, 16, true, 0.0001, 0, -3.2768, 3.2767, "m"},
        {"dyaw", 32, 16, true, 0.0001, 0, -3.2768, 3.2767, "rad"}}},
      {kCanBattery, "BATTERY", 8, 100,
       {{"state_of_charge", 0, 8, false, 0.5, 0, 0, 100, "%"},
        {"voltage", 8, 16, false, 0.01, 0, 0, 655.35, "V"},
        {"current", 24, 16, true, 0.1, 0, -3276.8, 3276.7, "A"}}},
      {kCanValidationStatus, "VALIDATION_STATUS", 8, 100,
       {{"violations", 0, 16, false, 1, 0, 0, 65535, ""},
        {"last_rule", 16, 8, false, 1, 0, 0, 255, ""},
        {"armed", 24, 2, false, 1, 0, 0, 2, ""},
        {"safe_stop", 26, 1, false, 1, 0, 0, 1, ""}}},
  };
  return messages;
}

const CanMessageSpec* FindCanMessage(uint32_t id) {
  for (const auto& m : SeleneCanMessages())
    if (m.id == id) return &m;
  return nullptr;
}

const CanSignal& FindCanSignal(const CanMessageSpec& m, const std::string& name) {
  for (const auto& s : m.signals)
    if (name == s.name) return s;
  throw Error(fmt::format("CAN message {} has no signal '{}'", m.name, name));
}

uint64_t GetRawSignal(const uint8_t* data, int start, int length) {
  uint64_t v = 0;
  for (int k = 0; k < length; ++k) {
    const int bit = start + k;
    v |= static_cast<uint64_t>((data[bit / 8] >> (bit % 8)) & 1u) << k;
  }
  return v;
}

void SetRawSignal(uint8_t* data, int start, int length, uint64_t raw) {
  for (int k = 0; k < length; ++k) {
    const int bit = start + k;
    const auto mask = static_cast<uint8_t>(1u << (bit % 8));
    if ((raw >> k) & 1u) {
      data[bit / 8] |= mask;
    } else {
      data[bit / 8] &= static_cast<uint8_t>(~mask);
    }
  }
}

double DecodeSignal(const CanSignal& s, const uint8_t* data) {
  uint64_t raw = GetRawSignal(data, s.start_bit, s.length);
  double v;
  if (s.is_signed && s.length < 64 && ((raw >> (s.length - 1)) & 1u)) {
    v = static_cast<double>(static_cast<int64_t>(raw) - (int64_t{1} << s.length));
  } else {
    v = static_cast<double>(raw);
  }
  return v * s.factor + s.offset;
}

void EncodeSignal(const CanSignal& s, double value, uint8_t* data) {
  if (!std::isfinite(value)) value = 0;
  value = std::fmin(std::fmax(value, s.min), s.max);
  int64_t raw = std::llround((value - s.offset) / s.factor);
  if (raw < 0) raw += int64_t{1} << s.length;
  SetRawSignal(data, s.start_bit, s.length, static_cast<uint64_t>(raw));
}

uint8_t Crc8SaeJ1850(const uint8_t* data, size_t n) {
  uint8_t crc = 0xFF;
  for (size_t i = 0; i < n; ++i) {
    crc ^= data[i];
    for (int b = 0; b < 8; ++b) crc = static_cast<uint8_t>(crc & 0x80 ? (crc << 1) ^ 0x1D : crc << 1);
  }
  return static_cast<uint8_t>(crc ^ 0xFF);
}

namespace {

CanFrame Framed(uint32_t id) {
  CanFrame f;
  f.id = id;
  f.dlc = FindCanMessage(id)->dlc;
  return f;
}

void Seal(CanFrame* f, int counter) {
  const CanMessageSpec& m = *FindCanMessage(f->id);
  SetRawSignal(f->data.data(), FindCanSignal(m, "counter").start_bit, 4, static_cast<uint64_t>(counter & 15));
  f->data[7] = Crc8SaeJ1850(f->data.data(), 7);
}

}  // namespace

CanFrame EncodeCmdVel(const CmdVel& c) {
  CanFrame f = Framed(kCanCmdVel);
  const CanMessageSpec& m = *FindCanMessage(kCanCmdVel);
  EncodeSignal(FindCanSignal(m, "linear_velocity"), c.linear_velocity, f.data.data());
  EncodeSignal(FindCanSignal(m, "yaw_rate"), c.yaw_rate, f.data.data());
  EncodeSignal(FindCanSignal(m, "ride_height"), c.ride_height, f.data.data());
  EncodeSignal(FindCanSignal(m, "mode"), c.mode, f.data.data());
  Seal(&f, c.counter);
  return f;
}

CanFrame EncodeArm(ArmRequest r, int counter) {
  CanFrame f = Framed(kCanArm);
  SetRawSignal(f.data.data(), 0, 2, static_cast<uint64_t>(r));
  Seal(&f, counter);
  return f;
}

CanFrame EncodeHeartbeat(uint8_t nmt_state) {
  CanFrame f = Framed(kCanHeartbeat);
  f.data[0] = static_cast<uint8_t>(nmt_state & 0x7F);
  return f;
}

CmdVel DecodeCmdVel(const CanFrame& f) {
  const CanMessageSpec& m = *FindCanMessage(kCanCmdVel);
  CmdVel c;
  c.linear_velocity = DecodeSignal(FindCanSignal(m, "linear_velocity"), f.data.data());
  c.yaw_rate = DecodeSignal(FindCanSignal(m, "yaw_rate"), f.data.data());
  c.ride_height = DecodeSignal(FindCanSignal(m, "ride_height"), f.data.data());
  c.mode = static_cast<int>(GetRawSignal(f.data.data(), 40, 4));
  c.counter = static_cast<int>(GetRawSignal(f.data.data(), 44, 4));
  return c;
}

namespace {
const CanSignal& Signal(uint32_t id, const char* name) { return FindCanSignal(*FindCanMessage(id), name); }
}  // namespace

CanFrame EncodeMotion(double speed, double yaw_rate, int counter, uint16_t fault_flags) {
  static const CanSignal &s_speed = Signal(kCanMotion, "speed"), &s_yaw = Signal(kCanMotion, "yaw_rate"),
                         &s_counter = Signal(kCanMotion, "counter"), &s_faults = Signal(kCanMotion, "fault_flags");
  CanFrame f = Framed(kCanMotion);
  EncodeSignal(s_speed, speed, f.data.data());
  EncodeSignal(s_yaw, yaw_rate, f.data.data());
  EncodeSignal(s_counter, counter & 15, f.data.data());
  EncodeSignal(s_faults, fault_flags, f.data.data());
  return f;
}

CanFrame EncodePoseIncrement(double dx, double dy, double dyaw) {
  static const CanSignal &s_dx = Signal(kCanPoseIncrement, "dx"), &s_dy = Signal(kCanPoseIncrement, "dy"),
                         &s_dyaw = Signal(kCanPoseIncrement, "dyaw");
  CanFrame f = Framed(kCanPoseIncrement);
  EncodeSignal(s_dx, dx, f.data.data());
  EncodeSignal(s_dy, dy, f.data.data());
  EncodeSignal(s_dyaw, dyaw, f.data.data());
  return f;
}

CanFrame EncodeBattery(double soc_percent, double voltage, double current) {
  static const CanSignal &s_soc = Signal(kCanBattery, "state_of_charge"), &s_v = Signal(kCanBattery, "voltage"),
                         &s_i = Signal(kCanBattery, "current");
  CanFrame f = Framed(kCanBattery);
  EncodeSignal(s_soc, soc_percent, f.data.data());
  EncodeSignal(s_v, voltage, f.data.data());
  EncodeSignal(s_i, current, f.data.data());
  return f;
}

CanFrame EncodeValidationStatus(uint64_t violations, int last_rule, int armed, bool safe_stop) {
  static const CanSignal &s_n = Signal(kCanValidationStatus, "violations"),
                         &s_rule = Signal(kCanValidationStatus, "last_rule"),
                         &s_armed = Signal(kCanValidationStatus, "armed"),
                         &s_stop = Signal(kCanValidationStatus, "safe_stop");
  CanFrame f = Framed(kCanValidationStatus);
  EncodeSignal(s_n, static_cast<double>(std::min<uint64_t>(violations, 65535)), f.data.data());
  EncodeSignal(s_rule, last_rule, f.data.data());
  EncodeSignal(s_armed, armed, f.data.data());
  EncodeSignal(s_stop, safe_stop ? 1 : 0, f.data.data());
  return f;
}

std::optional<CanFrame> ParseCandumpLine(const std::string& line, std::string* error) {
  // (SECONDS.MICROS) IFACE ID#DATA  or  ID#R  ; error frames carry 0x20000000
  CanFrame f;
  const size_t open = line.find('('), close = line.find(')');
  if (open != 0 || close == std::string::npos) {
    *error = "expected '(timestamp)' at the start";
    return std::nullopt;
  }
  try {
    size_t used = 0;
    f.timestamp_s = std::stod(line.substr(1, close - 1), &used);
    if (used != close - 1) throw std::invalid_argument("ts");
  } catch (const std::exception&) {
    *error = "bad timestamp";
    return std::nullopt;
  }
  if (!std::isfinite(f.timestamp_s)) {  // stod reads "nan" and "inf"
    *error = "bad timestamp: not a finite number";
    return std::nullopt;
  }
  std::istringstream rest(line.substr(close + 1));
  std::string iface, frame;
  if (!(rest >> iface >> frame)) {
    *error = "expected 'interface ID#DATA' after the timestamp";
    return std::nullopt;
  }
  const size_t hash = frame.find('#');
  if (hash == std::string::npos || (hash != 3 && hash != 8)) {
    *error = fmt::format("'{}': expected a 3- or 8-digit hex id before '#'", frame);
    return std::nullopt;
  }
  uint32_t id = 0;
  for (size_t k = 0; k < hash; ++k) {
    const char c = frame[k];
    const int d = std::isxdigit(static_cast<unsigned char>(c)) ? std::stoi(std::string(1, c), nullptr, 16) : -1;
    if (d < 0) {
      *error = fmt::format("'{}': id is not hex", frame);
      return std::nullopt;
    }
    id = id * 16 + static_cast<uint32_t>(d);
  }
  f.extended = hash == 8;
  f.error = (id & 0x20000000u) != 0;
  f.id = id & (f.extended ? 0x1FFFFFFFu : 0x7FFu);
  std::string data = frame.substr(hash + 1);
  if (!data.empty() && (data[0] == 'R' || data[0] == 'r')) {
    f.remote = true;
    return f;
  }
  if (data.size() % 2 != 0 || data.size() > 16) {
    *error = fmt::format("'{}': data must be 0..8 bytes of two hex digits", frame);
    return std::nullopt;
  }
  f.dlc = static_cast<uint8_t>(data.size() / 2);
  for (size_t k = 0; k < f.dlc; ++k) {
    const std::string byte = data.substr(2 * k, 2);
    if (!std::isxdigit(static_cast<unsigned char>(byte[0])) || !std::isxdigit(static_cast<unsigned char>(byte[1]))) {
      *error = fmt::format("'{}': data is not hex", frame);
      return std::nullopt;
    }
    f.data[k] = static_cast<uint8_t>(std::stoi(byte, nullptr, 16));
  }
  return f;
}

std::string FormatCandumpLine(const CanFrame& f, const std::string& iface) {
  std::string data;
  // a frame holds 8 bytes whatever its DLC says (the validator flags a DLC
  // beyond 8 with this text)
  for (int k = 0; k < std::min<int>(f.dlc, 8); ++k) data += fmt::format("{:02X}", f.data[k]);
  const uint32_t id = f.id | (f.error ? 0x20000000u : 0u);
  return fmt::format("({:.6f}) {} {}#{}", f.timestamp_s, iface,
                     f.extended || f.error ? fmt::format("{:08X}", id) : fmt::format("{:03X}", id),
                     f.remote ? std::string("R") : data);
}

}  // namespace selene::io
