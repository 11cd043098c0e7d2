// The network layer of `boodle serve` in-process: access decisions (token, Host, Origin), target
// decoding and static files, then a real Server on port 0 with an echo handler and a Hub: auth
// 401/403/cookie/bearer, JSON errors, static files and the SPA fallback, traversal refused, 413,
// keep-alive, and the WebSocket stream (events in order, latest frame, a slow client, stop).
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <thread>

#include "access.hpp"
#include "boodle/server/server.hpp"
#include "server_client.hpp"
#include "test_util.hpp"

namespace boodle::server {
namespace {

namespace fs = std::filesystem;
using boodle::testing::Headers;
using boodle::testing::http_request;
using boodle::testing::TempDir;
using boodle::testing::WsClient;
using std::chrono::milliseconds;
using Clock = std::chrono::steady_clock;

TEST(ServerAccess, TokensCookiesAndBearer) {
  EXPECT_TRUE(token_equal("abc", "abc"));
  EXPECT_FALSE(token_equal("abd", "abc"));
  EXPECT_FALSE(token_equal("ab", "abc"));
  EXPECT_FALSE(token_equal("abcd", "abc"));
  EXPECT_FALSE(token_equal("", "abc"));
  EXPECT_EQ(cookie_value("a=1; boodle_token_80=T2 ;x=y", "boodle_token_80"), "T2");
  EXPECT_EQ(cookie_value("boodle_token_8=T", "boodle_token_80"), std::nullopt);
  EXPECT_EQ(bearer_value("Bearer abc"), "abc");
  EXPECT_EQ(bearer_value("bearer  abc "), "abc");
  EXPECT_EQ(bearer_value("Basic abc"), std::nullopt);
  const auto token = make_token();
  EXPECT_EQ(token.size(), 32u);
  EXPECT_EQ(token.find_first_not_of("0123456789abcdef"), std::string::npos);
  EXPECT_NE(make_token(), token);
}

TEST(ServerAccess, HostOriginAndTokenChecks) {
  const auto hosts = allowed_hosts("127.0.0.1", 8080);
  const auto check = [&](Credentials c) { return check_access(c, hosts, "secret"); };
  Credentials ok{"127.0.0.1:8080", std::nullopt, "secret", std::nullopt, std::nullopt};
  EXPECT_EQ(check(ok), Access::kAllowed);
  for (const char* host : {"localhost:8080", "LOCALHOST:8080", "[::1]:8080"}) {
    Credentials c = ok;
    c.host = host;
    EXPECT_EQ(check(c), Access::kAllowed) << host;
  }
  for (const char* host : {"", "127.0.0.1", "127.0.0.1:8081", "evil.example:8080"}) {
    Credentials c = ok;
    c.host = host;
    EXPECT_EQ(check(c), Access::kBadHost) << host;
  }
  for (const char* origin : {"http://evil.example", "null", "https://127.0.0.1:8080",
                             "http://127.0.0.1:8081", "http://127.0.0.1:8080.evil.example"}) {
    Credentials c = ok;
    c.origin = origin;
    EXPECT_EQ(check(c), Access::kBadOrigin) << origin;
  }
  Credentials c = ok;
  c.origin = "http://localhost:8080";
  EXPECT_EQ(check(c), Access::kAllowed);
  c.query_token.reset();
  EXPECT_EQ(check(c), Access::kNoToken);
  c.cookie_token = "secret";
  EXPECT_EQ(check(c), Access::kAllowed);
  c.bearer_token = "stale";  // the bearer comes before the cookie
  EXPECT_EQ(check(c), Access::kBadToken);
  c.query_token = "secret";  // and a fresh ?token= before both
  EXPECT_EQ(check(c), Access::kAllowed);
  EXPECT_EQ(access_error(Access::kNoToken).first, 401);
  EXPECT_EQ(access_error(Access::kBadToken).first, 403);
  EXPECT_EQ(allowed_hosts("10.0.0.5", 1).back(), "10.0.0.5:1");
  EXPECT_EQ(allowed_hosts("0.0.0.0", 1).size(), 3u);
}

TEST(ServerAccess, DecodesTargets) {
  auto t = decode_target("/api/v1/states/chick%20a/0?x=a%2Fb&y=+1&&flag");
  ASSERT_TRUE(t);
  EXPECT_EQ(t->path, "/api/v1/states/chick a/0");
  ASSERT_EQ(t->query.size(), 3u);
  EXPECT_EQ(t->query[0], (std::pair<std::string, std::string>{"x", "a/b"}));
  EXPECT_EQ(t->query[1], (std::pair<std::string, std::string>{"y", " 1"}));
  EXPECT_EQ(t->query[2], (std::pair<std::string, std::string>{"flag", ""}));
  EXPECT_EQ(decode_target("/a+b")->path, "/a+b");  // '+' is a space in queries only
  EXPECT_FALSE(decode_target("/a%2"));
  EXPECT_FALSE(decode_target("/a%zz"));
  EXPECT_FALSE(decode_target("/a%00b"));
  EXPECT_EQ(content_type_for("x/app.JS"), "text/javascript; charset=utf-8");
  EXPECT_EQ(content_type_for("m.wasm"), "application/wasm");
  EXPECT_EQ(content_type_for("a.bin"), "application/octet-stream");
}

/// A UI build: index.html, app.js, assets/style.css; a secret beside it; a symlink out.
struct UiFolder {
  TempDir dir{"server-net-ui"};
  fs::path root = dir / "dist";
  UiFolder() {
    fs::create_directories(root / "assets");
    std::ofstream(root / "index.html") << "<html>boodle ui</html>";
    std::ofstream(root / "app.js") << "console.log(1)";
    std::ofstream(root / "assets" / "style.css") << "body{}";
    std::ofstream(dir / "secret.txt") << "do not serve";
    fs::create_symlink(dir / "secret.txt", root / "link.txt");
  }
};

TEST(ServerAccess, ResolvesStaticFilesInsideTheRootOnly) {
  const UiFolder ui;
  using Kind = StaticLookup::Kind;
  const auto canon = [&](const fs::path& p) { return fs::canonical(p); };
  EXPECT_EQ(resolve_static(ui.root, "/").file, canon(ui.root / "index.html"));
  EXPECT_EQ(resolve_static(ui.root, "/app.js").file, canon(ui.root / "app.js"));
  EXPECT_EQ(resolve_static(ui.root, "/landmarks/edit").file, canon(ui.root / "index.html"));
  EXPECT_EQ(resolve_static(ui.root, "/assets").file, canon(ui.root / "index.html"));
  EXPECT_EQ(resolve_static(ui.root, "/missing.js").kind, Kind::kNotFound);
  EXPECT_EQ(resolve_static(ui.root, "/../secret.txt").kind, Kind::kForbidden);
  EXPECT_EQ(resolve_static(ui.root, "/assets/../../secret.txt").kind, Kind::kForbidden);
  EXPECT_EQ(resolve_static(ui.root, "//etc/passwd").file, canon(ui.root / "index.html"));
  EXPECT_EQ(resolve_static(ui.root, "/link.txt").kind, Kind::kForbidden);
  EXPECT_EQ(resolve_static(ui.root, "/a\\..\\b").kind, Kind::kForbidden);
  EXPECT_EQ(resolve_static("", "/").kind, Kind::kNotBuilt);
  EXPECT_EQ(resolve_static(ui.dir.path(), "/").kind, Kind::kNotBuilt);  // no index.html
}

/// An echo handler: the decoded request as JSON; "/api/v1/throw" throws.
Response echo(const Request& r) {
  if (r.path == "/api/v1/throw") throw std::runtime_error("boom");
  nlohmann::json query = nlohmann::json::array();
  for (const auto& [k, v] : r.query) query.push_back({k, v});
  return json_response({{"method", r.method},
                        {"path", r.path},
                        {"query", query},
                        {"body", r.body},
                        {"content_type", r.content_type}});
}

class ServerNet : public ::testing::Test {
 protected:
  void SetUp() override {
    ServerOptions options;
    options.token = "t0k3n";
    options.static_root = ui_.root;
    options.max_body_bytes = 1024;
    auto started = Server::start(options, echo, &hub_);
    ASSERT_TRUE(started) << started.error().message();
    server_ = std::move(*started);
    port_ = server_->port();
  }
  std::string host() const { return "127.0.0.1:" + std::to_string(port_); }
  testing::HttpReply get(const std::string& target, const Headers& headers = {}) {
    return http_request(port_, "GET", target, "", headers);
  }
  /// Waits (bounded) until the hub has `n` subscribers.
  bool wait_subscribers(std::size_t n) {
    const auto deadline = Clock::now() + milliseconds(5000);
    while (hub_.subscribers() != n && Clock::now() < deadline)
      std::this_thread::sleep_for(milliseconds(5));
    return hub_.subscribers() == n;
  }

