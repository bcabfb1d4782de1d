// The operator-console server: the Foxglove WebSocket protocol v1
// (subprotocol foxglove.websocket.v1; tests/data/protocols) and, on the
// same port, the console page over HTTP. Built on Boost.Beast.
//
// Server channels carry JSON messages (encoding "json", JSON Schema), so
// Foxglove, Lichtblick and the built-in console read them alike; clients
// may publish (capability clientPublish, encoding json), e.g. a Teleop
// panel's geometry_msgs/msg/Twist.
//
// Safety: binds to 127.0.0.1 unless told otherwise; WebSocket upgrades from
// a browser must come from this server's own origin (or one allowed
// explicitly); messages over max_message_bytes close that connection;
// static files only from the web root (no "..", no symlinks out, regular
// files only); an optional token, required on the WebSocket URL
// (?token=...), guards driving. A client that stops reading has its queue
// capped: new data for it is dropped, and it is disconnected when it stays
// over the cap for slow_client_timeout_s. None of this ever blocks the
// caller of Publish.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace selene::hmi {

struct ServerOptions {
  std::string bind_address = "127.0.0.1";
  uint16_t port = 0;                    // 0: any free port (see port())
  std::filesystem::path web_root;       // empty: no HTTP files
  std::string name = "selene";
  std::string token;                    // empty: none required
  std::vector<std::string> allowed_origins;  // besides http://<host>:<port> of this server
  size_t max_message_bytes = 1 << 20;   // incoming WebSocket messages
  size_t client_queue_bytes = 8 << 20;  // outgoing, per client
  double slow_client_timeout_s = 5.0;
};

struct ChannelSpec {
  std::string topic;
  std::string schema_name;
  std::string schema;                   // JSON Schema text
  std::string encoding = "json";
  std::string schema_encoding = "jsonschema";
};

struct ClientMessage {
  uint64_t client = 0;
  std::string topic, schema_name, encoding;
  std::string payload;
};

struct ServerStats {
  int64_t connections = 0, clients_now = 0;
  int64_t messages_sent = 0, bytes_sent = 0;
  int64_t dropped_for_slow_clients = 0, slow_clients_disconnected = 0;
  int64_t bad_messages = 0;       // malformed JSON, unknown ops or channels, bad binary frames
  int64_t oversized_closed = 0;   // connections closed for a too large message
  int64_t client_messages = 0;    // accepted client publishes
  int64_t http_requests = 0, http_rejected = 0, upgrades_rejected = 0;
};

class FoxgloveServer {
 public:
  using OnClientMessage = std::function<void(const ClientMessage&)>;
  // Starts listening and serving on its own thread. Throws selene::Error
  // naming the address when it cannot bind.
  FoxgloveServer(const ServerOptions& options, std::vector<ChannelSpec> channels, OnClientMessage on_message);
  ~FoxgloveServer();
  FoxgloveServer(const FoxgloveServer&) = delete;
  FoxgloveServer& operator=(const FoxgloveServer&) = delete;

  uint16_t port() const;
  std::string url() const;  // ws://host:port
  // Channel ids are 1 + the index in the constructor's list.
  uint32_t channel(const std::string& topic) const;  // 0: none
  // Any thread; copies the payload and returns at once.
  void Publish(uint32_t channel, uint64_t timestamp_ns, std::string payload);
  bool has_subscribers(uint32_t channel) const;
  ServerStats stats() const;

  struct Impl;  // opaque (Asio objects)

 private:
  std::shared_ptr<Impl> impl_;
};

}  // namespace selene::hmi
