// Selene's CAN protocol (io/can/selene.dbc) as a codec: the message and
// signal table, little-endian (Intel) signal packing with scale, offset and
// range, CRC-8/SAE-J1850 checksums and the candump -l log format. Plain
// data; the SocketCAN transport and the validator build on it.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace selene::io {

// Classic CAN frame as it arrives (timestamp: the kernel's receive time, s).
struct CanFrame {
  uint32_t id = 0;  // 11-bit, or 29-bit when extended
  bool extended = false, remote = false, error = false;
  uint8_t dlc = 0;
  std::array<uint8_t, 8> data{};
  double timestamp_s = 0;
};

struct CanSignal {
  const char* name;
  int start_bit, length;  // Intel byte order: start is the least significant bit
  bool is_signed;
  double factor, offset, min, max;
  const char* unit;
};

struct CanMessageSpec {
  uint32_t id;
  const char* name;
  uint8_t dlc;
  int cycle_ms;  // GenMsgCycleTime; 0: on event
  std::vector<CanSignal> signals;
};

// Message ids (io/can/selene.dbc).
inline constexpr uint32_t kCanCmdVel = 0x100, kCanArm = 0x101, kCanHeartbeat = 0x710, kCanMotion = 0x200,
                          kCanPoseIncrement = 0x201, kCanBattery = 0x202, kCanValidationStatus = 0x203;

const std::vector<CanMessageSpec>& SeleneCanMessages();
const CanMessageSpec* FindCanMessage(uint32_t id);
const CanSignal& FindCanSignal(const CanMessageSpec& m, const std::string& name);

// Raw bits and physical values. Encode rounds to the nearest step and
// clamps to the signal's range.
uint64_t GetRawSignal(const uint8_t* data, int start_bit, int length);
void SetRawSignal(uint8_t* data, int start_bit, int length, uint64_t raw);
double DecodeSignal(const CanSignal& s, const uint8_t* data);
void EncodeSignal(const CanSignal& s, double value, uint8_t* data);

// CRC-8/SAE-J1850: polynomial 0x1D, initial 0xFF, final XOR 0xFF
// (check value 0x4B for "123456789").
uint8_t Crc8SaeJ1850(const uint8_t* data, size_t n);

struct CmdVel {
  double linear_velocity = 0, yaw_rate = 0, ride_height = 0;
  int mode = 0, counter = 0;
};
enum class ArmRequest { kDisarm = 0, kArm = 1, kEstop = 2 };

// Frames with the counter and checksum filled in.
CanFrame EncodeCmdVel(const CmdVel& c);
CanFrame EncodeArm(ArmRequest r, int counter);
CanFrame EncodeHeartbeat(uint8_t nmt_state);
CmdVel DecodeCmdVel(const CanFrame& f);
// The simulator's telemetry frames (signal lookups done once, not per frame).
CanFrame EncodeMotion(double speed, double yaw_rate, int counter, uint16_t fault_flags = 0);
CanFrame EncodePoseIncrement(double dx, double dy, double dyaw);
CanFrame EncodeBattery(double state_of_charge_percent, double voltage, double current);
CanFrame EncodeValidationStatus(uint64_t violations, int last_rule, int armed, bool safe_stop);

// One line of `candump -l` ("(1700000000.123456) vcan0 100#0011223344"),
// or nullopt with *error set when it cannot be read.
std::optional<CanFrame> ParseCandumpLine(const std::string& line, std::string* error);
std::string FormatCandumpLine(const CanFrame& f, const std::string& interface);

}  // namespace selene::io
