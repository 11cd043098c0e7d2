#include "decode.hpp"

#include <charconv>
#include <cmath>
#include <limits>

namespace boodle::server {

using nlohmann::json;

namespace {

constexpr const char* kVec3 = "[x, y, z] (LPS)";

bool finite_number(const json& v) { return v.is_number() && std::isfinite(v.get<double>()); }

std::string list_of(std::initializer_list<std::string_view> names) {
  std::string list;
  for (auto n : names) list += (list.empty() ? "" : ", ") + std::string(n);
  return list;
}

// The whole of `text` as a T, or nullopt (a sign, a fraction or trailing text).
template <class T>
std::optional<T> whole_number(std::string_view text) {
  T value{};
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || end != text.data() + text.size()) return std::nullopt;
  return value;
}

Error bad_item(const std::string& at, std::string what, std::string expected) {
  return make_error(ErrorCode::kInvalidArgument, at, std::move(what), std::move(expected));
}

// [x, y, z] of finite numbers at pointer `at`.
Expected<Eigen::Vector3d> vec3_at(const json& v, const std::string& at) {
  if (!v.is_array() || v.size() != 3 || !finite_number(v[0]) || !finite_number(v[1]) ||
      !finite_number(v[2]))
    return bad_item(at, "not three finite numbers", kVec3);
  return Eigen::Vector3d(v[0].get<double>(), v[1].get<double>(), v[2].get<double>());
}

}  // namespace

BodyFields::BodyFields(const json& object, std::string pointer)
    : object_(&object), pointer_(std::move(pointer)) {}

std::string BodyFields::where(std::string_view key) const {
  return pointer_ + "/" + std::string(key);
}

Error BodyFields::error(std::string_view key, std::string what, std::string expected) const {
  return make_error(ErrorCode::kInvalidArgument, where(key), std::move(what), std::move(expected));
}

const json* BodyFields::find(std::string_view key) const {
  auto it = object_->find(key);
  return it == object_->end() || it->is_null() ? nullptr : &*it;
}

bool BodyFields::has(std::string_view key) const { return object_->contains(key); }

Expected<void> BodyFields::only(std::initializer_list<std::string_view> known) const {
  for (const auto& [key, value] : object_->items()) {
    bool found = false;
    for (auto k : known) found = found || key == k;
    if (!found) return error(key, "unknown field '" + key + "'", "one of: " + list_of(known));
  }
  return ok();
}

Expected<void> BodyFields::require(std::string_view key, std::string_view expected) const {
  if (find(key) != nullptr) return ok();
  return error(key, "missing", std::string(expected));
}

Expected<void> BodyFields::read_string(std::string_view key, std::string& out, Text text) const {
  const json* v = find(key);
  if (v == nullptr) return ok();
  const char* expected = text == Text::kAny ? "a string" : "a non-empty string";
  if (!v->is_string()) return error(key, std::string("a ") + v->type_name(), expected);
  if (text == Text::kNonEmpty && v->get_ref<const std::string&>().empty())
    return error(key, "an empty string", expected);
  out = v->get<std::string>();
  return ok();
}

Expected<void> BodyFields::read_bool(std::string_view key, bool& out) const {
  const json* v = find(key);
  if (v == nullptr) return ok();
  if (!v->is_boolean()) return error(key, std::string("a ") + v->type_name(), "true or false");
  out = v->get<bool>();
  return ok();
}

Expected<void> BodyFields::read_number(std::string_view key, double min, double max,
                                       std::optional<double>& out) const {
  const json* v = find(key);
  if (v == nullptr) return ok();
  const std::string range = "a number in [" + json(min).dump() + ", " + json(max).dump() + "]";
  if (!finite_number(*v)) return error(key, "not a finite number", range);
  const double x = v->get<double>();
  if (x < min || x > max) return error(key, json(x).dump() + " is out of range", range);
  out = x;
  return ok();
}

Expected<void> BodyFields::read_integer(std::string_view key, std::int64_t min, std::int64_t max,
                                        std::optional<std::int64_t>& out) const {
  const json* v = find(key);
  if (v == nullptr) return ok();
  const std::string range =
      "an integer in [" + std::to_string(min) + ", " + std::to_string(max) + "]";
  if (!v->is_number_integer()) return error(key, "not an integer", range);
  const bool too_big = v->is_number_unsigned() &&
                       v->get<std::uint64_t>() >
                           static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max());
  const std::int64_t x = too_big ? 0 : v->get<std::int64_t>();
  if (too_big || x < min || x > max) return error(key, v->dump() + " is out of range", range);
  out = x;
  return ok();
}

Expected<void> BodyFields::read_vec3(std::string_view key,
                                     std::optional<Eigen::Vector3d>& out) const {
  const json* v = find(key);
  if (v == nullptr) return ok();
  auto p = vec3_at(*v, where(key));
  if (!p) return p.error();
  out = *p;
  return ok();
}

namespace {

// The array `key` of `fields`, each element read with `item(element, its pointer)` → Expected<T>.
template <class T, class ReadItem>
Expected<void> read_list(const BodyFields& fields, std::string_view key, std::string_view expected,
                         ReadItem item, std::vector<T>& out) {
  const json* v = fields.find(key);
  if (v == nullptr) return ok();
  if (!v->is_array()) return fields.error(key, "not an array", std::string(expected));
  std::vector<T> items;
  for (std::size_t i = 0; i < v->size(); ++i) {
    auto x = item((*v)[i], fields.where(key) + "/" + std::to_string(i));
    if (!x) return x.error();
    items.push_back(std::move(*x));
  }
  out = std::move(items);
  return ok();
}

}  // namespace

