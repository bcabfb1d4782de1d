// SocketCAN transport: a raw CAN socket (classic CAN) on an interface,
// non-blocking, with the kernel's receive timestamps, id filters, error
// frames, and recovery when the interface goes down and comes back up (or
// the controller goes bus-off and restarts). Linux only; where the kernel
// has no AF_CAN the constructor says so.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "selene/io/can.h"

namespace selene::io {

struct SocketCanStats {
  uint64_t received = 0, sent = 0, send_failed = 0, error_frames = 0, bus_off = 0, reopened = 0;
};

class SocketCan {
 public:
  // Throws selene::Error naming the interface and the reason.
  explicit SocketCan(const std::string& interface);
  ~SocketCan();
  SocketCan(const SocketCan&) = delete;
  SocketCan& operator=(const SocketCan&) = delete;

  // Accept only these (id, mask) pairs (plus error frames); empty: all.
  void SetFilters(const std::vector<std::pair<uint32_t, uint32_t>>& id_masks);
  // The next frame, without waiting; false when none is queued. Error
  // frames come through with error = true (bus-off counted).
  bool Receive(CanFrame* frame);
  // Without waiting; false (and counted) when the interface cannot take it.
  bool Send(const CanFrame& frame);
  // After the interface went down: try to open it again (cheap when up).
  void Recover();
  const SocketCanStats& stats() const { return stats_; }
  const std::string& interface() const { return interface_; }

 private:
  void Open();
  std::string interface_;
  int fd_ = -1;
  bool down_ = false;
  std::vector<std::pair<uint32_t, uint32_t>> filters_;
  SocketCanStats stats_;
};

}  // namespace selene::io
