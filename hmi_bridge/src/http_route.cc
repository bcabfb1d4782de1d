#include "selene/hmi/http_route.h"

#include <sstream>
#include <system_error>

namespace selene::hmi {
namespace {

bool OriginAllowed(const std::string& origin, const HttpPolicy& policy) {
  if (origin.empty()) return true;  // not a browser (Foxglove's node client, tools)
  const std::string port = std::to_string(policy.port);
  for (const std::string host : {"127.0.0.1", "localhost", "[::1]"})
    if (origin == "http://" + host + ":" + port) return true;
  for (const auto& a : policy.allowed_origins)
    if (origin == a) return true;
  return false;
}

HttpRoute Refuse(int status, std::string body, bool upgrade = false) {
  HttpRoute r;
  r.kind = HttpRoute::Kind::kRefuse;
  r.status = status;
  r.body = std::move(body);
  r.upgrade_refused = upgrade;
  return r;
}

}  // namespace

std::string QueryValue(const std::string& target, const std::string& key) {
  const size_t q = target.find('?');
  if (q == std::string::npos) return {};
  std::istringstream in(target.substr(q + 1));
  for (std::string kv; std::getline(in, kv, '&');)
    if (kv.rfind(key + "=", 0) == 0) return kv.substr(key.size() + 1);
  return {};
}

HttpRoute RouteHttpRequest(const HttpRequestView& req, const HttpPolicy& policy) {
  if (req.upgrade) {
    if (req.subprotocols.find(kFoxgloveSubprotocol) == std::string::npos)
      return Refuse(400, "subprotocol foxglove.websocket.v1 required\n", true);
    if (!OriginAllowed(req.origin, policy)) return Refuse(403, "origin not allowed\n", true);
    if (!policy.token.empty() && QueryValue(req.target, "token") != policy.token)
      return Refuse(401, "token required\n", true);
    HttpRoute r;
    r.kind = HttpRoute::Kind::kUpgrade;
    r.status = 101;
    return r;
  }
  if (req.method != "GET" && req.method != "HEAD") return Refuse(405, "GET only\n");
  std::string path = req.target.substr(0, req.target.find('?'));
  if (path == "/") path = "/index.html";
  // no traversal: plain names only, resolved inside the root
  if (policy.web_root.empty() || path.empty() || path[0] != '/' || path.find("..") != std::string::npos ||
      path.find('\\') != std::string::npos || path.find('%') != std::string::npos ||
      path.find("//") != std::string::npos || path.find('\0') != std::string::npos)
    return Refuse(404, "not found\n");
  std::error_code ec;
  const std::filesystem::path root = std::filesystem::canonical(policy.web_root, ec);
  if (ec) return Refuse(404, "not found\n");
  const std::filesystem::path file = std::filesystem::weakly_canonical(root / path.substr(1), ec);
  const auto rel = file.lexically_relative(root);
  if (ec || rel.empty() || rel.native().rfind("..", 0) == 0 || !std::filesystem::is_regular_file(file, ec))
    return Refuse(404, "not found\n");
  HttpRoute r;
  r.kind = HttpRoute::Kind::kFile;
  r.status = 200;
  r.file = file;
  return r;
}

}  // namespace selene::hmi
