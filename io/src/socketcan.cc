#include "selene/io/socketcan.h"

#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <linux/sock_diag.h>
#include <net/if.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/uio.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstring>

#include "selene/runtime/check.h"

namespace selene::io {

// recvmmsg/sendmmsg arrays, allocated once with the socket.
struct SocketCan::Buffers {
  // each message's control data: its receive time and the drop count
  static constexpr size_t kControl = CMSG_SPACE(sizeof(timespec)) + CMSG_SPACE(sizeof(uint32_t));
  std::array<can_frame, kMaxBatch> rx_frames{}, tx_frames{};
  std::array<iovec, kMaxBatch> rx_iov{}, tx_iov{};
  std::array<mmsghdr, kMaxBatch> rx_msgs{}, tx_msgs{};
  alignas(cmsghdr) std::array<std::array<char, kControl>, kMaxBatch> control{};
};

namespace {

bool InterfaceGone(int e) { return e == ENETDOWN || e == ENODEV; }

can_frame Pack(const CanFrame& f) {
  can_frame frame{};
  frame.can_id = f.error ? (f.id & CAN_ERR_MASK) | CAN_ERR_FLAG
                         : f.id | (f.extended ? CAN_EFF_FLAG : 0u) | (f.remote ? CAN_RTR_FLAG : 0u);
  frame.can_dlc = std::min<uint8_t>(f.dlc, 8);
  std::memcpy(frame.data, f.data.data(), frame.can_dlc);
  return frame;
}

// The frame and what came with it: the kernel's receive time, and (after
// drops) the socket's cumulative drop count, *drops untouched without one.
void Unpack(const can_frame& frame, msghdr* msg, CanFrame* out, uint32_t* drops, bool* have_drops) {
  *out = {};
  out->extended = (frame.can_id & CAN_EFF_FLAG) != 0;
  out->remote = (frame.can_id & CAN_RTR_FLAG) != 0;
  out->error = (frame.can_id & CAN_ERR_FLAG) != 0;
  out->id = frame.can_id & (out->extended ? CAN_EFF_MASK : CAN_SFF_MASK);
  out->dlc = std::min<uint8_t>(frame.can_dlc, 8);
  std::memcpy(out->data.data(), frame.data, out->dlc);
  for (cmsghdr* c = CMSG_FIRSTHDR(msg); c; c = CMSG_NXTHDR(msg, c)) {
    if (c->cmsg_level != SOL_SOCKET) continue;
    if (c->cmsg_type == SO_TIMESTAMPNS) {
      timespec ts;
      std::memcpy(&ts, CMSG_DATA(c), sizeof ts);
      out->timestamp_s = static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
    } else if (c->cmsg_type == SO_RXQ_OVFL) {
      std::memcpy(drops, CMSG_DATA(c), sizeof *drops);
      *have_drops = true;
    }
  }
}

}  // namespace

SocketCan::SocketCan(const std::string& interface, const SocketCanOptions& options)
    : interface_(interface), options_(options), buf_(std::make_unique<Buffers>()) {
  SELENE_THROW_UNLESS(!interface.empty() && interface.size() < IFNAMSIZ, "CAN interface name '{}' is not valid",
                      interface);
  SELENE_THROW_UNLESS(options.receive_buffer_bytes >= 0, "CAN interface {}: receive buffer of {} bytes", interface,
                      options.receive_buffer_bytes);
  Open();
}

SocketCan::~SocketCan() {
  if (fd_ >= 0) close(fd_);
}

void SocketCan::Open() {
  const int fd = socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  SELENE_THROW_UNLESS(fd >= 0, "CAN interface {}: {}{}", interface_, std::strerror(errno),
                      errno == EAFNOSUPPORT ? " (this kernel has no SocketCAN; use a vcan interface in a VM or "
                                              "user-mode-linux guest)"
                                            : "");
  ifreq ifr{};
  std::strncpy(ifr.ifr_name, interface_.c_str(), IFNAMSIZ - 1);
  if (ioctl(fd, SIOCGIFINDEX, &ifr) < 0) {
    const int e = errno;
    close(fd);
    throw Error(fmt::format("CAN interface {}: {}", interface_, std::strerror(e)));
  }
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = ifr.ifr_ifindex;
  const int on = 1;
  setsockopt(fd, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on);  // kernel receive times
  setsockopt(fd, SOL_SOCKET, SO_RXQ_OVFL, &on, sizeof on);     // the drop count with each frame
  if (options_.receive_buffer_bytes > 0) {
    // the kernel doubles what it is asked for; past rmem_max only with
    // CAP_NET_ADMIN, else the socket keeps what SO_RCVBUF granted
    const int want = options_.receive_buffer_bytes;
    setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &want, sizeof want);
    int got = 0;
    socklen_t len = sizeof got;
    if (getsockopt(fd, SOL_SOCKET, SO_RCVBUF, &got, &len) == 0 && got / 2 < want)
      setsockopt(fd, SOL_SOCKET, SO_RCVBUFFORCE, &want, sizeof want);
  }
  {
    int got = 0;
    socklen_t len = sizeof got;
    if (getsockopt(fd, SOL_SOCKET, SO_RCVBUF, &got, &len) == 0) stats_.receive_buffer_bytes = got;
  }
  if (!options_.receive) {
    // no filters at all: the kernel queues nothing for this socket
    const can_err_mask_t none = 0;
    setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &none, sizeof none);
    setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, nullptr, 0);
  } else {
    const can_err_mask_t errors = CAN_ERR_MASK;  // every error class
    setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &errors, sizeof errors);
    if (!filters_.empty()) {
      std::vector<can_filter> f;
      for (const auto& [id, mask] : filters_) f.push_back({id, mask});
      setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, f.data(), static_cast<socklen_t>(f.size() * sizeof(can_filter)));
    }
  }
  if (bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) < 0) {
    const int e = errno;
    close(fd);
    throw Error(fmt::format("CAN interface {}: bind: {}", interface_, std::strerror(e)));
  }
  if (fd_ >= 0) {
    RefreshKernelDrops();  // the old socket's last drops, before its count is gone
    close(fd_);
  }
  fd_ = fd;
  drops_seen_ = 0;  // a new socket counts from zero
  down_ = false;
}

