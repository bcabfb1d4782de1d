#include "selene/hmi/foxglove_server.h"

#include <atomic>
#include <chrono>
#include <deque>
#include <fstream>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>
#include <thread>
#include <utility>  // before Asio: Boost 1.74's awaitable.hpp needs std::exchange in C++20

#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <nlohmann/json.hpp>

#include "selene/hmi/foxglove_protocol.h"
#include "selene/hmi/http_route.h"
#include "selene/runtime/check.h"
#include "selene/runtime/log.h"

namespace selene::hmi {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;

namespace {

struct Counters {
  std::atomic<int64_t> connections{0}, clients_now{0}, messages_sent{0}, bytes_sent{0}, dropped{0}, slow_closed{0},
      bad{0}, oversized{0}, client_messages{0}, http_requests{0}, http_rejected{0}, upgrades_rejected{0};
};

std::string ContentType(const std::filesystem::path& p) {
  const std::string e = p.extension().string();
  if (e == ".html") return "text/html; charset=utf-8";
  if (e == ".js" || e == ".mjs") return "text/javascript; charset=utf-8";
  if (e == ".css") return "text/css; charset=utf-8";
  if (e == ".json") return "application/json";
  if (e == ".png") return "image/png";
  if (e == ".svg") return "image/svg+xml";
  return "application/octet-stream";
}

void PutU32(std::string* s, uint32_t v) {
  for (int k = 0; k < 4; ++k) s->push_back(static_cast<char>((v >> (8 * k)) & 0xff));
}
void PutU64(std::string* s, uint64_t v) {
  for (int k = 0; k < 8; ++k) s->push_back(static_cast<char>((v >> (8 * k)) & 0xff));
}

}  // namespace

class WsSession;

struct FoxgloveServer::Impl : std::enable_shared_from_this<FoxgloveServer::Impl> {
  ServerOptions o;
  std::vector<ChannelSpec> channels;
  OnClientMessage on_message;
  // Owned apart so that the destructor can destroy it first (see there).
  std::unique_ptr<asio::io_context> ioc_owner = std::make_unique<asio::io_context>(1);
  asio::io_context& ioc = *ioc_owner;
  std::optional<tcp::acceptor> acceptor{std::in_place, ioc};
  uint16_t port = 0;
  std::string own_origin;  // "http://<address>:<port>" when bound to one address beyond loopback
  std::set<std::shared_ptr<WsSession>> sessions;  // io thread only
  std::mutex subscribed_mutex;
  std::map<uint32_t, int> subscribers;  // channel -> subscriptions over all clients
  Counters c;
  std::thread thread;
  uint64_t next_client = 1;

  void Accept();
  void Subscribed(uint32_t channel, int delta) {
    std::lock_guard<std::mutex> lock(subscribed_mutex);
    subscribers[channel] += delta;
  }
};

// One WebSocket client.
class WsSession : public std::enable_shared_from_this<WsSession> {
 public:
  WsSession(std::shared_ptr<FoxgloveServer::Impl> server, tcp::socket socket)
      : s_(std::move(server)),
        ws_(std::move(socket)),
        id_(s_->next_client++),
        state_(
            s_->channels.size(), id_, [this](int level, const std::string& message) { Status(level, message); },
            [this](uint32_t channel, int delta) { s_->Subscribed(channel, delta); }) {}

  void Start(http::request<http::string_body> req) {
    ws_.read_message_max(s_->o.max_message_bytes);
    ws_.set_option(websocket::stream_base::timeout::suggested(beast::role_type::server));
    ws_.set_option(websocket::stream_base::decorator([](websocket::response_type& res) {
      res.set(http::field::sec_websocket_protocol, kFoxgloveSubprotocol);
      res.set(http::field::server, "selene");
    }));
    ws_.async_accept(req, [self = shared_from_this()](beast::error_code ec) {
      if (ec) return;
      self->open_ = true;
      self->s_->sessions.insert(self);
      ++self->s_->c.connections;
      ++self->s_->c.clients_now;
      self->Hello();
      self->Read();
    });
  }

