// The operator-console server with the real Foxglove client library, and
// against bad input.
#include <arpa/inet.h>
#include <ifaddrs.h>
#include <net/if.h>
#include <netinet/in.h>

#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <cmath>
#include <fstream>
#include <functional>
#include <set>
#include <chrono>
#include <cstdio>
#include <thread>
#include <utility>

#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "selene/hmi/console_messages.h"
#include "selene/hmi/foxglove_server.h"
#include "selene/runtime/check.h"
#include "support.h"

namespace selene::hmi {
namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;

std::string RunNode(const std::string& args) {
  const std::string cmd = std::string("node ") + selene_test::SourceDir() + "/tests/hmi/foxglove_check/check.mjs " + args + " 2>&1";
  std::string out;
  FILE* p = popen(cmd.c_str(), "r");
  char buf[4096];
  for (size_t n; p && (n = fread(buf, 1, sizeof buf, p)) > 0;) out.append(buf, n);
  if (p) pclose(p);
  return out;
}

// A tiny rover: odometry integrates the last Twist received; a camera
// frame (a real JPEG) five times a second.
struct FakeRover {
  std::atomic<double> v{0}, w{0};
  std::atomic<bool> stop{false};
  std::thread thread;
  void Run(FoxgloveServer* s) {
    thread = std::thread([this, s] {
      cv::Mat img(48, 64, CV_8UC3, cv::Scalar(90, 90, 90));
      std::vector<uchar> jpeg;
      cv::imencode(".jpg", img, jpeg);
      double x = 0, yaw = 0;
      for (int k = 0; !stop; ++k) {
        const double dt = 0.02;
        x += v * std::cos(yaw) * dt;
        yaw += w * dt;
        OdometryMessage m;
        m.t_ns = static_cast<uint64_t>(k) * 20000000ULL;
        m.x = x;
        m.yaw = yaw;
        m.v = v;
        m.w = w;
        s->Publish(s->channel("/odom"), m.t_ns, OdometryJson(m));
        if (k % 10 == 0)
          s->Publish(s->channel("/camera/delayed"), m.t_ns,
                     CompressedImageJson(m.t_ns, "mast", "jpeg", std::string(jpeg.begin(), jpeg.end())));
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
    });
  }
  void Stop() {
    stop = true;
    if (thread.joinable()) thread.join();
  }
  ~FakeRover() { Stop(); }
};

TEST(FoxgloveServer, RealFoxgloveClientSubscribesDecodesAndDrives) {
  FakeRover rover;
  FoxgloveServer server({}, ConsoleChannels(), [&](const ClientMessage& m) {
    if (m.topic != "/cmd_vel") return;
    double v = 0, w = 0;
    ParseTwistJson(m.payload, &v, &w);
    rover.v = v;
    rover.w = w;
  });
  rover.Run(&server);
  // the rover publishes to the server: it stops before the server goes (declared after it, destroyed before)
  struct StopFirst {
    FakeRover* r;
    ~StopFirst() { r->Stop(); }
  } stop_first{&rover};
  const std::string out = RunNode(fmt::format("ws://127.0.0.1:{}", server.port()));
  nlohmann::json j;
  ASSERT_NO_THROW(j = nlohmann::json::parse(out)) << out;
  ASSERT_TRUE(j["error"].is_null()) << out;
  EXPECT_EQ(j["serverInfo"]["name"], "selene");
  EXPECT_NE(j["serverInfo"]["capabilities"].dump().find("clientPublish"), std::string::npos);
  EXPECT_EQ(j["channels"].size(), ConsoleChannels().size());
  EXPECT_EQ(j["camera"]["format"], "jpeg");
  EXPECT_TRUE(j["camera"]["jpeg"].get<bool>());  // decoded from base64 to a JPEG
  const auto& odom = j["odometry"];
  ASSERT_GT(odom.size(), 30u);
  EXPECT_GT(odom.back()["x"].get<double>(), odom.front()["x"].get<double>() + 0.05);  // the Twist drove it
  EXPECT_NEAR(odom.back()["v"].get<double>(), 0.8, 1e-12);
  EXPECT_GT(server.stats().client_messages, 0);
}

// A raw client for the bad cases.
struct RawClient {
  asio::io_context ioc;
  websocket::stream<tcp::socket> ws{ioc};
  beast::error_code Connect(uint16_t port, const std::string& origin = "", const std::string& target = "/") {
    tcp::resolver r(ioc);
    asio::connect(ws.next_layer(), r.resolve("127.0.0.1", std::to_string(port)));
    ws.set_option(websocket::stream_base::decorator([origin](websocket::request_type& req) {
      req.set(http::field::sec_websocket_protocol, "foxglove.websocket.v1");
      if (!origin.empty()) req.set(http::field::origin, origin);
    }));
    beast::error_code ec;
    ws.handshake("127.0.0.1", target, ec);
    return ec;
  }
  std::string ReadText() {
    beast::flat_buffer b;
    ws.read(b);
    return beast::buffers_to_string(b.data());
  }
};

std::string HttpGet(uint16_t port, const std::string& target, int* status) {
  asio::io_context ioc;
  tcp::socket s(ioc);
  tcp::resolver r(ioc);
  asio::connect(s, r.resolve("127.0.0.1", std::to_string(port)));
  http::request<http::empty_body> req(http::verb::get, target, 11);
  req.set(http::field::host, "127.0.0.1");
  http::write(s, req);
  beast::flat_buffer b;
  http::response<http::string_body> res;
  beast::error_code ec;
  http::read(s, b, res, ec);
  *status = static_cast<int>(res.result_int());
  return res.body();
}

TEST(FoxgloveServer, BadInputIsCountedAndTheServerStaysUp) {
  std::atomic<int> accepted{0};
  ServerOptions o;
  o.max_message_bytes = 64 * 1024;
  o.client_queue_bytes = 256 * 1024;
  o.slow_client_timeout_s = 0.5;
  o.web_root = selene_test::SourceDir() + "/hmi_bridge/config";  // any folder with a file in it
  FoxgloveServer server(o, ConsoleChannels(), [&](const ClientMessage& m) {
    double v, w;
    ParseTwistJson(m.payload, &v, &w);  // throws on bad payloads: reported to the client
    ++accepted;
  });
  {
    RawClient c;
    ASSERT_FALSE(c.Connect(server.port()));
    EXPECT_NE(c.ReadText().find("serverInfo"), std::string::npos);
    EXPECT_NE(c.ReadText().find("advertise"), std::string::npos);
    auto send_text = [&](const std::string& t) {
      c.ws.text(true);
      c.ws.write(asio::buffer(t));
      return c.ReadText();
    };
    EXPECT_NE(send_text("{not json").find("malformed JSON"), std::string::npos);
    EXPECT_NE(send_text(R"({"no":"op"})").find("'op'"), std::string::npos);
    EXPECT_NE(send_text(R"({"op":"subscribe","subscriptions":[{"id":1,"channelId":99}]})").find("unknown channel 99"),
              std::string::npos);
    EXPECT_NE(send_text(R"({"op":"advertise","channels":[{"id":5,"topic":"/cmd_vel","encoding":"cdr","schemaName":"x"}]})")
                  .find("not supported"),
              std::string::npos);
    c.ws.binary(true);
    const std::string unknown_channel("\x01\x07\x00\x00\x00{}", 7);
    c.ws.write(asio::buffer(unknown_channel));
    EXPECT_NE(c.ReadText().find("not advertised"), std::string::npos);
    c.ws.text(true);
    c.ws.write(asio::buffer(std::string(R"({"op":"advertise","channels":[{"id":2,"topic":"/cmd_vel","encoding":"json","schemaName":"geometry_msgs/msg/Twist"}]})")));
    c.ws.binary(true);
    const std::string bad_twist = std::string("\x01\x02\x00\x00\x00", 5) + R"({"linear":{"x":"fast"}})";
    c.ws.write(asio::buffer(bad_twist));
    EXPECT_NE(c.ReadText().find("linear.x missing or not a number"), std::string::npos);
    const std::string good_twist = std::string("\x01\x02\x00\x00\x00", 5) + R"({"linear":{"x":0.5},"angular":{"z":0}})";
    c.ws.write(asio::buffer(good_twist));
    // an oversized message closes this connection only
    const std::string huge = std::string("\x01\x02\x00\x00\x00", 5) + std::string(100 * 1024, ' ');
    beast::error_code ec;
    c.ws.write(asio::buffer(huge), ec);
    beast::flat_buffer b;
    c.ws.read(b, ec);
    EXPECT_TRUE(ec) << "the connection stayed open after an oversized message";
  }
  for (int k = 0; k < 100 && server.stats().oversized_closed == 0; ++k)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_EQ(accepted.load(), 1);
  EXPECT_EQ(server.stats().oversized_closed, 1);
  EXPECT_GE(server.stats().bad_messages, 6);
  // a browser page from elsewhere may not connect; one from this server may
  {
    RawClient evil;
    EXPECT_TRUE(evil.Connect(server.port(), "http://evil.example"));
    RawClient own;
    EXPECT_FALSE(own.Connect(server.port(), fmt::format("http://127.0.0.1:{}", server.port())));
  }
  // static files: served from the root, nothing outside it
  int status = 0;
  EXPECT_NE(HttpGet(server.port(), "/teleop_xbox360.yaml", &status).find("enable_button"), std::string::npos);
  EXPECT_EQ(status, 200);
  // a target with no path (only a query) or not starting with '/' once
  // threw std::out_of_range on the server's thread, which ended the process
  for (const char* t : {"/../CMakeLists.txt", "/%2e%2e/CMakeLists.txt", "//etc/passwd", "/nothing.html", "?x",
                        "teleop_xbox360.yaml"}) {
    HttpGet(server.port(), t, &status);
    EXPECT_EQ(status, 404) << t;
  }
  EXPECT_NE(HttpGet(server.port(), "/teleop_xbox360.yaml", &status).find("enable_button"), std::string::npos)
      << "the server stopped serving after a bad target";
  // a client that subscribes and stops reading: its data is dropped, then it is let go
  {
    RawClient slow;
    ASSERT_FALSE(slow.Connect(server.port()));
    slow.ReadText();
    slow.ReadText();
    slow.ws.text(true);
    slow.ws.write(asio::buffer(std::string(R"({"op":"subscribe","subscriptions":[{"id":1,"channelId":1}]})")));
    const std::string frame(32 * 1024, 'x');
    const auto t0 = std::chrono::steady_clock::now();
    while (server.stats().slow_clients_disconnected == 0 && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(20)) {
      server.Publish(1, 0, frame);
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    EXPECT_GT(server.stats().dropped_for_slow_clients, 0);
    EXPECT_EQ(server.stats().slow_clients_disconnected, 1);
  }
  // and the server still serves
  RawClient after;
  EXPECT_FALSE(after.Connect(server.port()));
  EXPECT_NE(after.ReadText().find("serverInfo"), std::string::npos);
}

// The machine's first non-loopback IPv4 address, or "" when it has none.
std::string OtherAddress() {
  ifaddrs* list = nullptr;
  if (getifaddrs(&list) != 0) return "";
  std::string out;
  for (ifaddrs* a = list; a && out.empty(); a = a->ifa_next) {
    if (!a->ifa_addr || a->ifa_addr->sa_family != AF_INET || (a->ifa_flags & IFF_LOOPBACK)) continue;
    char buf[INET_ADDRSTRLEN];
    inet_ntop(AF_INET, &reinterpret_cast<sockaddr_in*>(a->ifa_addr)->sin_addr, buf, sizeof buf);
    out = buf;
  }
  freeifaddrs(list);
  return out;
}

bool Reachable(const std::string& address, uint16_t port) {
  asio::io_context ioc;
  tcp::socket s(ioc);
  beast::error_code ec;
  s.connect(tcp::endpoint(asio::ip::make_address(address), port), ec);
  return !ec;
}

// The console listens on loopback unless it is told another address; then
// it is reachable there.
TEST(FoxgloveServer, ListensOnLoopbackUnlessToldOtherwise) {
  const std::string other = OtherAddress();
  if (other.empty()) GTEST_SKIP() << "this machine has no non-loopback IPv4 address to try";
  {
    FoxgloveServer server(ServerOptions{}, ConsoleChannels(), nullptr);
    EXPECT_TRUE(Reachable("127.0.0.1", server.port()));
    EXPECT_FALSE(Reachable(other, server.port())) << "the default server answers on " << other;
  }
  ServerOptions o;
  o.bind_address = "0.0.0.0";
  FoxgloveServer server(o, ConsoleChannels(), nullptr);
  EXPECT_TRUE(Reachable(other, server.port()));
}

TEST(FoxgloveServer, TokenGuardsTheConnection) {
  ServerOptions o;
  o.token = "s3cret";
  FoxgloveServer server(o, ConsoleChannels(), nullptr);
  RawClient none, wrong, right;
  EXPECT_TRUE(none.Connect(server.port()));
  EXPECT_TRUE(wrong.Connect(server.port(), "", "/?token=guess"));
  EXPECT_FALSE(right.Connect(server.port(), "", "/?token=s3cret"));
  EXPECT_EQ(server.stats().upgrades_rejected, 2);
}

TEST(ConsoleMessages, Base64AndTwist) {
  EXPECT_EQ(Base64Encode(""), "");
  EXPECT_EQ(Base64Encode("f"), "Zg==");
  EXPECT_EQ(Base64Encode("fo"), "Zm8=");
  EXPECT_EQ(Base64Encode("foobar"), "Zm9vYmFy");
  double v = 0, w = 0;
  ParseTwistJson(R"({"linear":{"x":0.4,"y":0,"z":0},"angular":{"x":0,"y":0,"z":-0.2}})", &v, &w);
  EXPECT_DOUBLE_EQ(v, 0.4);
  EXPECT_DOUBLE_EQ(w, -0.2);
  EXPECT_THROW(ParseTwistJson("[]", &v, &w), Error);
  EXPECT_THROW(ParseTwistJson(R"({"linear":{"x":1e999},"angular":{"z":0}})", &v, &w), Error);
}

}  // namespace
}  // namespace selene::hmi

namespace selene::hmi {
namespace {

// The shipped Foxglove/Lichtblick layout (hmi_bridge/config/foxglove_layout.json)
// parses, and every topic its panels name is one the console serves or, for
// the Teleop panel, takes.
TEST(FoxgloveLayout, EveryPanelTopicIsAConsoleChannel) {
  const std::string path = selene_test::SourceDir() + "/hmi_bridge/config/foxglove_layout.json";
  std::ifstream in(path);
  ASSERT_TRUE(in) << path;
  const nlohmann::json layout = nlohmann::json::parse(in);
  std::set<std::string> served;
  for (const ChannelSpec& c : ConsoleChannels()) served.insert(c.topic);
  std::vector<std::string> named;
  for (const auto& [id, panel] : layout.at("configById").items()) {
    if (panel.contains("imageMode") && panel["imageMode"].contains("imageTopic"))
      named.push_back(panel["imageMode"]["imageTopic"]);
    if (panel.contains("topics"))
      for (const auto& [topic, cfg] : panel["topics"].items()) named.push_back(topic);
    if (panel.contains("paths"))
      for (const auto& p : panel["paths"]) {
        const std::string v = p.at("value");
        named.push_back(v.substr(0, v.find('.')));
      }
    if (id.rfind("Teleop!", 0) == 0) {
      EXPECT_EQ(panel.at("topic"), "/cmd_vel");
    }
  }
  ASSERT_GE(named.size(), 6u);
  for (const auto& t : named) EXPECT_TRUE(served.count(t)) << t << " is not a console channel";
  // the layout's tree names only panels it configures
  std::function<void(const nlohmann::json&)> walk = [&](const nlohmann::json& node) {
    if (node.is_string()) {
      EXPECT_TRUE(layout["configById"].contains(node.get<std::string>())) << node;
      return;
    }
    walk(node.at("first"));
    walk(node.at("second"));
  };
  walk(layout.at("layout"));
}

}  // namespace
}  // namespace selene::hmi

namespace selene::hmi {
namespace {

// The quaternion of a Z-Y-X attitude: yaw turns x toward y, pitch + puts the
// nose down, roll + lifts the left side (the rover state's conventions).
TEST(ConsoleMessages, QuaternionFromYawPitchRollRotatesAsTheRoverState) {
  const auto rotate = [](const Quaternion& q, double vx, double vy, double vz) {
    // v' = q v q*, expanded
    const double tx = 2 * (q.y * vz - q.z * vy), ty = 2 * (q.z * vx - q.x * vz), tz = 2 * (q.x * vy - q.y * vx);
    return std::array<double, 3>{vx + q.w * tx + (q.y * tz - q.z * ty), vy + q.w * ty + (q.z * tx - q.x * tz),
                                 vz + q.w * tz + (q.x * ty - q.y * tx)};
  };
  const auto near = [](const std::array<double, 3>& a, std::array<double, 3> b) {
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(a[k], b[k], 1e-12) << k;
  };
  near(rotate(QuaternionFromYawPitchRoll(M_PI / 2, 0, 0), 1, 0, 0), {0, 1, 0});
  near(rotate(QuaternionFromYawPitchRoll(0, 0.3, 0), 1, 0, 0), {std::cos(0.3), 0, -std::sin(0.3)});
  near(rotate(QuaternionFromYawPitchRoll(0, 0, 0.2), 0, 1, 0), {0, std::cos(0.2), std::sin(0.2)});
  const Quaternion q = QuaternionFromYawPitchRoll(1.0, -0.4, 0.25);
  EXPECT_NEAR(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w, 1.0, 1e-12);
  // and the transforms message carries them as Foxglove names the fields
  const nlohmann::json j = nlohmann::json::parse(
      FrameTransformsJson({{1'500'000'000, "odom", "base_link", 1, 2, 3, QuaternionFromYawPitchRoll(M_PI / 2, 0, 0)}}));
  EXPECT_EQ(j["transforms"][0]["parent_frame_id"], "odom");
  EXPECT_EQ(j["transforms"][0]["timestamp"]["sec"], 1);
  EXPECT_EQ(j["transforms"][0]["timestamp"]["nsec"], 500'000'000);
  EXPECT_NEAR(j["transforms"][0]["rotation"]["w"].get<double>(), std::sqrt(0.5), 1e-12);
}

}  // namespace
}  // namespace selene::hmi
