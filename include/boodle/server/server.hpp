#pragma once
/// The network layer of `boodle serve`: one port for HTTP (the REST API under /api/, the UI's
/// static files) and the WebSocket stream (/api/v1/stream, fed by a Hub). It authenticates every
/// request with a token (query `token=`, then the cookie `boodle_token_PORT` set from it, or
/// `Authorization: Bearer`), checks Host and Origin, and calls the Handler for /api/ requests
/// (docs/protocol.md, "Connection and authentication"). Boost.Beast is included by
/// src/server/beast_server.cpp only.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>

#include "boodle/core/error.hpp"
#include "boodle/server/http.hpp"
#include "boodle/server/hub.hpp"

namespace boodle::server {

struct ServerOptions {
  std::string host = "127.0.0.1";  ///< the address to bind; loopback by default
  std::uint16_t port = 0;          ///< 0: the OS picks one (port() tells which)
  std::string token;               ///< required, non-empty (make_token)
  /// The UI's build (ui/dist: index.html and assets); empty or missing: "/" answers a page that
  /// says how to build the UI.
  std::filesystem::path static_root;
  int io_threads = 2;  ///< threads running the network and the handlers
  /// The largest request body accepted (bytes); a larger one is answered 413 without reading it.
  std::uint64_t max_body_bytes = std::uint64_t{64} << 20;
};

/// A running server. Thread-safe: stop() may be called from any thread (a signal handler's
/// helper thread, a test) except the server's own io threads (a handler), since it joins them.
class Server {
 public:
  /// Binds and starts serving; errors: an address in use or not allowed (kIo), an empty token.
  /// `api` serves every /api/ path except the stream; `hub` (not owned, may be null: no stream)
  /// must outlive the server.
  [[nodiscard]] static Expected<std::unique_ptr<Server>> start(ServerOptions options, Handler api,
                                                               Hub* hub);
  virtual ~Server() = default;
  /// The bound port.
  [[nodiscard]] virtual std::uint16_t port() const = 0;
  /// "http://127.0.0.1:PORT/?token=TOKEN", what `boodle serve` prints.
  [[nodiscard]] virtual std::string url() const = 0;
  /// Stops accepting, closes connections and returns once the threads ended. Idempotent.
  virtual void stop() = 0;
  /// Blocks until stop() (from another thread) has finished.
  virtual void wait() = 0;
};

/// A random token: 32 hex characters from std::random_device.
[[nodiscard]] std::string make_token();

}  // namespace boodle::server
