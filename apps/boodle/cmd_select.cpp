// boodle select: voxel selections from landmarks (sphere, k nearest, polygon), their union,
// intersection and difference, stored by name in the state.
#include <cstdio>

#include "boodle/app/json.hpp"
#include "boodle/app/selections.hpp"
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

// The mode, with --op for combine; nullopt for an unknown mode.
Expected<std::optional<Mode>> mode_of(const SelectArgs& a) {
  if (a.mode != "combine") {
    auto mode = app::selection_mode(a.mode);
    // The set operations are named by --op, not as modes of their own.
    return mode && app::is_combination(*mode) ? std::optional<Mode>() : mode;
  }
  auto op = app::selection_mode(a.op);
  if (!op || !app::is_combination(*op))
    return make_error(ErrorCode::kInvalidArgument, "--op", "'" + a.op + "' is unknown",
                      "union, intersection or difference");
  return op;
}

// The polygon's flags: --pins, --view-dir, --depth, --slice-thickness.
Expected<void> polygon_flags(const SelectArgs& a, app::SelectRequest& r) {
  for (const auto& pin : split_list(a.pins, ';')) {
    auto p = parse_point_um(pin, "--pins");
    if (!p) return p.error();
    r.pins_um.push_back(*p);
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
    r.view_dir = d;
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
    r.depth_min_um = *lo;
    r.depth_max_um = *hi;
  }
  auto t = optional_length(a.slice_thickness, "--slice-thickness");
  if (!t) return t.error();
  r.slice_thickness_um = *t;
  return ok();
}

// The request from the flags (each mode reads its own).
Expected<app::SelectRequest> to_request(const SelectArgs& a, Mode mode) {
  app::SelectRequest r;
  r.state = state_ref(a.state);
  r.name = a.name;
  r.mode = mode;
  r.set = a.set;
  r.landmarks = split_list(a.landmarks);
  r.k = a.k;
  r.a = a.a;
  r.b = a.b;
  r.replace = a.replace;
  if (mode == Mode::kSphere) {
    auto radius = optional_length(a.radius, "--radius");
    if (!radius) return radius.error();
    r.radius_um = *radius;
    auto step = optional_length(a.curve_step, "--curve-step");
    if (!step) return step.error();
    r.curve_step_um = *step;
  } else if (mode == Mode::kPolygon) {
    if (auto p = polygon_flags(a, r); !p) return p.error();
  }
  return r;
}

void print_stats(const std::string& name, const std::string& state,
                 const lm::SelectionStats& stats) {
  std::printf("selection '%s' of %s: %zu voxels, mean grey %.1f\n", name.c_str(), state.c_str(),
              stats.voxel_count, stats.mean_grey);
  for (const auto& p : stats.per_source)
    std::printf("  %4llu %-20s %8zu voxels\n", static_cast<unsigned long long>(p.landmark_id),
                p.label.c_str(), p.voxel_count);
}

int list(const SelectArgs& a) {
  auto list = app::list_selections(state_ref(a.state));
  if (!list) return report(list.error());
  if (a.json) {
    print_json(app::to_json(*list));
    return 0;
  }
  std::printf("selections of %s:\n", list->state_name.c_str());
  for (const auto& i : list->selections)
    std::printf("  %-20s %-12s %9zu voxels  mean grey %8.1f  set '%s'\n", i.name.c_str(),
                lm::to_json(i.spec).value("mode", "").c_str(), i.stats.voxel_count,
                i.stats.mean_grey, i.landmark_set.c_str());
  if (list->selections.empty()) std::printf("  (none)\n");
  return 0;
}

int show(const SelectArgs& a) {
  auto sel = app::load_selection(state_ref(a.state), a.name);
  if (!sel) return report(sel.error());
  if (a.json) print_json(app::to_json(*sel));
  else print_stats(sel->selection.name, sel->state_name, sel->selection.stats);
  return 0;
}

int run(const SelectArgs& a) {
  if (a.mode == "list") return list(a);
  if (a.mode == "show") return show(a);
  if (a.mode == "delete") {
    if (auto r = app::delete_selection(state_ref(a.state), a.name); !r) return report(r.error());
    std::printf("deleted selection '%s' of %s\n", a.name.c_str(), state_ref(a.state).name().c_str());
    return 0;
  }
  auto mode = mode_of(a);
  if (!mode) return report(mode.error());
  if (!*mode)
    return report(make_error(ErrorCode::kInvalidArgument, "select", "unknown mode '" + a.mode + "'",
                             std::string("one of: ") + kModes));
  auto request = to_request(a, **mode);
  if (!request) return report(request.error());
  auto made = app::make_selection(*request);
  if (!made) return report(made.error());
  if (a.json) print_json(app::to_json(*made));
  else print_stats(made->info.name, made->state_name, made->info.stats);
  return 0;
}

}  // namespace

// The --help footer.
constexpr const char* kExamples = R"(Examples:
  boodle select sphere --project p --series phantom --index 0 --radius 0.05mm --name around
  boodle select knn --project p --series phantom --index 0 --k 500 --landmarks apex,core --name near
  boodle select polygon --project p --series phantom --index 0 --pins "100,100,128;200,100,128;150,200,128" --view-dir 0,0,1 --name prism
  boodle select polygon --project p --series phantom --index 0 --landmarks apex,left_bud,right_bud --slice-thickness 20um --name slab
  boodle select combine --project p --series phantom --index 0 --op difference --a around --b near --name shell
  boodle select list --project p --series phantom --index 0 --json
Each selection reports its voxel count, mean grey value and count per source landmark.)";

void register_select(CLI::App& root, Registry& registry) {
  auto args = std::make_shared<SelectArgs>();
  auto* cmd = add_command(
      root, registry, args, run, kExamples, "select",
      "Select voxels from landmarks (sphere, knn, polygon), combine and list selections.");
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
}

}  // namespace boodle::cli
