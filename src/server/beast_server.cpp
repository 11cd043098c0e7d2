// The network layer of `boodle serve` (server.hpp) on Boost.Beast: HTTP/1.1 with keep-alive and
// the WebSocket stream on one port. This is the only translation unit of the server that includes
// Beast or Asio (each costs ~17 s to compile); what it decides (access, target decoding, static
// files) lives in access.cpp, free of them.
//
// Threads: `io_threads` threads run one io_context. Every connection lives on its own strand, so
// its handlers never run concurrently; REST handlers run on these threads too.
#include <algorithm>
#include <array>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <fstream>
#include <limits>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "access.hpp"
#include "beast.hpp"
#include "boodle/server/server.hpp"

namespace boodle::server {
namespace {

using namespace beast_io;  // NOLINT: beast, http, websocket, net, tcp
using HttpRequest = http::request<http::string_body>;
using HttpResponse = http::response<http::string_body>;

constexpr auto kIdleTimeout = std::chrono::seconds(120);  ///< a keep-alive connection's silence
constexpr auto kTransferTimeout = std::chrono::minutes(5);  ///< one body read or response write
constexpr auto kLingerTimeout = std::chrono::seconds(2);  ///< see HttpSession::linger
constexpr auto kStopGrace = std::chrono::seconds(2);  ///< for clients to finish closing on stop()
constexpr std::size_t kMaxPendingReplies = 16;  ///< pongs queued per socket; more pings are dropped
constexpr std::size_t kMaxClientMessage = 64 * 1024;  ///< a client's WebSocket message
constexpr std::string_view kStreamPath = "/api/v1/stream";

std::string_view sv(beast::string_view s) { return {s.data(), s.size()}; }

/// A connection that stop() closes.
class Connection {
 public:
  virtual ~Connection() = default;
  /// Thread-safe: posts the close to the connection's strand.
  virtual void shutdown() = 0;
  /// Called after the io threads ended: drop what refers to objects outside the server (the
  /// hub subscription), since queued handlers are only destroyed with the io_context.
  virtual void detach() {}
};

/// What every connection shares; owned by the server, outlives every connection's handlers.
struct Shared {
  ServerOptions options;
  Handler handler;
  Hub* hub = nullptr;
  std::uint16_t port = 0;
  std::vector<std::string> hosts;  ///< allowed Host values (access.hpp)
  std::string cookie_name;         ///< per port: servers on other ports keep their own cookie

  /// Adds a live connection; false once stopping (the caller drops it, which closes it).
  bool track(const std::shared_ptr<Connection>& connection) {
    std::lock_guard lock(mutex_);
    if (stopping_) return false;
    std::erase_if(connections_, [](const auto& c) { return c.expired(); });
    connections_.push_back(connection);
    return true;
  }
  /// Marks the server stopping (track refuses from now on) and returns the live connections.
  std::vector<std::shared_ptr<Connection>> begin_stop() {
    std::lock_guard lock(mutex_);
    stopping_ = true;
    std::vector<std::shared_ptr<Connection>> live;
    for (const auto& c : connections_)
      if (auto s = c.lock()) live.push_back(std::move(s));
    return live;
  }
  bool stopping() {
    std::lock_guard lock(mutex_);
    return stopping_;
  }

