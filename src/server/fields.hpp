#pragma once
/// Decoding what a route receives (a JSON body's fields, query parameters, the path's {series}
/// and {index}) into the workflow layer's values, with errors a front end can show: each is
/// kInvalidArgument naming the field, a body field as a JSON pointer ("request body#/radius_um",
/// "request body#/state/index"), a query parameter as "query ?max_points", a path segment as
/// "path {index}". Shared by every routes_*.cpp.

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>

#include "boodle/app/state.hpp"
#include "boodle/core/error.hpp"
#include "boodle/server/http.hpp"
#include "router.hpp"

namespace boodle::server {

/// The fields of one JSON object of a request body. Refers to the object (which must outlive it)
/// and knows its JSON pointer for errors.
class BodyFields {
 public:
  /// `object` must be a JSON object (parse_body's result, or a nested object()).
  explicit BodyFields(const nlohmann::json& object, std::string pointer = "request body#");

  /// The pointer of a field: "request body#/key".
  [[nodiscard]] std::string where(std::string_view key) const;
  /// An error at the first key not in `known` ("unknown field"), expecting the known keys: a
  /// typo is an error, not a silently ignored field.
  [[nodiscard]] Expected<void> only(std::initializer_list<std::string_view> known) const;
  [[nodiscard]] bool has(std::string_view key) const;

  /// A non-empty string.
  [[nodiscard]] Expected<std::string> string(std::string_view key) const;
  [[nodiscard]] Expected<std::optional<std::string>> optional_string(std::string_view key) const;
  /// A finite number in [min, max].
  [[nodiscard]] Expected<double> number(std::string_view key, double min, double max) const;
  [[nodiscard]] Expected<std::optional<double>> optional_number(std::string_view key, double min,
                                                                double max) const;
  /// An integer (a number with no fraction) in [min, max].
  [[nodiscard]] Expected<std::int64_t> integer(std::string_view key, std::int64_t min,
                                               std::int64_t max) const;
  [[nodiscard]] Expected<std::optional<std::int64_t>> optional_integer(std::string_view key,
                                                                       std::int64_t min,
                                                                       std::int64_t max) const;
  [[nodiscard]] Expected<std::optional<bool>> optional_bool(std::string_view key) const;
  /// [x, y, z]: three finite numbers.
  [[nodiscard]] Expected<Eigen::Vector3d> vec3(std::string_view key) const;
  [[nodiscard]] Expected<std::optional<Eigen::Vector3d>> optional_vec3(std::string_view key) const;
  /// A nested object's fields (its pointer extends this one's).
  [[nodiscard]] Expected<BodyFields> object(std::string_view key) const;
  /// {"series": non-empty string, "index": integer >= 0} at `key`, a state of `project`.
  [[nodiscard]] Expected<app::StateRef> state(std::string_view key,
                                              const std::filesystem::path& project) const;

 private:
  [[nodiscard]] const nlohmann::json* find(std::string_view key) const;
  [[nodiscard]] Error missing(std::string_view key, std::string_view expected) const;
  [[nodiscard]] Error wrong(std::string_view key, std::string_view expected) const;
  const nlohmann::json* object_;
  std::string pointer_;
};

/// The state a route's {series} and {index} name, in `project`.
[[nodiscard]] Expected<app::StateRef> state_from_path(const RouteArgs& args,
                                                      const std::filesystem::path& project);

/// Query parameter `key` as an integer in [min, max]; `fallback` when absent.
[[nodiscard]] Expected<std::int64_t> query_integer(const Request& request, std::string_view key,
                                                   std::int64_t fallback, std::int64_t min,
                                                   std::int64_t max);

/// `result` encoded with `encode` as a JSON response (`status`), or its error.
template <class T, class Encode>
[[nodiscard]] Response json_or_error(const Expected<T>& result, Encode&& encode, int status = 200) {
  if (!result) return error_response(result.error());
  return json_response(encode(*result), status);
}

}  // namespace boodle::server
