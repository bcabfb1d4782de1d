#include "selene/io/socketcan.h"

#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/uio.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "selene/runtime/check.h"

namespace selene::io {

SocketCan::SocketCan(const std::string& interface) : interface_(interface) {
  SELENE_THROW_UNLESS(!interface.empty() && interface.size() < IFNAMSIZ, "CAN interface name '{}' is not valid",
                      interface);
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
  const can_err_mask_t errors = CAN_ERR_MASK;                    // every error class
  setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &errors, sizeof errors);
  if (!filters_.empty()) {
    std::vector<can_filter> f;
    for (const auto& [id, mask] : filters_) f.push_back({id, mask});
    setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, f.data(), static_cast<socklen_t>(f.size() * sizeof(can_filter)));
  }
  if (bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) < 0) {
    const int e = errno;
    close(fd);
    throw Error(fmt::format("CAN interface {}: bind: {}", interface_, std::strerror(e)));
  }
  if (fd_ >= 0) close(fd_);
  fd_ = fd;
  down_ = false;
}

void SocketCan::SetFilters(const std::vector<std::pair<uint32_t, uint32_t>>& id_masks) {
  filters_ = id_masks;
  std::vector<can_filter> f;
  for (const auto& [id, mask] : filters_) f.push_back({id, mask});
  if (f.empty()) f.push_back({0, 0});  // all
  setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_FILTER, f.data(), static_cast<socklen_t>(f.size() * sizeof(can_filter)));
}

bool SocketCan::Receive(CanFrame* out) {
  if (down_) return false;
  can_frame frame{};
  char control[CMSG_SPACE(sizeof(timespec))];
  iovec iov{&frame, sizeof frame};
  msghdr msg{};
  msg.msg_iov = &iov;
  msg.msg_iovlen = 1;
  msg.msg_control = control;
  msg.msg_controllen = sizeof control;
  const ssize_t n = recvmsg(fd_, &msg, MSG_DONTWAIT);
  if (n < 0) {
    if (errno == ENETDOWN || errno == ENODEV) down_ = true;
    return false;
  }
  if (n < static_cast<ssize_t>(CAN_MTU)) return false;  // not a classic frame (CAN FD off)
  *out = {};
  out->extended = (frame.can_id & CAN_EFF_FLAG) != 0;
  out->remote = (frame.can_id & CAN_RTR_FLAG) != 0;
  out->error = (frame.can_id & CAN_ERR_FLAG) != 0;
  out->id = frame.can_id & (out->extended ? CAN_EFF_MASK : CAN_SFF_MASK);
  out->dlc = std::min<uint8_t>(frame.can_dlc, 8);
  std::memcpy(out->data.data(), frame.data, out->dlc);
  for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c; c = CMSG_NXTHDR(&msg, c)) {
    if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SO_TIMESTAMPNS) {
      timespec ts;
      std::memcpy(&ts, CMSG_DATA(c), sizeof ts);
      out->timestamp_s = static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
    }
  }
  ++stats_.received;
  if (out->error) {
    ++stats_.error_frames;
    if (frame.can_id & CAN_ERR_BUSOFF) ++stats_.bus_off;
  }
  return true;
}

bool SocketCan::Send(const CanFrame& f) {
  if (down_) {
    ++stats_.send_failed;
    return false;
  }
  can_frame frame{};
  frame.can_id = f.id | (f.extended ? CAN_EFF_FLAG : 0u) | (f.remote ? CAN_RTR_FLAG : 0u);
  frame.can_dlc = f.dlc;
  std::memcpy(frame.data, f.data.data(), f.dlc);
  const ssize_t n = send(fd_, &frame, sizeof frame, MSG_DONTWAIT);
  if (n != static_cast<ssize_t>(sizeof frame)) {
    if (errno == ENETDOWN || errno == ENODEV) down_ = true;
    ++stats_.send_failed;
    return false;
  }
  ++stats_.sent;
  return true;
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
