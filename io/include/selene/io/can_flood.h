// Flood traffic for stress tests of the CAN command input (`selene can
// flood` sends it; the tests feed it to the validator): a repeating mix of
// frames the validator must take and frames it must drop, each tagged with
// what it is, so that a test can account for every frame by its kind; and
// the paced sender that puts it on a bus in batches.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>

#include "selene/io/can.h"
#include "selene/runtime/loop_clock.h"

namespace selene::io {

// Frames per second of a saturated 1 Mbit/s classic CAN bus. A base-format
// (11-bit id) data frame with 8 data bytes has start of frame 1 + id 11 +
// RTR 1 + IDE 1 + r0 1 + DLC 4 + data 64 + CRC 15 = 98 bit-stuffed bits,
// then CRC delimiter 1 + ACK slot 1 + ACK delimiter 1 + end of frame 7 +
// intermission 3 = 13 more: 111 bits with no stuff bit. Stuffing inserts a
// bit after five equal ones, at most floor((98 - 1) / 4) = 24 in those 98
// bits: 135 bits (the worst case (34 + 8 s + 13 + floor((34 + 8 s - 1) / 4))
// bits for s data bytes of Davis, Burns, Bril and Lukkien, "Controller Area
// Network (CAN) schedulability analysis: refuted, revisited and revised",
// Real-Time Systems 35, 2007). At 1 Mbit/s: 7407 (worst-case stuffing) to
// 9009 (none) frames/s. 9000, just under the ceiling, is a full bus of
// 8-byte frames whatever their stuff bits. The receiver's work is per frame,
// so frames/s is what loads it; in bits, the garbage mix below is lighter
// than that (its cut frames are shorter, an extended id adds 20 bits, and
// its error frames are a controller's reports, not bus traffic): about 0.9
// Mbit/s before stuffing.
inline constexpr double kCanFullBusFramesPerS = 9000;

enum class FloodKind {
  kValid,        // CMD_VEL, standstill, counter in sequence, checksum right
  kWrongDlc,     // a CMD_VEL cut to 1..7 bytes
  kUnknownId,    // base ids 0x300..0x3FF and extended ids, none in selene.dbc
  kBadChecksum,  // a CMD_VEL with its checksum byte flipped
  kBadCounter,   // a sealed CMD_VEL whose counter skips one value
  kOutOfRange,   // a sealed CMD_VEL with yaw_rate 2 rad/s (DBC range 1.5)
  kErrorFrame,   // CAN_ERR_FLAG, controller problem: rx warning
  kCount
};
const char* FloodKindName(FloodKind k);

// The mix, deterministic: per 12 frames 6 valid and one of each other kind
// (garbage), or valid frames only. Frames dropped before the validator
// reads their counter (wrong DLC, bad checksum) are extra frames on the
// bus, not taken out of the sequence: the counter rule sees one skip per
// kBadCounter frame and nothing else. Plain state, no allocation.
class CanFloodMix {
 public:
  explicit CanFloodMix(bool garbage) : garbage_(garbage) {}
  // The next frame (timestamp 0) and its kind.
  CanFrame Next(FloodKind* kind);

 private:
  bool garbage_;
  uint64_t n_ = 0;
  int counter_ = 0;          // the next CMD_VEL counter in sequence
  uint32_t noise_ = 12345;   // payload of the unknown ids (an LCG)
};

// A flood: rate_hz * seconds frames of the mix, frame k handed over no
// earlier than k / rate_hz after the start. A batch goes once min_batch
// frames are due (or the last ones), at most kCanFloodMaxBatch at a time:
// frames leave in bursts of a few ms, at the rate on average. One system
// call per batch (sendmmsg) instead of one per frame is what lets a sender
// reach the bus rate under user-mode-linux, where each call is slow.
inline constexpr size_t kCanFloodMaxBatch = 64;

struct CanFloodPlan {
  double rate_hz = kCanFullBusFramesPerS;  // 1 .. 1e6
  double seconds = 3;                      // > 0, at most an hour
  bool garbage = true;                     // the stress mix, else valid frames only
  int min_batch = 16;                      // 1 .. kCanFloodMaxBatch
};
// Throws selene::Error naming the value and its range; returns the frame count.
int64_t CheckCanFloodPlan(const CanFloodPlan& plan);

struct CanFloodResult {
  int64_t sent = 0;
  int64_t refused = 0;  // frames the bus did not take at once (offered again)
  int64_t batches = 0;  // calls of send
  std::array<uint64_t, static_cast<int>(FloodKind::kCount)> by_kind{};  // of the frames sent
  int64_t wall_ns = 0;  // from the start to the last batch taken
};

// Hands up to n (<= kCanFloodMaxBatch) frames to the bus; returns how many
// it took, in order (the rest are offered again).
using CanBatchSend = std::function<size_t(const CanFrame* frames, size_t n)>;

// Sends the plan on `send`, paced by `clock`. Throws selene::Error on a bad
// plan, or when the bus takes no frame for a second.
CanFloodResult SendCanFlood(const CanFloodPlan& plan, const CanBatchSend& send, LoopClock* clock);

}  // namespace selene::io