 private:
  std::mutex mutex_;
  bool stopping_ = false;
  std::vector<std::weak_ptr<Connection>> connections_;
};

/// A Response as Beast's message, with the headers every answer carries.
HttpResponse to_beast(Response response, unsigned version, bool keep_alive) {
  HttpResponse out;
  out.version(version);
  out.result(static_cast<unsigned>(response.status));
  out.set(http::field::server, "boodle");
  out.set(http::field::content_type, response.content_type);
  out.set(http::field::cache_control, "no-store");
  out.set("X-Content-Type-Options", "nosniff");
  out.set("X-Frame-Options", "DENY");  // no other page may frame the UI (clickjacking)
  out.keep_alive(keep_alive);
  out.body() = std::move(response.body);
  out.prepare_payload();
  return out;
}

Response error_with_status(const Error& error, int status) {
  Response r = error_response(error);
  r.status = status;
  return r;
}

/// A static file of the UI (or the "not built" page); `cache` is its Cache-Control.
Response static_response(const std::filesystem::path& root, std::string_view path,
                         std::string& cache) {
  const StaticLookup lookup = resolve_static(root, path);
  cache = "no-cache";
  switch (lookup.kind) {
    case StaticLookup::Kind::kNotBuilt:
      return Response{200, "text/html; charset=utf-8", ui_not_built_page()};
    case StaticLookup::Kind::kForbidden:
      return error_with_status(make_error(ErrorCode::kInvalidArgument, std::string(path),
                                          "a path outside the UI", "a file of the UI build"),
                               403);
    case StaticLookup::Kind::kNotFound:
      return error_response(make_error(ErrorCode::kNotFound, std::string(path),
                                       "no such file in the UI", "a file of the UI build"));
    case StaticLookup::Kind::kFile:
      break;
  }
  std::ifstream in(lookup.file, std::ios::binary);
  std::ostringstream data;
  data << in.rdbuf();
  if (!in)
    return error_response(make_error(ErrorCode::kIo, lookup.file.string(), "cannot read the file"));
  // Vite names what it puts under assets/ by content hash: those never change.
  if (path.substr(0, 8) == "/assets/") cache = "public, max-age=31536000, immutable";
  return Response{200, std::string(content_type_for(lookup.file)), std::move(data).str()};
}

/// Calls the API handler; an exception from it answers 500 rather than ending the server.
Response call_handler(const Handler& handler, HttpRequest&& req, Target&& target) {
  Request request;
  request.method = std::string(sv(req.method_string()));
  request.path = std::move(target.path);
  request.query = std::move(target.query);
  request.content_type = std::string(sv(req[http::field::content_type]));
  request.body = std::move(req.body());
  try {
    return handler(request);
  } catch (const std::exception& e) {
    return error_response(make_error(ErrorCode::kInternal, request.path,
                                     std::string("internal error: ") + e.what(),
                                     "no exception; please report this with the request"));
  }
}

Credentials credentials_of(const HttpRequest& req, const Target& target,
                           const std::string& cookie_name) {
  Credentials c;
  c.host = std::string(sv(req[http::field::host]));
  if (auto o = req.find(http::field::origin); o != req.end()) c.origin = std::string(sv(o->value()));
  if (auto t = std::find_if(target.query.begin(), target.query.end(),
                            [](const auto& kv) { return kv.first == "token"; });
      t != target.query.end())
    c.query_token = t->second;
  if (auto a = req.find(http::field::authorization); a != req.end())
    c.bearer_token = bearer_value(sv(a->value()));
  for (auto [it, end] = req.equal_range(http::field::cookie); it != end && !c.cookie_token; ++it)
    c.cookie_token = cookie_value(sv(it->value()), cookie_name);
  return c;
}

/// One /api/v1/stream client. Messages come from its Hub subscriber one at a time: exactly one
/// async_write is in flight; when the subscriber runs dry the session waits for the hub's notify,
/// which posts write_next to this session's strand.
class WsSession final : public Connection, public std::enable_shared_from_this<WsSession> {
 public:
  WsSession(beast::tcp_stream&& stream, Shared& shared)
      : ws_(std::move(stream)), executor_(ws_.get_executor()), shared_(shared) {}

  void start(HttpRequest&& upgrade) {
    upgrade_ = std::move(upgrade);
    beast::get_lowest_layer(ws_).expires_never();  // the websocket's own timeouts take over
    ws_.set_option(websocket::stream_base::timeout::suggested(beast::role_type::server));
    ws_.set_option(websocket::stream_base::decorator(
        [](websocket::response_type& res) { res.set(http::field::server, "boodle"); }));
    ws_.read_message_max(kMaxClientMessage);
    ws_.async_accept(upgrade_, beast::bind_front_handler(&WsSession::on_accept, shared_from_this()));
  }

