// The routes' one request decoder (src/server/decode.hpp): body fields by JSON pointer, nested
// objects and arrays, the path's state and query integers.
#include <gtest/gtest.h>

#include <limits>

#include "decode.hpp"

namespace boodle::server {
namespace {

using nlohmann::json;

// The error of `result`, which must have failed.
template <class T>
Error error_of(const Expected<T>& result) {
  EXPECT_FALSE(result.has_value());
  return result ? Error{} : result.error();
}

// The value of `result`, which must have succeeded.
template <class T>
T value_of(const Expected<T>& result) {
  EXPECT_TRUE(result.has_value()) << (result ? "" : result.error().message());
  return result ? *result : T{};
}

TEST(ServerDecode, UnknownFieldsAreErrorsListingTheKnownOnes) {
  const json body = {{"radius_um", 1}, {"colour", "red"}};
  const BodyFields f(body);
  EXPECT_TRUE(f.only({"radius_um", "colour"}).has_value());
  const Error e = error_of(f.only({"radius_um", "name"}));
  EXPECT_EQ(e.code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(e.where, "request body#/colour");
  EXPECT_NE(e.what.find("colour"), std::string::npos);
  EXPECT_EQ(e.expected, "one of: radius_um, name");
}

TEST(ServerDecode, MissingAndNullFieldsAreAbsentAndLeaveTheDefault) {
  const json body = {{"name", nullptr}};
  const BodyFields f(body);
  std::string name = "default";
  std::optional<double> radius;
  bool all = true;
  ASSERT_TRUE(first_error({f.read_string("name", name), f.read_number("radius_um", 0, 1, radius),
                           f.read_bool("all", all)}));
  EXPECT_EQ(name, "default");
  EXPECT_FALSE(radius);
  EXPECT_TRUE(all);
  EXPECT_TRUE(f.has("name"));  // null is there, for fields where null means something
  EXPECT_FALSE(f.has("radius_um"));
  const Error e = error_of(f.require("name", "the selection's name"));
  EXPECT_EQ(e.where, "request body#/name");
  EXPECT_EQ(e.what, "missing");
  EXPECT_EQ(e.expected, "the selection's name");
}

TEST(ServerDecode, WrongTypesNameTheFieldAndTheExpectedForm) {
  const json body = {{"s", 1}, {"b", "yes"}, {"n", "big"}, {"empty", ""}};
  const BodyFields f(body);
  std::string s;
  bool b = false;
  std::optional<double> n;
  EXPECT_EQ(error_of(f.read_string("s", s)).where, "request body#/s");
  EXPECT_EQ(error_of(f.read_string("s", s)).expected, "a string");
  EXPECT_EQ(error_of(f.read_bool("b", b)).expected, "true or false");
  EXPECT_EQ(error_of(f.read_number("n", 0, 1, n)).where, "request body#/n");
  EXPECT_TRUE(f.read_string("empty", s).has_value());
  EXPECT_EQ(error_of(f.read_string("empty", s, Text::kNonEmpty)).expected, "a non-empty string");
  EXPECT_EQ(error_of(f.required_string("empty", "a name")).where, "request body#/empty");
  EXPECT_EQ(error_of(f.required_string("absent", "a name")).what, "missing");
}

TEST(ServerDecode, NumbersAndIntegersKeepTheirRanges) {
  const json body = {{"x", 2.5},
                     {"low", -1},
                     {"whole", 3.0},
                     {"i", 7},
                     {"huge", std::numeric_limits<std::uint64_t>::max()}};
  const BodyFields f(body);
  std::optional<double> x;
  ASSERT_TRUE(f.read_number("x", 0, 10, x));
  EXPECT_EQ(x, 2.5);
  ASSERT_TRUE(f.read_number("i", 0, 10, x));  // an integer is a number too
  EXPECT_EQ(x, 7.0);
  const Error out = error_of(f.read_number("low", 0, 10, x));
  EXPECT_EQ(out.where, "request body#/low");
  EXPECT_EQ(out.expected, "a number in [0.0, 10.0]");

  std::optional<std::int64_t> i;
  ASSERT_TRUE(f.read_integer("i", 1, 7, i));
  EXPECT_EQ(i, 7);
  EXPECT_EQ(error_of(f.read_integer("i", 1, 6, i)).expected, "an integer in [1, 6]");
  EXPECT_EQ(error_of(f.read_integer("x", 0, 10, i)).what, "not an integer");
  EXPECT_EQ(error_of(f.read_integer("whole", 0, 10, i)).what, "not an integer");  // 3.0
  EXPECT_EQ(error_of(f.read_integer("huge", 0, std::numeric_limits<std::int64_t>::max(), i)).where,
            "request body#/huge");
  EXPECT_EQ(i, 7);  // a failed read leaves the value
}

TEST(ServerDecode, Vec3NeedsThreeFiniteNumbers) {
  const json body = {{"ok", {1, 2.5, -3}}, {"two", {1, 2}}, {"text", {1, "2", 3}}, {"flat", 1}};
  const BodyFields f(body);
  std::optional<Eigen::Vector3d> p;
  ASSERT_TRUE(f.read_vec3("ok", p));
  EXPECT_EQ(*p, Eigen::Vector3d(1, 2.5, -3));
  for (const char* bad : {"two", "text", "flat"}) {
    const Error e = error_of(f.read_vec3(bad, p));
    EXPECT_EQ(e.where, "request body#/" + std::string(bad));
    EXPECT_EQ(e.expected, "[x, y, z] (LPS)");
  }
  std::vector<Eigen::Vector3d> pins;
  const json list = {{"pins", {{0, 0, 0}, {1, 2}}}};
  EXPECT_EQ(error_of(BodyFields(list).read_vec3_list("pins", pins)).where, "request body#/pins/1");
}

TEST(ServerDecode, NestedObjectsExtendThePointer) {
  const json body = {
      {"speed", {{"steps_per_s", -1}}},
      {"ratings", {{{"genome", 0}, {"rating", 0.5}}, {{"genome", 1}, {"rating", 2}}}},
      {"bad_list", {1}}};
  const BodyFields f(body);
  std::optional<BodyFields> speed;
  ASSERT_TRUE(f.read_object("speed", "a speed", speed));
  std::optional<double> steps;
  EXPECT_EQ(error_of(speed->read_number("steps_per_s", 0, 1e9, steps)).where,
            "request body#/speed/steps_per_s");
  EXPECT_EQ(error_of(f.required_object("absent", "a speed")).where, "request body#/absent");

  std::vector<BodyFields> ratings;
  ASSERT_TRUE(f.read_objects("ratings", "{\"genome\", \"rating\"}", ratings));
  ASSERT_EQ(ratings.size(), 2u);
  std::optional<double> rating;
  EXPECT_TRUE(ratings[0].read_number("rating", 0, 1, rating));
  EXPECT_EQ(error_of(ratings[1].read_number("rating", 0, 1, rating)).where,
            "request body#/ratings/1/rating");
  EXPECT_EQ(error_of(ratings[1].only({"genome"})).where, "request body#/ratings/1/rating");
  EXPECT_EQ(error_of(f.read_objects("bad_list", "a rating", ratings)).where,
            "request body#/bad_list/0");
}

TEST(ServerDecode, StatesInTheBodyAndThePath) {
  const std::filesystem::path project = "/p";
  const json good = {{"state", {{"series", "ph"}, {"index", 2}}}};
  auto state = BodyFields(good).required_state("state", project);
  ASSERT_TRUE(state);
  EXPECT_EQ(state->series, "ph");
  EXPECT_EQ(state->index, 2);
  for (const auto& [body, where] : std::vector<std::pair<json, std::string>>{
           {json::object(), "request body#/state"},
           {{{"state", 1}}, "request body#/state"},
           {{{"state", {{"series", "ph"}}}}, "request body#/state/index"},
           {{{"state", {{"series", "ph"}, {"index", -1}}}}, "request body#/state/index"},
           {{{"state", {{"series", ""}, {"index", 0}}}}, "request body#/state/series"},
           {{{"state", {{"series", "ph"}, {"index", 0}, {"x", 0}}}}, "request body#/state/x"}})
    EXPECT_EQ(error_of(BodyFields(body).required_state("state", project)).where, where)
        << body.dump();

  auto from_path = state_from_path({{"series", "ph"}, {"index", "3"}}, project);
  ASSERT_TRUE(from_path);
  EXPECT_EQ(from_path->index, 3);
  for (const char* bad : {"x", "-1", "1.5", ""}) {
    const Error e = error_of(state_from_path({{"series", "ph"}, {"index", bad}}, project));
    EXPECT_EQ(e.where, "path {index}");
    EXPECT_NE(e.what.find("'" + std::string(bad) + "'"), std::string::npos);
  }
}

TEST(ServerDecode, QueryIntegersAndBodiesThatMayBeEmpty) {
  Request request{"GET", "/x", {{"size", "48"}, {"bad", "4x"}}, "", ""};
  EXPECT_EQ(value_of(query_integer(request, "size", 96, 8, 1024)), 48);
  EXPECT_EQ(value_of(query_integer(request, "absent", 96, 8, 1024)), 96);
  EXPECT_EQ(error_of(query_integer(request, "size", 96, 64, 1024)).where, "query ?size");
  EXPECT_EQ(error_of(query_integer(request, "bad", 96, 8, 1024)).expected,
            "an integer in [8, 1024]");
  request.body = " \n";
  EXPECT_EQ(value_of(body_or_empty(request)), json::object());
  request.body = "[1]";
  EXPECT_EQ(error_of(body_or_empty(request)).where, "request body");
}

TEST(ServerDecode, RequiredNamesListTheKnownOnes) {
  auto parse = [](std::string_view name) -> std::optional<int> {
    if (name == "one") return 1;
    return std::nullopt;
  };
  const json body = {{"mode", "two"}, {"good", "one"}};
  const BodyFields f(body);
  EXPECT_EQ(value_of(f.required_name("good", parse, "one")), 1);
  const Error e = error_of(f.required_name("mode", parse, "one"));
  EXPECT_EQ(e.where, "request body#/mode");
  EXPECT_EQ(e.expected, "one");
  EXPECT_EQ(error_of(f.required_name("absent", parse, "one")).what, "missing");
}

}  // namespace
}  // namespace boodle::server
