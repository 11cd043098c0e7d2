#pragma once
/// Decoding what a route receives (a JSON body's fields, query parameters, the path's {series}
/// and {index}) into the workflow layer's values, and answering a route's result. The one home of
/// request decoding for every routes_*.cpp.
///
/// Every error is kInvalidArgument naming what was wrong: a body field as a JSON pointer
/// ("request body#/radius_um", nested: "request body#/state/index", "request body#/ratings/0"),
/// a path segment as "path {index}", a query parameter as "query ?max_points"; and the form
/// expected. A field the route does not know is an error too (a typo is not silently ignored).
/// A field that is null counts as absent.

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

/// Whether a string field may be "".
enum class Text { kAny, kNonEmpty };

/// The fields of one JSON object of a request body, with its JSON pointer for errors. Refers to
/// the object, which must outlive it. Readers of optional fields (read_*) leave `out` as it is
/// when the field is absent, so a default set before the read stands; each returns its error.
class BodyFields {
 public:
  /// `object` is a JSON object (parse_body's result, or a nested one); `pointer` is its own.
  explicit BodyFields(const nlohmann::json& object, std::string pointer = "request body#");

  /// The pointer of a field: "request body#/key".
  [[nodiscard]] std::string where(std::string_view key) const;
  /// An error at field `key`.
  [[nodiscard]] Error error(std::string_view key, std::string what, std::string expected) const;
  /// The field's value, or nullptr when it is absent or null.
  [[nodiscard]] const nlohmann::json* find(std::string_view key) const;
  /// Whether the key is there at all (null included: "steps_per_s": null means unlimited).
  [[nodiscard]] bool has(std::string_view key) const;

  /// Fails on the first key not in `known`, listing the known ones.
  [[nodiscard]] Expected<void> only(std::initializer_list<std::string_view> known) const;
  /// Fails when `key` is absent (or null), saying what it should be.
  [[nodiscard]] Expected<void> require(std::string_view key, std::string_view expected) const;

  [[nodiscard]] Expected<void> read_string(std::string_view key, std::string& out,
                                           Text text = Text::kAny) const;
  [[nodiscard]] Expected<void> read_bool(std::string_view key, bool& out) const;
  /// A finite number in [min, max].
  [[nodiscard]] Expected<void> read_number(std::string_view key, double min, double max,
                                           std::optional<double>& out) const;
  /// A JSON integer (2.0 is not one) in [min, max].
  [[nodiscard]] Expected<void> read_integer(std::string_view key, std::int64_t min,
                                            std::int64_t max,
                                            std::optional<std::int64_t>& out) const;
  /// [x, y, z] of finite numbers.
  [[nodiscard]] Expected<void> read_vec3(std::string_view key,
                                         std::optional<Eigen::Vector3d>& out) const;
  /// [[x, y, z], ...].
  [[nodiscard]] Expected<void> read_vec3_list(std::string_view key,
                                              std::vector<Eigen::Vector3d>& out) const;
  /// An array of strings; integers are taken as their decimal text (ids where labels may stand).
  [[nodiscard]] Expected<void> read_name_list(std::string_view key,
                                              std::vector<std::string>& out) const;
  /// An array of integers.
  [[nodiscard]] Expected<void> read_id_list(std::string_view key,
                                            std::vector<std::int64_t>& out) const;
  /// An array of finite numbers.
  [[nodiscard]] Expected<void> read_number_list(std::string_view key,
                                                std::vector<double>& out) const;
  /// A nested object (`expected` describes it), its pointer extending this one's.
  [[nodiscard]] Expected<void> read_object(std::string_view key, std::string_view expected,
                                           std::optional<BodyFields>& out) const;
  /// An array of objects, each at its own pointer (".../key/0", ".../key/1", ...).
  [[nodiscard]] Expected<void> read_objects(std::string_view key, std::string_view expected,
                                            std::vector<BodyFields>& out) const;

  /// The non-empty string `key`, which must be there.
  [[nodiscard]] Expected<std::string> required_string(std::string_view key,
                                                      std::string_view expected) const;
  /// The nested object `key`, which must be there.
  [[nodiscard]] Expected<BodyFields> required_object(std::string_view key,
                                                     std::string_view expected) const;
  /// {"series": non-empty string, "index": integer >= 0} at `key`: a state of `project`.
  [[nodiscard]] Expected<app::StateRef> required_state(std::string_view key,
                                                       const std::filesystem::path& project) const;
  /// The required string `key` as the value `parse(name)` gives (a std::optional); a name it
  /// does not know fails, listing `names`.
  template <class Parse>
  [[nodiscard]] auto required_name(std::string_view key, Parse parse, std::string_view names) const
      -> Expected<typename decltype(parse(std::string_view()))::value_type> {
    auto name = required_string(key, names);
    if (!name) return name.error();
    if (auto value = parse(*name)) return *value;
    return error(key, "unknown " + std::string(key) + " '" + *name + "'", std::string(names));
  }

  /// The object itself (a field the route passes on whole).
  [[nodiscard]] const nlohmann::json& object() const { return *object_; }

 private:
  const nlohmann::json* object_;
  std::string pointer_;
};

/// The first error of `reads` (all of them run, in order), or ok.
[[nodiscard]] Expected<void> first_error(std::initializer_list<Expected<void>> reads);

/// The request's JSON body (parse_body), or {} when it has none (controls without parameters).
[[nodiscard]] Expected<nlohmann::json> body_or_empty(const Request& request);

/// The state a route's {series} and {index} name, in `project`.
[[nodiscard]] Expected<app::StateRef> state_from_path(const RouteArgs& args,
                                                      const std::filesystem::path& project);

/// Query parameter `key` as an integer in [min, max]; `fallback` when absent.
[[nodiscard]] Expected<std::int64_t> query_integer(const Request& request, std::string_view key,
                                                   std::int64_t fallback, std::int64_t min,
                                                   std::int64_t max);

/// What a route on one state gets: the state of its path, the JSON body (an empty object for a
/// route without one), the request (for its query) and the path's `{name}` segments.
struct StateRequest {
  app::StateRef state;
  nlohmann::json body;
  const Request& request;
  const RouteArgs& args;

  /// The body's fields.
  [[nodiscard]] BodyFields fields() const { return BodyFields(body); }
};
using StateCall = std::function<Response(const StateRequest& on)>;
/// Whether a state route reads a JSON body.
enum class Body { kNone, kJson };
/// A route under /api/v1/states/{series}/{index} in `project`: decodes the state (and the body)
/// and answers their errors, else calls `call`.
[[nodiscard]] Route state_route(std::filesystem::path project, Body body, StateCall call);

/// `result`'s JSON (app::to_json, or the value type's own to_json) with `status`, or the error.
template <class T>
[[nodiscard]] Response answer(const Expected<T>& result, int status = 200) {
  if (!result) return error_response(result.error());
  using app::to_json;
  return json_response(to_json(*result), status);
}

/// `decoded`'s error, or answer(call(*decoded)): a route that decodes a request, then calls one
/// app function with it.
template <class T, class Call>
[[nodiscard]] Response answer_decoded(const Expected<T>& decoded, Call&& call) {
  if (!decoded) return error_response(decoded.error());
  return answer(call(*decoded));
}

}  // namespace boodle::server
