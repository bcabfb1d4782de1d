// The DDS command path on raw CDR bytes (4-byte encapsulation header, then
// a geometry_msgs/msg/Twist body), as a ROS 2 teleop node sends them.
//
// On the wire, Cyclone checks and byte-swaps the sample (its CDR
// normaliser) and decodes it into the idlc-generated struct before
// DdsCommandSource's listener sees it; that decode is inside Cyclone, so
// the target runs the same two exported Cyclone steps with Selene's own
// type descriptor, then what Selene owns: TwistRejection (the listener's
// check) and the validator's timing and rate rules. Selene's own CDR
// decoder for recordings (DecodeTwistCdr, used for MCAP replay and
// `selene validate`) gets the same bytes, and where Cyclone accepts them
// both must read the same linear.x and angular.z.
#include <dds/dds.h>
#include <dds/ddsi/ddsi_cdrstream.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "fuzz_support.h"
#include "ros2.h"
#include "selene/io/command_validation.h"
#include "selene/io/dds.h"
#include "selene/io/mcap.h"

namespace {
constexpr uint32_t kXcdr1 = 1;

bool SameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace selene::io;
  const std::vector<uint8_t> bytes(data, data + size);

  double own_x = 0, own_z = 0;
  bool own_ok = true;
  try {
    DecodeTwistCdr(bytes, &own_x, &own_z);
  } catch (const selene::Error&) {
    own_ok = false;
  }

  // Cyclone: encapsulation 0x0000 CDR_BE, 0x0001 CDR_LE (XCDR1).
  if (size < 4 || size > 1024 || data[0] != 0 || data[1] > 1) return 0;
  const bool little = data[1] == 1;
  std::vector<char> body(data + 4, data + size);
  uint32_t off = 0;
  const uint32_t* ops = geometry_msgs_msg_dds__Twist__desc.m_ops;
  const bool bswap = little != (DDSRT_ENDIAN == DDSRT_LITTLE_ENDIAN);
  if (body.empty() || !dds_stream_normalize_data(body.data(), &off, static_cast<uint32_t>(body.size()), bswap,
                                                 kXcdr1, ops))
    return 0;
  geometry_msgs_msg_dds__Twist_ t{};
  dds_istream_t is;
  dds_istream_init(&is, static_cast<uint32_t>(body.size()), body.data(), kXcdr1);
  dds_stream_read(&is, reinterpret_cast<char*>(&t), ops);
  dds_istream_fini(&is);

  if (!own_ok) selene::fuzz::Finding("DecodeTwistCdr rejects a Twist that Cyclone accepts");
  if (!SameBits(own_x, t.linear.x) || !SameBits(own_z, t.angular.z))
    selene::fuzz::Finding("DecodeTwistCdr and Cyclone read different values");

  const TwistValues f = {t.linear.x, t.linear.y, t.linear.z, t.angular.x, t.angular.y, t.angular.z};
  const std::string why = TwistRejection(f, CommandLimits{});
  bool finite = true;
  for (double x : f) finite = finite && std::isfinite(x);
  if (why.empty() != (finite && std::abs(f[0]) <= 3.0 && std::abs(f[1]) <= 3.0 && std::abs(f[5]) <= 1.0))
    selene::fuzz::Finding("TwistRejection disagrees with the limits");
  if (why.empty()) {
    // accepted: on to the timing and rate rules, as the listener does, with
    // a sender stamp taken from the command's own bits
    ValidationRules r;
    r.require_armed = false;
    CommandValidator v(r, 16);
    const double now = 1.7e9;
    v.OnVelocityCommand(f[0], f[5], now - std::fmod(std::abs(f[2]), 1.0), now, 0);
    v.OnVelocityCommand(-f[0], -f[5], now + 0.02, now + 0.02, 0);
    (void)v.Report();
  }
  return 0;
}
