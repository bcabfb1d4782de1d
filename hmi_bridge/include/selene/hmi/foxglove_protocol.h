// The client side of one Foxglove WebSocket connection as plain data: what
// a client's text (subscribe, unsubscribe, advertise, unadvertise) and
// binary (client message data, opcode 0x01) messages do to its
// subscriptions and advertised channels. No sockets: the Beast session
// (foxglove_server.cc) feeds it the messages it reads, and the fuzz target
// (tests/fuzz) feeds it arbitrary bytes.
//
// Bad input never throws: each problem is reported through the status
// callback (level 1 warning, 2 error, as the protocol's "status" op) and
// the message, or the one entry of it that is wrong, is ignored.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "selene/hmi/foxglove_server.h"

namespace selene::hmi {

class FoxgloveClientState {
 public:
  using StatusFn = std::function<void(int level, const std::string& message)>;
  // channel, +1 on a new subscription to it, -1 when one ends
  using SubscribedFn = std::function<void(uint32_t channel, int delta)>;

  struct ClientChannel {
    std::string topic, schema_name, encoding;
  };

  // Subscriptions one client may hold: each is a copy of its channel's
  // messages on the client's socket, so a client that asks for hundreds
  // (to one channel, again and again) is refused past this with a status
  // rather than multiplying the server's output.
  static constexpr size_t kMaxSubscriptions = 64;

  // server_channels: the server's channels have ids 1..server_channels.
  FoxgloveClientState(size_t server_channels, uint64_t client_id, StatusFn status, SubscribedFn subscribed);

  void OnText(const std::string& text);
  // The message a client published on one of its advertised channels, or
  // nullopt (and a status) when the frame is not one.
  std::optional<ClientMessage> OnBinary(const std::string& data);

  // The subscription ids on a server channel.
  std::vector<uint32_t> SubscriptionsTo(uint32_t channel) const;
  // Ends every subscription (the connection closes).
  void UnsubscribeAll();

  const std::map<uint32_t, uint32_t>& subscriptions() const { return subs_; }  // subscription -> channel
  const std::map<uint32_t, ClientChannel>& client_channels() const { return client_channels_; }

 private:
  size_t server_channels_;
  uint64_t client_id_;
  StatusFn status_;
  SubscribedFn subscribed_;
  std::map<uint32_t, uint32_t> subs_;
  std::map<uint32_t, ClientChannel> client_channels_;
};

}  // namespace selene::hmi
