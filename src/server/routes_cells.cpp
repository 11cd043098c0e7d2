// Cells of a state: list (by type), cell types, place by hand, remove, and populate a selection
// or preview the population without storing it (docs/protocol.md, "Cells and population").
#include "boodle/app/cells.hpp"
#include "decode.hpp"
#include "routes.hpp"

namespace boodle::server {
namespace {

using nlohmann::json;

constexpr std::string_view kState = "/api/v1/states/{series}/{index}";
constexpr double kMaxRadiusUm = 1e6;
constexpr std::int64_t kMaxParticles = 1 << 20;
constexpr std::int64_t kMaxU32 = 0xffffffffLL;

std::string path(std::string_view suffix) { return std::string(kState) + std::string(suffix); }

Expected<app::PlaceCellRequest> decode_place(const BodyFields& body, app::StateRef state) {
  app::PlaceCellRequest r;
  r.state = std::move(state);
  std::optional<std::int64_t> voxel, particles;
  if (auto e = first_error({body.only({"type", "at_um", "voxel", "radius_um", "particles"}),
                            body.require("type", "a cell type's name"),
                            body.read_string("type", r.type), body.read_vec3("at_um", r.at_um),
                            body.read_integer("voxel", 0, kMaxU32, voxel),
                            body.read_number("radius_um", 0.0, kMaxRadiusUm, r.radius_um),
                            body.read_integer("particles", 1, kMaxParticles, particles)});
      !e)
    return e.error();
  if (voxel) r.voxel = static_cast<std::uint32_t>(*voxel);
  if (particles) r.particles = static_cast<std::uint32_t>(*particles);
  if (!r.at_um && !r.voxel)
    return body.require("at_um", "[x, y, z] in LPS µm, or \"voxel\": an index into the cloud")
        .error();
  return r;
}

Expected<app::RemoveCellsRequest> decode_remove(const BodyFields& body, app::StateRef state) {
  app::RemoveCellsRequest r;
  r.state = std::move(state);
  if (auto e = first_error({body.only({"all", "selection", "ids"}), body.read_bool("all", r.all),
                            body.read_string("selection", r.selection),
                            body.read_id_list("ids", r.ids)});
      !e)
    return e.error();
  if (!r.all && r.selection.empty() && r.ids.empty())
    return make_error(ErrorCode::kInvalidArgument, "request body", "which cells?",
                      "\"all\": true, \"selection\": NAME or \"ids\": [...]");
  return r;
}

// The population rules of the body's "rules" (the JSON of `boodle populate --rules`), when given.
Expected<void> read_rules(const BodyFields& body, std::optional<population::PopulationRules>& out) {
  const json* given = body.find("rules");
  if (given == nullptr) return ok();
  auto rules = population::rules_from_json(*given, "request body");
  if (!rules) {
    // The reader names pointers from the rules' root; in the body they sit under /rules.
    Error e = rules.error();
    const std::string root = "request body#";
    if (e.where.starts_with(root)) e.where = body.where("rules") + e.where.substr(root.size());
    return e;
  }
  out = std::move(*rules);
  return ok();
}

// The body's "rules_graph" (a population-rule graph, as a `--rules-graph` file holds), when given.
Expected<void> read_rules_graph(const BodyFields& body, std::optional<sim::GraphSpec>& out) {
  const json* given = body.find("rules_graph");
  if (given == nullptr) return ok();
  auto g = sim::read_graph(*given, "request body", "/rules_graph");
  if (!g) return g.error();
  out = std::move(*g);
  return ok();
}

// The request, and whether it is a preview.
Expected<std::pair<app::PopulateRequest, bool>> decode_populate(const BodyFields& body,
                                                                app::StateRef state) {
  app::PopulateRequest r;
  r.state = std::move(state);
  bool preview = false;
  std::optional<double> radius;
  std::optional<std::int64_t> particles, count, seed;
  constexpr std::int64_t kMax = std::numeric_limits<std::int64_t>::max();
  if (auto e = first_error({body.only({"selection", "rules", "rules_graph", "type", "radius_um",
                                       "particles", "count", "seed", "keep", "preview"}),
                            body.require("selection", "the stored selection to fill"),
                            body.read_string("selection", r.selection), read_rules(body, r.rules),
                            read_rules_graph(body, r.rules_graph), body.read_string("type", r.type),
                            body.read_number("radius_um", 0.0, kMaxRadiusUm, radius),
                            body.read_integer("particles", 1, kMaxParticles, particles),
                            body.read_integer("count", 1, kMax, count),
                            body.read_integer("seed", 0, kMax, seed),
                            body.read_bool("keep", r.keep), body.read_bool("preview", preview)});
      !e)
    return e.error();
  if (radius) r.radius_um = *radius;
  if (particles) r.particles = static_cast<std::uint32_t>(*particles);
  if (count) r.count = static_cast<std::size_t>(*count);
  if (seed) r.seed = static_cast<std::uint64_t>(*seed);
  return std::pair{std::move(r), preview};
}

}  // namespace

void add_cell_routes(Router& router, ApiContext& context) {
  const auto& project = context.options.project;
  router.add("GET", path("/cells"), state_route(project, Body::kNone, [](const StateRequest& on) {
               return answer(
                   app::list_cells({on.state, std::string(on.request.param("type").value_or(""))}));
             }));
  router.add("GET", path("/cell-types"),
             state_route(project, Body::kNone, [](const StateRequest& on) {
               return answer(app::list_cell_types(on.state));
             }));
  router.add("POST", path("/cells"), state_route(project, Body::kJson, [](const StateRequest& on) {
               return answer_decoded(decode_place(on.fields(), on.state), app::place_cell);
             }));
  router.add("POST", path("/cells/remove"),
             state_route(project, Body::kJson, [](const StateRequest& on) {
               return answer_decoded(decode_remove(on.fields(), on.state), app::remove_cells);
             }));
  router.add("POST", path("/populate"),
             state_route(project, Body::kJson, [&context](const StateRequest& on) {
               return answer_preview_or_store(
                   decode_populate(on.fields(), on.state), context,
                   [](const app::PopulateRequest& r) { return app::preview_population(r); },
                   [](const app::PopulateRequest& r) { return app::populate_selection(r); });
             }));
}

}  // namespace boodle::server
