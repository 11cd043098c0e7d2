#include "boodle/app/selections.hpp"

#include "boodle/landmarks/voxel_index.hpp"
#include "boodle/scans/scans.hpp"

namespace boodle::app {
namespace {

namespace lm = landmarks;
using Mode = SelectionMode;

// Labels or ids, in order.
Expected<std::vector<std::uint64_t>> landmark_ids(const lm::LandmarkSet& set,
                                                  const std::vector<std::string>& names) {
  std::vector<std::uint64_t> ids;
  for (const auto& item : names) {
    const lm::Landmark* l = set.find_label(item);
    if (l == nullptr && !item.empty() && item.find_first_not_of("0123456789") == std::string::npos)
      l = set.find(std::stoull(item));
    if (l == nullptr)
      return make_error(ErrorCode::kNotFound, "--landmarks",
                        "no landmark '" + item + "' in set '" + set.name + "'",
                        "labels or ids from 'boodle landmarks list'");
    ids.push_back(l->id);
  }
  return ids;
}

Expected<lm::SelectionSpec> sphere_or_knn_spec(const SelectRequest& r, const lm::LandmarkSet& set) {
  lm::SelectionSpec spec;
  if (!r.landmarks.empty()) {
    auto ids = landmark_ids(set, r.landmarks);
    if (!ids) return ids.error();
    spec.landmark_ids = *ids;
  }
  spec.mode = r.mode;
  if (r.mode == Mode::kSphere) {
    if (!r.radius_um)
      return make_error(ErrorCode::kInvalidArgument, "--radius", "missing",
                        "a length such as 0.2mm, 200um or 200 (µm)");
    spec.radius_um = *r.radius_um;
    spec.curve_step_um = r.curve_step_um;
  } else {
    if (r.k == 0)
      return make_error(ErrorCode::kInvalidArgument, "--k", "missing or 0",
                        "the number of nearest voxels per landmark, >= 1");
    spec.k = r.k;
  }
  return spec;
}

Expected<lm::SelectionSpec> polygon_spec(const SelectRequest& r, const lm::LandmarkSet* set) {
  lm::SelectionSpec spec;
  spec.mode = Mode::kPolygon;
  if (!r.pins_um.empty()) {
    spec.pins_um = r.pins_um;
  } else if (!r.landmarks.empty() && set != nullptr) {
    auto ids = landmark_ids(*set, r.landmarks);
    if (!ids) return ids.error();
    const lm::Landmark* first = set->find(ids->front());
    if (ids->size() == 1 && first->kind == lm::LandmarkKind::kClosedCurve) {
      spec.polygon_landmark = first->id;
    } else {
      for (auto id : *ids) spec.pins_um.push_back(set->find(id)->position_um());
    }
  } else {
    return make_error(ErrorCode::kInvalidArgument, "select polygon", "no pins",
                      "--pins \"x,y,z;x,y,z;x,y,z\" or --landmarks a,b,c (or one closed curve)");
  }
  spec.view_dir = r.view_dir;
  spec.depth_min_um = r.depth_min_um;
  spec.depth_max_um = r.depth_max_um;
  spec.slice_thickness_um = r.slice_thickness_um;
  return spec;
}

// Union, intersection or difference of two stored selections.
Expected<void> combine(const OpenState& s, const SelectRequest& r, store::StoredSelection& out) {
  if (r.a.empty() || r.b.empty())
    return make_error(ErrorCode::kInvalidArgument, "select combine", "missing --a or --b",
                      "--a S1 --b S2: two stored selections");
  auto sa = s.project.load_selection(s.state.id, r.a);
  if (!sa) return sa.error();
  auto sb = s.project.load_selection(s.state.id, r.b);
  if (!sb) return sb.error();
  out.spec.mode = r.mode;
  out.spec.operands = {sa->spec, sb->spec};
  out.landmark_set = sa->landmark_set == sb->landmark_set ? sa->landmark_set : "";
  out.result = r.mode == Mode::kUnion ? lm::selection_union(sa->result, sb->result)
               : r.mode == Mode::kIntersection
                   ? lm::selection_intersection(sa->result, sb->result)
                   : lm::selection_difference(sa->result, sb->result);
  return ok();
}

// Sphere, knn or polygon about the landmarks (or free pins) over the state's voxel cloud.
Expected<void> from_landmarks(const OpenState& s, const SelectRequest& r,
                              const preprocess::VoxelCloud& cloud, store::StoredSelection& out) {
  std::optional<lm::LandmarkSet> set;
  if (r.mode != Mode::kPolygon || r.pins_um.empty()) {
    auto name = resolve_set(s, r.set);
    if (!name) return name.error();
    auto loaded = s.project.load_landmark_set(s.state.id, *name);
    if (!loaded) return loaded.error();
    set = std::move(*loaded);
    out.landmark_set = set->name;
  }
  auto spec = r.mode == Mode::kPolygon ? polygon_spec(r, set ? &*set : nullptr)
                                       : sphere_or_knn_spec(r, *set);
  if (!spec) return spec.error();
  out.spec = *spec;
  const lm::VoxelIndex index(cloud);
  auto result = lm::evaluate(out.spec, index, set ? *set : lm::LandmarkSet{});
  if (!result) return result.error();
  out.result = std::move(*result);
  return ok();
}

Expected<void> require_name(const std::string& name) {
  if (!name.empty()) return ok();
  return make_error(ErrorCode::kInvalidArgument, "--name", "missing",
                    "the selection's name, e.g. --name bud");
}

// The request evaluated over the state's voxel cloud, with its stats; nothing is stored.
Expected<store::StoredSelection> evaluate_request(const OpenState& s, const SelectRequest& r) {
  auto scan = state_scan(s, r.state, r.cache);
  if (!scan) return scan.error();
  store::StoredSelection out;
  out.name = r.name;
  auto made =
      is_combination(r.mode) ? combine(s, r, out) : from_landmarks(s, r, (*scan)->cloud, out);
  if (!made) return made.error();
  out.stats = lm::selection_stats(out.result, (*scan)->cloud);
  return out;
}

}  // namespace

std::optional<SelectionMode> selection_mode(std::string_view name) {
  static constexpr std::pair<std::string_view, Mode> kModes[] = {
      {"sphere", Mode::kSphere},
      {"knn", Mode::kKnn},
      {"polygon", Mode::kPolygon},
      {"union", Mode::kUnion},
      {"intersection", Mode::kIntersection},
      {"difference", Mode::kDifference}};
  for (const auto& [n, mode] : kModes)
    if (n == name) return mode;
  return std::nullopt;
}

bool is_combination(SelectionMode mode) {
  return mode == Mode::kUnion || mode == Mode::kIntersection || mode == Mode::kDifference;
}

Expected<SelectionResult> make_selection(const SelectRequest& r) {
  auto s = open_state(r.state);
  if (!s) return s.error();
  if (auto n = require_name(r.name); !n) return n.error();
  auto stored = evaluate_request(*s, r);
  if (!stored) return stored.error();
  if (stored->result.empty())
    return make_error(ErrorCode::kInvalidArgument, "selection '" + r.name + "' of " + s->name,
                      "the selection is empty: no tissue voxel matched, so nothing was stored",
                      "a larger --radius or --k, or landmarks/pins over the tissue");
  if (auto saved = s->project.save_selection(s->state.id, *stored, r.replace); !saved)
    return saved.error();
  return SelectionResult{s->name,
                         {stored->name, stored->landmark_set, stored->spec, stored->stats, {}}};
}

Expected<LoadedSelection> preview_selection(const SelectRequest& r) {
  auto s = open_state(r.state);
  if (!s) return s.error();
  auto evaluated = evaluate_request(*s, r);
  if (!evaluated) return evaluated.error();
  return LoadedSelection{s->name, std::move(*evaluated)};
}

Expected<SelectionList> list_selections(const StateRef& ref) {
  return on_state<SelectionList>(
      ref, [](const OpenState& s) { return s.project.list_selections(s.state.id); });
}

Expected<LoadedSelection> load_selection(const StateRef& ref, const std::string& name) {
  return on_state<LoadedSelection>(ref, [&](const OpenState& s) -> Expected<store::StoredSelection> {
    if (auto n = require_name(name); !n) return n.error();
    return s.project.load_selection(s.state.id, name);
  });
}

Expected<void> delete_selection(const StateRef& ref, const std::string& name) {
  auto s = open_state(ref);
  if (!s) return s.error();
  if (auto n = require_name(name); !n) return n.error();
  return s->project.delete_selection(s->state.id, name);
}

}  // namespace boodle::app
