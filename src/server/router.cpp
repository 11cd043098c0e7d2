#include "router.hpp"

#include <utility>

namespace boodle::server {

std::vector<std::string> split_path(std::string_view path) {
  std::vector<std::string> out;
  std::size_t i = 0;
  while (i < path.size()) {
    if (path[i] == '/') {
      ++i;
      continue;
    }
    const std::size_t end = path.find('/', i);
    const std::size_t stop = end == std::string_view::npos ? path.size() : end;
    out.emplace_back(path.substr(i, stop - i));
    i = stop;
  }
  return out;
}

void Router::add(std::string method, std::string_view pattern, Route route) {
  entries_.push_back(Entry{std::move(method), split_path(pattern), std::move(route)});
}

namespace {
bool is_parameter(const std::string& segment) {
  return segment.size() >= 2 && segment.front() == '{' && segment.back() == '}';
}

bool match(const std::vector<std::string>& pattern, const std::vector<std::string>& path,
           RouteArgs& args) {
  if (pattern.size() != path.size()) return false;
  for (std::size_t i = 0; i < pattern.size(); ++i) {
    if (is_parameter(pattern[i])) {
      if (path[i].empty()) return false;
      args[pattern[i].substr(1, pattern[i].size() - 2)] = path[i];
    } else if (pattern[i] != path[i]) {
      return false;
    }
  }
  return true;
}
}  // namespace

Response Router::dispatch(const Request& request) const {
  const auto path = split_path(request.path);
  bool path_matched = false;
  std::string allowed;
  for (const auto& entry : entries_) {
    RouteArgs args;
    if (!match(entry.segments, path, args)) continue;
    if (entry.method == request.method) return entry.route(request, args);
    path_matched = true;
    allowed += (allowed.empty() ? "" : ", ") + entry.method;
  }
  if (path_matched) {
    Response r = error_response(make_error(ErrorCode::kInvalidArgument, request.path,
                                           "method " + request.method + " not allowed", allowed));
    r.status = 405;
    return r;
  }
  return error_response(
      make_error(ErrorCode::kNotFound, request.path, "no such API path", "a path of docs/protocol.md"));
}

}  // namespace boodle::server