  void shutdown() override {
    net::post(executor_, [self = shared_from_this()] {
      self->closing_ = true;
      self->subscriber_.reset();
      if (!self->accepted_) {
        beast::get_lowest_layer(self->ws_).close();
      } else if (self->ws_.is_open()) {
        // going_away (1001): the server is shutting down; the client may reconnect later.
        self->ws_.async_close(websocket::close_code::going_away, [self](beast::error_code) {});
      }
    });
  }

  void detach() override {
    subscriber_.reset();
    beast::get_lowest_layer(ws_).close();  // a client that never answered the close sees EOF
  }

 private:
  void on_accept(beast::error_code ec) {
    if (ec || closing_) return;
    accepted_ = true;
    // The hub calls this with its lock held: it only posts. It holds a weak pointer so that a
    // session is never destroyed (and unsubscribed) inside the hub's lock.
    subscriber_ = shared_.hub->subscribe([executor = executor_, weak = weak_from_this()] {
      net::post(executor, [weak] {
        if (auto self = weak.lock()) self->write_next();
      });
    });
    read_next();
    write_next();
  }

  void write_next() {
    if (writing_ || closing_ || !subscriber_) return;
    std::optional<HubMessage> message;
    if (!replies_.empty()) {
      message = HubMessage{false, std::move(replies_.front())};
      replies_.pop_front();
    } else {
      message = subscriber_->next();
    }
    if (!message) return;  // the next notify wakes us
    writing_ = true;
    in_flight_ = std::move(message->data);  // kept alive until the write completes
    ws_.binary(message->binary);
    ws_.async_write(net::buffer(*in_flight_),
                    beast::bind_front_handler(&WsSession::on_write, shared_from_this()));
  }

  void on_write(beast::error_code ec, std::size_t) {
    writing_ = false;
    in_flight_.reset();
    if (ec) return stop_streaming();
    write_next();
  }

  void read_next() {
    ws_.async_read(read_buffer_, beast::bind_front_handler(&WsSession::on_read, shared_from_this()));
  }

  /// Client messages are ignored except {"type": "ping"}, answered {"type": "pong"} (a UI's
  /// liveness check that works where WebSocket pings are not exposed to scripts).
  void on_read(beast::error_code ec, std::size_t) {
    if (ec) return stop_streaming();
    if (ws_.got_text()) {
      const auto text = beast::buffers_to_string(read_buffer_.data());
      const auto json = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
      if (json.is_object() && json.value("type", "") == "ping" &&
          replies_.size() < kMaxPendingReplies) {
        replies_.push_back(std::make_shared<const std::string>(R"({"type":"pong"})"));
        write_next();
      }
    }
    read_buffer_.consume(read_buffer_.size());
    read_next();
  }

  /// The socket failed or closed: unsubscribe at once so the hub stops queueing for it.
  void stop_streaming() {
    closing_ = true;
    subscriber_.reset();
  }

  websocket::stream<beast::tcp_stream> ws_;
  net::any_io_executor executor_;  ///< the connection's strand
  Shared& shared_;
  HttpRequest upgrade_;
  beast::flat_buffer read_buffer_;
  std::shared_ptr<Subscriber> subscriber_;
  std::shared_ptr<const std::string> in_flight_;
  std::deque<std::shared_ptr<const std::string>> replies_;
  bool accepted_ = false, writing_ = false, closing_ = false;
};

/// One HTTP connection: reads a request's header, checks access, then reads the body and
/// answers, or hands the socket to a WsSession for /api/v1/stream.
class HttpSession final : public Connection, public std::enable_shared_from_this<HttpSession> {
 public:
  HttpSession(tcp::socket&& socket, Shared& shared)
      : stream_(std::move(socket)), executor_(stream_.get_executor()), shared_(shared) {}

  void start() {
    net::dispatch(executor_, beast::bind_front_handler(&HttpSession::read_header,
                                                       shared_from_this()));
  }

  void shutdown() override {
    net::post(executor_, [self = shared_from_this()] { self->close(tcp::socket::shutdown_both); });
  }
  void detach() override { close(tcp::socket::shutdown_both); }

