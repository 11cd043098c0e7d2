// boodle landmarks: import, list, edit (with undo/redo across invocations), export and copy the
// landmark sets of a simulation state.
#include <cstdio>

#include "boodle/app/json.hpp"
#include "boodle/app/landmarks.hpp"
#include "commands.hpp"
#include "state_args.hpp"

namespace boodle::cli {
namespace {

namespace lm = landmarks;

struct LandmarksArgs {
  StateArgs state;
  std::string action, file, set, format, unit, coordinate_system, label, new_label, at, to,
      description, to_series, to_set;
  std::optional<std::uint64_t> id;
  std::size_t point = 0;
  int to_index = -1;
  bool all = false, replace = false, json = false;
};

constexpr const char* kActions =
    "import, list, add, move, rename, remove, show, hide, export, copy, undo, redo";

Expected<lm::ReadOptions> read_options(const LandmarksArgs& a) {
  lm::ReadOptions o;
  if (!a.format.empty()) {
    auto f = lm::parse_landmark_format(a.format);
    if (!f) return f.error();
    o.format = *f;
  }
  if (!a.unit.empty()) {
    auto u = parse_length_um("1" + a.unit, "--unit");
    if (!u) return u.error();
    o.unit_um = *u;
  }
  if (!a.coordinate_system.empty()) {
    if (a.coordinate_system == "lps" || a.coordinate_system == "LPS")
      o.coordinate_system = lm::CoordinateSystem::kLps;
    else if (a.coordinate_system == "ras" || a.coordinate_system == "RAS")
      o.coordinate_system = lm::CoordinateSystem::kRas;
    else
      return make_error(ErrorCode::kInvalidArgument, "--coordinate-system",
                        "'" + a.coordinate_system + "' is not a frame", "lps or ras");
  }
  return o;
}

void print_set(const lm::LandmarkSet& set, bool json) {
  if (json) {
    print_json(lm::to_json(set));
    return;
  }
  std::printf("set '%s': %zu landmarks (LPS µm)\n", set.name.c_str(), set.size());
  std::printf("%4s %-16s %-12s %10s %10s %10s %7s\n", "id", "label", "kind", "x", "y", "z",
              "visible");
  for (const auto& l : set.landmarks) {
    const auto& p = l.position_um();
    std::printf("%4llu %-16s %-12s %10.1f %10.1f %10.1f %7s%s%s\n",
                static_cast<unsigned long long>(l.id), l.label.c_str(), lm::to_string(l.kind),
                p.x(), p.y(), p.z(), l.visible ? "yes" : "no",
                l.description ? "  " : "", l.description ? l.description->c_str() : "");
  }
}

void print_outcome(const std::string& what, const app::LandmarkEditResult& r, bool json) {
  if (json) {
    print_json(app::to_json(r));
    return;
  }
  const auto& o = r.outcome;
  std::printf("%s: set '%s' now has %zu landmarks (undo %zu, redo %zu)\n", what.c_str(),
              o.set.name.c_str(), o.set.size(), o.undo_depth, o.redo_depth);
}

int import(const LandmarksArgs& a) {
  app::ImportLandmarksRequest r{state_ref(a.state), a.file, {}, a.set, a.replace};
  if (!a.file.empty()) {
    auto options = read_options(a);
    if (!options) return report(options.error());
    r.read = *options;
  }
  auto imported = app::import_landmarks(r);
  if (!imported) return report(imported.error());
  print_warnings(imported->warnings);
  if (a.json) print_set(imported->set, true);
  else std::printf("imported %zu landmarks into set '%s' of %s\n", imported->set.size(),
                   imported->set.name.c_str(), imported->state_name.c_str());
  return 0;
}

int list(const LandmarksArgs& a) {
  if (!a.set.empty()) {
    auto set = app::load_landmark_set(state_ref(a.state), a.set);
    if (!set) return report(set.error());
    print_set(*set, a.json);
    return 0;
  }
  auto list = app::list_landmark_sets(state_ref(a.state));
  if (!list) return report(list.error());
  if (a.json) {
    print_json(app::to_json(*list));
    return 0;
  }
  std::printf("landmark sets of %s:\n", list->state_name.c_str());
  for (const auto& i : list->sets)
    std::printf("  %-20s %5zu landmarks  undo %zu  redo %zu  %s\n", i.name.c_str(),
                i.landmark_count, i.undo_depth, i.redo_depth, i.updated_utc.c_str());
  if (list->sets.empty()) std::printf("  (none)\n");
  return 0;
}

int export_set(const LandmarksArgs& a) {
  auto ro = read_options(a);
  if (!ro) return report(ro.error());
  app::ExportLandmarksRequest r{state_ref(a.state), a.set, a.file, {}};
  r.write.format = ro->format;
  r.write.unit_um = ro->unit_um;
  r.write.coordinate_system = ro->coordinate_system;
  auto written = app::export_landmarks(r);
  if (!written) return report(written.error());
  std::printf("wrote %zu landmarks of set '%s' to %s\n", written->landmarks, written->set.c_str(),
              written->file.string().c_str());
  return 0;
}

int copy(const LandmarksArgs& a) {
  app::CopyLandmarksRequest r{state_ref(a.state), a.set, state_ref(a.state), a.to_set, a.replace};
  r.to.index = a.to_index;
  if (!a.to_series.empty()) r.to.series = a.to_series;
  auto copied = app::copy_landmarks(r);
  if (!copied) return report(copied.error());
  print_warnings(copied->warnings);
  std::printf("copied %zu landmarks of set '%s' from %s to %s as '%s'\n", copied->copy.size(),
              copied->source_set.c_str(), copied->from_name.c_str(), copied->to_name.c_str(),
              copied->copy.name.c_str());
  return 0;
}

int edit(const LandmarksArgs& a, app::LandmarkEditKind kind) {
  app::EditLandmarksRequest r{.state = state_ref(a.state), .set = a.set, .kind = kind, .id = a.id,
                              .label = a.label, .all = a.all, .position_um = std::nullopt,
                              .point = a.point, .new_label = a.new_label,
                              .description = a.description};
  const std::string& point = kind == app::LandmarkEditKind::kAdd ? a.at : a.to;
  if (!point.empty()) {
    auto p = parse_point_um(point, kind == app::LandmarkEditKind::kAdd ? "--at" : "--to");
    if (!p) return report(p.error());
    r.position_um = *p;
  }
  auto edited = app::edit_landmarks(r);
  if (!edited) return report(edited.error());
  if (!edited->changed) {
    std::printf("nothing to change: set '%s' is empty\n", edited->outcome.set.name.c_str());
    return 0;
  }
  print_warnings(edited->warnings);
  print_outcome(a.action, *edited, a.json);
  return 0;
}

int run(const LandmarksArgs& a) {
  const std::string& act = a.action;
  if (act == "import") return import(a);
  if (act == "list") return list(a);
  if (act == "export") return export_set(a);
  if (act == "copy") return copy(a);
  if (act == "undo" || act == "redo") {
    auto o = act == "undo" ? app::undo_landmark_edit(state_ref(a.state), a.set)
                           : app::redo_landmark_edit(state_ref(a.state), a.set);
    if (!o) return report(o.error());
    print_outcome(act, *o, a.json);
    return 0;
  }
  if (auto kind = app::landmark_edit_kind(act)) return edit(a, *kind);
  return report(make_error(ErrorCode::kInvalidArgument, "landmarks",
                           "unknown action '" + act + "'", std::string("one of: ") + kActions));
}

}  // namespace

// The --help footer.
constexpr const char* kExamples = R"(Examples:
  boodle landmarks import ph/stage0.mrk.json --project p --series phantom --index 0 --set anatomy
  boodle landmarks list --project p --series phantom --index 0 [--set anatomy] [--json]
  boodle landmarks add --project p --series phantom --index 0 --label tip --at 120,80,0.04mm
  boodle landmarks move --project p --series phantom --index 0 --label tip --to 125,80,40
  boodle landmarks rename --project p --series phantom --index 0 --id 3 --new-label bud
  boodle landmarks hide --project p --series phantom --index 0 --all
  boodle landmarks undo --project p --series phantom --index 0   # works across invocations
  boodle landmarks export out.fcsv --project p --series phantom --index 0 --coordinate-system ras
  boodle landmarks copy --project p --series phantom --index 0 --to-index 1
Positions are LPS micrometres (what Slicer shows in mm, x1000, with RAS x and y negated).
A landmark outside the state's volume gives a warning and is kept.)";

void register_landmarks(CLI::App& root, Registry& registry) {
  auto args = std::make_shared<LandmarksArgs>();
  auto* cmd = add_command(
      root, registry, args, run, kExamples, "landmarks",
      "Import, list, edit (with undo/redo), export and copy a state's landmark sets.");
  cmd->add_option("action", args->action, kActions)->required();
  cmd->add_option("file", args->file, "import: the landmark file; export: the output file");
  add_state_options(cmd, args->state);
  cmd->add_option("--set", args->set,
                  "landmark set name (import: default the file's name; else: the only set)");
  cmd->add_option("--format", args->format,
                  "file format: mrk.json, fcsv, pts, tag, tps, morphologika (default: extension)");
  cmd->add_option("--unit", args->unit, "file unit when the file declares none: mm, um");
  cmd->add_option("--coordinate-system", args->coordinate_system,
                  "override the file's frame: lps or ras");
  cmd->add_option("--id", args->id, "the landmark's id");
  cmd->add_option("--label", args->label, "the landmark's label (add: the new label)");
  cmd->add_option("--new-label", args->new_label, "rename: the new label");
  cmd->add_option("--at", args->at, "add: position x,y,z in LPS (bare numbers µm, or 0.1mm)");
  cmd->add_option("--to", args->to, "move: new position x,y,z in LPS");
  cmd->add_option("--point", args->point, "move: control point of a curve")->capture_default_str();
  cmd->add_option("--description", args->description, "add: a description");
  cmd->add_flag("--all", args->all, "show/hide: every landmark (one undo step)");
  cmd->add_option("--to-index", args->to_index, "copy: the target state's index");
  cmd->add_option("--to-series", args->to_series, "copy: the target series (default: the same)");
  cmd->add_option("--to-set", args->to_set, "copy: the name in the target (default: the same)");
  cmd->add_flag("--replace", args->replace, "import/copy: overwrite a set of the same name");
  cmd->add_flag("--json", args->json, "print JSON");
}

}  // namespace boodle::cli
