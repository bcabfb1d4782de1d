// The operator console's WebSocket message handling (FoxgloveClientState:
// subscribe, unsubscribe, advertise, unadvertise, client message data) on
// a sequence of client messages. Each message: a type byte (even: text,
// odd: binary), a length byte, then that many bytes (or the rest).
// Checked: the subscription counts handed to the server always match the
// client's subscriptions, and end at zero once it disconnects.
#include <map>
#include <string>

#include "fuzz_support.h"
#include "selene/hmi/foxglove_protocol.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::map<uint32_t, int> counted;  // channel -> subscriptions, as the server keeps them
  int statuses = 0;
  selene::hmi::FoxgloveClientState s(
      3, 7, [&](int level, const std::string&) { statuses += level > 0; },
      [&](uint32_t channel, int delta) {
        if (channel == 0 || channel > 3) selene::fuzz::Finding("a subscription to a channel the server lacks");
        counted[channel] += delta;
      });
  while (size >= 2) {
    const bool text = data[0] % 2 == 0;
    const size_t n = data[1] == 255 ? size - 2 : std::min<size_t>(data[1], size - 2);
    const std::string msg(reinterpret_cast<const char*>(data + 2), n);
    data += 2 + n;
    size -= 2 + n;
    if (text) {
      s.OnText(msg);
    } else if (auto m = s.OnBinary(msg)) {
      if (m->client != 7 || m->payload.size() != msg.size() - 5 || m->encoding != "json")
        selene::fuzz::Finding("a client message that does not match its frame");
    }
    std::map<uint32_t, int> expected;
    for (const auto& [sub, ch] : s.subscriptions()) ++expected[ch];
    for (const auto& [ch, k] : counted)
      if (k != (expected.count(ch) ? expected[ch] : 0)) selene::fuzz::Finding("subscription counts drifted");
  }
  s.UnsubscribeAll();
  for (const auto& [ch, k] : counted)
    if (k != 0) selene::fuzz::Finding("subscriptions left after the client went away");
  return 0;
}
