#pragma once
/// The REST API of `boodle serve` (docs/protocol.md): a thin adapter over the workflow layer.
/// Each route decodes a Request, calls one boodle::app function and encodes its result with
/// app/json.hpp; long work (import, simulation, GA runs) runs as a job on its own thread, can be
/// cancelled, and reports through the Hub. No network code here: tests call handle() directly.

#include <filesystem>
#include <memory>
#include <vector>

#include "boodle/server/http.hpp"
#include "boodle/server/hub.hpp"

namespace boodle::server {

struct ApiOptions {
  std::filesystem::path project;  ///< the project folder the session works on (created if missing)
  /// Folders the import dialogue may browse and read from; empty: the project's parent folder.
  std::vector<std::filesystem::path> allowed_roots;
  int threads = 0;  ///< for simulations and GA runs; 0: all cores
};

/// One server session: the project, its jobs and the hub they report to. Several browser tabs
/// share it. Thread-safe.
class Api {
 public:
  explicit Api(ApiOptions options);
  ~Api();  ///< cancels running jobs and joins their threads
  Api(const Api&) = delete;
  Api& operator=(const Api&) = delete;

  /// Answers one request under /api/v1 (JSON errors with the app's where/what/expected).
  [[nodiscard]] Response handle(const Request& request);
  /// Where jobs publish frames and events (the server's stream).
  [[nodiscard]] Hub& hub();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace boodle::server
