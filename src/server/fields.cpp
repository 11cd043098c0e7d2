#include "fields.hpp"

#include <charconv>
#include <cmath>
#include <limits>

namespace boodle::server {

using nlohmann::json;

namespace {

std::string range_text(double min, double max) {
  auto text = [](double v) {
    json j = v;
    return j.dump();
  };
  return text(min) + " to " + text(max);
}

/// `value` as an integer when it is one (a JSON integer, or a float with no fraction).
std::optional<std::int64_t> as_integer(const json& value) {
  if (value.is_number_unsigned()) {
    const auto u = value.get<std::uint64_t>();
    if (u > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()))
      return std::nullopt;
    return static_cast<std::int64_t>(u);
  }
  if (value.is_number_integer()) return value.get<std::int64_t>();
  if (value.is_number_float()) {
    const double d = value.get<double>();
    if (std::isfinite(d) && d == std::floor(d) && std::abs(d) < 9.0e15)
      return static_cast<std::int64_t>(d);
  }
  return std::nullopt;
}

}  // namespace

BodyFields::BodyFields(const json& object, std::string pointer)
    : object_(&object), pointer_(std::move(pointer)) {}

std::string BodyFields::where(std::string_view key) const {
  return pointer_ + "/" + std::string(key);
}

Expected<void> BodyFields::only(std::initializer_list<std::string_view> known) const {
  std::string names;
  for (auto k : known) names += (names.empty() ? "" : ", ") + std::string(k);
  for (const auto& [key, value] : object_->items()) {
    bool found = false;
    for (auto k : known) found = found || key == k;
    if (!found) return make_error(ErrorCode::kInvalidArgument, where(key), "unknown field", names);
  }
  return ok();
}

const json* BodyFields::find(std::string_view key) const {
  auto it = object_->find(key);
  return it == object_->end() ? nullptr : &*it;
}

bool BodyFields::has(std::string_view key) const { return find(key) != nullptr; }

Error BodyFields::missing(std::string_view key, std::string_view expected) const {
  return make_error(ErrorCode::kInvalidArgument, where(key), "missing", std::string(expected));
}

Error BodyFields::wrong(std::string_view key, std::string_view expected) const {
  const json* v = find(key);
  const std::string got =
      v == nullptr ? "missing" : v->dump(-1, ' ', false, json::error_handler_t::replace);
  return make_error(ErrorCode::kInvalidArgument, where(key), got, std::string(expected));
}

Expected<std::optional<std::string>> BodyFields::optional_string(std::string_view key) const {
  const json* v = find(key);
  if (v == nullptr) return std::optional<std::string>();
  if (!v->is_string()) return wrong(key, "a string");
  return std::optional<std::string>(v->get<std::string>());
}

Expected<std::string> BodyFields::string(std::string_view key) const {
  auto s = optional_string(key);
  if (!s) return s.error();
  if (!*s) return missing(key, "a non-empty string");
  if ((*s)->empty()) return wrong(key, "a non-empty string");
  return std::move(**s);
}

Expected<std::optional<double>> BodyFields::optional_number(std::string_view key, double min,
                                                            double max) const {
  const json* v = find(key);
  if (v == nullptr) return std::optional<double>();
  const std::string expected = "a number from " + range_text(min, max);
  if (!v->is_number()) return wrong(key, expected);
  const double d = v->get<double>();
  if (!std::isfinite(d) || d < min || d > max) return wrong(key, expected);
  return std::optional<double>(d);
}

Expected<double> BodyFields::number(std::string_view key, double min, double max) const {
  auto d = optional_number(key, min, max);
  if (!d) return d.error();
  if (!*d) return missing(key, "a number from " + range_text(min, max));
  return **d;
}