  // Queue a message (io thread). Data messages beyond the cap are dropped.
  void Send(std::shared_ptr<const std::string> data, bool text, bool droppable) {
    if (!open_) return;
    if (droppable && queued_ + data->size() > s_->o.client_queue_bytes) {
      ++s_->c.dropped;
      const auto now = std::chrono::steady_clock::now();
      if (!over_since_) over_since_ = now;
      if (std::chrono::duration<double>(now - *over_since_).count() > s_->o.slow_client_timeout_s) {
        ++s_->c.slow_closed;
        Close();
      }
      return;
    }
    if (droppable) over_since_.reset();
    queued_ += data->size();
    out_.push_back({std::move(data), text});
    if (out_.size() == 1) Write();
  }

  void Publish(uint32_t channel, uint64_t t_ns, const std::shared_ptr<const std::string>& payload) {
    // a copy: Send may close the session and end its subscriptions
    for (const uint32_t sub : state_.SubscriptionsTo(channel)) {
      if (!open_) return;
      auto msg = std::make_shared<std::string>();
      msg->reserve(13 + payload->size());
      msg->push_back(0x01);
      PutU32(msg.get(), sub);
      PutU64(msg.get(), t_ns);
      msg->append(*payload);
      Send(std::move(msg), false, true);
    }
  }

  void Close() {
    if (!open_) return;
    open_ = false;
    state_.UnsubscribeAll();
    s_->sessions.erase(shared_from_this());
    --s_->c.clients_now;
    beast::error_code ec;
    beast::get_lowest_layer(ws_).socket().close(ec);
  }

 private:
  struct Out {
    std::shared_ptr<const std::string> data;
    bool text;
  };

  void Hello() {
    nlohmann::json info = {{"op", "serverInfo"},
                           {"name", s_->o.name},
                           {"capabilities", {"clientPublish", "time"}},
                           {"supportedEncodings", {"json"}},
                           {"metadata", {{"server", "selene"}}},
                           {"sessionId", std::to_string(std::chrono::system_clock::now().time_since_epoch().count())}};
    SendJson(info);
    nlohmann::json adv = {{"op", "advertise"}, {"channels", nlohmann::json::array()}};
    for (size_t k = 0; k < s_->channels.size(); ++k) {
      const ChannelSpec& c = s_->channels[k];
      adv["channels"].push_back({{"id", k + 1},
                                 {"topic", c.topic},
                                 {"encoding", c.encoding},
                                 {"schemaName", c.schema_name},
                                 {"schema", c.schema},
                                 {"schemaEncoding", c.schema_encoding}});
    }
    SendJson(adv);
  }

  void SendJson(const nlohmann::json& j) { Send(std::make_shared<std::string>(j.dump()), true, false); }

  void Status(int level, const std::string& message) {
    ++s_->c.bad;
    SendJson({{"op", "status"}, {"level", level}, {"message", message}});
  }

  void Write() {
    ws_.text(out_.front().text);
    ws_.async_write(asio::buffer(*out_.front().data), [self = shared_from_this()](beast::error_code ec, size_t n) {
      if (ec) {
        self->Close();
        return;
      }
      ++self->s_->c.messages_sent;
      self->s_->c.bytes_sent += static_cast<int64_t>(n);
      self->queued_ -= self->out_.front().data->size();
      self->out_.pop_front();
      if (!self->out_.empty() && self->open_) self->Write();
    });
  }

  void Read() {
    ws_.async_read(in_, [self = shared_from_this()](beast::error_code ec, size_t) {
      if (ec) {
        if (ec == websocket::error::message_too_big) ++self->s_->c.oversized;
        self->Close();
        return;
      }
      const std::string data = beast::buffers_to_string(self->in_.data());
      self->in_.consume(self->in_.size());
      if (self->ws_.got_text()) {
        self->OnText(data);
      } else {
        self->OnBinary(data);
      }
      if (self->open_) self->Read();
    });
  }

  void OnText(const std::string& text) { state_.OnText(text); }

