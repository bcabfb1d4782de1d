// The console server's request routing (selene/hmi/http_route.h): static
// files only from inside the web root, upgrades only with the Foxglove
// subprotocol, an allowed origin and the token.
#include "selene/hmi/http_route.h"

#include <fstream>

#include <gtest/gtest.h>

#include "support.h"

namespace selene::hmi {
namespace {

namespace fs = std::filesystem;
using Kind = HttpRoute::Kind;

struct Site {
  Site() : dir(selene_test::TempDir("site")) {
    fs::create_directories(dir / "web/sub");
    std::ofstream(dir / "web/index.html") << "<html></html>";
    std::ofstream(dir / "web/sub/a.js") << "1";
    std::ofstream(dir / "secret.txt") << "secret";
    policy.port = 8765;
    policy.token = "t0k";
    policy.allowed_origins = {"https://studio.example"};
    policy.web_root = dir / "web";
  }
  HttpRoute Get(const std::string& target) const { return RouteHttpRequest({"GET", target, false, "", ""}, policy); }
  fs::path dir;
  HttpPolicy policy;
};

TEST(HttpRoute, ServesFilesInsideTheRootOnly) {
  const Site s;
  EXPECT_EQ(s.Get("/").kind, Kind::kFile);
  EXPECT_EQ(s.Get("/").file, fs::canonical(s.dir / "web/index.html"));
  EXPECT_EQ(s.Get("/sub/a.js?v=2").file, fs::canonical(s.dir / "web/sub/a.js"));
  for (const char* bad : {"/../secret.txt", "/sub/../../secret.txt", "/%2e%2e/secret.txt", "//etc/passwd", "/sub",
                          "/missing.html", "/sub\\a.js"}) {
    const HttpRoute r = s.Get(bad);
    EXPECT_EQ(r.kind, Kind::kRefuse) << bad;
    EXPECT_EQ(r.status, 404) << bad;
  }
  // a target with no path (only a query) or not starting with '/': refused,
  // never an exception on the server's thread
  EXPECT_EQ(s.Get("?x=1").status, 404);
  EXPECT_EQ(s.Get("").status, 404);
  EXPECT_EQ(s.Get("index.html").status, 404);
  EXPECT_EQ(RouteHttpRequest({"POST", "/", false, "", ""}, s.policy).status, 405);
}

TEST(HttpRoute, UpgradesNeedTheSubprotocolTheOriginAndTheToken) {
  const Site s;
  const auto up = [&](const std::string& target, const std::string& proto, const std::string& origin) {
    return RouteHttpRequest({"GET", target, true, proto, origin}, s.policy);
  };
  EXPECT_EQ(up("/?token=t0k", "foxglove.websocket.v1", "").kind, Kind::kUpgrade);
  EXPECT_EQ(up("/?token=t0k", "foxglove.websocket.v1", "http://localhost:8765").kind, Kind::kUpgrade);
  EXPECT_EQ(up("/?token=t0k", "foxglove.websocket.v1", "https://studio.example").kind, Kind::kUpgrade);
  const HttpRoute no_proto = up("/?token=t0k", "json", "");
  EXPECT_EQ(no_proto.status, 400);
  EXPECT_TRUE(no_proto.upgrade_refused);
  EXPECT_EQ(up("/?token=t0k", "foxglove.websocket.v1", "http://evil.example").status, 403);
  EXPECT_EQ(up("/?token=t0k", "foxglove.websocket.v1", "http://localhost:8766").status, 403);
  EXPECT_EQ(up("/", "foxglove.websocket.v1", "").status, 401);
  EXPECT_EQ(up("/?token=t0", "foxglove.websocket.v1", "").status, 401);
  EXPECT_EQ(QueryValue("/?a=1&token=t0k&b", "token"), "t0k");
  EXPECT_EQ(QueryValue("/", "token"), "");
}

}  // namespace
}  // namespace selene::hmi
