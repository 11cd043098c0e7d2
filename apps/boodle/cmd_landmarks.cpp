// boodle landmarks: import, list, edit (with undo/redo across invocations), export and copy the
// landmark sets of a simulation state.
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>

#include "boodle/landmarks/io.hpp"
#include "boodle/scans/scans.hpp"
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

// The landmark named by --id or --label.
Expected<std::uint64_t> resolve_landmark(const lm::LandmarkSet& set, const LandmarksArgs& a) {
  if (a.id) {
    if (set.find(*a.id) == nullptr)
      return make_error(ErrorCode::kNotFound, "--id",
                        "no landmark with id " + std::to_string(*a.id) + " in set '" + set.name + "'",
                        "an id from 'boodle landmarks list'");
    return *a.id;
  }
  if (!a.label.empty()) {
    const auto* l = set.find_label(a.label);
    if (l == nullptr)
      return make_error(ErrorCode::kNotFound, "--label",
                        "no landmark labelled '" + a.label + "' in set '" + set.name + "'",
                        "a label from 'boodle landmarks list'");
    return l->id;
  }
  return make_error(ErrorCode::kInvalidArgument, a.action, "which landmark?", "--id N or --label L");
}

// Warns about landmarks outside the state's volume; they are kept.
void warn_outside(const OpenState& s, const StateArgs& a, const lm::LandmarkSet& set) {
  auto scan = scans::load_scan(s.project, a.series, a.index);
  if (!scan) {
    std::fprintf(stderr, "boodle: warning: cannot check landmarks against the volume: %s\n",
                 scan.error().message().c_str());
    return;
  }
  for (const auto& w : lm::check_inside(set, lm::bounds_of(scan->grey.geometry)))
    std::fprintf(stderr, "boodle: warning: %s, set '%s', landmark %llu '%s': %s\n",
                 s.name.c_str(), set.name.c_str(), static_cast<unsigned long long>(w.landmark_id),
                 w.label.c_str(), w.message.c_str());
}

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
    std::cout << lm::to_json(set).dump(2) << "\n";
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

void print_outcome(const std::string& what, const store::LandmarkEditOutcome& o, bool json) {
  if (json) {
    nlohmann::json j = {{"set", lm::to_json(o.set)},
                        {"undo_depth", o.undo_depth},
                        {"redo_depth", o.redo_depth}};
    std::cout << j.dump(2) << "\n";
    return;
  }
  std::printf("%s: set '%s' now has %zu landmarks (undo %zu, redo %zu)\n", what.c_str(),
              o.set.name.c_str(), o.set.size(), o.undo_depth, o.redo_depth);
}

