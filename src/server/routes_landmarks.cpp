// Landmark sets of a state: list, get, import a file, edit (add, move, rename, remove, show, hide),
// undo and redo (docs/protocol.md, "Landmarks").
#include <filesystem>
#include <vector>

#include "boodle/app/landmarks.hpp"
#include "boodle/app/view.hpp"
#include "decode.hpp"
#include "routes.hpp"

namespace boodle::server {
namespace {

using nlohmann::json;
using Kind = app::LandmarkEditKind;

constexpr std::string_view kSets = "/api/v1/states/{series}/{index}/landmarks";

std::string path(std::string_view suffix) { return std::string(kSets) + std::string(suffix); }

// The landmark an edit names: by id or label (show/hide: or all of them).
Expected<void> require_landmark(const BodyFields& body, const app::EditLandmarksRequest& r) {
  if (r.kind == Kind::kAdd || r.id || !r.label.empty()) return ok();
  if ((r.kind == Kind::kShow || r.kind == Kind::kHide) && r.all) return ok();
  return body.require("id", "the landmark's id, or its \"label\"");
}

// The fields each op needs, named as the body names them (the app's errors name CLI flags).
Expected<void> require_for_op(const BodyFields& body, const app::EditLandmarksRequest& r) {
  if (auto l = require_landmark(body, r); !l) return l;
  switch (r.kind) {
    case Kind::kAdd:
      return first_error({body.require("label", "the new landmark's label"),
                          body.require("position_um", "[x, y, z] in LPS µm")});
    case Kind::kMove:
      return body.require("position_um", "[x, y, z] in LPS µm");
    case Kind::kRename:
      return body.require("new_label", "the landmark's new label");
    case Kind::kRemove:
    case Kind::kShow:
    case Kind::kHide:
      return ok();
  }
  return ok();
}

Expected<app::EditLandmarksRequest> decode_edit(const BodyFields& body, app::StateRef state,
                                                std::string set) {
  if (auto f = body.only(
          {"op", "id", "label", "position_um", "point", "new_label", "description", "all"});
      !f)
    return f.error();
  auto kind = body.required_name("op", app::landmark_edit_kind, app::kLandmarkEditNames);
  if (!kind) return kind.error();
  app::EditLandmarksRequest r;
  r.state = std::move(state);
  r.set = std::move(set);
  r.kind = *kind;
  std::optional<std::int64_t> id, point;
  constexpr std::int64_t kMax = std::numeric_limits<std::int64_t>::max();
  if (auto e = first_error(
          {body.read_integer("id", 1, kMax, id), body.read_string("label", r.label),
           body.read_vec3("position_um", r.position_um), body.read_integer("point", 0, kMax, point),
           body.read_string("new_label", r.new_label),
           body.read_string("description", r.description), body.read_bool("all", r.all)});
      !e)
    return e.error();
  if (id) r.id = static_cast<std::uint64_t>(*id);
  if (point) r.point = static_cast<std::size_t>(*point);
  if (auto need = require_for_op(body, r); !need) return need.error();
  return r;
}

// The file must lie inside the allowed roots, as the import dialogue's scan does: a page that
// can name any path could read any landmark-shaped file of the machine.
Expected<app::ImportLandmarksRequest> decode_import(const BodyFields& body, app::StateRef state,
                                                    std::string set,
                                                    const std::vector<std::filesystem::path>& roots) {
  app::ImportLandmarksRequest r{std::move(state), {}, {}, std::move(set), false};
  std::string file;
  if (auto e = first_error(
          {body.only({"path", "replace"}),
           body.require("path", "a landmark file: .mrk.json, .fcsv, .pts, .tag, .tps, .txt"),
           body.read_string("path", file), body.read_bool("replace", r.replace)});
      !e)
    return e.error();
  auto inside = app::resolve_within_roots(file, roots, body.where("path"));
  if (!inside) return inside.error();
  r.file = *inside;
  return r;
}

}  // namespace

void add_landmark_routes(Router& router, ApiContext& context) {
  const auto& project = context.options.project;
  router.add("GET", kSets, state_route(project, Body::kNone, [](const StateRequest& on) {
               return answer(app::list_landmark_sets(on.state));
             }));
  router.add("GET", path("/{set}"), state_route(project, Body::kNone, [](const StateRequest& on) {
               return answer(app::load_landmark_set(on.state, on.args.at("set")));
             }));
  router.add("POST", path("/{set}/import"),
             state_route(project, Body::kJson, [&context](const StateRequest& on) {
               return answer_decoded(decode_import(on.fields(), on.state, on.args.at("set"),
                                                   allowed_roots(context.options)),
                                     app::import_landmarks);
             }));
  router.add("POST", path("/{set}/edit"),
             state_route(project, Body::kJson, [](const StateRequest& on) {
               return answer_decoded(decode_edit(on.fields(), on.state, on.args.at("set")),
                                     app::edit_landmarks);
             }));
  router.add("POST", path("/{set}/undo"),
             state_route(project, Body::kNone, [](const StateRequest& on) {
               return answer(app::undo_landmark_edit(on.state, on.args.at("set")));
             }));
  router.add("POST", path("/{set}/redo"),
             state_route(project, Body::kNone, [](const StateRequest& on) {
               return answer(app::redo_landmark_edit(on.state, on.args.at("set")));
             }));
}

}  // namespace boodle::server
