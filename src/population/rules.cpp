#include "boodle/population/rules.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <set>

#include "boodle/core/fs.hpp"
#include "boodle/landmarks/detail/json_fields.hpp"
#include "boodle/sim/population_graph.hpp"

namespace boodle::population {

using nlohmann::json;
namespace dj = landmarks::detail;

namespace {
/// Largest finite grey bound: graph parameters lie within ±1e30.
constexpr double kMaxGreyBound = 1e30;
}  // namespace

const CellType* PopulationRules::find(std::string_view name) const {
  for (const auto& t : cell_types)
    if (t.name == name) return &t;
  return nullptr;
}

const CellType* PopulationRules::classify(double mean_grey) const {
  for (const auto& r : ranges)
    if (mean_grey >= r.min_grey && mean_grey < r.max_grey) return find(r.type);
  return default_type ? find(*default_type) : nullptr;
}

double PopulationRules::gather_radius() const {
  if (gather_radius_um) return *gather_radius_um;
  double r = std::numeric_limits<double>::infinity();
  for (const auto& t : cell_types) r = std::min(r, t.radius_um);
  return r;
}

PopulationRules single_type_rules(double radius_um, std::string name, std::uint32_t particles) {
  PopulationRules rules;
  rules.cell_types.push_back({name, radius_um, particles, json::object()});
  rules.default_type = std::move(name);
  return rules;
}

Expected<void> validate(const PopulationRules& rules, std::string_view where) {
  if (rules.cell_types.empty())
    return dj::json_error(where, "/cell_types", "no cell types", "at least one cell type");
  std::set<std::string> names;
  for (std::size_t i = 0; i < rules.cell_types.size(); ++i) {
    const auto& t = rules.cell_types[i];
    const std::string ptr = "/cell_types/" + std::to_string(i);
    if (t.name.empty() || t.name == kSkip)
      return dj::json_error(where, ptr + "/name", fmt::format("bad type name '{}'", t.name),
                            "a non-empty name other than \"skip\"");
    if (!names.insert(t.name).second)
      return dj::json_error(where, ptr + "/name", "duplicate type name '" + t.name + "'",
                            "unique names");
    if (!(t.radius_um > 0.0) || !std::isfinite(t.radius_um))
      return dj::json_error(where, ptr + "/radius_um", fmt::format("radius {}", t.radius_um),
                            "a radius > 0 µm");
    if (t.particles == 0)
      return dj::json_error(where, ptr + "/particles", "0 particles", "an integer >= 1");
    if (!t.parameters.is_object())
      return dj::json_error(where, ptr + "/parameters", "not an object", "a JSON object");
  }
  for (std::size_t i = 0; i < rules.ranges.size(); ++i) {
    const auto& r = rules.ranges[i];
    const std::string ptr = "/ranges/" + std::to_string(i);
    if (std::isnan(r.min_grey) || std::isnan(r.max_grey) || !(r.min_grey < r.max_grey))
      return dj::json_error(where, ptr, fmt::format("empty range [{}, {})", r.min_grey, r.max_grey),
                            "min_grey < max_grey");
    // The bounds become graph parameters, which lie within ±1e30 (far beyond any grey value).
    for (const double b : {r.min_grey, r.max_grey})
      if (std::isfinite(b) && std::abs(b) > kMaxGreyBound)
        return dj::json_error(where, ptr, fmt::format("grey bound {}", b),
                              "a bound within ±1e30, or none (unbounded)");
    if (!names.count(r.type))
      return dj::json_error(where, ptr + "/type", "unknown cell type '" + r.type + "'",
                            "the name of a cell type");
  }
  // Ranges are half-open, so [a, b) and [b, c) touch without overlapping.
  std::vector<std::size_t> order(rules.ranges.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return rules.ranges[a].min_grey < rules.ranges[b].min_grey;
  });
  for (std::size_t k = 1; k < order.size(); ++k) {
    const auto& prev = rules.ranges[order[k - 1]];
    const auto& cur = rules.ranges[order[k]];
    if (cur.min_grey < prev.max_grey)
      return dj::json_error(where, "/ranges/" + std::to_string(order[k]),
                            fmt::format("range [{}, {}) overlaps range {} [{}, {})", cur.min_grey,
                                        cur.max_grey, order[k - 1], prev.min_grey, prev.max_grey),
                            "non-overlapping half-open ranges [min_grey, max_grey)");
  }
  if (rules.default_type && !names.count(*rules.default_type))
    return dj::json_error(where, "/default", "unknown cell type '" + *rules.default_type + "'",
                          "\"skip\" or the name of a cell type");
  if (rules.gather_radius_um &&
      (!(*rules.gather_radius_um > 0.0) || !std::isfinite(*rules.gather_radius_um)))
    return dj::json_error(where, "/gather_radius_um", "not positive", "a radius > 0 µm");
  return ok();
}

