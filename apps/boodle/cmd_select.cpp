// boodle select: voxel selections from landmarks (sphere, k nearest, polygon), their union,
// intersection and difference, stored by name in the state.
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>

#include "boodle/landmarks/voxel_index.hpp"
#include "boodle/scans/scans.hpp"
#include "commands.hpp"
#include "state_args.hpp"

namespace boodle::cli {
namespace {

namespace lm = landmarks;
using Mode = lm::SelectionSpec::Mode;

struct SelectArgs {
  StateArgs state;
  std::string mode, name, set, landmarks, radius, curve_step, pins, view_dir, depth,
      slice_thickness, op, a, b;
  std::size_t k = 0;
  bool replace = false, json = false;
};

constexpr const char* kModes = "sphere, knn, polygon, combine, list, show, delete";

// --landmarks "a,b,3": labels or ids, in order.
Expected<std::vector<std::uint64_t>> landmark_ids(const lm::LandmarkSet& set,
                                                  const std::string& list) {
  std::vector<std::uint64_t> ids;
  for (const auto& item : split_list(list)) {
    const lm::Landmark* l = set.find_label(item);
    if (l == nullptr && item.find_first_not_of("0123456789") == std::string::npos)
      l = set.find(std::stoull(item));
    if (l == nullptr)
      return make_error(ErrorCode::kNotFound, "--landmarks",
                        "no landmark '" + item + "' in set '" + set.name + "'",
                        "labels or ids from 'boodle landmarks list'");
    ids.push_back(l->id);
  }
  return ids;
}

Expected<std::optional<double>> optional_length(const std::string& text, std::string_view flag) {
  if (text.empty()) return std::optional<double>();
  auto v = parse_length_um(text, flag);
  if (!v) return v.error();
  return std::optional<double>(*v);
}

// The spec for sphere/knn/polygon from the flags.
Expected<lm::SelectionSpec> spec_from_args(const SelectArgs& a, const lm::LandmarkSet* set) {
  lm::SelectionSpec spec;
  if (a.mode == "sphere" || a.mode == "knn") {
    if (!a.landmarks.empty()) {
      auto ids = landmark_ids(*set, a.landmarks);
      if (!ids) return ids.error();
      spec.landmark_ids = *ids;
    }
    if (a.mode == "sphere") {
      spec.mode = Mode::kSphere;
      if (a.radius.empty())
        return make_error(ErrorCode::kInvalidArgument, "--radius", "missing",
                          "a length such as 0.2mm, 200um or 200 (µm)");
      auto r = parse_length_um(a.radius, "--radius");
      if (!r) return r.error();
      spec.radius_um = *r;
      auto step = optional_length(a.curve_step, "--curve-step");
      if (!step) return step.error();
      spec.curve_step_um = *step;
    } else {
      spec.mode = Mode::kKnn;
      if (a.k == 0)
        return make_error(ErrorCode::kInvalidArgument, "--k", "missing or 0",
                          "the number of nearest voxels per landmark, >= 1");
      spec.k = a.k;
    }
    return spec;
  }
  spec.mode = Mode::kPolygon;
  if (!a.pins.empty()) {
    for (const auto& pin : split_list(a.pins, ';')) {
      auto p = parse_point_um(pin, "--pins");
      if (!p) return p.error();
      spec.pins_um.push_back(*p);
    }
  } else if (!a.landmarks.empty() && set != nullptr) {
    auto ids = landmark_ids(*set, a.landmarks);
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
  if (!a.view_dir.empty()) {
    const auto parts = split_list(a.view_dir);
    if (parts.size() != 3)
      return make_error(ErrorCode::kInvalidArgument, "--view-dir", "needs three numbers",
                        "a direction x,y,z in LPS, e.g. 0,0,1");
    Eigen::Vector3d d;
    for (int i = 0; i < 3; ++i) {
      auto v = parse_number(parts[static_cast<std::size_t>(i)], "--view-dir");
      if (!v) return v.error();
      d[i] = *v;
    }
    spec.view_dir = d;
  }
  if (!a.depth.empty()) {
    const auto comma = a.depth.find(',');
    if (comma == std::string::npos)
      return make_error(ErrorCode::kInvalidArgument, "--depth", "needs MIN,MAX",
                        "two lengths, either may be empty: -50um,50um or ,100");
    auto lo = optional_length(a.depth.substr(0, comma), "--depth");
    if (!lo) return lo.error();
    auto hi = optional_length(a.depth.substr(comma + 1), "--depth");
    if (!hi) return hi.error();
    spec.depth_min_um = *lo;
    spec.depth_max_um = *hi;
  }
  auto t = optional_length(a.slice_thickness, "--slice-thickness");
  if (!t) return t.error();
  spec.slice_thickness_um = *t;
  return spec;
}

void print_stats(const std::string& name, const std::string& state,
                 const lm::SelectionStats& stats) {
  std::printf("selection '%s' of %s: %zu voxels, mean grey %.1f\n", name.c_str(), state.c_str(),
              stats.voxel_count, stats.mean_grey);
  for (const auto& p : stats.per_source)
    std::printf("  %4llu %-20s %8zu voxels\n", static_cast<unsigned long long>(p.landmark_id),
                p.label.c_str(), p.voxel_count);
}

int run(const SelectArgs& a) {
  auto opened = open_state(a.state);
  if (!opened) return report(opened.error());
  auto& s = *opened;

  if (a.mode == "list") {
    auto list = s.project.list_selections(s.state.id);
    if (!list) return report(list.error());
    if (a.json) {
      nlohmann::json j = nlohmann::json::array();
      for (const auto& i : *list) j.push_back(store::to_json(i));
      std::cout << j.dump(2) << "\n";
    } else {
      std::printf("selections of %s:\n", s.name.c_str());
      for (const auto& i : *list)
        std::printf("  %-20s %-12s %9zu voxels  mean grey %8.1f  set '%s'\n", i.name.c_str(),
                    lm::to_json(i.spec).value("mode", "").c_str(), i.stats.voxel_count,
                    i.stats.mean_grey, i.landmark_set.c_str());
      if (list->empty()) std::printf("  (none)\n");
    }
    return 0;
  }
  if (a.name.empty())
    return report(make_error(ErrorCode::kInvalidArgument, "--name", "missing",
                             "the selection's name, e.g. --name bud"));
  if (a.mode == "show") {
    auto sel = s.project.load_selection(s.state.id, a.name);
    if (!sel) return report(sel.error());
    if (a.json) {
      auto j = store::to_json(store::SelectionInfo{sel->name, sel->landmark_set, sel->spec,
                                                   sel->stats, sel->updated_utc});
      j["voxels"] = sel->result.voxels;
      std::cout << j.dump(2) << "\n";
    } else {
      print_stats(sel->name, s.name, sel->stats);
    }
    return 0;
  }
  if (a.mode == "delete") {
    if (auto r = s.project.delete_selection(s.state.id, a.name); !r) return report(r.error());
    std::printf("deleted selection '%s' of %s\n", a.name.c_str(), s.name.c_str());
    return 0;
  }

  auto scan = scans::load_scan(s.project, a.state.series, a.state.index);
  if (!scan) return report(scan.error());
  const auto& cloud = scan->cloud;
  store::StoredSelection stored;
  stored.name = a.name;
  if (a.mode == "combine") {
    Mode op;
    if (a.op == "union") op = Mode::kUnion;
    else if (a.op == "intersection") op = Mode::kIntersection;
    else if (a.op == "difference") op = Mode::kDifference;
    else
      return report(make_error(ErrorCode::kInvalidArgument, "--op", "'" + a.op + "' is unknown",
                               "union, intersection or difference"));
    if (a.a.empty() || a.b.empty())
      return report(make_error(ErrorCode::kInvalidArgument, "select combine", "missing --a or --b",
                               "--a S1 --b S2: two stored selections"));
    auto sa = s.project.load_selection(s.state.id, a.a);
    if (!sa) return report(sa.error());
    auto sb = s.project.load_selection(s.state.id, a.b);
    if (!sb) return report(sb.error());
    stored.spec.mode = op;
    stored.spec.operands = {sa->spec, sb->spec};
    stored.landmark_set = sa->landmark_set == sb->landmark_set ? sa->landmark_set : "";
    stored.result = op == Mode::kUnion          ? lm::selection_union(sa->result, sb->result)
                    : op == Mode::kIntersection ? lm::selection_intersection(sa->result, sb->result)
                                                : lm::selection_difference(sa->result, sb->result);
  } else if (a.mode == "sphere" || a.mode == "knn" || a.mode == "polygon") {
    std::optional<lm::LandmarkSet> set;
    const bool needs_set = a.mode != "polygon" || a.pins.empty();
    if (needs_set) {
      auto name = resolve_set(s, a.set);
      if (!name) return report(name.error());
      auto loaded = s.project.load_landmark_set(s.state.id, *name);
      if (!loaded) return report(loaded.error());
      set = std::move(*loaded);
      stored.landmark_set = set->name;
    }
    auto spec = spec_from_args(a, set ? &*set : nullptr);
    if (!spec) return report(spec.error());
    stored.spec = *spec;
    const lm::VoxelIndex index(cloud);
    auto result = lm::evaluate(stored.spec, index, set ? *set : lm::LandmarkSet{});
    if (!result) return report(result.error());
    stored.result = std::move(*result);
  } else {
    return report(make_error(ErrorCode::kInvalidArgument, "select", "unknown mode '" + a.mode + "'",
                             std::string("one of: ") + kModes));
  }
  if (stored.result.empty())
    return report(make_error(ErrorCode::kInvalidArgument, "selection '" + a.name + "' of " + s.name,
                             "the selection is empty: no tissue voxel matched, so nothing was "
                             "stored",
                             "a larger --radius or --k, or landmarks/pins over the tissue"));
  stored.stats = lm::selection_stats(stored.result, cloud);
  if (auto r = s.project.save_selection(s.state.id, stored, a.replace); !r)
    return report(r.error());
  if (a.json) {
    std::cout << store::to_json(store::SelectionInfo{stored.name, stored.landmark_set, stored.spec,
                                                     stored.stats, {}})
                     .dump(2)
              << "\n";
  } else {
    print_stats(stored.name, s.name, stored.stats);
  }
  return 0;
}

}  // namespace

void register_select(CLI::App& root, Registry& registry) {
  auto args = std::make_shared<SelectArgs>();
  auto* cmd = root.add_subcommand(
      "select", "Select voxels from landmarks (sphere, knn, polygon), combine and list selections.");
  cmd->add_option("mode", args->mode, kModes)->required();
  add_state_options(cmd, args->state);
  cmd->add_option("--name", args->name, "the selection's name");
  cmd->add_option("--set", args->set, "landmark set (default: the state's only set)");
  cmd->add_option("--landmarks", args->landmarks,
                  "labels or ids: sphere/knn: which landmarks (default all); polygon: the pins");
  cmd->add_option("--radius", args->radius, "sphere: radius, e.g. 0.2mm, 200um, 200 (µm)");
  cmd->add_option("--curve-step", args->curve_step, "sphere: spacing of samples along curves");
  cmd->add_option("--k", args->k, "knn: voxels per landmark");
  cmd->add_option("--pins", args->pins, "polygon: \"x,y,z;x,y,z;...\" in LPS (bare numbers µm)");
  cmd->add_option("--view-dir", args->view_dir,
                  "polygon: camera direction x,y,z (default: the pins' plane normal)");
  cmd->add_option("--depth", args->depth, "polygon: depth range MIN,MAX about the pins' plane");
  cmd->add_option("--slice-thickness", args->slice_thickness,
                  "polygon on a slice: select within this thickness");
  cmd->add_option("--op", args->op, "combine: union, intersection or difference");
  cmd->add_option("--a", args->a, "combine: the first selection");
  cmd->add_option("--b", args->b, "combine: the second selection");
  cmd->add_flag("--replace", args->replace, "overwrite a selection of the same name");
  cmd->add_flag("--json", args->json, "print JSON");
  cmd->footer(
      "Examples:\n"
      "  boodle select sphere --project p --series phantom --index 0 --radius 0.05mm --name around\n"
      "  boodle select knn --project p --series phantom --index 0 --k 500 --landmarks apex,core --name near\n"
      "  boodle select polygon --project p --series phantom --index 0 --pins \"100,100,128;200,100,128;150,200,128\" --view-dir 0,0,1 --name prism\n"
      "  boodle select polygon --project p --series phantom --index 0 --landmarks apex,left_bud,right_bud --slice-thickness 20um --name slab\n"
      "  boodle select combine --project p --series phantom --index 0 --op difference --a around --b near --name shell\n"
      "  boodle select list --project p --series phantom --index 0 --json\n"
      "Each selection reports its voxel count, mean grey value and count per source landmark.");
  registry.add(cmd, [args]() -> int { return run(*args); });
}

}  // namespace boodle::cli
