#include "boodle/app/landmarks.hpp"

#include "boodle/scans/scans.hpp"

namespace boodle::app {
namespace {

namespace lm = landmarks;

// Warnings for landmarks outside the state's volume (they are kept).
std::vector<std::string> outside_warnings(const OpenState& s, const StateRef& ref,
                                          const lm::LandmarkSet& set) {
  auto scan = scans::load_scan(s.project, ref.series, ref.index);
  if (!scan) return {"cannot check landmarks against the volume: " + scan.error().message()};
  std::vector<std::string> warnings;
  for (const auto& w : lm::check_inside(set, lm::bounds_of(scan->grey.geometry)))
    warnings.push_back(s.name + ", set '" + set.name + "', landmark " +
                       std::to_string(w.landmark_id) + " '" + w.label + "': " + w.message);
  return warnings;
}

// The landmark named by id or label.
Expected<std::uint64_t> resolve_landmark(const lm::LandmarkSet& set,
                                         const EditLandmarksRequest& r, std::string_view action) {
  if (r.id) {
    if (set.find(*r.id) == nullptr)
      return make_error(ErrorCode::kNotFound, "--id",
                        "no landmark with id " + std::to_string(*r.id) + " in set '" + set.name + "'",
                        "an id from 'boodle landmarks list'");
    return *r.id;
  }
  if (!r.label.empty()) {
    const auto* l = set.find_label(r.label);
    if (l == nullptr)
      return make_error(ErrorCode::kNotFound, "--label",
                        "no landmark labelled '" + r.label + "' in set '" + set.name + "'",
                        "a label from 'boodle landmarks list'");
    return l->id;
  }
  return make_error(ErrorCode::kInvalidArgument, std::string(action), "which landmark?",
                    "--id N or --label L");
}

const char* action_name(LandmarkEditKind kind) {
  switch (kind) {
    case LandmarkEditKind::kAdd: return "add";
    case LandmarkEditKind::kMove: return "move";
    case LandmarkEditKind::kRename: return "rename";
    case LandmarkEditKind::kRemove: return "remove";
    case LandmarkEditKind::kShow: return "show";
    case LandmarkEditKind::kHide: return "hide";
  }
  return "edit";
}

// The edits of one request against the current set (empty: nothing to change).
Expected<std::vector<lm::LandmarkEdit>> edits_for(const lm::LandmarkSet& set,
                                                  const EditLandmarksRequest& r) {
  using Kind = LandmarkEditKind;
  const std::string action = action_name(r.kind);
  if (r.kind == Kind::kAdd) {
    if (r.label.empty() || !r.position_um)
      return make_error(ErrorCode::kInvalidArgument, "landmarks add", "missing --label or --at",
                        "--label NAME --at x,y,z (LPS; bare numbers µm)");
    auto l = lm::make_point(r.label, *r.position_um);
    if (!r.description.empty()) l.description = r.description;
    return std::vector<lm::LandmarkEdit>{lm::AddLandmark{l, std::nullopt}};
  }
  const bool visible = r.kind == Kind::kShow;
  std::vector<lm::LandmarkEdit> edits;
  if ((r.kind == Kind::kShow || r.kind == Kind::kHide) && r.all) {
    for (const auto& l : set.landmarks) edits.push_back(lm::SetVisibility{l.id, visible});
    return edits;
  }
  auto id = resolve_landmark(set, r, action);
  if (!id) return id.error();
  switch (r.kind) {
    case Kind::kShow:
    case Kind::kHide: edits.push_back(lm::SetVisibility{*id, visible}); break;
    case Kind::kMove:
      if (!r.position_um)
        return make_error(ErrorCode::kInvalidArgument, "landmarks move", "missing --to",
                          "--to x,y,z (LPS; bare numbers µm)");
      edits.push_back(lm::MoveLandmark{*id, *r.position_um, r.point});
      break;
    case Kind::kRename:
      if (r.new_label.empty())
        return make_error(ErrorCode::kInvalidArgument, "landmarks rename", "missing --new-label",
                          "--new-label NAME");
      edits.push_back(lm::RenameLandmark{*id, r.new_label});
      break;
    case Kind::kRemove: edits.push_back(lm::RemoveLandmark{*id}); break;
    case Kind::kAdd: break;  // handled above
  }
  return edits;
}

// The set an edit applies to; an add to a set that does not exist yet stores it empty first.
Expected<lm::LandmarkSet> set_to_edit(OpenState& s, const std::string& name, LandmarkEditKind kind,
                                      bool& created) {
  if (kind != LandmarkEditKind::kAdd) return s.project.load_landmark_set(s.state.id, name);
  auto found = s.project.find_landmark_set(s.state.id, name);
  if (!found) return found.error();
  if (*found) return std::move(**found);
  lm::LandmarkSet empty;
  empty.name = name;
  if (auto saved = s.project.save_landmark_set(s.state.id, empty, false); !saved)
    return saved.error();
  created = true;
  return empty;
}

Expected<LandmarkEditResult> undo_or_redo(const StateRef& ref, const std::string& set, bool redo) {
  auto s = open_state(ref);
  if (!s) return s.error();
  auto name = resolve_set(*s, set);
  if (!name) return name.error();
  auto o = redo ? s->project.redo_landmark_edit(s->state.id, *name)
                : s->project.undo_landmark_edit(s->state.id, *name);
  if (!o) return o.error();
  return LandmarkEditResult{s->name, std::move(*o), true, {}};
}

}  // namespace

std::optional<LandmarkEditKind> landmark_edit_kind(std::string_view name) {
  for (auto kind : {LandmarkEditKind::kAdd, LandmarkEditKind::kMove, LandmarkEditKind::kRename,
                    LandmarkEditKind::kRemove, LandmarkEditKind::kShow, LandmarkEditKind::kHide})
    if (name == action_name(kind)) return kind;
  return std::nullopt;
}

Expected<LandmarkSetList> list_landmark_sets(const StateRef& ref) {
  return on_state<LandmarkSetList>(
      ref, [](const OpenState& s) { return s.project.list_landmark_sets(s.state.id); });
}

Expected<lm::LandmarkSet> load_landmark_set(const StateRef& ref, const std::string& set) {
  auto s = open_state(ref);
  if (!s) return s.error();
  return s->project.load_landmark_set(s->state.id, set);
}

Expected<LandmarkSetResult> import_landmarks(const ImportLandmarksRequest& r) {
  auto s = open_state(r.state);
  if (!s) return s.error();
  if (r.file.empty())
    return make_error(ErrorCode::kInvalidArgument, "landmarks import", "no FILE given",
                      "a .mrk.json, .fcsv, .pts, .tag, .tps or Morphologika .txt file");
  std::vector<std::string> warnings;
  auto set = lm::read_landmarks(r.file, r.read, &warnings);
  if (!set) return set.error();
  if (!r.set.empty()) set->name = r.set;
  for (auto& w : outside_warnings(*s, r.state, *set)) warnings.push_back(std::move(w));
  if (auto saved = s->project.save_landmark_set(s->state.id, *set, r.replace); !saved)
    return saved.error();
  return LandmarkSetResult{s->name, std::move(*set), std::move(warnings)};
}

Expected<LandmarkEditResult> edit_landmarks(const EditLandmarksRequest& r) {
  auto s = open_state(r.state);
  if (!s) return s.error();
  auto name = resolve_set(*s, r.set);
  if (!name) return name.error();
  // Build the edits against the current set, then apply them in one store transaction.
  bool created = false;
  auto set = set_to_edit(*s, *name, r.kind, created);
  if (!set) return set.error();
  // A set made for this add goes again when the add fails, so nothing is left behind.
  auto failed = [&](const Error& e) -> Expected<LandmarkEditResult> {
    if (created) (void)s->project.delete_landmark_set(s->state.id, *name);
    return e;
  };
  auto edits = edits_for(*set, r);
  if (!edits) return failed(edits.error());
  LandmarkEditResult result{s->name, {}, false, {}};
  if (edits->empty()) {
    result.outcome.set = std::move(*set);
    return result;
  }
  auto o = s->project.edit_landmark_set(s->state.id, *name, *edits);
  if (!o) return failed(o.error());
  result.outcome = std::move(*o);
  result.changed = true;
  if (r.kind == LandmarkEditKind::kAdd || r.kind == LandmarkEditKind::kMove)
    result.warnings = outside_warnings(*s, r.state, result.outcome.set);
  return result;
}

Expected<LandmarkEditResult> undo_landmark_edit(const StateRef& state, const std::string& set) {
  return undo_or_redo(state, set, /*redo=*/false);
}

Expected<LandmarkEditResult> redo_landmark_edit(const StateRef& state, const std::string& set) {
  return undo_or_redo(state, set, /*redo=*/true);
}

Expected<ExportLandmarksResult> export_landmarks(const ExportLandmarksRequest& r) {
  auto s = open_state(r.state);
  if (!s) return s.error();
  auto name = resolve_set(*s, r.set);
  if (!name) return name.error();
  if (r.file.empty())
    return make_error(ErrorCode::kInvalidArgument, "landmarks export", "no FILE given",
                      "an output path such as out.mrk.json or out.fcsv");
  auto set = s->project.load_landmark_set(s->state.id, *name);
  if (!set) return set.error();
  if (auto w = lm::write_landmarks(*set, r.file, r.write); !w) return w.error();
  return ExportLandmarksResult{set->name, set->size(), r.file};
}

Expected<CopyLandmarksResult> copy_landmarks(const CopyLandmarksRequest& r) {
  auto s = open_state(r.from);
  if (!s) return s.error();
  auto name = resolve_set(*s, r.set);
  if (!name) return name.error();
  if (r.to.index < 0)
    return make_error(ErrorCode::kInvalidArgument, "--to-index", "missing",
                      "the index of the state to copy the set to");
  auto set = s->project.load_landmark_set(s->state.id, *name);
  if (!set) return set.error();
  auto t = open_state(r.to);
  if (!t) return t.error();
  auto copy = lm::copy_landmark_set(*set, r.to_set.empty() ? set->name : r.to_set);
  auto warnings = outside_warnings(*t, r.to, copy);
  if (auto saved = t->project.save_landmark_set(t->state.id, copy, r.replace); !saved)
    return saved.error();
  return CopyLandmarksResult{s->name, t->name, set->name, std::move(copy), std::move(warnings)};
}

}  // namespace boodle::app
