// `selene can flood`: floods a CAN interface at a frame rate (by default a
// saturated 1 Mbit/s bus) with the validator's stress mix (valid commands,
// wrong DLC, unknown ids, bad checksums and counters, out-of-range values,
// error frames) or with valid commands only, for stress tests of a running
// `selene run` with io.can.* (or of any other receiver). Frames go out in
// paced sendmmsg() batches (io/include/selene/io/can_flood.h).
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "selene/io/can_flood.h"

namespace selene::cli {

struct CanFloodOptions {
  std::string interface = "vcan0";
  double rate_hz = io::kCanFullBusFramesPerS;
  double seconds = 3;
  std::string mix = "garbage";  // or "valid"
  int min_batch = 16;           // frames due before a batch goes (1..64)
};

// Sends rate_hz * seconds frames and returns what went out: frames sent by
// kind, frames the kernel refused (offered again), system calls, wall time
// and the rate achieved. Throws selene::Error naming the option on bad
// options, and naming the interface when it cannot be opened or refuses
// every frame for a second.
nlohmann::json CanFlood(const CanFloodOptions& options);

}  // namespace selene::cli