namespace {

sim::GraphParam text_param(std::string name, std::string text) {
  sim::GraphParam p;
  p.name = std::move(name);
  p.text = std::move(text);
  return p;
}
sim::GraphParam number_param(std::string name, double value) {
  sim::GraphParam p;
  p.name = std::move(name);
  p.value = value;
  return p;
}

/// Appends range i's condition (the candidate's mean grey in [min, max)) and returns the id of
/// the node whose `out` holds it.
std::string range_condition(sim::GraphSpec& g, const GreyRange& r, std::size_t i) {
  const std::string id = "range" + std::to_string(i);
  const double y = 160.0 * static_cast<double>(i);
  std::vector<std::string> bounds;
  auto bound = [&](const char* suffix, const char* op, double value) {
    const std::string b = id + suffix;
    g.nodes.push_back(
        {b, "compare", 1, {text_param("op", op), number_param("b", value)}, {240, y}});
    g.edges.push_back({"candidate", "mean_grey", b, "a"});
    bounds.push_back(b);
  };
  if (std::isfinite(r.min_grey)) bound("_min", ">=", r.min_grey);
  if (std::isfinite(r.max_grey)) bound("_max", "<", r.max_grey);
  if (bounds.size() == 1) return bounds[0];
  if (bounds.empty()) {
    sim::GraphParam on = number_param("value", 1);
    on.boolean = true;
    g.nodes.push_back({id, "switch", 1, {on}, {240, y}});
  } else {
    g.nodes.push_back({id, "and", 1, {}, {480, y}});
    g.edges.push_back({bounds[0], "out", id, "a"});
    g.edges.push_back({bounds[1], "out", id, "b"});
  }
  return id;
}

}  // namespace

sim::GraphSpec rules_graph(const PopulationRules& rules) {
  sim::GraphSpec g;
  g.loaded = true;
  g.kind = sim::GraphKind::kPopulation;
  g.name = "population rules";
  g.nodes.push_back({"candidate", "candidate", 1, {}, {0, 0}});
  const std::size_t n = rules.ranges.size();
  const auto y_end = 160.0 * static_cast<double>(n);
  g.nodes.push_back({"default",
                     "cell_type",
                     1,
                     {text_param("type", rules.default_type.value_or(std::string(kSkip)))},
                     {720, y_end}});
  // pick0 = range0 ? type0 : pick1, ..., the last pick's b the default: the first range that
  // holds the mean grey wins, as classify's loop.
  for (std::size_t i = 0; i < n; ++i) {
    const std::string cond = range_condition(g, rules.ranges[i], i);
    const std::string k = std::to_string(i), type = "type" + k, pick = "pick" + k;
    const double y = 160.0 * static_cast<double>(i);
    g.nodes.push_back({type, "cell_type", 1, {text_param("type", rules.ranges[i].type)}, {720, y}});
    g.nodes.push_back({pick, "select_type", 1, {}, {960, y}});
    g.edges.push_back({cond, "out", pick, "cond"});
    g.edges.push_back({type, "out", pick, "a"});
    g.edges.push_back({i + 1 < n ? "pick" + std::to_string(i + 1) : "default", "out", pick, "b"});
  }
  g.nodes.push_back({"place", "place", 1, {}, {1200, 0}});
  g.edges.push_back({n > 0 ? "pick0" : "default", "out", "place", "type"});
  return g;
}

Expected<sim::GraphProgram> compile_rules(const PopulationRules& rules) {
  std::vector<std::string> names;
  for (const auto& t : rules.cell_types) names.push_back(t.name);
  const sim::GraphSpec shorthand = rules.graph ? sim::GraphSpec{} : rules_graph(rules);
  const sim::GraphSpec& g = rules.graph ? *rules.graph : shorthand;
  auto program = sim::compile_population_graph(g, names);
  if (!program) {
    Error e = program.error();
    e.where = (g.path.empty() ? std::string("population rules graph") : g.path) + "#" + e.where;
    return e;
  }
  return program;
}

namespace {
json grey_bound(double v) { return std::isinf(v) ? json(nullptr) : json(v); }
}  // namespace

json to_json(const CellType& t) {
  return {{"name", t.name},
          {"radius_um", t.radius_um},
          {"particles", t.particles},
          {"parameters", t.parameters}};
}

json to_json(const PopulationRules& rules) {
  json types = json::array();
  for (const auto& t : rules.cell_types) types.push_back(to_json(t));
  json ranges = json::array();
  for (const auto& r : rules.ranges) {
    json j = {{"type", r.type}};
    if (!std::isinf(r.min_grey)) j["min_grey"] = grey_bound(r.min_grey);
    if (!std::isinf(r.max_grey)) j["max_grey"] = grey_bound(r.max_grey);
    ranges.push_back(j);
  }
  json j = {{"cell_types", types},
            {"ranges", ranges},
            {"default", rules.default_type ? *rules.default_type : std::string(kSkip)}};
  if (rules.gather_radius_um) j["gather_radius_um"] = *rules.gather_radius_um;
  return j;
}

