#include "selene/hmi/foxglove_protocol.h"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <stdexcept>
#include <utility>

namespace selene::hmi {
namespace {

struct BadField : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// A subscription or channel id: a JSON integer in [0, 2^32). Not
// get<uint32_t>(), which converts any number: -1 wraps, 2.5 truncates, and
// 1e20 is undefined behaviour (a float beyond the target type's range).
uint32_t Id(const nlohmann::json& v, const char* name) {
  if (!v.is_number_unsigned() || v.get<uint64_t>() > UINT32_MAX)
    throw BadField(std::string(name) + " must be an integer in [0, 4294967295], got " + v.dump());
  return static_cast<uint32_t>(v.get<uint64_t>());
}

}  // namespace

FoxgloveClientState::FoxgloveClientState(size_t server_channels, uint64_t client_id, StatusFn status,
                                         SubscribedFn subscribed)
    : server_channels_(server_channels),
      client_id_(client_id),
      status_(std::move(status)),
      subscribed_(std::move(subscribed)) {}

void FoxgloveClientState::OnText(const std::string& text) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    status_(2, std::string("malformed JSON: ") + e.what());
    return;
  }
  if (!j.is_object() || !j.contains("op") || !j["op"].is_string()) {
    status_(2, "a JSON message needs a string field 'op'");
    return;
  }
  const std::string op = j["op"];
  try {
    if (op == "subscribe") {
      for (const auto& s : j.at("subscriptions")) {
        const uint32_t id = Id(s.at("id"), "id"), ch = Id(s.at("channelId"), "channelId");
        if (ch == 0 || ch > server_channels_) {
          status_(2, "subscribe: unknown channel " + std::to_string(ch));
          continue;
        }
        if (subs_.count(id)) {
          status_(2, "subscribe: subscription id " + std::to_string(id) + " is in use");
          continue;
        }
        if (subs_.size() >= kMaxSubscriptions) {
          status_(2, "subscribe: at most " + std::to_string(kMaxSubscriptions) +
                         " subscriptions per client; subscription id " + std::to_string(id) + " refused");
          continue;
        }
        subs_[id] = ch;
        subscribed_(ch, +1);
      }
    } else if (op == "unsubscribe") {
      for (const auto& id : j.at("subscriptionIds")) {
        auto it = subs_.find(Id(id, "a subscription id"));
        if (it == subs_.end()) {
          status_(1, "unsubscribe: no subscription " + id.dump());
          continue;
        }
        subscribed_(it->second, -1);
        subs_.erase(it);
      }
    } else if (op == "advertise") {
      for (const auto& c : j.at("channels")) {
        ClientChannel cc{c.at("topic").get<std::string>(), c.value("schemaName", ""),
                         c.at("encoding").get<std::string>()};
        if (cc.encoding != "json") {
          status_(2, "advertise: encoding '" + cc.encoding + "' is not supported (json)");
          continue;
        }
        client_channels_[Id(c.at("id"), "id")] = cc;
      }
    } else if (op == "unadvertise") {
      for (const auto& id : j.at("channelIds")) client_channels_.erase(Id(id, "a channel id"));
    } else {
      status_(1, "unsupported op '" + op + "'");
    }
  } catch (const nlohmann::json::exception& e) {
    status_(2, op + ": " + e.what());
  } catch (const BadField& e) {
    status_(2, op + ": " + e.what());
  }
}

std::optional<ClientMessage> FoxgloveClientState::OnBinary(const std::string& data) {
  if (data.size() < 5 || static_cast<uint8_t>(data[0]) != 0x01) {
    status_(2, "binary message: expected opcode 0x01 (client message data) and a channel id");
    return std::nullopt;
  }
  uint32_t ch = 0;
  for (int k = 0; k < 4; ++k) ch |= static_cast<uint32_t>(static_cast<uint8_t>(data[1 + k])) << (8 * k);
  auto it = client_channels_.find(ch);
  if (it == client_channels_.end()) {
    status_(2, "client message on channel " + std::to_string(ch) + ", which was not advertised");
    return std::nullopt;
  }
  ClientMessage m;
  m.client = client_id_;
  m.topic = it->second.topic;
  m.schema_name = it->second.schema_name;
  m.encoding = it->second.encoding;
  m.payload = data.substr(5);
  return m;
}

std::vector<uint32_t> FoxgloveClientState::SubscriptionsTo(uint32_t channel) const {
  std::vector<uint32_t> to;
  for (const auto& [sub, ch] : subs_)
    if (ch == channel) to.push_back(sub);
  return to;
}

void FoxgloveClientState::UnsubscribeAll() {
  for (const auto& [sub, ch] : subs_) subscribed_(ch, -1);
  subs_.clear();
}

}  // namespace selene::hmi
