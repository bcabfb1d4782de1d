#include "cli/can_command.h"

#include "selene/io/socketcan.h"
#include "selene/runtime/check.h"
#include "selene/runtime/loop_clock.h"

namespace selene::cli {

static_assert(io::kCanFloodMaxBatch <= io::SocketCan::kMaxBatch);

nlohmann::json CanFlood(const CanFloodOptions& o) {
  SELENE_THROW_UNLESS(o.mix == "garbage" || o.mix == "valid", "--mix '{}': expected garbage or valid", o.mix);
  const io::CanFloodPlan plan{.rate_hz = o.rate_hz, .seconds = o.seconds, .garbage = o.mix == "garbage",
                              .min_batch = o.min_batch};
  try {
    io::CheckCanFloodPlan(plan);
  } catch (const Error& e) {
    throw Error(fmt::format("--rate {}, --seconds {}, --min-batch {}: {}", o.rate_hz, o.seconds, o.min_batch, e.what()));
  }
  io::SocketCan can(o.interface, {.receive = false});  // a sender: nothing queued for it
  MonotonicClock clock;
  io::CanFloodResult r;
  try {
    r = io::SendCanFlood(
        plan, [&](const io::CanFrame* frames, size_t n) { return can.SendBatch(frames, n); }, &clock);
  } catch (const Error& e) {
    throw Error(fmt::format("CAN interface {}: {}", o.interface, e.what()));
  }
  nlohmann::json kinds = nlohmann::json::object();
  for (int k = 0; k < static_cast<int>(io::FloodKind::kCount); ++k)
    kinds[io::FloodKindName(static_cast<io::FloodKind>(k))] = r.by_kind[k];
  const double wall_s = static_cast<double>(r.wall_ns) * 1e-9;
  return {{"interface", o.interface},
          {"mix", o.mix},
          {"rate_requested_hz", o.rate_hz},
          {"seconds_requested", o.seconds},
          {"sent", r.sent},
          {"by_kind", kinds},
          {"refused", r.refused},
          {"system_calls", r.batches},
          {"wall_s", wall_s},
          // frame 0 is due at the start: the frames after it over the time to the last
          {"rate_achieved_hz", wall_s > 0 ? nlohmann::json(static_cast<double>(r.sent - 1) / wall_s)
                                          : nlohmann::json(nullptr)}};
}

}  // namespace selene::cli
