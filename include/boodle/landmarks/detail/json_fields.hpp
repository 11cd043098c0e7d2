#pragma once
/// Strict readers for Boodle's own JSON documents (landmark sets, edits, selection specs,
/// population rules): every error names the source and the JSON pointer, and unknown keys are
/// errors. Internal to the landmarks and population modules.

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "boodle/core/error.hpp"

namespace boodle::landmarks::detail {

/// "source#/a/b" for an error at a JSON pointer.
inline std::string at(std::string_view where, const std::string& pointer) {
  return std::string(where) + "#" + pointer;
}

inline Error json_error(std::string_view where, const std::string& pointer, std::string what,
                        std::string expected = {}) {
  return make_error(ErrorCode::kFormat, at(where, pointer), std::move(what), std::move(expected));
}

/// Fails on a key of `j` not in `allowed` (and when `j` is not an object).
inline Expected<void> only_keys(const nlohmann::json& j,
                                std::initializer_list<std::string_view> allowed,
                                std::string_view where, const std::string& pointer) {
  if (!j.is_object()) return json_error(where, pointer, "not an object", "a JSON object");
  for (const auto& [key, value] : j.items()) {
    bool known = false;
    for (auto a : allowed) known = known || key == a;
    if (!known) {
      std::string list;
      for (auto a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
      return json_error(where, pointer + "/" + key, "unknown key '" + key + "'", "one of: " + list);
    }
  }
  return ok();
}

inline Expected<double> number(const nlohmann::json& j, std::string_view where,
                               const std::string& pointer) {
  if (!j.is_number()) return json_error(where, pointer, "not a number", "a number");
  const double v = j.get<double>();
  if (!std::isfinite(v)) return json_error(where, pointer, "not finite", "a finite number");
  return v;
}

inline Expected<std::uint64_t> unsigned_integer(const nlohmann::json& j, std::string_view where,
                                                const std::string& pointer) {
  if (!j.is_number_unsigned() && !(j.is_number_integer() && j.get<std::int64_t>() >= 0))
    return json_error(where, pointer, "not a non-negative integer", "an integer >= 0");
  return j.get<std::uint64_t>();
}

inline Expected<std::string> string(const nlohmann::json& j, std::string_view where,
                                    const std::string& pointer) {
  if (!j.is_string()) return json_error(where, pointer, "not a string", "a string");
  return j.get<std::string>();
}

inline Expected<bool> boolean(const nlohmann::json& j, std::string_view where,
                              const std::string& pointer) {
  if (!j.is_boolean()) return json_error(where, pointer, "not a boolean", "true or false");
  return j.get<bool>();
}

inline Expected<Eigen::Vector3d> vec3(const nlohmann::json& j, std::string_view where,
                                      const std::string& pointer) {
  if (!j.is_array() || j.size() != 3)
    return json_error(where, pointer, "not a 3-vector", "[x, y, z] of numbers");
  Eigen::Vector3d v;
  for (int i = 0; i < 3; ++i) {
    auto c = number(j[static_cast<std::size_t>(i)], where, pointer + "/" + std::to_string(i));
    if (!c) return c.error();
    v[i] = *c;
  }
  return v;
}

inline nlohmann::json vec3_json(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

/// The member `key` of object `j`, or nullptr when absent.
inline const nlohmann::json* member(const nlohmann::json& j, std::string_view key) {
  auto it = j.find(key);
  return it == j.end() ? nullptr : &*it;
}

inline Error missing(std::string_view where, const std::string& pointer, std::string_view key,
                     std::string expected) {
  return json_error(where, pointer + "/" + std::string(key),
                    "missing required key '" + std::string(key) + "'", std::move(expected));
}

/// The required member `key` of object `j` (at `pointer`), read with `read` (one of the readers
/// above); a missing key fails with `expected` as the form it should take.
template <class Read>
auto read_required(const nlohmann::json& j, std::string_view key, std::string_view where,
                   const std::string& pointer, Read read, std::string expected)
    -> decltype(read(j, where, pointer)) {
  const nlohmann::json* v = member(j, key);
  if (!v) return missing(where, pointer, key, std::move(expected));
  return read(*v, where, pointer + "/" + std::string(key));
}

/// Reads the member `key` of object `j` (at `pointer`) with `read` into `out`, when present;
/// `out` keeps its value when the key is absent.
template <class Read, class T>
Expected<void> read_optional(const nlohmann::json& j, std::string_view key, std::string_view where,
                             const std::string& pointer, Read read, T& out) {
  const nlohmann::json* v = member(j, key);
  if (!v) return ok();
  auto x = read(*v, where, pointer + "/" + std::string(key));
  if (!x) return x.error();
  out = static_cast<T>(std::move(*x));
  return ok();
}

/// The elements of array `list` (at `pointer`), each read with
/// `read_item(element, where, pointer + "/" + index)`; `expected` is the form named when `list`
/// is not an array.
template <class ReadItem>
auto read_array(const nlohmann::json& list, std::string_view where, const std::string& pointer,
                std::string expected, const ReadItem& read_item)
    -> Expected<std::vector<std::remove_cvref_t<decltype(*read_item(list, where, pointer))>>> {
  using Item = std::remove_cvref_t<decltype(*read_item(list, where, pointer))>;
  if (!list.is_array()) return json_error(where, pointer, "not an array", std::move(expected));
  std::vector<Item> out;
  for (std::size_t i = 0; i < list.size(); ++i) {
    auto item = read_item(list[i], where, pointer + "/" + std::to_string(i));
    if (!item) return item.error();
    out.push_back(std::move(*item));
  }
  return out;
}

/// An array of 3-vectors; `expected` is the form named when `j` is not an array.
inline Expected<std::vector<Eigen::Vector3d>> vec3_list(const nlohmann::json& j,
                                                        std::string_view where,
                                                        const std::string& pointer,
                                                        std::string expected) {
  return read_array(j, where, pointer, std::move(expected), vec3);
}

}  // namespace boodle::landmarks::detail