Expected<std::optional<std::int64_t>> BodyFields::optional_integer(std::string_view key,
                                                                   std::int64_t min,
                                                                   std::int64_t max) const {
  const json* v = find(key);
  if (v == nullptr) return std::optional<std::int64_t>();
  const std::string expected =
      "an integer from " + std::to_string(min) + " to " + std::to_string(max);
  const auto i = as_integer(*v);
  if (!i || *i < min || *i > max) return wrong(key, expected);
  return std::optional<std::int64_t>(*i);
}

Expected<std::int64_t> BodyFields::integer(std::string_view key, std::int64_t min,
                                           std::int64_t max) const {
  auto i = optional_integer(key, min, max);
  if (!i) return i.error();
  if (!*i)
    return missing(key, "an integer from " + std::to_string(min) + " to " + std::to_string(max));
  return **i;
}

Expected<std::optional<bool>> BodyFields::optional_bool(std::string_view key) const {
  const json* v = find(key);
  if (v == nullptr) return std::optional<bool>();
  if (!v->is_boolean()) return wrong(key, "true or false");
  return std::optional<bool>(v->get<bool>());
}

Expected<std::optional<Eigen::Vector3d>> BodyFields::optional_vec3(std::string_view key) const {
  const json* v = find(key);
  if (v == nullptr) return std::optional<Eigen::Vector3d>();
  constexpr const char* kExpected = "[x, y, z]: three finite numbers";
  if (!v->is_array() || v->size() != 3) return wrong(key, kExpected);
  Eigen::Vector3d out;
  for (int a = 0; a < 3; ++a) {
    const auto& c = (*v)[static_cast<std::size_t>(a)];
    if (!c.is_number() || !std::isfinite(c.get<double>())) return wrong(key, kExpected);
    out[a] = c.get<double>();
  }
  return std::optional<Eigen::Vector3d>(out);
}

Expected<Eigen::Vector3d> BodyFields::vec3(std::string_view key) const {
  auto v = optional_vec3(key);
  if (!v) return v.error();
  if (!*v) return missing(key, "[x, y, z]: three finite numbers");
  return **v;
}

Expected<BodyFields> BodyFields::object(std::string_view key) const {
  const json* v = find(key);
  if (v == nullptr) return missing(key, "a JSON object");
  if (!v->is_object()) return wrong(key, "a JSON object");
  return BodyFields(*v, where(key));
}

Expected<app::StateRef> BodyFields::state(std::string_view key,
                                          const std::filesystem::path& project) const {
  auto fields = object(key);
  if (!fields) return fields.error();
  if (auto r = fields->only({"series", "index"}); !r) return r.error();
  auto series = fields->string("series");
  if (!series) return series.error();
  auto index = fields->integer("index", 0, std::numeric_limits<int>::max());
  if (!index) return index.error();
  return app::StateRef{project, std::move(*series), static_cast<int>(*index)};
}

Expected<app::StateRef> state_from_path(const RouteArgs& args,
                                        const std::filesystem::path& project) {
  const std::string& text = args.at("index");
  int index = -1;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), index);
  if (ec != std::errc() || end != text.data() + text.size() || index < 0)
    return make_error(ErrorCode::kInvalidArgument, "path {index}", "'" + text + "'",
                      "the state's index in its series: 0, 1, ...");
  return app::StateRef{project, args.at("series"), index};
}

Expected<std::int64_t> query_integer(const Request& request, std::string_view key,
                                     std::int64_t fallback, std::int64_t min, std::int64_t max) {
  const auto text = request.param(key);
  if (!text) return fallback;
  std::int64_t value = 0;
  const auto [end, ec] = std::from_chars(text->data(), text->data() + text->size(), value);
  if (ec != std::errc() || end != text->data() + text->size() || value < min || value > max)
    return make_error(ErrorCode::kInvalidArgument, "query ?" + std::string(key),
                      "'" + std::string(*text) + "'",
                      "an integer from " + std::to_string(min) + " to " + std::to_string(max));
  return value;
}

}  // namespace boodle::server
