#include "access.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <random>
#include <system_error>

#include "boodle/server/server.hpp"

namespace boodle::server {

namespace fs = std::filesystem;

namespace {

bool iequal(std::string_view a, std::string_view b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           return std::tolower(static_cast<unsigned char>(x)) ==
                  std::tolower(static_cast<unsigned char>(y));
         });
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

int hex_digit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

/// Whether `path` lies inside `root` (both canonical), component by component: "/a/bc" is not
/// under "/a/b".
bool is_under(const fs::path& path, const fs::path& root) {
  auto p = path.begin();
  for (auto r = root.begin(); r != root.end(); ++r, ++p) {
    if (r->empty()) continue;  // a trailing separator
    if (p == path.end() || *p != *r) return false;
  }
  return true;
}

}  // namespace

std::string make_token() {
  std::random_device device;
  std::string token;
  token.reserve(32);
  constexpr std::array<char, 16> kHex = {'0', '1', '2', '3', '4', '5', '6', '7',
                                         '8', '9', 'a', 'b', 'c', 'd', 'e', 'f'};
  for (int word = 0; word < 4; ++word) {
    std::uint32_t bits = device();
    for (int k = 0; k < 8; ++k, bits >>= 4) token.push_back(kHex[bits & 0xF]);
  }
  return token;
}

bool token_equal(std::string_view presented, std::string_view token) {
  // Every character of `token` is compared whatever the earlier ones gave; only the lengths
  // (the token's is public: 32) decide how long this takes.
  unsigned diff = presented.size() == token.size() ? 0u : 1u;
  for (std::size_t i = 0; i < token.size(); ++i) {
    const char p = i < presented.size() ? presented[i] : '\0';
    diff |= static_cast<unsigned char>(p ^ token[i]);
  }
  return diff == 0;
}

std::vector<std::string> allowed_hosts(std::string_view bound_host, std::uint16_t port) {
  const std::string suffix = ":" + std::to_string(port);
  std::vector<std::string> hosts = {"127.0.0.1" + suffix, "localhost" + suffix, "[::1]" + suffix};
  const bool wildcard = bound_host.empty() || bound_host == "0.0.0.0" || bound_host == "::";
  const bool loopback =
      bound_host == "127.0.0.1" || bound_host == "localhost" || bound_host == "::1";
  if (!wildcard && !loopback) {
    const bool ipv6 = bound_host.find(':') != std::string_view::npos;
    hosts.push_back(ipv6 ? "[" + std::string(bound_host) + "]" + suffix
                         : std::string(bound_host) + suffix);
  }
  return hosts;
}

Access check_access(const Credentials& credentials, const std::vector<std::string>& hosts,
                    std::string_view token) {
  // Host: a page on evil.example whose DNS name is re-pointed at 127.0.0.1 (DNS rebinding)
  // still sends "Host: evil.example:PORT", so only the loopback names are accepted.
  const auto host_ok = [&](std::string_view h) {
    return std::any_of(hosts.begin(), hosts.end(), [&](const std::string& a) { return iequal(a, h); });
  };
  if (!host_ok(credentials.host)) return Access::kBadHost;
  // Origin: browsers send it on cross-site requests and WebSocket handshakes; another web site
  // open in the same browser must not drive the session, even though the cookie would be sent.
  if (credentials.origin) {
    constexpr std::string_view kScheme = "http://";
    const std::string_view origin = *credentials.origin;
    if (origin.substr(0, kScheme.size()) != kScheme || !host_ok(origin.substr(kScheme.size())))
      return Access::kBadOrigin;
  }
  const std::optional<std::string>* presented = nullptr;
  for (const auto* t : {&credentials.query_token, &credentials.bearer_token,
                        &credentials.cookie_token})
    if (t->has_value()) {
      presented = t;
      break;
    }
  if (presented == nullptr) return Access::kNoToken;
  return token_equal(**presented, token) ? Access::kAllowed : Access::kBadToken;
}

std::pair<int, Error> access_error(Access access) {
  switch (access) {
    case Access::kAllowed:
      break;
    case Access::kBadHost:
      return {403, make_error(ErrorCode::kInvalidArgument, "Host header", "not a loopback host",
                              "127.0.0.1:PORT, localhost:PORT or [::1]:PORT")};
    case Access::kBadOrigin:
      return {403, make_error(ErrorCode::kInvalidArgument, "Origin header",
                              "a request from another web site",
                              "http://127.0.0.1:PORT or http://localhost:PORT")};
    case Access::kNoToken:
      return {401, make_error(ErrorCode::kInvalidArgument, "token", "no token",
                              "the URL that boodle serve printed (?token=...), its cookie, or "
                              "Authorization: Bearer TOKEN")};
    case Access::kBadToken:
      return {403, make_error(ErrorCode::kInvalidArgument, "token", "a wrong token",
                              "the token that this boodle serve printed")};
  }
  return {500, make_error(ErrorCode::kInternal, "access", "no access failure")};
}

std::optional<std::string> cookie_value(std::string_view header, std::string_view name) {
  while (!header.empty()) {
    const auto end = header.find(';');
    const std::string_view pair = trim(header.substr(0, end));
    header = end == std::string_view::npos ? std::string_view{} : header.substr(end + 1);
    const auto eq = pair.find('=');
    if (eq != std::string_view::npos && trim(pair.substr(0, eq)) == name)
      return std::string(trim(pair.substr(eq + 1)));
  }
  return std::nullopt;
}