  void OnBinary(const std::string& data) {
    std::optional<ClientMessage> m = state_.OnBinary(data);
    if (!m) return;
    ++s_->c.client_messages;
    if (s_->on_message) {
      try {
        s_->on_message(*m);
      } catch (const std::exception& e) {
        Status(2, std::string("rejected: ") + e.what());
      }
    }
  }

  std::shared_ptr<FoxgloveServer::Impl> s_;
  websocket::stream<beast::tcp_stream> ws_;
  uint64_t id_;
  bool open_ = false;
  beast::flat_buffer in_;
  std::deque<Out> out_;
  size_t queued_ = 0;
  std::optional<std::chrono::steady_clock::time_point> over_since_;
  FoxgloveClientState state_;  // subscriptions and advertised channels
};

// One HTTP connection: a static file, or the upgrade to a WebSocket.
class HttpSession : public std::enable_shared_from_this<HttpSession> {
 public:
  HttpSession(std::shared_ptr<FoxgloveServer::Impl> server, tcp::socket socket)
      : s_(std::move(server)), stream_(std::move(socket)) {}

  void Start() {
    parser_.emplace();
    parser_->body_limit(16 * 1024);
    parser_->header_limit(16 * 1024);
    stream_.expires_after(std::chrono::seconds(30));
    http::async_read(stream_, buffer_, *parser_, [self = shared_from_this()](beast::error_code ec, size_t) {
      if (ec) return;
      self->OnRequest(self->parser_->release());
    });
  }

 private:
  void Reply(http::status status, std::string body, const std::string& type, bool keep = false) {
    auto res = std::make_shared<http::response<http::string_body>>(status, 11);
    res->set(http::field::server, "selene");
    res->set(http::field::content_type, type);
    res->set(http::field::cache_control, "no-store");
    res->keep_alive(keep);
    res->body() = std::move(body);
    res->prepare_payload();
    http::async_write(stream_, *res, [self = shared_from_this(), res](beast::error_code, size_t) {
      beast::error_code ec;
      self->stream_.socket().shutdown(tcp::socket::shutdown_send, ec);
    });
  }

  void OnRequest(http::request<http::string_body> req) {
    ++s_->c.http_requests;
    HttpRequestView view;
    view.method = std::string(req.method_string());
    view.target = std::string(req.target());
    view.upgrade = websocket::is_upgrade(req);
    view.subprotocols = std::string(req[http::field::sec_websocket_protocol]);
    view.origin = std::string(req[http::field::origin]);
    HttpPolicy policy;
    policy.port = s_->port;
    policy.allowed_origins = s_->o.allowed_origins;
    // the page this server serves, when bound to one address beyond
    // loopback, comes from that address: its own origin
    if (!s_->own_origin.empty()) policy.allowed_origins.push_back(s_->own_origin);
    policy.token = s_->o.token;
    policy.web_root = s_->o.web_root;
    const HttpRoute route = RouteHttpRequest(view, policy);
    switch (route.kind) {
      case HttpRoute::Kind::kUpgrade:
        stream_.expires_never();
        std::make_shared<WsSession>(s_, stream_.release_socket())->Start(std::move(req));
        return;
      case HttpRoute::Kind::kRefuse:
        ++(route.upgrade_refused ? s_->c.upgrades_rejected : s_->c.http_rejected);
        Reply(static_cast<http::status>(route.status), route.body, "text/plain");
        return;
      case HttpRoute::Kind::kFile: {
        std::ifstream in(route.file, std::ios::binary);
        std::stringstream ss;
        ss << in.rdbuf();
        Reply(http::status::ok, ss.str(), ContentType(route.file));
        return;
      }
    }
  }

