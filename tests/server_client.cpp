// The test client of server_client.hpp on Boost.Beast. Every operation is asynchronous under a
// deadline (run_until), so a server that never answers fails a test instead of hanging it.
#include "server_client.hpp"

#include <fcntl.h>
#include <poll.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <thread>

#include "beast.hpp"

extern char** environ;

namespace boodle::testing {
namespace {

using namespace beast_io;  // NOLINT: beast, http, websocket, net, tcp
using Clock = std::chrono::steady_clock;

/// Runs `ioc` until `done()` or `timeout`; whether done.
template <class Done>
bool run_until(net::io_context& ioc, Done done, milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  ioc.restart();
  while (!done())
    if (ioc.run_one_until(deadline) == 0) break;  // timed out, or nothing left to run
  return done();
}

/// After a timeout: cancels what is pending by closing `stream`, then runs the cancelled handlers
/// so that none outlives the locals it refers to.
void abandon(net::io_context& ioc, beast::tcp_stream& stream) {
  stream.close();
  ioc.restart();
  ioc.run_for(std::chrono::seconds(2));
}

bool iequal(std::string_view a, std::string_view b) {
  return beast::iequals(beast::string_view(a.data(), a.size()), beast::string_view(b.data(), b.size()));
}

beast::error_code connect(net::io_context& ioc, beast::tcp_stream& stream, std::uint16_t port,
                          milliseconds timeout) {
  beast::error_code result = net::error::timed_out;
  bool done = false;
  stream.expires_after(timeout);
  stream.async_connect(tcp::endpoint(net::ip::make_address("127.0.0.1"), port),
                       [&](beast::error_code ec) {
                         result = ec;
                         done = true;
                       });
  if (!run_until(ioc, [&] { return done; }, timeout)) abandon(ioc, stream);
  return result;
}

std::string host_of(std::uint16_t port) { return "127.0.0.1:" + std::to_string(port); }

}  // namespace

std::string HttpReply::header(std::string_view name) const {
  for (const auto& [k, v] : headers)
    if (iequal(k, name)) return v;
  return {};
}

nlohmann::json HttpReply::json() const {
  return nlohmann::json::parse(body, nullptr, /*allow_exceptions=*/false);
}

struct HttpConnection::Impl {
  net::io_context ioc;
  beast::tcp_stream stream{ioc};
  beast::flat_buffer buffer;
  std::uint16_t port = 0;
  milliseconds timeout{};
  bool open = false;
  std::string error;
};

HttpConnection::HttpConnection(std::uint16_t port, milliseconds timeout)
    : impl_(std::make_unique<Impl>()) {
  impl_->port = port;
  impl_->timeout = timeout;
  const auto ec = connect(impl_->ioc, impl_->stream, port, timeout);
  impl_->open = !ec;
  if (ec) impl_->error = "connect: " + ec.message();
}

HttpConnection::~HttpConnection() = default;

bool HttpConnection::open() const { return impl_->open; }

HttpReply HttpConnection::request(const std::string& method, const std::string& target,
                                  const std::string& body, const Headers& headers) {
  HttpReply reply;
  if (!impl_->open) {
    reply.error = impl_->error.empty() ? "the connection is closed" : impl_->error;
    return reply;
  }
  http::request<http::string_body> req;
  req.method_string(method);
  req.target(target);
  req.version(11);
  req.keep_alive(true);
  bool has_host = false;
  for (const auto& [k, v] : headers) {
    req.insert(k, v);
    has_host = has_host || iequal(k, "host");
  }
  if (!has_host) req.set(http::field::host, host_of(impl_->port));
  req.body() = body;
  if (!body.empty() || method == "POST" || method == "PUT") req.prepare_payload();

  beast::error_code ec = net::error::timed_out;
  bool written = false, read = false;
  http::response_parser<http::string_body> parser;
  parser.body_limit(std::uint64_t{1} << 32);  // clouds and meshes are large
  impl_->stream.expires_after(impl_->timeout);
  http::async_write(impl_->stream, req, [&](beast::error_code e, std::size_t) {
    written = true;
    ec = e;
    if (e) return;
    http::async_read(impl_->stream, impl_->buffer, parser, [&](beast::error_code e2, std::size_t) {
      read = true;
      ec = e2;
    });
  });
  if (!run_until(impl_->ioc, [&] { return (written && ec) || read; }, impl_->timeout))
    abandon(impl_->ioc, impl_->stream);
  if (!read || ec) {
    impl_->open = false;
    reply.error = (written ? "read: " : "write: ") + ec.message();
    return reply;
  }
  auto res = parser.release();
  reply.status = static_cast<int>(res.result_int());
  for (const auto& field : res)
    reply.headers.emplace_back(std::string(field.name_string()), std::string(field.value()));
  reply.body = std::move(res.body());
  if (!res.keep_alive()) impl_->open = false;
  return reply;
}

HttpReply http_request(std::uint16_t port, const std::string& method, const std::string& target,
                       const std::string& body, const Headers& headers, milliseconds timeout) {
  HttpConnection connection(port, timeout);
  return connection.request(method, target, body, headers);
}

std::string raw_exchange(std::uint16_t port, const std::string& bytes, milliseconds timeout) {
  net::io_context ioc;
  beast::tcp_stream stream(ioc);
  if (connect(ioc, stream, port, timeout)) return {};
  std::string answer;
  bool done = false;
  stream.expires_after(timeout);
  net::async_write(stream, net::buffer(bytes), [&](beast::error_code ec, std::size_t) {
    if (ec) {
      done = true;
      return;
    }
    // Reads to the end: the server closes the connection after its answer.
    net::async_read(stream, net::dynamic_buffer(answer), [&](beast::error_code, std::size_t) {
      done = true;
    });
  });
  if (!run_until(ioc, [&] { return done; }, timeout)) abandon(ioc, stream);
  return answer;
}

struct WsClient::Impl {
  net::io_context ioc;
  websocket::stream<beast::tcp_stream> ws{ioc};
  beast::flat_buffer buffer;
  milliseconds timeout{};
  bool ok = false, reading = false, read_done = false;
  beast::error_code read_ec;
  int status = 0;
  std::string error;
};

WsClient::WsClient(std::uint16_t port, const std::string& target, const Headers& headers,
                   milliseconds timeout)
    : impl_(std::make_unique<Impl>()) {
  impl_->timeout = timeout;
  auto& stream = beast::get_lowest_layer(impl_->ws);
  if (auto ec = connect(impl_->ioc, stream, port, timeout)) {
    impl_->error = "connect: " + ec.message();
    return;
  }
  stream.expires_never();  // the websocket's own timeouts from here
  websocket::stream_base::timeout limits{};
  limits.handshake_timeout = timeout;
  limits.idle_timeout = websocket::stream_base::none();
  limits.keep_alive_pings = false;
  impl_->ws.set_option(limits);
  impl_->ws.set_option(websocket::stream_base::decorator([headers](websocket::request_type& req) {
    for (const auto& [k, v] : headers) req.set(k, v);
  }));
  impl_->ws.read_message_max(std::uint64_t{1} << 30);
  websocket::response_type res;
  beast::error_code ec = net::error::timed_out;
  bool done = false;
  impl_->ws.async_handshake(res, host_of(port), target, [&](beast::error_code e) {
    ec = e;
    done = true;
  });
  if (!run_until(impl_->ioc, [&] { return done; }, timeout)) abandon(impl_->ioc, stream);
  impl_->status = static_cast<int>(res.result_int());
  impl_->ok = done && !ec;
  if (!impl_->ok) impl_->error = "handshake: " + ec.message();
}

WsClient::~WsClient() { close(); }

bool WsClient::ok() const { return impl_->ok; }
int WsClient::handshake_status() const { return impl_->status; }
const std::string& WsClient::error() const { return impl_->error; }

std::optional<WsMessage> WsClient::read(milliseconds timeout) {
  if (!impl_->ok) return std::nullopt;
  if (!impl_->reading) {
    impl_->reading = true;
    impl_->read_done = false;
    impl_->buffer.clear();
    impl_->ws.async_read(impl_->buffer, [this](beast::error_code ec, std::size_t) {
      impl_->read_ec = ec;
      impl_->read_done = true;
    });
  }
  if (!run_until(impl_->ioc, [&] { return impl_->read_done; }, timeout)) return std::nullopt;
  impl_->reading = false;
  if (impl_->read_ec) {
    impl_->ok = false;
    impl_->error = "read: " + impl_->read_ec.message();
    return std::nullopt;
  }
  return WsMessage{impl_->ws.got_binary(), beast::buffers_to_string(impl_->buffer.data())};
}

bool WsClient::send_text(const std::string& text) {
  if (!impl_->ok) return false;
  beast::error_code ec = net::error::timed_out;
  bool done = false;
  impl_->ws.text(true);
  impl_->ws.async_write(net::buffer(text), [&](beast::error_code e, std::size_t) {
    ec = e;
    done = true;
  });
  if (!run_until(impl_->ioc, [&] { return done; }, impl_->timeout)) {
    impl_->ok = false;
    abandon(impl_->ioc, beast::get_lowest_layer(impl_->ws));
  }
  return done && !ec;
}

void WsClient::close() {
  if (!impl_->ok) return;
  impl_->ok = false;
  bool done = false;
  impl_->ws.async_close(websocket::close_code::normal, [&](beast::error_code) { done = true; });
  if (!run_until(impl_->ioc, [&] { return done; }, milliseconds(2000)))
    abandon(impl_->ioc, beast::get_lowest_layer(impl_->ws));
}

ServeProcess::ServeProcess(const std::string& boodle, const std::vector<std::string>& args,
                           milliseconds timeout) {
  int fds[2];
  if (pipe(fds) != 0) {
    error = "pipe failed";
    return;
  }
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, fds[1], STDOUT_FILENO);
  posix_spawn_file_actions_addclose(&actions, fds[0]);
  posix_spawn_file_actions_addclose(&actions, fds[1]);
  std::vector<std::string> words = {boodle, "serve"};
  words.insert(words.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& w : words) argv.push_back(w.data());
  argv.push_back(nullptr);
  const int rc = posix_spawn(&pid, boodle.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  ::close(fds[1]);
  stdout_fd_ = fds[0];
  if (rc != 0) {
    pid = -1;
    error = "cannot run " + boodle;
    return;
  }
  // Reads stdout up to the first newline, never past the deadline.
  const auto deadline = Clock::now() + timeout;
  std::string out;
  while (out.find('\n') == std::string::npos) {
    const auto left = std::chrono::duration_cast<milliseconds>(deadline - Clock::now()).count();
    pollfd p{stdout_fd_, POLLIN, 0};
    if (left <= 0 || poll(&p, 1, static_cast<int>(left)) <= 0) {
      error = "no URL line within the timeout; stdout so far: " + out;
      return;
    }
    char buf[512];
    const ssize_t n = ::read(stdout_fd_, buf, sizeof buf);
    if (n <= 0) {
      error = "stdout closed before the URL line; stdout: " + out;
      return;
    }
    out.append(buf, static_cast<std::size_t>(n));
  }
  line = out.substr(0, out.find('\n'));
  const auto http = line.find("http://");
  const auto slash = http == std::string::npos ? http : line.find('/', http + 7);
  const auto colon = slash == std::string::npos ? slash : line.rfind(':', slash);
  const auto token_at = line.find("?token=");
  if (http == std::string::npos || slash == std::string::npos || colon == std::string::npos ||
      colon < http + 7 || token_at == std::string::npos) {
    error = "not a URL line: " + line;
    return;
  }
  url = line.substr(http);
  token = line.substr(token_at + 7);
  port = static_cast<std::uint16_t>(std::stoi(line.substr(colon + 1, slash - colon - 1)));
}

ServeProcess::~ServeProcess() {
  if (pid > 0) stop(SIGKILL, milliseconds(5000));
  if (stdout_fd_ >= 0) ::close(stdout_fd_);
}

int ServeProcess::stop(int signal, milliseconds timeout) {
  if (pid <= 0) return -1;
  kill(pid, signal);
  const auto deadline = Clock::now() + timeout;
  int status = 0;
  pid_t done = 0;
  while ((done = waitpid(pid, &status, WNOHANG)) == 0 && Clock::now() < deadline)
    std::this_thread::sleep_for(milliseconds(20));
  if (done == 0) {
    kill(pid, SIGKILL);
    waitpid(pid, &status, 0);
    pid = -1;
    return -1;
  }
  pid = -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace boodle::testing
