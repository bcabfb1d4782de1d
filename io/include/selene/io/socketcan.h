// SocketCAN transport: a raw CAN socket (classic CAN) on an interface,
// non-blocking, with the kernel's receive timestamps, id filters, error
// frames, and recovery when the interface goes down and comes back up (or
// the controller goes bus-off and restarts). Linux only; where the kernel
// has no AF_CAN the constructor says so.
//
// Frames the kernel could not queue because the socket's receive buffer was
// full are counted too (SO_RXQ_OVFL, and SO_MEMINFO's drop count for the
// drops after the last frame read), so that the frames received plus the
// frames dropped account for every frame the socket was offered. Batches
// (recvmmsg, sendmmsg) take many frames per system call.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "selene/io/can.h"

namespace selene::io {

struct SocketCanOptions {
  // SO_RCVBUF in bytes (the kernel doubles it for its bookkeeping); 0: the
  // system default. Beyond net.core.rmem_max it takes CAP_NET_ADMIN
  // (SO_RCVBUFFORCE); without it the socket keeps what it was granted.
  int receive_buffer_bytes = 0;
  // false: a socket that only sends (no frames queued for it at all).
  bool receive = true;
};

struct SocketCanStats {
  uint64_t received = 0, sent = 0, send_failed = 0, error_frames = 0, bus_off = 0, reopened = 0;
  // frames the kernel dropped for this socket because its receive queue was
  // full, since it was opened (summed over reopens)
  uint64_t kernel_dropped = 0;
  int receive_buffer_bytes = 0;  // as granted (SO_RCVBUF read back)
};

class SocketCan {
 public:
  // The most frames one ReceiveBatch or SendBatch call moves.
  static constexpr size_t kMaxBatch = 64;

  // Throws selene::Error naming the interface and the reason.
  explicit SocketCan(const std::string& interface, const SocketCanOptions& options = {});
  ~SocketCan();
  SocketCan(const SocketCan&) = delete;
  SocketCan& operator=(const SocketCan&) = delete;

  // Accept only these (id, mask) pairs (plus error frames); empty: all.
  void SetFilters(const std::vector<std::pair<uint32_t, uint32_t>>& id_masks);
  // The next frame, without waiting; false when none is queued. Error
  // frames come through with error = true (bus-off counted).
  bool Receive(CanFrame* frame);
  // Up to min(max, kMaxBatch) queued frames in one system call, without
  // waiting; returns how many (0: none queued). Never allocates.
  size_t ReceiveBatch(CanFrame* frames, size_t max);
  // Without waiting; false (and counted) when the interface cannot take it.
  bool Send(const CanFrame& frame);
  // Up to min(n, kMaxBatch) frames in one system call, without waiting;
  // returns how many the kernel took, in order. The others count as
  // send_failed (a frame offered again counts once per refusal).
  size_t SendBatch(const CanFrame* frames, size_t n);
  // After the interface went down: try to open it again (cheap when up).
  void Recover();
  // Brings stats().kernel_dropped up to date with the kernel's own count
  // (SO_MEMINFO): drops after the last frame read carry no SO_RXQ_OVFL.
  void RefreshKernelDrops();
  const SocketCanStats& stats() const { return stats_; }
  const std::string& interface() const { return interface_; }

 private:
  struct Buffers;
  void Open();
  void CountDrops(uint32_t kernel_count);
  void CountReceived(const CanFrame& f, bool bus_off);
  std::string interface_;
  SocketCanOptions options_;
  int fd_ = -1;
  bool down_ = false;
  uint32_t drops_seen_ = 0;  // the kernel's cumulative count on this socket
  std::vector<std::pair<uint32_t, uint32_t>> filters_;
  std::unique_ptr<Buffers> buf_;
  SocketCanStats stats_;
};

}  // namespace selene::io