  std::shared_ptr<FoxgloveServer::Impl> s_;
  beast::tcp_stream stream_;
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::string_body>> parser_;
};

void FoxgloveServer::Impl::Accept() {
  acceptor->async_accept([self = shared_from_this()](beast::error_code ec, tcp::socket socket) {
    if (!ec) std::make_shared<HttpSession>(self, std::move(socket))->Start();
    if (self->acceptor->is_open()) self->Accept();
  });
}

FoxgloveServer::FoxgloveServer(const ServerOptions& o, std::vector<ChannelSpec> channels, OnClientMessage on_message)
    : impl_(std::make_shared<Impl>()) {
  Impl& m = *impl_;
  m.o = o;
  m.channels = std::move(channels);
  m.on_message = std::move(on_message);
  beast::error_code ec;
  const auto address = asio::ip::make_address(o.bind_address, ec);
  SELENE_THROW_UNLESS(!ec, "console: bad bind address '{}': {}", o.bind_address, ec.message());
  const tcp::endpoint ep(address, o.port);
  m.acceptor->open(ep.protocol(), ec);
  if (!ec) m.acceptor->set_option(asio::socket_base::reuse_address(true), ec);
  if (!ec) m.acceptor->bind(ep, ec);
  if (!ec) m.acceptor->listen(asio::socket_base::max_listen_connections, ec);
  SELENE_THROW_UNLESS(!ec, "console: cannot listen on {}:{}: {}", o.bind_address, o.port, ec.message());
  m.port = m.acceptor->local_endpoint().port();
  if (!address.is_unspecified() && !address.is_loopback())
    m.own_origin = address.is_v6() ? fmt::format("http://[{}]:{}", o.bind_address, m.port)
                                   : fmt::format("http://{}:{}", o.bind_address, m.port);
  m.Accept();
  m.thread = std::thread([&m] { m.ioc.run(); });
}

FoxgloveServer::~FoxgloveServer() {
  Impl& m = *impl_;
  // Close, then stop, on the io thread (a stop() from here could come
  // first and leave the connections open).
  asio::post(m.ioc, [&m] {
    beast::error_code ec;
    m.acceptor->close(ec);
    for (auto s : std::set<std::shared_ptr<WsSession>>(m.sessions)) s->Close();
    m.ioc.stop();
  });
  if (m.thread.joinable()) m.thread.join();
  // The stopped io_context still holds each connection's pending handler,
  // which holds its session, which holds this Impl: a cycle that leaked
  // every server with a client (LeakSanitizer, asan preset). Destroying
  // the io_context destroys those handlers (Asio's way of releasing
  // shared_ptr-owned connections); the acceptor goes first, as it uses it.
  m.acceptor.reset();
  m.sessions.clear();
  m.ioc_owner.reset();
}

uint16_t FoxgloveServer::port() const { return impl_->port; }

std::string FoxgloveServer::url() const {
  return fmt::format("ws://{}:{}", impl_->o.bind_address, impl_->port);
}

uint32_t FoxgloveServer::channel(const std::string& topic) const {
  for (size_t k = 0; k < impl_->channels.size(); ++k)
    if (impl_->channels[k].topic == topic) return static_cast<uint32_t>(k + 1);
  return 0;
}

bool FoxgloveServer::has_subscribers(uint32_t channel) const {
  std::lock_guard<std::mutex> lock(impl_->subscribed_mutex);
  auto it = impl_->subscribers.find(channel);
  return it != impl_->subscribers.end() && it->second > 0;
}

void FoxgloveServer::Publish(uint32_t channel, uint64_t t_ns, std::string payload) {
  auto data = std::make_shared<const std::string>(std::move(payload));
  asio::post(impl_->ioc, [m = impl_, channel, t_ns, data] {
    for (auto& s : std::set<std::shared_ptr<WsSession>>(m->sessions)) s->Publish(channel, t_ns, data);
  });
}

ServerStats FoxgloveServer::stats() const {
  const Counters& c = impl_->c;
  ServerStats s;
  s.connections = c.connections;
  s.clients_now = c.clients_now;
  s.messages_sent = c.messages_sent;
  s.bytes_sent = c.bytes_sent;
  s.dropped_for_slow_clients = c.dropped;
  s.slow_clients_disconnected = c.slow_closed;
  s.bad_messages = c.bad;
  s.oversized_closed = c.oversized;
  s.client_messages = c.client_messages;
  s.http_requests = c.http_requests;
  s.http_rejected = c.http_rejected;
  s.upgrades_rejected = c.upgrades_rejected;
  return s;
}

}  // namespace selene::hmi
