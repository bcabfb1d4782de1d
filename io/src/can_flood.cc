#include "selene/io/can_flood.h"

#include <algorithm>
#include <cmath>

#include "selene/runtime/check.h"

namespace selene::io {
namespace {

constexpr FloodKind kCycle[12] = {FloodKind::kValid, FloodKind::kUnknownId,   FloodKind::kValid, FloodKind::kWrongDlc,
                                  FloodKind::kValid, FloodKind::kBadChecksum, FloodKind::kValid, FloodKind::kBadCounter,
                                  FloodKind::kValid, FloodKind::kOutOfRange,  FloodKind::kValid, FloodKind::kErrorFrame};

// linux/can/error.h: CAN_ERR_CRTL (controller problems) in the id,
// CAN_ERR_CRTL_RX_WARNING in data[1]
constexpr uint32_t kErrClassController = 0x004;
constexpr uint8_t kErrRxWarning = 0x04;

CanFrame Standstill(int counter) {
  CmdVel c;
  c.mode = 1;
  c.counter = counter;
  return EncodeCmdVel(c);
}

}  // namespace

const char* FloodKindName(FloodKind k) {
  static const char* kNames[] = {"valid",     "wrong_dlc",    "unknown_id", "bad_checksum",
                                 "bad_counter", "out_of_range", "error_frame"};
  return kNames[static_cast<int>(k)];
}

CanFrame CanFloodMix::Next(FloodKind* kind) {
  const FloodKind k = garbage_ ? kCycle[n_ % 12] : FloodKind::kValid;
  const uint64_t n = n_++;
  *kind = k;
  CanFrame f;
  switch (k) {
    case FloodKind::kValid:
      f = Standstill(counter_);
      counter_ = (counter_ + 1) & 15;
      break;
    case FloodKind::kWrongDlc:
      f = Standstill(counter_);  // dropped before its counter is read: not in the sequence
      f.dlc = static_cast<uint8_t>(1 + (n / 12) % 7);
      break;
    case FloodKind::kUnknownId:
      if ((n / 12) % 2 == 0) {
        f.id = 0x300 + static_cast<uint32_t>((n / 12) % 0x100);
      } else {
        f.extended = true;
        f.id = 0x18FF0000u | static_cast<uint32_t>((n / 12) & 0xFFFF);
      }
      f.dlc = 8;
      for (auto& b : f.data) {
        noise_ = noise_ * 1664525u + 1013904223u;
        b = static_cast<uint8_t>(noise_ >> 24);
      }
      break;
    case FloodKind::kBadChecksum:
      f = Standstill(counter_);  // dropped before its counter is read: not in the sequence
      f.data[7] ^= 0x5A;
      break;
    case FloodKind::kBadCounter:
      f = Standstill((counter_ + 1) & 15);  // one value skipped, as if a frame were lost
      counter_ = (counter_ + 2) & 15;
      break;
    case FloodKind::kOutOfRange: {
      f = Standstill(counter_);  // in sequence: its counter is read before its range
      counter_ = (counter_ + 1) & 15;
      static const CanSignal& yaw = FindCanSignal(*FindCanMessage(kCanCmdVel), "yaw_rate");
      SetRawSignal(f.data.data(), yaw.start_bit, yaw.length, 20000);  // 2 rad/s
      f.data[7] = Crc8SaeJ1850(f.data.data(), 7);
      break;
    }
    case FloodKind::kErrorFrame:
      f.error = true;
      f.id = kErrClassController;
      f.dlc = 8;
      f.data[1] = kErrRxWarning;
      break;
    case FloodKind::kCount:
      break;
  }
  return f;
}

int64_t CheckCanFloodPlan(const CanFloodPlan& p) {
  SELENE_THROW_UNLESS(std::isfinite(p.rate_hz) && p.rate_hz >= 1 && p.rate_hz <= 1e6,
                      "flood rate {} frames/s: expected 1 .. 1e6", p.rate_hz);
  SELENE_THROW_UNLESS(std::isfinite(p.seconds) && p.seconds > 0 && p.seconds <= 3600,
                      "flood duration {} s: expected more than 0, at most 3600", p.seconds);
  SELENE_THROW_UNLESS(p.min_batch >= 1 && p.min_batch <= static_cast<int>(kCanFloodMaxBatch),
                      "flood batch of {} frames: expected 1 .. {}", p.min_batch, kCanFloodMaxBatch);
  const auto total = static_cast<int64_t>(std::llround(p.rate_hz * p.seconds));
  SELENE_THROW_UNLESS(total >= 1, "a flood of {} frames/s for {} s is not a single frame", p.rate_hz, p.seconds);
  return total;
}

CanFloodResult SendCanFlood(const CanFloodPlan& plan, const CanBatchSend& send, LoopClock* clock) {
  const int64_t total = CheckCanFloodPlan(plan);
  constexpr int64_t kStuckNs = 1'000'000'000, kRetryNs = 200'000;
  CanFloodMix mix(plan.garbage);
  // frame k is due at start + k / rate
  const int64_t start = clock->NowNs();
  const auto due_ns = [&](int64_t k) { return start + static_cast<int64_t>(static_cast<double>(k) * 1e9 / plan.rate_hz); };
  // frames made but not yet taken stay at the front, in order
  std::array<CanFrame, kCanFloodMaxBatch> batch;
  std::array<FloodKind, kCanFloodMaxBatch> kinds{};
  size_t pending = 0;
  CanFloodResult r;
  int64_t last_progress = start;
  while (r.sent < total) {
    const int64_t now = clock->NowNs();
    // frames due by now, counted as due_ns counts them (so that waking at
    // due_ns(k) always finds frame k due)
    int64_t due = std::min<int64_t>(
        total, static_cast<int64_t>(std::floor(static_cast<double>(now - start) * 1e-9 * plan.rate_hz)) + 1);
    while (due < total && due_ns(due) <= now) ++due;
    while (due > 0 && due_ns(due - 1) > now) --due;
    if (due - r.sent < plan.min_batch && due < total) {
      clock->SleepUntilNs(due_ns(std::min<int64_t>(total - 1, r.sent + plan.min_batch - 1)));
      continue;
    }
    const auto n = static_cast<size_t>(std::min<int64_t>(due - r.sent, static_cast<int64_t>(kCanFloodMaxBatch)));
    for (; pending < n; ++pending) batch[pending] = mix.Next(&kinds[pending]);
    const size_t took = std::min(send(batch.data(), n), n);
    ++r.batches;
    for (size_t k = 0; k < took; ++k) ++r.by_kind[static_cast<int>(kinds[k])];
    r.refused += static_cast<int64_t>(n - took);
    for (size_t k = took; k < pending; ++k) {
      batch[k - took] = batch[k];
      kinds[k - took] = kinds[k];
    }
    pending -= took;
    r.sent += static_cast<int64_t>(took);
    if (took > 0) {
      last_progress = clock->NowNs();
      r.wall_ns = last_progress - start;
    } else {
      SELENE_THROW_UNLESS(clock->NowNs() - last_progress < kStuckNs,
                          "the bus took no frame for a second ({} of {} sent)", r.sent, total);
    }
    if (took < n) clock->SleepUntilNs(clock->NowNs() + kRetryNs);  // a full queue: let it drain
  }
  return r;
}

}  // namespace selene::io