 private:
  void read_header() {
    parser_.emplace();
    // No limit while reading the header: a Content-Length over the limit is answered 413 in
    // on_header, after the access checks; read_body sets the limit for chunked bodies.
    // (Not boost::none: Beast 1.74 compares a Content-Length against it and fails.)
    parser_->body_limit(std::numeric_limits<std::uint64_t>::max());
    stream_.expires_after(kIdleTimeout);
    http::async_read_header(stream_, buffer_, *parser_,
                            beast::bind_front_handler(&HttpSession::on_header, shared_from_this()));
  }

  void on_header(beast::error_code ec, std::size_t) {
    if (ec) return fail(ec);
    const HttpRequest& req = parser_->get();
    auto target = decode_target(sv(req.target()));
    if (!target) return reply(error_response(target.error()), false);
    const Access access = check_access(credentials_of(req, *target, shared_.cookie_name),
                                       shared_.hosts, shared_.options.token);
    if (access != Access::kAllowed) {
      const auto [status, error] = access_error(access);
      return reply(error_with_status(error, status), false);
    }
    set_cookie_ = std::any_of(target->query.begin(), target->query.end(),
                              [](const auto& kv) { return kv.first == "token"; });
    target_ = std::move(*target);
    if (target_.path == kStreamPath && shared_.hub != nullptr) return upgrade();
    const auto length = parser_->content_length();
    if (length && *length > shared_.options.max_body_bytes) return too_large();
    if (beast::iequals(req[http::field::expect], "100-continue")) return send_continue();
    read_body();
  }

  void upgrade() {
    if (!websocket::is_upgrade(parser_->get()) || !parser_->is_done())
      return reply(error_with_status(make_error(ErrorCode::kInvalidArgument,
                                                std::string(kStreamPath), "not a WebSocket upgrade",
                                                "a WebSocket handshake (GET, Upgrade: websocket)"),
                                     426),
                   false);
    upgraded_ = true;
    auto ws = std::make_shared<WsSession>(std::move(stream_), shared_);
    if (shared_.track(ws)) ws->start(parser_->release());
  }

  void send_continue() {
    auto cont = std::make_shared<http::response<http::empty_body>>(http::status::continue_,
                                                                   parser_->get().version());
    http::async_write(stream_, *cont,
                      [self = shared_from_this(), cont](beast::error_code ec, std::size_t) {
                        if (ec) return self->close(tcp::socket::shutdown_both);
                        self->read_body();
                      });
  }

  void read_body() {
    parser_->body_limit(shared_.options.max_body_bytes);
    stream_.expires_after(kTransferTimeout);
    http::async_read(stream_, buffer_, *parser_,
                     beast::bind_front_handler(&HttpSession::on_body, shared_from_this()));
  }

  void on_body(beast::error_code ec, std::size_t) {
    if (ec == http::error::body_limit) return too_large();
    if (ec) return fail(ec);
    HttpRequest req = parser_->release();
    const bool keep_alive = req.keep_alive();
    const unsigned version = req.version();
    std::string cache = "no-store";
    Response response;
    if (target_.path.rfind("/api/", 0) == 0) {
      response = call_handler(shared_.handler, std::move(req), std::move(target_));
    } else if (req.method() != http::verb::get) {
      response = error_with_status(make_error(ErrorCode::kInvalidArgument, target_.path,
                                              "a " + std::string(sv(req.method_string())) +
                                                  " request for a UI file",
                                              "GET"),
                                   405);
    } else {
      response = static_response(shared_.options.static_root, target_.path, cache);
    }
    HttpResponse out = to_beast(std::move(response), version, keep_alive);
    out.set(http::field::cache_control, cache);
    send(std::move(out));
  }

  void too_large() {
    const auto limit = std::to_string(shared_.options.max_body_bytes);
    reply(error_with_status(make_error(ErrorCode::kInvalidArgument, "request body",
                                       "larger than the server accepts",
                                       "at most " + limit + " bytes"),
                            413),
          false);
  }

  void reply(Response response, bool keep_alive) {
    send(to_beast(std::move(response), parser_->get().version(), keep_alive));
  }

