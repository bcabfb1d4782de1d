// The console's HTTP request handling on any bytes: Beast's request parser
// (as the server runs it, with its body limit) and then the route the
// server takes for what it parsed (selene/hmi/http_route.h). Checked: a file
// served is a regular file inside the web root, never outside it; an
// upgrade is granted only with the Foxglove subprotocol offered, an allowed
// origin and the token; everything else is refused with a 4xx status.
#include <boost/beast/http.hpp>
#include <boost/beast/websocket/rfc6455.hpp>

#include <filesystem>
#include <fstream>
#include <string>

#include "fuzz_support.h"
#include "selene/hmi/http_route.h"

namespace {

namespace fs = std::filesystem;
namespace http = boost::beast::http;

// A web root with a file, a folder and a secret beside the root.
struct Site {
  Site() : dir(fs::temp_directory_path() / ("http_fuzz-" + std::to_string(getpid()))) {
    fs::create_directories(dir / "web/sub");
    std::ofstream(dir / "web/index.html") << "<html></html>";
    std::ofstream(dir / "web/sub/a.js") << "1";
    std::ofstream(dir / "secret.txt") << "secret";
    root = fs::canonical(dir / "web");
    policy.port = 8765;
    policy.allowed_origins = {"https://studio.example"};
    policy.token = "t0k";
    policy.web_root = root;
  }
  ~Site() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
  fs::path dir, root;
  selene::hmi::HttpPolicy policy;
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static Site site;
  http::request_parser<http::string_body> parser;
  parser.body_limit(1 << 16);
  boost::beast::error_code ec;
  parser.put(boost::asio::buffer(data, size), ec);
  if (ec || !parser.is_header_done()) return 0;
  const auto& req = parser.get();
  selene::hmi::HttpRequestView view;
  view.method = std::string(req.method_string());
  view.target = std::string(req.target());
  view.upgrade = boost::beast::websocket::is_upgrade(req);
  view.subprotocols = std::string(req[http::field::sec_websocket_protocol]);
  view.origin = std::string(req[http::field::origin]);
  const selene::hmi::HttpRoute r = selene::hmi::RouteHttpRequest(view, site.policy);
  using Kind = selene::hmi::HttpRoute::Kind;
  switch (r.kind) {
    case Kind::kFile: {
      if (view.upgrade || (view.method != "GET" && view.method != "HEAD")) selene::fuzz::Finding("a file for a non-GET");
      const auto rel = r.file.lexically_relative(site.root);
      if (rel.empty() || rel.native().rfind("..", 0) == 0) selene::fuzz::Finding("a file outside the web root");
      if (!fs::is_regular_file(r.file)) selene::fuzz::Finding("served something that is not a regular file");
      if (fs::canonical(r.file) != r.file) selene::fuzz::Finding("a served path that is not canonical");
      break;
    }
    case Kind::kUpgrade:
      if (!view.upgrade) selene::fuzz::Finding("an upgrade for a plain request");
      if (view.subprotocols.find(selene::hmi::kFoxgloveSubprotocol) == std::string::npos)
        selene::fuzz::Finding("an upgrade without the subprotocol");
      if (!view.origin.empty() && view.origin != "http://127.0.0.1:8765" && view.origin != "http://localhost:8765" &&
          view.origin != "http://[::1]:8765" && view.origin != "https://studio.example")
        selene::fuzz::Finding("an upgrade from a foreign origin");
      if (selene::hmi::QueryValue(view.target, "token") != "t0k") selene::fuzz::Finding("an upgrade without the token");
      break;
    case Kind::kRefuse:
      if (r.status < 400 || r.status > 499 || r.body.empty()) selene::fuzz::Finding("a refusal without a 4xx reason");
      break;
  }
  return 0;
}
