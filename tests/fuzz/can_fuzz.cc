// The CAN codec and the command validator on arbitrary input. The first
// byte picks the mode:
//   even: the rest is a `candump -l` log, validated offline as `selene
//         validate` does (ValidateCandumpLog: ParseCandumpLine, then the
//         validator with the log's own clock);
//   odd:  the rest is raw frames as SocketCAN delivers them (14 bytes
//         each: id (4, little-endian, with the EFF/RTR/ERR flags of
//         can_id), dlc, an arrival delay in ms, 8 data bytes), fed to
//         CommandValidator::OnFrame with a clock that moves by the delays,
//         and each frame decoded as CMD_VEL and written back as candump.
#include <cmath>
#include <cstring>

#include "fuzz_support.h"
#include "selene/io/can.h"
#include "selene/io/command_validation.h"

namespace {

void Frames(const uint8_t* d, size_t n) {
  using namespace selene::io;
  CommandValidator v(ValidationRules{}, 64);
  double now = 1000.0;
  for (; n >= 14; d += 14, n -= 14) {
    uint32_t can_id = 0;
    std::memcpy(&can_id, d, 4);
    CanFrame f;
    f.extended = can_id & 0x80000000u;
    f.remote = can_id & 0x40000000u;
    f.error = can_id & 0x20000000u;
    f.id = can_id & (f.extended ? 0x1fffffffu : 0x7ffu);
    f.dlc = d[4];  // SocketCAN gives 0..8; a larger one must not be trusted either
    now += 1e-3 * d[5];
    std::memcpy(f.data.data(), d + 6, 8);
    f.timestamp_s = now - 1e-4 * (d[5] & 0x0f);
    v.Tick(now);
    v.OnFrame(f, now);
    const CmdVel c = DecodeCmdVel(f);
    if (!std::isfinite(c.linear_velocity) || !std::isfinite(c.yaw_rate) || !std::isfinite(c.ride_height))
      selene::fuzz::Finding("DecodeCmdVel gave a value that is not finite");
    std::string error;
    const auto back = ParseCandumpLine(FormatCandumpLine(f, "vcan0"), &error);
    if (!f.error && f.dlc <= 8 && !back) selene::fuzz::Finding("a formatted candump line does not parse");
  }
  (void)v.Report();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  if (data[0] % 2 == 0) {
    static selene::fuzz::TempFile log("can_fuzz.log");
    const auto& path = log.Write(data + 1, size - 1);
    selene::fuzz::ExpectError([&] { (void)selene::io::ValidateCandumpLog(path, selene::io::ValidationRules{}); });
  } else {
    Frames(data + 1, size - 1);
  }
  return 0;
}
