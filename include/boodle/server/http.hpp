#pragma once
/// The server's HTTP values, free of any network library: a decoded request, the response a
/// handler returns, and JSON helpers. The REST API (api.hpp) maps Request → Response; the network
/// layer (server.hpp, Boost.Beast in one .cpp) only moves them. Tests call handlers directly.

#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "boodle/core/error.hpp"

namespace boodle::server {

/// One HTTP request as a handler sees it (after authentication and Host/Origin checks).
struct Request {
  std::string method;  ///< "GET", "POST", "PUT", "DELETE"
  std::string path;    ///< percent-decoded, without the query: "/api/v1/states/chick/0"
  std::vector<std::pair<std::string, std::string>> query;  ///< percent-decoded, in order
  std::string body;
  std::string content_type;  ///< of the body; may be empty

  /// The first query value of `key`, or none.
  [[nodiscard]] std::optional<std::string_view> param(std::string_view key) const;
};

/// What a handler answers. `body` is bytes: JSON text, or a binary payload
/// ("application/octet-stream") such as a voxel cloud.
struct Response {
  int status = 200;
  std::string content_type = "application/json";
  std::string body;
};

/// Maps a Request to a Response; must be safe to call from several threads at once.
using Handler = std::function<Response(const Request&)>;

/// `value` as a JSON response.
[[nodiscard]] Response json_response(const nlohmann::json& value, int status = 200);

/// The HTTP status of an error code: kInvalidArgument/kFormat/kUnsupported 400 (422 for
/// kUnsupported), kNotFound 404, kConflict 409, kCancelled 409, kIo/kInternal 500.
[[nodiscard]] int http_status(ErrorCode code);

/// {"error": {"code": "not_found", "where", "what", "expected", "message"}} with http_status.
[[nodiscard]] Response error_response(const Error& error);

/// The error code's name in JSON errors: "invalid_argument", "not_found", ...
[[nodiscard]] std::string_view error_code_name(ErrorCode code);

/// Parses a JSON request body; a kInvalidArgument error ("request body", the parser's message,
/// "a JSON object") for text that is not a JSON object.
[[nodiscard]] Expected<nlohmann::json> parse_body(const Request& request);

}  // namespace boodle::server