std::optional<std::string> bearer_value(std::string_view authorization) {
  authorization = trim(authorization);
  constexpr std::string_view kScheme = "bearer ";
  if (authorization.size() <= kScheme.size() ||
      !iequal(authorization.substr(0, kScheme.size()), kScheme))
    return std::nullopt;
  return std::string(trim(authorization.substr(kScheme.size())));
}

Expected<std::string> percent_decode(std::string_view text, bool plus_is_space) {
  std::string out;
  out.reserve(text.size());
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '+' && plus_is_space) {
      out.push_back(' ');
    } else if (c != '%') {
      out.push_back(c);
    } else {
      const int hi = i + 2 < text.size() ? hex_digit(text[i + 1]) : -1;
      const int lo = i + 2 < text.size() ? hex_digit(text[i + 2]) : -1;
      if (hi < 0 || lo < 0 || (hi == 0 && lo == 0))
        return make_error(ErrorCode::kInvalidArgument, "request target " + std::string(text),
                          "a bad percent escape", "%XX with two hex digits, not %00");
      out.push_back(static_cast<char>(hi * 16 + lo));
      i += 2;
    }
  }
  return out;
}

Expected<Target> decode_target(std::string_view target) {
  const auto question = target.find('?');
  auto path = percent_decode(target.substr(0, question), /*plus_is_space=*/false);
  if (!path) return path.error();
  Target out{std::move(*path), {}};
  std::string_view query =
      question == std::string_view::npos ? std::string_view{} : target.substr(question + 1);
  while (!query.empty()) {
    const auto amp = query.find('&');
    const std::string_view item = query.substr(0, amp);
    query = amp == std::string_view::npos ? std::string_view{} : query.substr(amp + 1);
    if (item.empty()) continue;
    const auto eq = item.find('=');
    auto key = percent_decode(item.substr(0, eq), true);
    auto value = percent_decode(eq == std::string_view::npos ? "" : item.substr(eq + 1), true);
    if (!key) return key.error();
    if (!value) return value.error();
    out.query.emplace_back(std::move(*key), std::move(*value));
  }
  return out;
}

std::string_view content_type_for(const fs::path& file) {
  static constexpr std::array<std::pair<std::string_view, std::string_view>, 14> kTypes = {{
      {".html", "text/html; charset=utf-8"},
      {".js", "text/javascript; charset=utf-8"},
      {".mjs", "text/javascript; charset=utf-8"},
      {".css", "text/css; charset=utf-8"},
      {".svg", "image/svg+xml"},
      {".png", "image/png"},
      {".jpg", "image/jpeg"},
      {".ico", "image/x-icon"},
      {".json", "application/json"},
      {".map", "application/json"},
      {".wasm", "application/wasm"},
      {".txt", "text/plain; charset=utf-8"},
      {".woff2", "font/woff2"},
      {".webp", "image/webp"},
  }};
  const std::string ext = file.extension().string();
  for (const auto& [e, type] : kTypes)
    if (iequal(e, ext)) return type;
  return "application/octet-stream";
}

StaticLookup resolve_static(const fs::path& root, std::string_view path) {
  using Kind = StaticLookup::Kind;
  std::error_code ec;
  if (root.empty() || !fs::is_regular_file(root / "index.html", ec)) return {Kind::kNotBuilt, {}};
  // Refuse before touching the file system: a ".." segment, a backslash or a NUL never names a
  // UI file; the canonical prefix check below also catches symlinks that lead out.
  std::string_view relative = path;
  while (!relative.empty() && relative.front() == '/') relative.remove_prefix(1);
  const fs::path rel(relative);
  if (relative.find('\\') != std::string_view::npos ||
      relative.find('\0') != std::string_view::npos || rel.is_absolute() ||
      std::any_of(rel.begin(), rel.end(), [](const fs::path& p) { return p == ".."; }))
    return {Kind::kForbidden, {}};
  const fs::path canonical_root = fs::canonical(root, ec);
  if (ec) return {Kind::kNotBuilt, {}};
  fs::path file = canonical_root / rel;
  if (relative.empty() || !fs::is_regular_file(file, ec)) {
    // The UI's own routes ("/landmarks") have no extension: they get the app, which routes them.
    if (!relative.empty() && rel.has_extension()) return {Kind::kNotFound, {}};
    file = canonical_root / "index.html";
  }
  const fs::path canonical = fs::canonical(file, ec);
  if (ec) return {Kind::kNotFound, {}};
  if (!is_under(canonical, canonical_root)) return {Kind::kForbidden, {}};
  return {Kind::kFile, canonical};
}

std::string ui_not_built_page() {
  return "<!doctype html>\n<html><head><meta charset=\"utf-8\"><title>Boodle</title></head>\n"
         "<body style=\"font-family: sans-serif; max-width: 40em; margin: 3em auto\">\n"
         "<h1>Boodle</h1>\n<p>The server is running, but the UI is not built: run "
         "<code>npm ci &amp;&amp; npm run build</code> in <code>ui/</code> (scripts/setup does "
         "it), or pass <code>--ui DIR</code> to <code>boodle serve</code>.</p>\n"
         "<p>The API answers under <code>/api/v1</code> (docs/protocol.md).</p>\n</body></html>\n";
}

}  // namespace boodle::server