int run(const LandmarksArgs& a) {
  auto opened = open_state(a.state);
  if (!opened) return report(opened.error());
  auto& s = *opened;
  const std::string& act = a.action;

  if (act == "import") {
    if (a.file.empty())
      return report(make_error(ErrorCode::kInvalidArgument, "landmarks import", "no FILE given",
                               "a .mrk.json, .fcsv, .pts, .tag, .tps or Morphologika .txt file"));
    auto options = read_options(a);
    if (!options) return report(options.error());
    auto set = lm::read_landmarks(a.file, *options);
    if (!set) return report(set.error());
    if (!a.set.empty()) set->name = a.set;
    warn_outside(s, a.state, *set);
    if (auto r = s.project.save_landmark_set(s.state.id, *set, a.replace); !r)
      return report(r.error());
    if (a.json) print_set(*set, true);
    else std::printf("imported %zu landmarks into set '%s' of %s\n", set->size(), set->name.c_str(),
                     s.name.c_str());
    return 0;
  }
  if (act == "list") {
    if (a.set.empty()) {
      auto sets = s.project.list_landmark_sets(s.state.id);
      if (!sets) return report(sets.error());
      if (a.json) {
        nlohmann::json j = nlohmann::json::array();
        for (const auto& i : *sets)
          j.push_back({{"name", i.name},
                       {"landmarks", i.landmark_count},
                       {"undo_depth", i.undo_depth},
                       {"redo_depth", i.redo_depth},
                       {"updated_utc", i.updated_utc}});
        std::cout << j.dump(2) << "\n";
      } else {
        std::printf("landmark sets of %s:\n", s.name.c_str());
        for (const auto& i : *sets)
          std::printf("  %-20s %5zu landmarks  undo %zu  redo %zu  %s\n", i.name.c_str(),
                      i.landmark_count, i.undo_depth, i.redo_depth, i.updated_utc.c_str());
        if (sets->empty()) std::printf("  (none)\n");
      }
      return 0;
    }
    auto set = s.project.load_landmark_set(s.state.id, a.set);
    if (!set) return report(set.error());
    print_set(*set, a.json);
    return 0;
  }

  auto set_name = resolve_set(s, a.set);
  if (!set_name) return report(set_name.error());

  if (act == "undo" || act == "redo") {
    auto o = act == "undo" ? s.project.undo_landmark_edit(s.state.id, *set_name)
                           : s.project.redo_landmark_edit(s.state.id, *set_name);
    if (!o) return report(o.error());
    print_outcome(act, *o, a.json);
    return 0;
  }
  if (act == "export") {
    if (a.file.empty())
      return report(make_error(ErrorCode::kInvalidArgument, "landmarks export", "no FILE given",
                               "an output path such as out.mrk.json or out.fcsv"));
    auto set = s.project.load_landmark_set(s.state.id, *set_name);
    if (!set) return report(set.error());
    auto ro = read_options(a);
    if (!ro) return report(ro.error());
    lm::WriteOptions wo;
    wo.format = ro->format;
    wo.unit_um = ro->unit_um;
    wo.coordinate_system = ro->coordinate_system;
    if (auto r = lm::write_landmarks(*set, a.file, wo); !r) return report(r.error());
    std::printf("wrote %zu landmarks of set '%s' to %s\n", set->size(), set->name.c_str(),
                a.file.c_str());
    return 0;
  }
  if (act == "copy") {
    if (a.to_index < 0)
      return report(make_error(ErrorCode::kInvalidArgument, "--to-index", "missing",
                               "the index of the state to copy the set to"));
    auto set = s.project.load_landmark_set(s.state.id, *set_name);
    if (!set) return report(set.error());
    StateArgs target = a.state;
    target.index = a.to_index;
    if (!a.to_series.empty()) target.series = a.to_series;
    auto t = open_state(target);
    if (!t) return report(t.error());
    auto copy = lm::copy_landmark_set(*set, a.to_set.empty() ? set->name : a.to_set);
    warn_outside(*t, target, copy);
    if (auto r = t->project.save_landmark_set(t->state.id, copy, a.replace); !r)
      return report(r.error());
    std::printf("copied %zu landmarks of set '%s' from %s to %s as '%s'\n", copy.size(),
                set->name.c_str(), s.name.c_str(), t->name.c_str(), copy.name.c_str());
    return 0;
  }

  // Edits: build them against the current set, then apply them in one store transaction.
  auto set = s.project.load_landmark_set(s.state.id, *set_name);
  if (!set) return report(set.error());
  std::vector<lm::LandmarkEdit> edits;
  bool check_volume = false;
  if (act == "add") {
    if (a.label.empty() || a.at.empty())
      return report(make_error(ErrorCode::kInvalidArgument, "landmarks add", "missing --label or --at",
                               "--label NAME --at x,y,z (LPS; bare numbers µm)"));
    auto p = parse_point_um(a.at, "--at");
    if (!p) return report(p.error());
    auto l = lm::make_point(a.label, *p);
    if (!a.description.empty()) l.description = a.description;
    edits.push_back(lm::AddLandmark{l, std::nullopt});
    check_volume = true;
  } else if (act == "show" || act == "hide") {
    if (a.all) {
      for (const auto& l : set->landmarks) edits.push_back(lm::SetVisibility{l.id, act == "show"});
    } else {
      auto id = resolve_landmark(*set, a);
      if (!id) return report(id.error());
      edits.push_back(lm::SetVisibility{*id, act == "show"});
    }
  } else if (act == "move" || act == "rename" || act == "remove") {
    auto id = resolve_landmark(*set, a);
    if (!id) return report(id.error());
    if (act == "move") {
      if (a.to.empty())
        return report(make_error(ErrorCode::kInvalidArgument, "landmarks move", "missing --to",
                                 "--to x,y,z (LPS; bare numbers µm)"));
      auto p = parse_point_um(a.to, "--to");
      if (!p) return report(p.error());
      edits.push_back(lm::MoveLandmark{*id, *p, a.point});
      check_volume = true;
    } else if (act == "rename") {
      if (a.new_label.empty())
        return report(make_error(ErrorCode::kInvalidArgument, "landmarks rename",
                                 "missing --new-label", "--new-label NAME"));
      edits.push_back(lm::RenameLandmark{*id, a.new_label});
    } else {
      edits.push_back(lm::RemoveLandmark{*id});
    }
  } else {
    return report(make_error(ErrorCode::kInvalidArgument, "landmarks",
                             "unknown action '" + act + "'", std::string("one of: ") + kActions));
  }
  if (edits.empty()) {
    std::printf("nothing to change: set '%s' is empty\n", set->name.c_str());
    return 0;
  }
  auto o = s.project.edit_landmark_set(s.state.id, *set_name, edits);
  if (!o) return report(o.error());
  if (check_volume) warn_outside(s, a.state, o->set);
  print_outcome(act, *o, a.json);
  return 0;
}

}  // namespace

void register_landmarks(CLI::App& root, Registry& registry) {
  auto args = std::make_shared<LandmarksArgs>();
  auto* cmd = root.add_subcommand(
      "landmarks", "Import, list, edit (with undo/redo), export and copy a state's landmark sets.");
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
  cmd->footer(
      "Examples:\n"
      "  boodle landmarks import ph/stage0.mrk.json --project p --series phantom --index 0 --set anatomy\n"
      "  boodle landmarks list --project p --series phantom --index 0 [--set anatomy] [--json]\n"
      "  boodle landmarks add --project p --series phantom --index 0 --label tip --at 120,80,0.04mm\n"
      "  boodle landmarks move --project p --series phantom --index 0 --label tip --to 125,80,40\n"
      "  boodle landmarks rename --project p --series phantom --index 0 --id 3 --new-label bud\n"
      "  boodle landmarks hide --project p --series phantom --index 0 --all\n"
      "  boodle landmarks undo --project p --series phantom --index 0   # works across invocations\n"
      "  boodle landmarks export out.fcsv --project p --series phantom --index 0 --coordinate-system ras\n"
      "  boodle landmarks copy --project p --series phantom --index 0 --to-index 1\n"
      "Positions are LPS micrometres (what Slicer shows in mm, x1000, with RAS x and y negated).\n"
      "A landmark outside the state's volume gives a warning and is kept.");
  registry.add(cmd, [args]() -> int { return run(*args); });
}

}  // namespace boodle::cli
