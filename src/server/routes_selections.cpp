// Voxel selections of a state: list, get with voxels, create (sphere, knn, polygon, union,
// intersection, difference) or preview without storing, delete (docs/protocol.md, "Selections").
#include "boodle/app/selections.hpp"
#include "decode.hpp"
#include "routes.hpp"

namespace boodle::server {
namespace {

using nlohmann::json;
using Mode = app::SelectionMode;

constexpr std::string_view kSelections = "/api/v1/states/{series}/{index}/selections";
constexpr double kMaxLengthUm = 1e7;  // 10 m: far beyond any scan, finite for the geometry

// The fields each mode needs, named as the body names them (the app's errors name CLI flags).
Expected<void> require_for_mode(const BodyFields& body, const app::SelectRequest& r) {
  switch (r.mode) {
    case Mode::kSphere:
      return body.require("radius_um", "the sphere's radius in µm, > 0");
    case Mode::kKnn:
      return body.require("k", "the number of voxels per landmark, >= 1");
    case Mode::kPolygon:
      if (!r.pins_um.empty() || !r.landmarks.empty()) return ok();
      return body.require("pins_um", "[[x, y, z], ...] in LPS µm, or \"landmarks\" as pins");
    case Mode::kUnion:
    case Mode::kIntersection:
    case Mode::kDifference:
      return first_error({body.require("a", "the name of a stored selection"),
                          body.require("b", "the name of a stored selection")});
  }
  return ok();
}

// The polygon's fields (pins, view direction, depth range, slice).
Expected<void> read_polygon(const BodyFields& body, app::SelectRequest& r) {
  return first_error(
      {body.read_vec3_list("pins_um", r.pins_um), body.read_vec3("view_dir", r.view_dir),
       body.read_number("depth_min_um", -kMaxLengthUm, kMaxLengthUm, r.depth_min_um),
       body.read_number("depth_max_um", -kMaxLengthUm, kMaxLengthUm, r.depth_max_um),
       body.read_number("slice_thickness_um", 0.0, kMaxLengthUm, r.slice_thickness_um)});
}

// The request, and whether it is a preview.
Expected<std::pair<app::SelectRequest, bool>> decode_select(const BodyFields& body,
                                                            app::StateRef state) {
  if (auto f = body.only({"name", "mode", "set", "landmarks", "radius_um", "curve_step_um", "k",
                          "pins_um", "view_dir", "depth_min_um", "depth_max_um",
                          "slice_thickness_um", "a", "b", "replace", "preview"});
      !f)
    return f.error();
  auto mode = body.required_name("mode", app::selection_mode, app::kSelectionModeNames);
  if (!mode) return mode.error();
  app::SelectRequest r;
  r.state = std::move(state);
  r.mode = *mode;
  bool preview = false;
  std::optional<std::int64_t> k;
  if (auto e = first_error(
          {body.read_bool("preview", preview), body.read_string("name", r.name),
           body.read_string("set", r.set), body.read_name_list("landmarks", r.landmarks),
           body.read_number("radius_um", 0.0, kMaxLengthUm, r.radius_um),
           body.read_number("curve_step_um", 0.0, kMaxLengthUm, r.curve_step_um),
           body.read_integer("k", 1, 1 << 30, k), read_polygon(body, r), body.read_string("a", r.a),
           body.read_string("b", r.b), body.read_bool("replace", r.replace)});
      !e)
    return e.error();
  if (k) r.k = static_cast<std::size_t>(*k);
  // A preview has no name to store under.
  if (!preview)
    if (auto n = body.require("name", "the selection's name"); !n) return n.error();
  if (auto need = require_for_mode(body, r); !need) return need.error();
  return std::pair{std::move(r), preview};
}

}  // namespace

void add_selection_routes(Router& router, ApiContext& context) {
  const auto& project = context.options.project;
  const std::string one = std::string(kSelections) + "/{name}";
  router.add("GET", kSelections, state_route(project, Body::kNone, [](const StateRequest& on) {
               return answer(app::list_selections(on.state));
             }));
  router.add("GET", one, state_route(project, Body::kNone, [](const StateRequest& on) {
               return answer(app::load_selection(on.state, on.args.at("name")));
             }));
  router.add("POST", kSelections,
             state_route(project, Body::kJson, [&context](const StateRequest& on) {
               return answer_preview_or_store(
                   decode_select(on.fields(), on.state), context,
                   [](const app::SelectRequest& r) { return app::preview_selection(r); },
                   [](const app::SelectRequest& r) { return app::make_selection(r); });
             }));
  router.add("DELETE", one, state_route(project, Body::kNone, [](const StateRequest& on) {
               const std::string& name = on.args.at("name");
               if (auto d = app::delete_selection(on.state, name); !d)
                 return error_response(d.error());
               return json_response({{"deleted", name}});
             }));
}

}  // namespace boodle::server
