#pragma once
/// Reading a JSON object of a Boodle file (scene, experiment, ...) with errors that name the
/// file and the JSON pointer ("scene.json#/cell_types/0/stiffness"), the JSON type found and the
/// form expected, and unknown keys refused. One reader per object; the first error wins.

#include <array>
#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>
#include <string_view>

#include "boodle/core/error.hpp"

namespace boodle {

namespace json_detail {
/// A key as a JSON pointer token (RFC 6901: "~" -> "~0", "/" -> "~1").
inline std::string escape_pointer(const std::string& key) {
  std::string out;
  for (char ch : key) {
    if (ch == '~')
      out += "~0";
    else if (ch == '/')
      out += "~1";
    else
      out += ch;
  }
  return out;
}
/// A double as a float without undefined behaviour: beyond float's range, +-infinity.
inline float to_float(double x) {
  constexpr double kMax = std::numeric_limits<float>::max();
  if (std::abs(x) > kMax)
    return x > 0 ? std::numeric_limits<float>::infinity() : -std::numeric_limits<float>::infinity();
  return static_cast<float>(x);
}
}  // namespace json_detail

/// Parses JSON text; errors (kFormat) at `where` (+ ":byte N" for syntax errors), expecting
/// `expected` ("a JSON scene document").
[[nodiscard]] inline Expected<nlohmann::json> parse_json(std::string_view text,
                                                         std::string_view where,
                                                         std::string_view expected) {
  try {
    return nlohmann::json::parse(text.begin(), text.end());
  } catch (const nlohmann::json::parse_error& e) {
    return make_error(ErrorCode::kFormat, std::string(where) + ":byte " + std::to_string(e.byte),
                      "invalid JSON: " + std::string(e.what()), std::string(expected));
  } catch (const nlohmann::json::exception& e) {
    // e.g. out_of_range 406: a number literal beyond double ("1e999").
    return make_error(ErrorCode::kFormat, std::string(where),
                      "invalid JSON: " + std::string(e.what()), std::string(expected));
  }
}

/// Reads one JSON object, remembering the first error and the keys it consumed. Each reader
/// writes its target only when the key is there with the right type, so the spec's defaults
/// are the scene's defaults.
class JsonReader {
 public:
  using json = nlohmann::json;
  JsonReader(const json& j, std::string pointer, std::string_view where, std::optional<Error>& error)
      : j_(j), ptr_(std::move(pointer)), where_(where), error_(error) {
    if (!j_.is_object()) fail(ptr_, "not an object", "a JSON object");
  }
  /// A reader of member `key` (an object) of this one.
  JsonReader child(const json& j, const std::string& pointer) const {
    return JsonReader(j, pointer, where_, error_);
  }

  [[nodiscard]] std::string at(const std::string& key) const {
    return ptr_ + "/" + json_detail::escape_pointer(key);
  }

  void fail(const std::string& pointer, std::string what, std::string expected) {
    if (!error_) {
      error_ = make_error(ErrorCode::kInvalidArgument,
                          std::string(where_) + "#" + (pointer.empty() ? "/" : pointer),
                          std::move(what), std::move(expected));
    }
  }

  const json* get(const std::string& key) {
    seen_.insert(key);
    if (!j_.is_object()) return nullptr;
    auto it = j_.find(key);
    return it == j_.end() ? nullptr : &*it;
  }
  bool has(const std::string& key) const { return j_.is_object() && j_.contains(key); }

  /// The value at `key` when it is there and `ok` accepts it; else an error (`expected`), or
  /// "missing" when `required`.
  template <typename Ok>
  const json* typed(const std::string& key, bool required, const char* expected, Ok ok) {
    const json* v = get(key);
    if (!v) {
      if (required) fail(at(key), "missing", expected);
      return nullptr;
    }
    if (!ok(*v)) {
      fail(at(key), "is " + std::string(v->type_name()), expected);
      return nullptr;
    }
    return v;
  }

  void number(const std::string& key, double& out, bool required = false) {
    if (auto* v = typed(key, required, "a number", [](const json& x) { return x.is_number(); }))
      out = v->get<double>();
  }
  void number(const std::string& key, float& out) {
    double x = out;
    number(key, x);
    out = json_detail::to_float(x);
  }
  void number(const std::string& key, std::optional<double>& out) {
    if (!has(key)) return;
    double x = 0;
    number(key, x);
    out = x;
  }
  void integer(const std::string& key, std::int64_t& out) {
    if (auto* v =
            typed(key, false, "an integer", [](const json& x) { return x.is_number_integer(); }))
      out = v->get<long long>();
  }
  void boolean(const std::string& key, bool& out) {
    if (auto* v = typed(key, false, "true or false", [](const json& x) { return x.is_boolean(); }))
      out = v->get<bool>();
  }
  void string(const std::string& key, std::string& out, bool required = false) {
    if (auto* v = typed(key, required, "a string", [](const json& x) { return x.is_string(); }))
      out = v->get<std::string>();
  }
  void string(const std::string& key, std::optional<std::string>& out) {
    if (!has(key)) return;
    std::string s;
    string(key, s);
    out = s;
  }
  void vec3(const std::string& key, std::array<double, 3>& out, bool required = false) {
    auto three = [](const json& v) {
      return v.is_array() && v.size() == 3 && v[0].is_number() && v[1].is_number() &&
             v[2].is_number();
    };
    const json* v = get(key);
    if (!v) {
      if (required) fail(at(key), "missing", "an array of 3 numbers");
      return;
    }
    if (!three(*v)) return fail(at(key), "is not an array of 3 numbers", "an array of 3 numbers");
    out = {(*v)[0].get<double>(), (*v)[1].get<double>(), (*v)[2].get<double>()};
  }
  const json* array(const std::string& key, bool required = false) {
    return typed(key, required, "an array", [](const json& x) { return x.is_array(); });
  }
  /// Reads every element of array `key` (each a JSON object) with `read_one(reader)`.
  template <typename ReadOne>
  void each(const std::string& key, bool required, ReadOne read_one) {
    const json* list = array(key, required);
    if (!list) return;
    for (std::size_t i = 0; i < list->size(); ++i) {
      JsonReader r = child((*list)[i], at(key) + "/" + std::to_string(i));
      read_one(r);
    }
  }
  /// A string that must be one of `names` (`expected` lists them); its index, or nullopt.
  std::optional<std::size_t> choice(const std::string& key,
                                    std::initializer_list<const char*> names, const char* expected,
                                    bool required = false) {
    std::string s;
    const bool there = has(key);
    string(key, s, required);
    if (!there || error_) return std::nullopt;
    std::size_t k = 0;
    for (const char* n : names) {
      if (s == n) return k;
      ++k;
    }
    fail(at(key), "'" + s + "'", expected);
    return std::nullopt;
  }

  /// Call after reading every key: anything not read is an unknown key.
  void finish(const std::string& known) {
    if (!j_.is_object()) return;
    for (auto it = j_.begin(); it != j_.end(); ++it) {
      if (!seen_.count(it.key()))
        fail(at(it.key()), "unknown key '" + it.key() + "'", "one of: " + known);
    }
  }
  [[nodiscard]] bool failed() const { return error_.has_value(); }

 private:
  const json& j_;
  std::string ptr_;
  std::string_view where_;
  std::optional<Error>& error_;
  std::set<std::string> seen_;
};

}  // namespace boodle
