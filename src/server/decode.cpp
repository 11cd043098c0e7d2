#include "decode.hpp"

#include <charconv>
#include <cmath>
#include <limits>

namespace boodle::server {
namespace {

using nlohmann::json;

Error bad_field(std::string_view field, std::string what, std::string expected) {
  return make_error(ErrorCode::kInvalidArgument, body_field(field), std::move(what),
                    std::move(expected));
}

// The field's value, or nullptr when it is absent or null (both mean "not given").
const json* given(const json& body, std::string_view field) {
  auto it = body.find(field);
  return it == body.end() || it->is_null() ? nullptr : &*it;
}

bool finite_number(const json& v) { return v.is_number() && std::isfinite(v.get<double>()); }

Expected<Eigen::Vector3d> vec3_of(const json& v, std::string_view field) {
  if (!v.is_array() || v.size() != 3 || !finite_number(v[0]) || !finite_number(v[1]) ||
      !finite_number(v[2]))
    return bad_field(field, "not three finite numbers", "[x, y, z] (LPS)");
  return Eigen::Vector3d(v[0].get<double>(), v[1].get<double>(), v[2].get<double>());
}

}  // namespace

std::string body_field(std::string_view field) { return "request body#/" + std::string(field); }

Expected<app::StateRef> state_of(const std::filesystem::path& project, const RouteArgs& args) {
  const std::string& series = args.at("series");
  const std::string& text = args.at("index");
  int index = -1;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), index);
  if (error != std::errc() || end != text.data() + text.size() || index < 0)
    return make_error(ErrorCode::kInvalidArgument, "/api/v1/states/" + series + "/" + text,
                      "'" + text + "' is not a state index", "0, 1, 2, ... (the state's order)");
  return app::StateRef{project, series, index};
}

Route state_route(std::filesystem::path project, Body body, StateCall call) {
  return [project = std::move(project), body, call = std::move(call)](
             const Request& request, const RouteArgs& args) -> Response {
    auto state = state_of(project, args);
    if (!state) return error_response(state.error());
    if (body == Body::kNone) return call({std::move(*state), json::object(), request, args});
    auto parsed = parse_body(request);
    if (!parsed) return error_response(parsed.error());
    return call({std::move(*state), std::move(*parsed), request, args});
  };
}

Expected<void> only_fields(const json& body, std::initializer_list<std::string_view> allowed) {
  for (const auto& [key, value] : body.items()) {
    bool known = false;
    for (auto a : allowed) known = known || key == a;
    if (known) continue;
    std::string list;
    for (auto a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
    return bad_field(key, "unknown field '" + key + "'", "one of: " + list);
  }
  return ok();
}

Expected<void> require(const json& body, std::string_view field, std::string_view expected) {
  if (given(body, field) != nullptr) return ok();
  return bad_field(field, "missing", std::string(expected));
}

Expected<std::string> required_string(const json& body, std::string_view field,
                                      std::string_view expected) {
  if (auto r = require(body, field, expected); !r) return r.error();
  std::string out;
  if (auto r = read_string(body, field, out); !r) return r.error();
  return out;
}

Expected<void> read_string(const json& body, std::string_view field, std::string& out) {
  const json* v = given(body, field);
  if (v == nullptr) return ok();
  if (!v->is_string()) return bad_field(field, std::string("a ") + v->type_name(), "a string");
  out = v->get<std::string>();
  return ok();
}

Expected<void> read_bool(const json& body, std::string_view field, bool& out) {
  const json* v = given(body, field);
  if (v == nullptr) return ok();
  if (!v->is_boolean())
    return bad_field(field, std::string("a ") + v->type_name(), "true or false");
  out = v->get<bool>();
  return ok();
}

Expected<void> read_number(const json& body, std::string_view field, double min, double max,
                           std::optional<double>& out) {
  const json* v = given(body, field);
  if (v == nullptr) return ok();
  const std::string range = "a number in [" + json(min).dump() + ", " + json(max).dump() + "]";
  if (!finite_number(*v)) return bad_field(field, "not a finite number", range);
  const double x = v->get<double>();
  if (x < min || x > max) return bad_field(field, json(x).dump() + " is out of range", range);
  out = x;
  return ok();
}

Expected<void> read_integer(const json& body, std::string_view field, std::int64_t min,
                            std::int64_t max, std::optional<std::int64_t>& out) {
  const json* v = given(body, field);
  if (v == nullptr) return ok();
  const std::string range =
      "an integer in [" + std::to_string(min) + ", " + std::to_string(max) + "]";
  if (!v->is_number_integer()) return bad_field(field, "not an integer", range);
  const bool too_big = v->is_number_unsigned() &&
                       v->get<std::uint64_t>() >
                           static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max());
  const std::int64_t x = too_big ? 0 : v->get<std::int64_t>();
  if (too_big || x < min || x > max) return bad_field(field, v->dump() + " is out of range", range);
  out = x;
  return ok();
}

Expected<void> read_vec3(const json& body, std::string_view field,
                         std::optional<Eigen::Vector3d>& out) {
  const json* v = given(body, field);
  if (v == nullptr) return ok();
  auto p = vec3_of(*v, field);
  if (!p) return p.error();
  out = *p;
  return ok();
}

namespace {
// The array `field`, each element read with `item(element, its pointer)` → Expected<T>.
template <class T, class ReadItem>
Expected<void> read_list(const json& body, std::string_view field, const char* expected,
                         ReadItem item, std::vector<T>& out) {
  const json* v = given(body, field);
  if (v == nullptr) return ok();
  if (!v->is_array()) return bad_field(field, "not an array", expected);
  std::vector<T> items;
  for (std::size_t i = 0; i < v->size(); ++i) {
    auto x = item((*v)[i], std::string(field) + "/" + std::to_string(i));
    if (!x) return x.error();
    items.push_back(std::move(*x));
  }
  out = std::move(items);
  return ok();
}
}  // namespace

Expected<void> read_vec3_list(const json& body, std::string_view field,
                              std::vector<Eigen::Vector3d>& out) {
  return read_list(body, field, "[[x, y, z], ...] (LPS)", vec3_of, out);
}

Expected<void> read_name_list(const json& body, std::string_view field,
                              std::vector<std::string>& out) {
  constexpr const char* kExpected = "an array of labels (strings) or ids (integers)";
  auto name = [&](const json& item, const std::string& at) -> Expected<std::string> {
    if (item.is_string()) return item.get<std::string>();
    if (item.is_number_unsigned()) return std::to_string(item.get<std::uint64_t>());
    return bad_field(at, "not a label or id", kExpected);
  };
  return read_list(body, field, kExpected, name, out);
}

Expected<void> read_id_list(const json& body, std::string_view field,
                            std::vector<std::int64_t>& out) {
  auto id = [](const json& item, const std::string& at) -> Expected<std::int64_t> {
    if (!item.is_number_integer()) return bad_field(at, "not an integer", "an id");
    return item.get<std::int64_t>();
  };
  return read_list(body, field, "an array of ids (integers)", id, out);
}

Expected<void> first_error(std::initializer_list<Expected<void>> reads) {
  for (const auto& r : reads)
    if (!r) return r;
  return ok();
}

}  // namespace boodle::server
