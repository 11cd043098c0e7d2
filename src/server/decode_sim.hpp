#pragma once
/// Request-body decoding for the simulation, run and session routes: typed optional fields whose
/// errors name the field as a JSON pointer ("request body#/state/index") with the expected form,
/// and unknown keys refused (listing the known ones). Header-only and local to those routes.

#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>

#include "boodle/app/state.hpp"
#include "boodle/core/error.hpp"
#include "boodle/server/http.hpp"

namespace boodle::server::sim_decode {

using nlohmann::json;

/// The request's JSON body, or {} when it has none (controls without parameters).
inline Expected<json> body_or_empty(const Request& request) {
  if (request.body.find_first_not_of(" \t\r\n") == std::string::npos) return json::object();
  return parse_body(request);
}

/// "request body#<pointer>".
inline std::string at(std::string_view pointer) { return "request body#" + std::string(pointer); }

inline Error field_error(std::string_view pointer, std::string what, std::string expected) {
  return make_error(ErrorCode::kInvalidArgument, at(pointer), std::move(what), std::move(expected));
}

/// Refuses keys of `object` (at `pointer`) that are not in `known`.
inline Expected<void> only_keys(const json& object, std::string_view pointer,
                                std::initializer_list<std::string_view> known) {
  for (const auto& [key, value] : object.items()) {
    bool found = false;
    for (std::string_view k : known) found = found || k == key;
    if (found) continue;
    std::string list;
    for (std::string_view k : known) list += (list.empty() ? "" : ", ") + std::string(k);
    return field_error(std::string(pointer) + "/" + key, "unknown key", "one of: " + list);
  }
  return ok();
}

/// The value at `key` when present and not null.
inline const json* find(const json& object, std::string_view key) {
  auto it = object.find(key);
  return it == object.end() || it->is_null() ? nullptr : &*it;
}

inline Expected<std::optional<bool>> opt_bool(const json& object, std::string_view pointer,
                                              std::string_view key) {
  const json* v = find(object, key);
  if (v == nullptr) return std::optional<bool>{};
  if (!v->is_boolean())
    return field_error(std::string(pointer) + "/" + std::string(key), v->dump(), "true or false");
  return std::optional<bool>(v->get<bool>());
}

/// A whole number in [lo, hi].
inline Expected<std::optional<std::int64_t>> opt_int(
    const json& object, std::string_view pointer, std::string_view key, std::int64_t lo = 0,
    std::int64_t hi = std::numeric_limits<std::int64_t>::max()) {
  const json* v = find(object, key);
  if (v == nullptr) return std::optional<std::int64_t>{};
  const std::string expected =
      "a whole number " + std::to_string(lo) +
      (hi == std::numeric_limits<std::int64_t>::max() ? " or more" : ".." + std::to_string(hi));
  if (!v->is_number_integer() && !(v->is_number_unsigned()))
    return field_error(std::string(pointer) + "/" + std::string(key), v->dump(), expected);
  const auto n = v->is_number_unsigned() && v->get<std::uint64_t>() > static_cast<std::uint64_t>(hi)
                     ? hi + 1
                     : v->get<std::int64_t>();
  if (n < lo || n > hi)
    return field_error(std::string(pointer) + "/" + std::string(key), v->dump(), expected);
  return std::optional<std::int64_t>(n);
}

/// A finite number.
inline Expected<std::optional<double>> opt_number(const json& object, std::string_view pointer,
                                                  std::string_view key) {
  const json* v = find(object, key);
  if (v == nullptr) return std::optional<double>{};
  if (!v->is_number() || !std::isfinite(v->get<double>()))
    return field_error(std::string(pointer) + "/" + std::string(key), v->dump(), "a number");
  return std::optional<double>(v->get<double>());
}

inline Expected<std::optional<std::string>> opt_string(const json& object, std::string_view pointer,
                                                       std::string_view key) {
  const json* v = find(object, key);
  if (v == nullptr) return std::optional<std::string>{};
  if (!v->is_string() || v->get<std::string>().empty())
    return field_error(std::string(pointer) + "/" + std::string(key), v->dump(),
                       "a non-empty string");
  return std::optional<std::string>(v->get<std::string>());
}

/// A required non-empty string.
inline Expected<std::string> req_string(const json& object, std::string_view pointer,
                                        std::string_view key) {
  auto v = opt_string(object, pointer, key);
  if (!v) return v.error();
  if (!*v)
    return field_error(std::string(pointer) + "/" + std::string(key), "missing",
                       "a non-empty string");
  return **v;
}

/// `object[key]` = {"series", "index"}: a state of `project`.
inline Expected<app::StateRef> req_state(const json& object, std::string_view pointer,
                                         std::string_view key,
                                         const std::filesystem::path& project) {
  const std::string here = std::string(pointer) + "/" + std::string(key);
  const json* v = find(object, key);
  if (v == nullptr || !v->is_object())
    return field_error(here, v == nullptr ? "missing" : v->dump(),
                       "a state {\"series\": name, \"index\": n}");
  if (auto ok = only_keys(*v, here, {"series", "index"}); !ok) return ok.error();
  auto series = req_string(*v, here, "series");
  if (!series) return series.error();
  auto index = opt_int(*v, here, "index", 0, std::numeric_limits<int>::max());
  if (!index) return index.error();
  if (!*index) return field_error(here + "/index", "missing", "a whole number 0 or more");
  return app::StateRef{project, *series, static_cast<int>(**index)};
}

}  // namespace boodle::server::sim_decode
