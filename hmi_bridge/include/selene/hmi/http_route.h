// What the console server does with one HTTP request, as plain data: a
// WebSocket upgrade (checked for the Foxglove subprotocol, the origin and
// the token), a static file of the web root (no traversal out of it), or a
// refusal with its status. No sockets: the Beast session
// (foxglove_server.cc) routes each request it reads through it, and the
// fuzz target (tests/fuzz/http_fuzz.cc) feeds it whatever Beast's parser
// makes of arbitrary bytes.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace selene::hmi {

// The WebSocket subprotocol the console speaks (Foxglove's protocol v1).
inline constexpr const char* kFoxgloveSubprotocol = "foxglove.websocket.v1";

struct HttpRequestView {
  std::string method;        // "GET", "HEAD", ...
  std::string target;        // as sent: path and query
  bool upgrade = false;      // a WebSocket upgrade request
  std::string subprotocols;  // Sec-WebSocket-Protocol as offered
  std::string origin;        // Origin, empty when the client sent none
};

struct HttpPolicy {
  int port = 0;                              // this server's, for its own origins
  std::vector<std::string> allowed_origins;  // besides http://<loopback>:<port>
  std::string token;                         // required as ?token=... on upgrades when set
  std::filesystem::path web_root;            // static files; empty: none
};

struct HttpRoute {
  enum class Kind { kUpgrade, kFile, kRefuse };
  Kind kind = Kind::kRefuse;
  int status = 404;           // the reply's status for kFile (200) and kRefuse
  std::string body;           // kRefuse: the reason, one line
  std::filesystem::path file; // kFile: the file, inside the web root
  bool upgrade_refused = false;  // kRefuse of an upgrade (counted apart)
};

HttpRoute RouteHttpRequest(const HttpRequestView& request, const HttpPolicy& policy);

// The value of KEY in the target's query string ("" when absent).
std::string QueryValue(const std::string& target, const std::string& key);

}  // namespace selene::hmi