  UiFolder ui_;
  Hub hub_;
  std::unique_ptr<Server> server_;
  std::uint16_t port_ = 0;
};

TEST_F(ServerNet, TokenFromQueryCookieOrBearer) {
  EXPECT_NE(port_, 0);
  EXPECT_EQ(server_->url(), "http://127.0.0.1:" + std::to_string(port_) + "/?token=t0k3n");
  auto r = get("/api/v1/version?token=t0k3n");
  ASSERT_EQ(r.status, 200) << r.error << r.body;
  const std::string cookie = r.header("Set-Cookie");
  EXPECT_EQ(cookie, "boodle_token_" + std::to_string(port_) +
                        "=t0k3n; HttpOnly; SameSite=Strict; Path=/");
  EXPECT_EQ(r.json()["path"], "/api/v1/version");
  const std::string pair = cookie.substr(0, cookie.find(';'));
  EXPECT_EQ(get("/api/v1/version", {{"Cookie", "other=1; " + pair}}).status, 200);
  EXPECT_EQ(get("/api/v1/version", {{"Authorization", "Bearer t0k3n"}}).status, 200);
  EXPECT_TRUE(get("/api/v1/version", {{"Authorization", "Bearer t0k3n"}}).header("Set-Cookie").empty());

  r = get("/api/v1/version");
  EXPECT_EQ(r.status, 401);
  EXPECT_EQ(r.json()["error"]["where"], "token");
  EXPECT_EQ(r.header("Content-Type"), "application/json");
  r = get("/api/v1/version?token=wrong");
  EXPECT_EQ(r.status, 403);
  EXPECT_EQ(r.json()["error"]["what"], "a wrong token");
  EXPECT_EQ(get("/", {{"Cookie", "boodle_token_" + std::to_string(port_) + "=wrong"}}).status, 403);
  EXPECT_EQ(get("/").status, 401);  // the UI's files need the token too
}

TEST_F(ServerNet, HostAndOriginAreChecked) {
  auto r = get("/api/v1/version?token=t0k3n", {{"Host", "evil.example:" + std::to_string(port_)}});
  EXPECT_EQ(r.status, 403);
  EXPECT_EQ(r.json()["error"]["where"], "Host header");
  EXPECT_EQ(get("/api/v1/version?token=t0k3n", {{"Host", "localhost:" + std::to_string(port_)}}).status,
            200);
  r = get("/api/v1/version?token=t0k3n", {{"Origin", "http://evil.example"}});
  EXPECT_EQ(r.status, 403);
  EXPECT_EQ(r.json()["error"]["where"], "Origin header");
  EXPECT_EQ(get("/api/v1/version?token=t0k3n", {{"Origin", "http://" + host()}}).status, 200);
}

TEST_F(ServerNet, RequestsReachTheHandlerDecoded) {
  auto r = http_request(port_, "POST", "/api/v1/states/chick%20a/0?token=t0k3n&x=a%2Fb", R"({"k":1})",
                        {{"Content-Type", "application/json"}});
  ASSERT_EQ(r.status, 200) << r.error;
  const auto j = r.json();
  EXPECT_EQ(j["method"], "POST");
  EXPECT_EQ(j["path"], "/api/v1/states/chick a/0");
  EXPECT_EQ(j["query"][1], nlohmann::json::array({"x", "a/b"}));
  EXPECT_EQ(j["body"], R"({"k":1})");
  EXPECT_EQ(j["content_type"], "application/json");
  EXPECT_EQ(r.header("Cache-Control"), "no-store");

  r = get("/api/v1/throw?token=t0k3n");
  EXPECT_EQ(r.status, 500);
  EXPECT_EQ(r.json()["error"]["code"], "internal");
  r = get("/api/v1/bad%zz?token=t0k3n");
  EXPECT_EQ(r.status, 400);
  EXPECT_EQ(r.json()["error"]["code"], "invalid_argument");
  r = get("/api/v1/stream?token=t0k3n");  // not an upgrade
  EXPECT_EQ(r.status, 426);

  // Keep-alive: several requests on one connection.
  testing::HttpConnection connection(port_);
  for (int i = 0; i < 3; ++i)
    EXPECT_EQ(connection.request("GET", "/api/v1/version?token=t0k3n").status, 200) << i;
  EXPECT_TRUE(connection.open());
}

TEST_F(ServerNet, BodiesOverTheLimitAre413) {
  auto r = http_request(port_, "POST", "/api/v1/x?token=t0k3n", std::string(2000, 'a'));
  EXPECT_EQ(r.status, 413) << r.error;
  EXPECT_EQ(r.json()["error"]["where"], "request body");
  EXPECT_EQ(http_request(port_, "POST", "/api/v1/x?token=t0k3n", std::string(1000, 'a')).status, 200);
  // Chunked, with no length up front: the parser's limit answers.
  const std::string chunk(1500, 'b');
  const std::string raw = "POST /api/v1/x?token=t0k3n HTTP/1.1\r\nHost: " + host() +
                          "\r\nTransfer-Encoding: chunked\r\n\r\n5dc\r\n" + chunk + "\r\n0\r\n\r\n";
  EXPECT_NE(testing::raw_exchange(port_, raw).find("HTTP/1.1 413"), std::string::npos);
  // A request with a huge length is refused without waiting for its body.
  const auto answer = testing::raw_exchange(
      port_, "POST /api/v1/x?token=t0k3n HTTP/1.1\r\nHost: " + host() +
                 "\r\nContent-Length: 100000000000\r\n\r\n",
      milliseconds(5000));
  EXPECT_NE(answer.find("HTTP/1.1 413"), std::string::npos) << answer;
  EXPECT_NE(testing::raw_exchange(port_, "garbage\r\n\r\n").find("HTTP/1.1 400"), std::string::npos);
}

TEST_F(ServerNet, StaticFilesSpaFallbackAndTraversal) {
  const Headers auth = {{"Authorization", "Bearer t0k3n"}};
  auto r = get("/", auth);
  EXPECT_EQ(r.status, 200);
  EXPECT_EQ(r.body, "<html>boodle ui</html>");
  EXPECT_EQ(r.header("Content-Type"), "text/html; charset=utf-8");
  r = get("/app.js", auth);
  EXPECT_EQ(r.header("Content-Type"), "text/javascript; charset=utf-8");
  EXPECT_EQ(r.body, "console.log(1)");
  r = get("/assets/style.css", auth);
  EXPECT_EQ(r.header("Content-Type"), "text/css; charset=utf-8");
  EXPECT_NE(r.header("Cache-Control").find("immutable"), std::string::npos);
  EXPECT_EQ(get("/simulate", auth).body, "<html>boodle ui</html>");  // the SPA's own route
  r = get("/missing.js", auth);
  EXPECT_EQ(r.status, 404);
  EXPECT_EQ(r.json()["error"]["code"], "not_found");
  for (const char* bad : {"/../secret.txt", "/%2e%2e/secret.txt", "/assets/..%2f..%2fsecret.txt",
                          "/link.txt"}) {
    r = get(bad, auth);
    EXPECT_EQ(r.status, 403) << bad;
    EXPECT_EQ(r.body.find("do not serve"), std::string::npos) << bad;
  }
  EXPECT_EQ(http_request(port_, "POST", "/app.js", "", auth).status, 405);
}

TEST(ServerNetNoUi, SaysHowToBuildTheUi) {
  Hub hub;
  ServerOptions options;
  options.token = "t";
  auto server = Server::start(options, echo, &hub);
  ASSERT_TRUE(server);
  const auto r = http_request((*server)->port(), "GET", "/?token=t");
  EXPECT_EQ(r.status, 200);
  EXPECT_NE(r.body.find("npm ci &amp;&amp; npm run build"), std::string::npos) << r.body;
}

TEST(ServerNetStart, RefusesAnEmptyTokenABadHostAndABusyPort) {
  ServerOptions options;
  EXPECT_FALSE(Server::start(options, echo, nullptr));
  options.token = "t";
  options.host = "not-an-address";
  EXPECT_FALSE(Server::start(options, echo, nullptr));
  options.host = "127.0.0.1";
  auto first = Server::start(options, echo, nullptr);
  ASSERT_TRUE(first);
  auto second = Server::start(options, echo, nullptr);
  ASSERT_TRUE(second);
  EXPECT_NE((*first)->port(), (*second)->port());
  options.port = (*first)->port();
  auto busy = Server::start(options, echo, nullptr);
  ASSERT_FALSE(busy);
  EXPECT_EQ(busy.error().code, ErrorCode::kIo);
}

TEST_F(ServerNet, WebSocketHandshakeNeedsTheTokenAndAnAllowedOrigin) {
  WsClient none(port_, "/api/v1/stream");
  EXPECT_FALSE(none.ok());
  EXPECT_EQ(none.handshake_status(), 401);
  WsClient wrong(port_, "/api/v1/stream?token=nope");
  EXPECT_EQ(wrong.handshake_status(), 403);
  WsClient evil(port_, "/api/v1/stream?token=t0k3n", {{"Origin", "http://evil.example"}});
  EXPECT_EQ(evil.handshake_status(), 403);
  WsClient good(port_, "/api/v1/stream?token=t0k3n", {{"Origin", "http://" + host()}});
  EXPECT_TRUE(good.ok()) << good.error();
  EXPECT_EQ(good.handshake_status(), 101);
  WsClient cookie(port_, "/api/v1/stream",
                  {{"Cookie", "boodle_token_" + std::to_string(port_) + "=t0k3n"}});
  EXPECT_TRUE(cookie.ok()) << cookie.error();
}

TEST_F(ServerNet, StreamsEventsInOrderThenTheLatestFrame) {
  WsClient ws(port_, "/api/v1/stream?token=t0k3n");
  ASSERT_TRUE(ws.ok()) << ws.error();
  ASSERT_TRUE(wait_subscribers(1));
  for (int i = 0; i < 10; ++i) hub_.publish_event(R"({"type":"job","n":)" + std::to_string(i) + "}");
  for (int i = 0; i < 5; ++i) hub_.publish_frame(std::make_shared<const std::string>("frame" + std::to_string(i)));
  int next_event = 0;
  std::string last_frame;
  for (int k = 0; k < 20 && last_frame != "frame4"; ++k) {
    auto m = ws.read(milliseconds(5000));
    ASSERT_TRUE(m) << ws.error();
    if (m->binary) {
      last_frame = m->data;
    } else {
      EXPECT_EQ(nlohmann::json::parse(m->data)["n"], next_event);
      ++next_event;
    }
  }
  EXPECT_EQ(next_event, 10);
  EXPECT_EQ(last_frame, "frame4");
  EXPECT_FALSE(ws.read(milliseconds(100)));  // nothing more; the read stays pending

  ASSERT_TRUE(ws.send_text("hello"));  // ignored
  ASSERT_TRUE(ws.send_text(R"({"type":"ping"})"));
  auto pong = ws.read(milliseconds(5000));
  ASSERT_TRUE(pong);
  EXPECT_FALSE(pong->binary);
  EXPECT_EQ(pong->data, R"({"type":"pong"})");
  ws.close();
  EXPECT_TRUE(wait_subscribers(0));
}

TEST_F(ServerNet, ASlowClientNeverBlocksThePublisherAndGetsTheLatestFrame) {
  WsClient ws(port_, "/api/v1/stream?token=t0k3n");
  ASSERT_TRUE(ws.ok()) << ws.error();
  ASSERT_TRUE(wait_subscribers(1));
  // 1000 frames of 512 KiB: far more than the socket buffers hold while the client reads nothing.
  constexpr int kFrames = 1000;
  constexpr std::size_t kBytes = 512 * 1024;
  // Only the publishing is timed (making 512 MiB of frames is slow under sanitizers).
  Clock::duration publishing{};
  for (int i = 0; i < kFrames; ++i) {
    auto frame = std::make_shared<std::string>(kBytes, '\0');
    std::memcpy(frame->data(), &i, sizeof i);
    const auto start = Clock::now();
    hub_.publish_frame(std::move(frame));
    publishing += Clock::now() - start;
  }
  EXPECT_LT(std::chrono::duration<double>(publishing).count(), 2.0)
      << "publishing waited for the socket";
  std::this_thread::sleep_for(milliseconds(300));  // still not reading
  int last = -1, received = 0;
  for (int k = 0; k < kFrames && last != kFrames - 1; ++k) {
    auto m = ws.read(milliseconds(5000));
    ASSERT_TRUE(m) << ws.error();
    ASSERT_TRUE(m->binary);
    ASSERT_EQ(m->data.size(), kBytes);
    int index = 0;
    std::memcpy(&index, m->data.data(), sizeof index);
    EXPECT_GT(index, last);
    last = index;
    ++received;
  }
  EXPECT_EQ(last, kFrames - 1);
  EXPECT_LT(received, kFrames / 2) << "the slow client should have skipped frames";
}

TEST_F(ServerNet, StopClosesTheStreamAndIsIdempotent) {
  WsClient ws(port_, "/api/v1/stream?token=t0k3n");
  ASSERT_TRUE(ws.ok()) << ws.error();
  testing::HttpConnection idle(port_);  // a keep-alive connection that stays open
  ASSERT_EQ(idle.request("GET", "/api/v1/version?token=t0k3n").status, 200);
  ASSERT_TRUE(wait_subscribers(1));
  std::atomic<bool> waited{false};
  std::thread waiter([&] {
    server_->wait();
    waited = true;
  });
  // The client keeps reading, as a browser does, so it answers the server's close at once.
  std::optional<testing::WsMessage> message;
  std::thread reader([&] { message = ws.read(milliseconds(5000)); });
  std::this_thread::sleep_for(milliseconds(50));
  const auto start = Clock::now();
  std::thread other([&] { server_->stop(); });
  server_->stop();
  other.join();
  EXPECT_LT(std::chrono::duration<double>(Clock::now() - start).count(), 1.5);
  waiter.join();
  EXPECT_TRUE(waited);
  reader.join();
  EXPECT_FALSE(message);
  EXPECT_FALSE(ws.ok()) << "the server closed the stream";
  EXPECT_NE(ws.error().find("closed"), std::string::npos) << ws.error();
  EXPECT_EQ(hub_.subscribers(), 0u);
  server_->stop();
  EXPECT_EQ(http_request(port_, "GET", "/api/v1/version?token=t0k3n", "", {}, milliseconds(1000)).status, 0);
}

}  // namespace
}  // namespace boodle::server