namespace {
Expected<CellType> cell_type_at(const json& t, std::string_view where, const std::string& ptr) {
  if (auto k = dj::only_keys(t, {"name", "radius_um", "particles", "particle_count", "parameters"},
                             where, ptr);
      !k)
    return k.error();
  // "particles" is the scene's name for it; "particle_count" is the name older rules files and
  // projects wrote, still read.
  if (dj::member(t, "particles") && dj::member(t, "particle_count"))
    return dj::json_error(where, ptr + "/particle_count", "given with particles",
                          "one of particles, particle_count");
  const char* particles_key = dj::member(t, "particle_count") ? "particle_count" : "particles";
  CellType type;
  auto n = dj::read_required(t, "name", where, ptr, dj::string, "a type name");
  if (!n) return n.error();
  type.name = *n;
  auto r = dj::read_required(t, "radius_um", where, ptr, dj::number, "a radius > 0 µm");
  if (!r) return r.error();
  type.radius_um = *r;
  if (const json* pc = dj::member(t, particles_key)) {
    const std::string at = ptr + "/" + particles_key;
    auto c = dj::unsigned_integer(*pc, where, at);
    if (!c) return c.error();
    if (*c > 1000000)
      return dj::json_error(where, at, "too many particles", "an integer in 1..1000000");
    type.particles = static_cast<std::uint32_t>(*c);
  }
  if (const json* p = dj::member(t, "parameters")) type.parameters = *p;
  return type;
}

Expected<GreyRange> grey_range_at(const json& r, std::string_view where, const std::string& ptr) {
  if (auto k = dj::only_keys(r, {"min_grey", "max_grey", "type"}, where, ptr); !k) return k.error();
  GreyRange range;
  for (const char* key : {"min_grey", "max_grey"}) {
    const json* v = dj::member(r, key);
    if (!v || v->is_null()) continue;  // null: unbounded
    auto x = dj::number(*v, where, ptr + "/" + key);
    if (!x) return x.error();
    (std::string_view(key) == "min_grey" ? range.min_grey : range.max_grey) = *x;
  }
  auto t = dj::read_required(r, "type", where, ptr, dj::string, "a cell type name");
  if (!t) return t.error();
  range.type = *t;
  return range;
}
}  // namespace

Expected<PopulationRules> rules_from_json(const json& j, std::string_view where) {
  if (auto k = dj::only_keys(j, {"cell_types", "ranges", "default", "gather_radius_um"}, where, "");
      !k)
    return k.error();
  PopulationRules rules;
  const json* types = dj::member(j, "cell_types");
  if (!types) return dj::missing(where, "", "cell_types", "an array of cell types");
  auto cell_types =
      dj::read_array(*types, where, "/cell_types", "an array of cell types", cell_type_at);
  if (!cell_types) return cell_types.error();
  rules.cell_types = std::move(*cell_types);
  if (const json* ranges = dj::member(j, "ranges")) {
    auto r = dj::read_array(*ranges, where, "/ranges", "an array of grey ranges", grey_range_at);
    if (!r) return r.error();
    rules.ranges = std::move(*r);
  }
  if (const json* d = dj::member(j, "default")) {
    auto s = dj::string(*d, where, "/default");
    if (!s) return s.error();
    if (*s != kSkip) rules.default_type = *s;
  } else if (rules.ranges.empty() && rules.cell_types.size() == 1) {
    rules.default_type = rules.cell_types[0].name;  // one type and no ranges: every voxel
  }
  if (auto g =
          dj::read_optional(j, "gather_radius_um", where, "", dj::number, rules.gather_radius_um);
      !g)
    return g.error();
  if (auto v = validate(rules, where); !v) return v.error();
  return rules;
}

Expected<PopulationRules> read_rules(const std::filesystem::path& path) {
  auto text = read_file(path);
  if (!text) return text.error();
  json j;
  try {
    j = json::parse(*text);
  } catch (const json::parse_error& e) {
    const std::size_t byte = std::min<std::size_t>(e.byte == 0 ? 0 : e.byte - 1, text->size());
    const auto line =
        1 + std::count(text->begin(), text->begin() + static_cast<std::ptrdiff_t>(byte), '\n');
    return make_error(ErrorCode::kFormat, fmt::format("{}:{}", path.string(), line),
                      std::string("invalid JSON: ") + e.what(), "a population rules document");
  } catch (const json::exception& e) {
    // out_of_range 406: a number literal beyond double ("1e999"); nlohmann gives no position.
    return make_error(ErrorCode::kFormat, path.string(), std::string("invalid JSON: ") + e.what(),
                      "a population rules document");
  }
  return rules_from_json(j, path.string());
}

}  // namespace boodle::population