  void send(HttpResponse response) {
    if (set_cookie_)
      response.set(http::field::set_cookie, shared_.cookie_name + "=" + shared_.options.token +
                                                "; HttpOnly; SameSite=Strict; Path=/");
    response_ = std::move(response);
    stream_.expires_after(kTransferTimeout);
    http::async_write(stream_, *response_,
                      beast::bind_front_handler(&HttpSession::on_write, shared_from_this(),
                                                response_->keep_alive()));
  }

  void on_write(bool keep_alive, beast::error_code ec, std::size_t) {
    response_.reset();
    set_cookie_ = false;
    if (ec) return close(tcp::socket::shutdown_both);
    if (!keep_alive || shared_.stopping()) return linger();
    read_header();
  }

  /// Ends the connection after an answer that may have left part of the request unread (a 413,
  /// a refused request): closing a socket with unread data sends a reset, which can destroy our
  /// answer before the client reads it. So: FIN first, then discard what still comes until the
  /// client closes or kLingerTimeout passes.
  void linger() {
    beast::error_code ec;
    stream_.socket().shutdown(tcp::socket::shutdown_send, ec);
    stream_.expires_after(kLingerTimeout);
    drain();
  }

  void drain() {
    stream_.async_read_some(net::buffer(drain_),
                            [self = shared_from_this()](beast::error_code ec, std::size_t) {
                              if (ec) return self->close(tcp::socket::shutdown_both);
                              self->drain();
                            });
  }

  /// A malformed request gets a 400 before the connection closes; a dropped one just closes.
  void fail(beast::error_code ec) {
    const bool malformed = &ec.category() == &http::make_error_code(http::error::bad_target).category() &&
                           ec != http::error::end_of_stream && ec != http::error::partial_message;
    if (!malformed) return close(tcp::socket::shutdown_both);
    send(to_beast(error_response(make_error(ErrorCode::kInvalidArgument, "request", ec.message(),
                                            "an HTTP/1.1 request")),
                  11, false));
  }

  void close(tcp::socket::shutdown_type how) {
    if (upgraded_) return;  // the socket belongs to the WsSession now
    beast::error_code ec;
    stream_.socket().shutdown(how, ec);
    stream_.close();
  }

  beast::tcp_stream stream_;
  net::any_io_executor executor_;  ///< the connection's strand (kept: stream_ moves on upgrade)
  Shared& shared_;
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::string_body>> parser_;
  std::optional<HttpResponse> response_;  ///< the one in flight
  std::array<char, 4096> drain_{};        ///< what linger() discards
  Target target_;
  bool set_cookie_ = false, upgraded_ = false;
};

class BeastServer final : public Server {
 public:
  BeastServer(ServerOptions options, Handler handler, Hub* hub)
      : ioc_(options.io_threads), acceptor_(net::make_strand(ioc_)) {
    shared_.options = std::move(options);
    shared_.handler = std::move(handler);
    shared_.hub = hub;
  }
  ~BeastServer() override { stop(); }

  Expected<void> listen();
  void run_threads();

  [[nodiscard]] std::uint16_t port() const override { return shared_.port; }
  [[nodiscard]] std::string url() const override;
  void stop() override;
  void wait() override {
    std::unique_lock lock(state_mutex_);
    state_cv_.wait(lock, [&] { return stopped_; });
  }

 private:
  void accept_next() {
    acceptor_.async_accept(net::make_strand(ioc_),
                           beast::bind_front_handler(&BeastServer::on_accept, this));
  }
  void on_accept(beast::error_code ec, tcp::socket socket);
  void io_thread();

