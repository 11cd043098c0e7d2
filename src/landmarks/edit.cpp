#include "boodle/landmarks/edit.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <nlohmann/json.hpp>

#include "boodle/landmarks/detail/json_fields.hpp"

namespace boodle::landmarks {

using nlohmann::json;
namespace dj = detail;

namespace {

template <class... Ts>
struct Overloaded : Ts... {
  using Ts::operator()...;
};
template <class... Ts>
Overloaded(Ts...) -> Overloaded<Ts...>;

Error not_found(const LandmarkSet& set, std::uint64_t id) {
  return make_error(ErrorCode::kNotFound, fmt::format("landmark set '{}'", set.name),
                    fmt::format("no landmark with id {}", id), "the id of an existing landmark");
}

std::size_t index_of(const LandmarkSet& set, std::uint64_t id) {
  for (std::size_t i = 0; i < set.landmarks.size(); ++i)
    if (set.landmarks[i].id == id) return i;
  return set.landmarks.size();
}

}  // namespace

Expected<AppliedEdit> apply_edit(LandmarkSet& set, const LandmarkEdit& edit) {
  return std::visit(
      Overloaded{
          [&](const AddLandmark& e) -> Expected<AppliedEdit> {
            Landmark l = e.landmark;
            if (l.id != 0 && set.find(l.id))
              return make_error(ErrorCode::kConflict, fmt::format("landmark set '{}'", set.name),
                                fmt::format("id {} is already in use", l.id), "a new id or 0");
            if (l.points_um.empty())
              return make_error(ErrorCode::kInvalidArgument, "add landmark", "no position",
                                "at least one point");
            for (const auto& p : l.points_um)
              if (!p.allFinite())
                return make_error(ErrorCode::kInvalidArgument, "add landmark",
                                  "non-finite position", "finite x, y, z");
            const std::size_t at =
                std::min(e.index.value_or(set.landmarks.size()), set.landmarks.size());
            if (l.id == 0) l.id = set.next_id;
            set.next_id = std::max(set.next_id, l.id + 1);
            const std::uint64_t id = l.id;
            set.landmarks.insert(set.landmarks.begin() + static_cast<std::ptrdiff_t>(at), l);
            return AppliedEdit{AddLandmark{std::move(l), at}, RemoveLandmark{id}};
          },
          [&](const RemoveLandmark& e) -> Expected<AppliedEdit> {
            const std::size_t i = index_of(set, e.id);
            if (i == set.landmarks.size()) return not_found(set, e.id);
            Landmark removed = set.landmarks[i];
            set.landmarks.erase(set.landmarks.begin() + static_cast<std::ptrdiff_t>(i));
            return AppliedEdit{e, AddLandmark{std::move(removed), i}};
          },
          [&](const MoveLandmark& e) -> Expected<AppliedEdit> {
            Landmark* l = set.find(e.id);
            if (!l) return not_found(set, e.id);
            if (e.point >= l->points_um.size())
              return make_error(ErrorCode::kInvalidArgument, fmt::format("landmark '{}'", l->label),
                                fmt::format("no point {}", e.point),
                                fmt::format("a point index below {}", l->points_um.size()));
            if (!e.to_um.allFinite())
              return make_error(ErrorCode::kInvalidArgument, "move landmark", "non-finite position",
                                "finite x, y, z");
            const Eigen::Vector3d from = l->points_um[e.point];
            l->points_um[e.point] = e.to_um;
            return AppliedEdit{e, MoveLandmark{e.id, from, e.point}};
          },
          [&](const RenameLandmark& e) -> Expected<AppliedEdit> {
            Landmark* l = set.find(e.id);
            if (!l) return not_found(set, e.id);
            std::string old = l->label;
            l->label = e.label;
            return AppliedEdit{e, RenameLandmark{e.id, std::move(old)}};
          },
          [&](const SetVisibility& e) -> Expected<AppliedEdit> {
            Landmark* l = set.find(e.id);
            if (!l) return not_found(set, e.id);
            const bool old = l->visible;
            l->visible = e.visible;
            return AppliedEdit{e, SetVisibility{e.id, old}};
          },
          [&](const SetDescription& e) -> Expected<AppliedEdit> {
            Landmark* l = set.find(e.id);
            if (!l) return not_found(set, e.id);
            auto old = l->description;
            l->description = e.description;
            return AppliedEdit{e, SetDescription{e.id, std::move(old)}};
          },
      },
      edit);
}

LandmarkSession::LandmarkSession(LandmarkSet set, std::size_t max_undo)
    : set_(std::move(set)), max_undo_(std::max<std::size_t>(max_undo, 1)) {}

Expected<AppliedEdit> LandmarkSession::apply(const LandmarkEdit& edit) {
  auto step = apply(std::vector<LandmarkEdit>{edit});
  if (!step) return step.error();
  return step->front();
}

Expected<std::vector<AppliedEdit>> LandmarkSession::apply(const std::vector<LandmarkEdit>& edits) {
  // Work on a copy so a failing edit in the middle of a batch leaves the set untouched.
  LandmarkSet work = set_;
  Step step;
  for (const auto& e : edits) {
    auto applied = apply_edit(work, e);
    if (!applied) return applied.error();
    step.push_back(std::move(*applied));
  }
  set_ = std::move(work);
  redo_.clear();
  undo_.push_back(step);
  if (undo_.size() > max_undo_) undo_.erase(undo_.begin());
  return step;
}

Expected<void> LandmarkSession::undo() {
  if (undo_.empty()) return make_error(ErrorCode::kInvalidArgument, "undo", "nothing to undo");
  Step step = std::move(undo_.back());
  undo_.pop_back();
  for (auto it = step.rbegin(); it != step.rend(); ++it) {
    auto r = apply_edit(set_, it->inverse);
    assert(r && "an inverse edit must apply to the state its edit produced");
    (void)r;
  }
  redo_.push_back(std::move(step));
  return ok();
}

Expected<void> LandmarkSession::redo() {
  if (redo_.empty()) return make_error(ErrorCode::kInvalidArgument, "redo", "nothing to redo");
  Step step = std::move(redo_.back());
  redo_.pop_back();
  for (const auto& e : step) {
    auto r = apply_edit(set_, e.forward);
    assert(r && "a redone edit must apply to the state its undo restored");
    (void)r;
  }
  undo_.push_back(std::move(step));
  return ok();
}

json to_json(const LandmarkEdit& edit) {
  return std::visit(
      Overloaded{
          [](const AddLandmark& e) {
            json j = {{"op", "add"}, {"landmark", to_json(e.landmark)}};
            if (e.index) j["index"] = *e.index;
            return j;
          },
          [](const RemoveLandmark& e) {
            return json{{"op", "remove"}, {"id", e.id}};
          },
          [](const MoveLandmark& e) {
            return json{{"op", "move"},
                        {"id", e.id},
                        {"to_um", dj::vec3_json(e.to_um)},
                        {"point", e.point}};
          },
          [](const RenameLandmark& e) {
            return json{{"op", "rename"}, {"id", e.id}, {"label", e.label}};
          },
          [](const SetVisibility& e) {
            return json{{"op", "set_visibility"}, {"id", e.id}, {"visible", e.visible}};
          },
          [](const SetDescription& e) {
            json j = {{"op", "set_description"}, {"id", e.id}};
            j["description"] = e.description ? json(*e.description) : json(nullptr);
            return j;
          },
      },
      edit);
}

namespace {

constexpr const char* kEditOps = "add, remove, move, rename, set_visibility or set_description";

Expected<std::uint64_t> edit_id(const json& j, std::string_view where) {
  return dj::read_required(j, "id", where, "", dj::unsigned_integer, "a landmark id");
}

Expected<LandmarkEdit> add_from_json(const json& j, std::string_view where) {
  if (auto k = dj::only_keys(j, {"op", "landmark", "index"}, where, ""); !k) return k.error();
  const json* v = dj::member(j, "landmark");
  if (!v) return dj::missing(where, "", "landmark", "a landmark object");
  auto l = landmark_from_json(*v, std::string(where) + "#/landmark");
  if (!l) return l.error();
  AddLandmark e{std::move(*l), std::nullopt};
  if (auto r = dj::read_optional(j, "index", where, "", dj::unsigned_integer, e.index); !r)
    return r.error();
  return LandmarkEdit{std::move(e)};
}

Expected<LandmarkEdit> remove_from_json(const json& j, std::string_view where) {
  if (auto k = dj::only_keys(j, {"op", "id"}, where, ""); !k) return k.error();
  auto id = edit_id(j, where);
  if (!id) return id.error();
  return LandmarkEdit{RemoveLandmark{*id}};
}

Expected<LandmarkEdit> move_from_json(const json& j, std::string_view where) {
  if (auto k = dj::only_keys(j, {"op", "id", "to_um", "point"}, where, ""); !k) return k.error();
  auto id = edit_id(j, where);
  if (!id) return id.error();
  auto p = dj::read_required(j, "to_um", where, "", dj::vec3, "[x, y, z] in LPS µm");
  if (!p) return p.error();
  MoveLandmark e{*id, *p, 0};
  if (auto r = dj::read_optional(j, "point", where, "", dj::unsigned_integer, e.point); !r)
    return r.error();
  return LandmarkEdit{e};
}

Expected<LandmarkEdit> rename_from_json(const json& j, std::string_view where) {
  if (auto k = dj::only_keys(j, {"op", "id", "label"}, where, ""); !k) return k.error();
  auto id = edit_id(j, where);
  if (!id) return id.error();
  auto s = dj::read_required(j, "label", where, "", dj::string, "a string");
  if (!s) return s.error();
  return LandmarkEdit{RenameLandmark{*id, *s}};
}

Expected<LandmarkEdit> set_visibility_from_json(const json& j, std::string_view where) {
  if (auto k = dj::only_keys(j, {"op", "id", "visible"}, where, ""); !k) return k.error();
  auto id = edit_id(j, where);
  if (!id) return id.error();
  auto b = dj::read_required(j, "visible", where, "", dj::boolean, "true or false");
  if (!b) return b.error();
  return LandmarkEdit{SetVisibility{*id, *b}};
}

Expected<LandmarkEdit> set_description_from_json(const json& j, std::string_view where) {
  if (auto k = dj::only_keys(j, {"op", "id", "description"}, where, ""); !k) return k.error();
  auto id = edit_id(j, where);
  if (!id) return id.error();
  SetDescription e{*id, std::nullopt};
  // null clears the description.
  if (const json* v = dj::member(j, "description"); v && !v->is_null()) {
    auto s = dj::string(*v, where, "/description");
    if (!s) return s.error();
    e.description = *s;
  }
  return LandmarkEdit{e};
}

}  // namespace

Expected<LandmarkEdit> landmark_edit_from_json(const json& j, std::string_view where) {
  if (!j.is_object()) return dj::json_error(where, "", "not an object", "an edit object");
  auto name = dj::read_required(j, "op", where, "", dj::string, kEditOps);
  if (!name) return name.error();
  if (*name == "add") return add_from_json(j, where);
  if (*name == "remove") return remove_from_json(j, where);
  if (*name == "move") return move_from_json(j, where);
  if (*name == "rename") return rename_from_json(j, where);
  if (*name == "set_visibility") return set_visibility_from_json(j, where);
  if (*name == "set_description") return set_description_from_json(j, where);
  return dj::json_error(where, "/op", "unknown edit '" + *name + "'", kEditOps);
}

}  // namespace boodle::landmarks
