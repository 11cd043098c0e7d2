#pragma once
/// The API's routing table: "METHOD /pattern/{name}/..." → a route function. A pattern's
/// `{name}` segments match one path segment each and arrive in RouteArgs. Routes are added once
/// (by each routes_*.cpp) and matched in the order added.

#include <functional>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "boodle/server/http.hpp"

namespace boodle::server {

/// The `{name}` segments of a matched pattern, by name.
using RouteArgs = std::map<std::string, std::string, std::less<>>;
using Route = std::function<Response(const Request&, const RouteArgs&)>;

class Router {
 public:
  /// Adds `route` for `method` and `pattern` ("/api/v1/states/{series}/{index}").
  void add(std::string method, std::string_view pattern, Route route);
  /// The matching route's response; 404 (no pattern matches the path) or 405 (a pattern matches
  /// but not the method) as JSON errors.
  [[nodiscard]] Response dispatch(const Request& request) const;

 private:
  struct Entry {
    std::string method;
    std::vector<std::string> segments;  ///< "{name}" for a parameter
    Route route;
  };
  std::vector<Entry> entries_;
};

/// The path's segments ("/a/b/" → {"a", "b"}).
[[nodiscard]] std::vector<std::string> split_path(std::string_view path);

}  // namespace boodle::server
