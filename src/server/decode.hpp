#pragma once
/// Decoding requests for the routes: the state a path names, and the fields of a JSON body. Every
/// error is kInvalidArgument naming the field as a JSON pointer ("request body#/radius_um") and
/// the form expected; a field the route does not know is an error too. Readers of optional
/// fields leave `out` as it is when the field is absent (or null).

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "boodle/app/json.hpp"
#include "boodle/app/state.hpp"
#include "boodle/core/error.hpp"
#include "boodle/server/http.hpp"
#include "router.hpp"

namespace boodle::server {

/// "request body#/field".
[[nodiscard]] std::string body_field(std::string_view field);

/// The state `{series}/{index}` of the route's path, in `project`.
[[nodiscard]] Expected<app::StateRef> state_of(const std::filesystem::path& project,
                                               const RouteArgs& args);

/// What a route on one state gets: the state of its path, the JSON body (an empty object for a
/// route without one), the request (for its query) and the path's `{name}` segments.
struct StateRequest {
  app::StateRef state;
  nlohmann::json body;
  const Request& request;
  const RouteArgs& args;
};
using StateCall = std::function<Response(const StateRequest& on)>;
/// Whether a state route reads a JSON body.
enum class Body { kNone, kJson };
/// A route under STATE in `project`: decodes the state (and the body) and answers their errors,
/// else calls `call`.
[[nodiscard]] Route state_route(std::filesystem::path project, Body body, StateCall call);

/// Fails on a field of `body` not in `allowed`, listing the allowed ones.
[[nodiscard]] Expected<void> only_fields(const nlohmann::json& body,
                                         std::initializer_list<std::string_view> allowed);
/// Fails when `field` is absent (or null), saying what it should be.
[[nodiscard]] Expected<void> require(const nlohmann::json& body, std::string_view field,
                                     std::string_view expected);
/// The string `field`, which must be there.
[[nodiscard]] Expected<std::string> required_string(const nlohmann::json& body,
                                                    std::string_view field,
                                                    std::string_view expected);

/// The required string `field` as the value `parse(name)` gives (a std::optional); a name it does
/// not know fails, listing `names`.
template <class Parse>
[[nodiscard]] auto required_name(const nlohmann::json& body, std::string_view field, Parse parse,
                                 std::string_view names)
    -> Expected<typename decltype(parse(std::string_view()))::value_type> {
  auto name = required_string(body, field, names);
  if (!name) return name.error();
  if (auto value = parse(*name)) return *value;
  return make_error(ErrorCode::kInvalidArgument, body_field(field),
                    "unknown " + std::string(field) + " '" + *name + "'", std::string(names));
}

[[nodiscard]] Expected<void> read_string(const nlohmann::json& body, std::string_view field,
                                         std::string& out);
[[nodiscard]] Expected<void> read_bool(const nlohmann::json& body, std::string_view field,
                                       bool& out);
/// A finite number in [min, max].
[[nodiscard]] Expected<void> read_number(const nlohmann::json& body, std::string_view field,
                                         double min, double max, std::optional<double>& out);
/// An integer in [min, max].
[[nodiscard]] Expected<void> read_integer(const nlohmann::json& body, std::string_view field,
                                          std::int64_t min, std::int64_t max,
                                          std::optional<std::int64_t>& out);
/// [x, y, z] of finite numbers.
[[nodiscard]] Expected<void> read_vec3(const nlohmann::json& body, std::string_view field,
                                       std::optional<Eigen::Vector3d>& out);
/// [[x, y, z], ...].
[[nodiscard]] Expected<void> read_vec3_list(const nlohmann::json& body, std::string_view field,
                                            std::vector<Eigen::Vector3d>& out);
/// An array of strings; integers are taken as their decimal text (ids where labels may stand).
[[nodiscard]] Expected<void> read_name_list(const nlohmann::json& body, std::string_view field,
                                            std::vector<std::string>& out);
/// An array of integers.
[[nodiscard]] Expected<void> read_id_list(const nlohmann::json& body, std::string_view field,
                                          std::vector<std::int64_t>& out);

/// The first error of `reads` (all of them run, in order), or ok.
[[nodiscard]] Expected<void> first_error(std::initializer_list<Expected<void>> reads);

/// `value`'s JSON (app::to_json, or the value type's own to_json) with 200, or the error.
template <class T>
[[nodiscard]] Response answer(const Expected<T>& result) {
  if (!result) return error_response(result.error());
  using app::to_json;
  return json_response(to_json(*result));
}

}  // namespace boodle::server