void SocketCan::SetFilters(const std::vector<std::pair<uint32_t, uint32_t>>& id_masks) {
  filters_ = id_masks;
  std::vector<can_filter> f;
  for (const auto& [id, mask] : filters_) f.push_back({id, mask});
  if (f.empty()) f.push_back({0, 0});  // all
  setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_FILTER, f.data(), static_cast<socklen_t>(f.size() * sizeof(can_filter)));
}

void SocketCan::CountDrops(uint32_t kernel_count) {
  // cumulative and 32-bit: count what is new, across a wrap; a frame queued
  // before the last SO_MEMINFO read carries an older count
  const auto fresh = static_cast<uint32_t>(kernel_count - drops_seen_);
  if (fresh == 0 || fresh > 0x80000000u) return;
  stats_.kernel_dropped += fresh;
  drops_seen_ = kernel_count;
}

void SocketCan::CountReceived(const CanFrame& f, bool bus_off) {
  ++stats_.received;
  if (f.error) {
    ++stats_.error_frames;
    if (bus_off) ++stats_.bus_off;
  }
}

void SocketCan::RefreshKernelDrops() {
  if (fd_ < 0) return;
  uint32_t mem[SK_MEMINFO_VARS] = {};
  socklen_t len = sizeof mem;
  if (getsockopt(fd_, SOL_SOCKET, SO_MEMINFO, mem, &len) == 0 && len > SK_MEMINFO_DROPS * sizeof(uint32_t))
    CountDrops(mem[SK_MEMINFO_DROPS]);
}

