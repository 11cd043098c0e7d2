#pragma once
// A tiny synchronous HTTP and WebSocket client for the server's tests, and a runner for the real
// `boodle serve`. Beast lives in server_client.cpp only (the boodle_server_client library), so
// a test that includes this header compiles fast. Every wait here is bounded by a timeout.

#include <sys/types.h>

#include <chrono>
#include <csignal>
#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace boodle::testing {

using Headers = std::vector<std::pair<std::string, std::string>>;
using std::chrono::milliseconds;

struct HttpReply {
  int status = 0;  ///< 0: no answer; `error` says why
  Headers headers;
  std::string body;
  std::string error;
  /// The first header `name` (case-insensitive), or "".
  [[nodiscard]] std::string header(std::string_view name) const;
  /// The body as JSON; a discarded value when it is not JSON.
  [[nodiscard]] nlohmann::json json() const;
};

/// Several requests on one keep-alive connection to 127.0.0.1:port.
class HttpConnection {
 public:
  explicit HttpConnection(std::uint16_t port, milliseconds timeout = milliseconds(10000));
  ~HttpConnection();
  HttpConnection(const HttpConnection&) = delete;
  HttpConnection& operator=(const HttpConnection&) = delete;
  /// Whether the connection is (still) open.
  [[nodiscard]] bool open() const;
  /// Sends "Host: 127.0.0.1:PORT" unless `headers` has a Host; a body gets Content-Length.
  HttpReply request(const std::string& method, const std::string& target,
                    const std::string& body = "", const Headers& headers = {});

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// One request on a fresh connection (HttpConnection::request).
HttpReply http_request(std::uint16_t port, const std::string& method, const std::string& target,
                       const std::string& body = "", const Headers& headers = {},
                       milliseconds timeout = milliseconds(10000));

/// Sends `bytes` as they are and returns everything the server answers until it closes the
/// connection or `timeout` passes (for requests a well-behaved client would not send).
std::string raw_exchange(std::uint16_t port, const std::string& bytes,
                         milliseconds timeout = milliseconds(10000));

struct WsMessage {
  bool binary = false;
  std::string data;
};

/// A WebSocket client of ws://127.0.0.1:PORT + target.
class WsClient {
 public:
  /// Connects and hands shakes; `headers` go into the handshake request (Origin, Cookie, ...).
  WsClient(std::uint16_t port, const std::string& target, const Headers& headers = {},
           milliseconds timeout = milliseconds(10000));
  ~WsClient();
  WsClient(const WsClient&) = delete;
  WsClient& operator=(const WsClient&) = delete;
  /// Whether the handshake succeeded and the socket has not failed since.
  [[nodiscard]] bool ok() const;
  /// The handshake answer's HTTP status: 101 when upgraded, 401/403 when refused, 0: no answer.
  [[nodiscard]] int handshake_status() const;
  [[nodiscard]] const std::string& error() const;
  /// The next message, or none after `timeout` (the read stays pending for the next call, so
  /// nothing is lost) or when the socket closed (then ok() is false).
  std::optional<WsMessage> read(milliseconds timeout);
  bool send_text(const std::string& text);
  /// Closes cleanly (bounded); the destructor does it too.
  void close();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// `boodle serve ARGS...` as a child process, with its printed URL, port and token. Its stderr
/// goes to the test's.
class ServeProcess {
 public:
  /// Starts `boodle` (the CLI's path) with `args` and waits up to `timeout` for the URL line.
  ServeProcess(const std::string& boodle, const std::vector<std::string>& args,
               milliseconds timeout = milliseconds(60000));
  ~ServeProcess();  ///< kills the process if it still runs
  ServeProcess(const ServeProcess&) = delete;
  ServeProcess& operator=(const ServeProcess&) = delete;
  /// Whether it printed its URL line.
  [[nodiscard]] bool ok() const { return port != 0; }
  /// Sends `signal` and waits up to `timeout` for the exit: its exit code; -1 when killed by a
  /// signal or still running after the timeout (then it is killed).
  int stop(int signal = SIGINT, milliseconds timeout = milliseconds(10000));

  std::string line;  ///< the stdout line: "boodle serve: http://127.0.0.1:PORT/?token=TOKEN"
  std::string url, token;
  std::uint16_t port = 0;
  std::string error;  ///< why it did not start
  pid_t pid = -1;

 private:
  int stdout_fd_ = -1;
};

}  // namespace boodle::testing
