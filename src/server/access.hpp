#pragma once
/// The network layer's decisions, free of Boost.Beast so they are cheap to compile and test:
/// who may talk to the server (token, Host, Origin), how a request target decodes into a
/// Request's path and query, and which static file answers a path. beast_server.cpp only moves
/// bytes between these and the socket.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "boodle/core/error.hpp"

namespace boodle::server {

/// The cookie that carries the token after the first `?token=` request.
inline constexpr std::string_view kTokenCookie = "boodle_token";

/// Whether `presented` equals `token`, in time that depends on their lengths only, never on
/// where they first differ (a timing attack cannot guess the token a character at a time).
[[nodiscard]] bool token_equal(std::string_view presented, std::string_view token);

/// The Host header values a request may carry: 127.0.0.1:PORT, localhost:PORT and [::1]:PORT,
/// plus `bound_host`:PORT when the server binds a specific address other than those.
[[nodiscard]] std::vector<std::string> allowed_hosts(std::string_view bound_host,
                                                     std::uint16_t port);

/// The outcome of the access checks, in the order they run.
enum class Access {
  kAllowed,
  kBadHost,    ///< 403: a Host that is not one of allowed_hosts (DNS rebinding)
  kBadOrigin,  ///< 403: an Origin that is not http:// + an allowed host (another web site)
  kNoToken,    ///< 401: no token in the query, an Authorization header or the cookie
  kBadToken,   ///< 403: a token that is not the server's
};

/// What a request presents to the access checks (header values; empty when absent).
struct Credentials {
  std::string host;
  std::optional<std::string> origin;
  std::optional<std::string> query_token;   ///< `?token=`, percent-decoded
  std::optional<std::string> bearer_token;  ///< `Authorization: Bearer T`
  std::optional<std::string> cookie_token;  ///< the boodle_token cookie
};

/// Runs the checks: Host, then Origin, then the first token present of query, bearer, cookie
/// (a fresh `?token=` wins over a stale cookie from an earlier server on the same port).
[[nodiscard]] Access check_access(const Credentials& credentials,
                                  const std::vector<std::string>& hosts, std::string_view token);

/// The access failure as a JSON-error-ready Error and its HTTP status (401 or 403).
[[nodiscard]] std::pair<int, Error> access_error(Access access);

/// The value of cookie `name` in a Cookie header ("a=1; boodle_token=T"), or none.
[[nodiscard]] std::optional<std::string> cookie_value(std::string_view header,
                                                      std::string_view name);

/// T of "Bearer T" (scheme case-insensitive), or none.
[[nodiscard]] std::optional<std::string> bearer_value(std::string_view authorization);

/// Decodes %XX escapes (and '+' as a space when `plus_is_space`, for query strings); an
/// incomplete or non-hex escape, or an encoded NUL, is a kInvalidArgument error.
[[nodiscard]] Expected<std::string> percent_decode(std::string_view text, bool plus_is_space);

/// A request target split and decoded: "/a%20b?x=1&y" → "/a b", {{"x","1"},{"y",""}}.
struct Target {
  std::string path;
  std::vector<std::pair<std::string, std::string>> query;
};
[[nodiscard]] Expected<Target> decode_target(std::string_view target);

/// The Content-Type of a file by its extension (html, js, css, svg, png, json, wasm, map, ...);
/// application/octet-stream for the rest.
[[nodiscard]] std::string_view content_type_for(const std::filesystem::path& file);

/// Which file answers a static (non-API) path.
struct StaticLookup {
  enum class Kind {
    kFile,       ///< serve `file`
    kNotBuilt,   ///< no static root or no index.html in it: serve ui_not_built_page()
    kNotFound,   ///< 404: a path with an extension that is not there
    kForbidden,  ///< 403: a path that leaves the root (.., an absolute path, a symlink out)
  };
  Kind kind = Kind::kNotFound;
  std::filesystem::path file;
};

/// Resolves the decoded URL path `path` under `root`: "/" and unknown paths without an extension
/// (the UI's own routes) give index.html; everything is canonicalised and must stay under root.
[[nodiscard]] StaticLookup resolve_static(const std::filesystem::path& root, std::string_view path);

/// The page served when the UI is not built.
[[nodiscard]] std::string ui_not_built_page();

}  // namespace boodle::server