Expected<void> BodyFields::read_vec3_list(std::string_view key,
                                          std::vector<Eigen::Vector3d>& out) const {
  return read_list(*this, key, "[[x, y, z], ...] (LPS)", vec3_at, out);
}

Expected<void> BodyFields::read_name_list(std::string_view key,
                                          std::vector<std::string>& out) const {
  constexpr const char* kExpected = "an array of labels (strings) or ids (integers)";
  auto name = [](const json& item, const std::string& at) -> Expected<std::string> {
    if (item.is_string()) return item.get<std::string>();
    if (item.is_number_unsigned()) return std::to_string(item.get<std::uint64_t>());
    return bad_item(at, "not a label or id", kExpected);
  };
  return read_list(*this, key, kExpected, name, out);
}

Expected<void> BodyFields::read_id_list(std::string_view key,
                                        std::vector<std::int64_t>& out) const {
  auto id = [](const json& item, const std::string& at) -> Expected<std::int64_t> {
    if (!item.is_number_integer()) return bad_item(at, "not an integer", "an id");
    return item.get<std::int64_t>();
  };
  return read_list(*this, key, "an array of ids (integers)", id, out);
}

Expected<void> BodyFields::read_number_list(std::string_view key,
                                            std::vector<double>& out) const {
  auto number = [](const json& item, const std::string& at) -> Expected<double> {
    if (!item.is_number() || !std::isfinite(item.get<double>()))
      return bad_item(at, item.is_number() ? "not finite" : "not a number", "a number");
    return item.get<double>();
  };
  return read_list(*this, key, "an array of numbers", number, out);
}

Expected<void> BodyFields::read_object(std::string_view key, std::string_view expected,
                                       std::optional<BodyFields>& out) const {
  const json* v = find(key);
  if (v == nullptr) return ok();
  if (!v->is_object()) return error(key, std::string("a ") + v->type_name(), std::string(expected));
  out = BodyFields(*v, where(key));
  return ok();
}

Expected<void> BodyFields::read_objects(std::string_view key, std::string_view expected,
                                        std::vector<BodyFields>& out) const {
  auto object = [&](const json& item, const std::string& at) -> Expected<BodyFields> {
    if (!item.is_object())
      return bad_item(at, std::string("a ") + item.type_name(), std::string(expected));
    return BodyFields(item, at);
  };
  return read_list(*this, key, "an array of " + std::string(expected), object, out);
}

Expected<std::string> BodyFields::required_string(std::string_view key,
                                                  std::string_view expected) const {
  std::string out;
  if (auto r = first_error({require(key, expected), read_string(key, out, Text::kNonEmpty)}); !r)
    return r.error();
  return out;
}

Expected<BodyFields> BodyFields::required_object(std::string_view key,
                                                 std::string_view expected) const {
  std::optional<BodyFields> out;
  if (auto r = first_error({require(key, expected), read_object(key, expected, out)}); !r)
    return r.error();
  return *out;
}

Expected<app::StateRef> BodyFields::required_state(std::string_view key,
                                                   const std::filesystem::path& project) const {
  auto state = required_object(key, "a state {\"series\": name, \"index\": n}");
  if (!state) return state.error();
  constexpr const char* kIndex = "the state's index in its series: 0, 1, ...";
  std::optional<std::int64_t> index;
  if (auto r =
          first_error({state->only({"series", "index"}), state->require("index", kIndex),
                       state->read_integer("index", 0, std::numeric_limits<int>::max(), index)});
      !r)
    return r.error();
  auto series = state->required_string("series", "the series' name");
  if (!series) return series.error();
  return app::StateRef{project, std::move(*series), static_cast<int>(*index)};
}

Expected<void> first_error(std::initializer_list<Expected<void>> reads) {
  for (const auto& r : reads)
    if (!r) return r;
  return ok();
}

Expected<json> body_or_empty(const Request& request) {
  if (request.body.find_first_not_of(" \t\r\n") == std::string::npos) return json::object();
  return parse_body(request);
}

Expected<app::StateRef> state_from_path(const RouteArgs& args,
                                        const std::filesystem::path& project) {
  const std::string& text = args.at("index");
  const auto index = whole_number<int>(text);
  if (!index || *index < 0)
    return make_error(ErrorCode::kInvalidArgument, "path {index}",
                      "'" + text + "' is not a state index",
                      "the state's index in its series: 0, 1, ...");
  return app::StateRef{project, args.at("series"), *index};
}

Expected<std::int64_t> query_integer(const Request& request, std::string_view key,
                                     std::int64_t fallback, std::int64_t min, std::int64_t max) {
  const auto text = request.param(key);
  if (!text) return fallback;
  const auto value = whole_number<std::int64_t>(*text);
  if (!value || *value < min || *value > max)
    return make_error(ErrorCode::kInvalidArgument, "query ?" + std::string(key),
                      "'" + std::string(*text) + "'",
                      "an integer in [" + std::to_string(min) + ", " + std::to_string(max) + "]");
  return *value;
}

Route state_route(std::filesystem::path project, Body body, StateCall call) {
  return [project = std::move(project), body, call = std::move(call)](
             const Request& request, const RouteArgs& args) -> Response {
    auto state = state_from_path(args, project);
    if (!state) return error_response(state.error());
    if (body == Body::kNone) return call({std::move(*state), json::object(), request, args});
    auto parsed = parse_body(request);
    if (!parsed) return error_response(parsed.error());
    return call({std::move(*state), std::move(*parsed), request, args});
  };
}

}  // namespace boodle::server