  // Declared before ioc_: handlers destroyed with the io_context may still refer to it.
  Shared shared_;
  net::io_context ioc_;
  tcp::acceptor acceptor_;  ///< on a strand: stop() posts its close there
  std::vector<std::thread> threads_;
  std::mutex stop_mutex_;  ///< serialises stop(): a second caller returns once the first is done
  std::mutex state_mutex_;
  std::condition_variable state_cv_;
  int running_threads_ = 0;
  bool stopped_ = false;
};

Expected<void> BeastServer::listen() {
  const std::string& host = shared_.options.host;
  beast::error_code ec;
  const auto address = net::ip::make_address(host == "localhost" ? "127.0.0.1" : host, ec);
  if (ec)
    return make_error(ErrorCode::kInvalidArgument, "host " + host, "not an IP address",
                      "127.0.0.1 (the default), ::1, localhost or an address of this machine");
  const tcp::endpoint endpoint(address, shared_.options.port);
  const std::string where = "address " + host + ":" + std::to_string(shared_.options.port);
  acceptor_.open(endpoint.protocol(), ec);
  if (!ec) acceptor_.set_option(net::socket_base::reuse_address(true), ec);
  if (!ec) acceptor_.bind(endpoint, ec);
  if (!ec) acceptor_.listen(net::socket_base::max_listen_connections, ec);
  if (ec)
    return make_error(ErrorCode::kIo, where, "cannot listen: " + ec.message(),
                      "a free port (--port 0 lets the system choose one)");
  shared_.port = acceptor_.local_endpoint().port();
  shared_.hosts = allowed_hosts(host, shared_.port);
  shared_.cookie_name = std::string(kTokenCookie) + "_" + std::to_string(shared_.port);
  accept_next();
  return ok();
}

void BeastServer::run_threads() {
  running_threads_ = shared_.options.io_threads;
  for (int t = 0; t < shared_.options.io_threads; ++t) threads_.emplace_back([this] { io_thread(); });
}

void BeastServer::io_thread() {
  // A handler that throws past its own guard (an allocation in Beast) must not end the server.
  for (;;) {
    try {
      ioc_.run();
      break;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "boodle serve: internal error: %s\n", e.what());
    }
  }
  {
    std::lock_guard lock(state_mutex_);
    --running_threads_;
  }
  state_cv_.notify_all();
}

void BeastServer::on_accept(beast::error_code ec, tcp::socket socket) {
  if (ec == net::error::operation_aborted || !acceptor_.is_open()) return;
  if (!ec) {
    auto session = std::make_shared<HttpSession>(std::move(socket), shared_);
    if (shared_.track(session)) session->start();
  }
  accept_next();
}

std::string BeastServer::url() const {
  std::string host = shared_.options.host;
  if (host == "0.0.0.0" || host == "::" || host.empty()) host = "127.0.0.1";
  if (host.find(':') != std::string::npos) host = "[" + host + "]";
  return "http://" + host + ":" + std::to_string(shared_.port) + "/?token=" + shared_.options.token;
}

void BeastServer::stop() {
  std::lock_guard serial(stop_mutex_);
  {
    std::lock_guard lock(state_mutex_);
    if (stopped_) return;
  }
  net::post(acceptor_.get_executor(), [this] {
    beast::error_code ec;
    acceptor_.close(ec);
  });
  for (const auto& connection : shared_.begin_stop()) connection->shutdown();
  // Clients normally answer the close at once and the threads run out of work; one that does
  // not gets kStopGrace, then the io_context stops under it.
  {
    std::unique_lock lock(state_mutex_);
    if (!state_cv_.wait_for(lock, kStopGrace, [&] { return running_threads_ == 0; })) ioc_.stop();
  }
  for (auto& t : threads_)
    if (t.joinable()) t.join();
  for (const auto& connection : shared_.begin_stop()) connection->detach();
  {
    std::lock_guard lock(state_mutex_);
    stopped_ = true;
  }
  state_cv_.notify_all();
}

}  // namespace

Expected<std::unique_ptr<Server>> Server::start(ServerOptions options, Handler api, Hub* hub) {
  if (options.token.empty())
    return make_error(ErrorCode::kInvalidArgument, "server token", "empty",
                      "a random token (make_token())");
  if (options.io_threads < 1)
    return make_error(ErrorCode::kInvalidArgument, "io_threads",
                      std::to_string(options.io_threads), "at least 1");
  if (!api) return make_error(ErrorCode::kInvalidArgument, "api handler", "none", "a Handler");
  auto server = std::make_unique<BeastServer>(std::move(options), std::move(api), hub);
  if (auto listening = server->listen(); !listening) return listening.error();
  server->run_threads();
  return std::unique_ptr<Server>(std::move(server));
}

}  // namespace boodle::server