bool SocketCan::Receive(CanFrame* out) {
  if (down_) return false;
  can_frame frame{};
  Buffers& b = *buf_;
  iovec iov{&frame, sizeof frame};
  msghdr msg{};
  msg.msg_iov = &iov;
  msg.msg_iovlen = 1;
  msg.msg_control = b.control[0].data();
  msg.msg_controllen = b.control[0].size();
  const ssize_t n = recvmsg(fd_, &msg, MSG_DONTWAIT);
  if (n < 0) {
    if (InterfaceGone(errno)) down_ = true;
    return false;
  }
  if (n < static_cast<ssize_t>(CAN_MTU)) return false;  // not a classic frame (CAN FD off)
  uint32_t drops = 0;
  bool have_drops = false;
  Unpack(frame, &msg, out, &drops, &have_drops);
  if (have_drops) CountDrops(drops);
  CountReceived(*out, (frame.can_id & CAN_ERR_BUSOFF) != 0);
  return true;
}

size_t SocketCan::ReceiveBatch(CanFrame* out, size_t max) {
  if (down_ || max == 0) return 0;
  Buffers& b = *buf_;
  const size_t n = std::min(max, kMaxBatch);
  for (size_t k = 0; k < n; ++k) {
    b.rx_iov[k] = {&b.rx_frames[k], sizeof(can_frame)};
    msghdr& h = b.rx_msgs[k].msg_hdr;
    h = {};
    h.msg_iov = &b.rx_iov[k];
    h.msg_iovlen = 1;
    h.msg_control = b.control[k].data();
    h.msg_controllen = b.control[k].size();
  }
  const int got = recvmmsg(fd_, b.rx_msgs.data(), static_cast<unsigned>(n), MSG_DONTWAIT, nullptr);
  if (got < 0) {
    if (InterfaceGone(errno)) down_ = true;
    return 0;
  }
  size_t m = 0;
  for (int k = 0; k < got; ++k) {
    if (b.rx_msgs[k].msg_len < CAN_MTU) continue;  // not a classic frame (CAN FD off)
    uint32_t drops = 0;
    bool have_drops = false;
    Unpack(b.rx_frames[k], &b.rx_msgs[k].msg_hdr, &out[m], &drops, &have_drops);
    if (have_drops) CountDrops(drops);
    CountReceived(out[m], (b.rx_frames[k].can_id & CAN_ERR_BUSOFF) != 0);
    ++m;
  }
  return m;
}

bool SocketCan::Send(const CanFrame& f) {
  if (down_) {
    ++stats_.send_failed;
    return false;
  }
  const can_frame frame = Pack(f);
  const ssize_t n = send(fd_, &frame, sizeof frame, MSG_DONTWAIT);
  if (n != static_cast<ssize_t>(sizeof frame)) {
    if (n < 0 && InterfaceGone(errno)) down_ = true;
    ++stats_.send_failed;
    return false;
  }
  ++stats_.sent;
  return true;
}

size_t SocketCan::SendBatch(const CanFrame* frames, size_t count) {
  const size_t n = std::min(count, kMaxBatch);
  if (n == 0) return 0;
  if (down_) {
    stats_.send_failed += n;
    return 0;
  }
  Buffers& b = *buf_;
  for (size_t k = 0; k < n; ++k) {
    b.tx_frames[k] = Pack(frames[k]);
    b.tx_iov[k] = {&b.tx_frames[k], sizeof(can_frame)};
    b.tx_msgs[k] = {};
    b.tx_msgs[k].msg_hdr.msg_iov = &b.tx_iov[k];
    b.tx_msgs[k].msg_hdr.msg_iovlen = 1;
  }
  int sent = sendmmsg(fd_, b.tx_msgs.data(), static_cast<unsigned>(n), MSG_DONTWAIT);
  if (sent < 0) {
    if (InterfaceGone(errno)) down_ = true;
    sent = 0;
  }
  stats_.sent += static_cast<uint64_t>(sent);
  stats_.send_failed += n - static_cast<size_t>(sent);
  return static_cast<size_t>(sent);
}

void SocketCan::Recover() {
  if (!down_) return;
  try {
    Open();
    ++stats_.reopened;
  } catch (const Error&) {
    // still down; try again later
  }
}

}  // namespace selene::io
