// boodle cells: place cells by hand, list and remove the cells of a state.
#include <cstdio>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>

#include "boodle/population/populate.hpp"
#include "boodle/scans/scans.hpp"
#include "commands.hpp"
#include "state_args.hpp"

namespace boodle::cli {
namespace {

struct CellsArgs {
  StateArgs state;
  std::string action, type, at, radius, ids, selection;
  std::optional<std::uint32_t> voxel;
  std::uint32_t particles = 64;
  bool all = false, json = false;
};

int place(OpenState& s, const CellsArgs& a) {
  if (a.type.empty())
    return report(make_error(ErrorCode::kInvalidArgument, "--type", "missing", "a cell type name"));
  auto stored_types = s.project.cell_types(s.state.id);
  if (!stored_types) return report(stored_types.error());
  population::PopulationRules rules;
  for (const auto& t : *stored_types)
    if (t.name == a.type) rules.cell_types.push_back(t);
  if (!a.radius.empty()) {
    auto r = parse_length_um(a.radius, "--radius");
    if (!r) return report(r.error());
    if (rules.cell_types.empty()) rules.cell_types.push_back({a.type, *r, a.particles, {}});
    rules.cell_types.front().radius_um = *r;
  }
  if (rules.cell_types.empty())
    return report(make_error(ErrorCode::kNotFound, "--type",
                             "no cell type '" + a.type + "' in " + s.name,
                             "a type from 'boodle cells list', or --radius R to make one"));
  Expected<population::PlacedCell> cell =
      make_error(ErrorCode::kInvalidArgument, "cells place", "no position", "--at x,y,z or --voxel I");
  if (a.voxel) {
    auto scan = scans::load_scan(s.project, a.state.series, a.state.index);
    if (!scan) return report(scan.error());
    cell = population::place_cell_at_voxel(scan->cloud, *a.voxel, rules, a.type);
  } else if (!a.at.empty()) {
    auto p = parse_point_um(a.at, "--at");
    if (!p) return report(p.error());
    cell = population::place_cell(rules, a.type, *p);
  }
  if (!cell) return report(cell.error());
  const auto& t = rules.cell_types.front();
  auto ids = s.project.add_cells(s.state.id, rules.cell_types,
                                 {store::StoredCell{0, *cell, t.radius_um, t.particle_count, ""}});
  if (!ids) return report(ids.error());
  const auto& p = cell->position_um;
  std::printf("placed cell %lld (%s) at %.1f,%.1f,%.1f in %s\n", static_cast<long long>(ids->front()),
              a.type.c_str(), p.x(), p.y(), p.z(), s.name.c_str());
  return 0;
}

int run(const CellsArgs& a) {
  auto opened = open_state(a.state);
  if (!opened) return report(opened.error());
  auto& s = *opened;
  if (a.action == "place") return place(s, a);
  if (a.action == "list") {
    auto cells = s.project.load_cells(s.state.id);
    if (!cells) return report(cells.error());
    if (a.json) {
      nlohmann::json j = nlohmann::json::array();
      for (const auto& c : *cells)
        if (a.type.empty() || c.cell.type == a.type) j.push_back(store::to_json(c));
      std::cout << j.dump(2) << "\n";
      return 0;
    }
    std::map<std::string, std::size_t> per_type;
    std::printf("%6s %-14s %10s %10s %10s %8s %9s %-12s\n", "id", "type", "x", "y", "z", "radius",
                "grey", "selection");
    for (const auto& c : *cells) {
      if (!a.type.empty() && c.cell.type != a.type) continue;
      ++per_type[c.cell.type];
      const auto& p = c.cell.position_um;
      std::printf("%6lld %-14s %10.1f %10.1f %10.1f %8.1f %9.1f %-12s\n",
                  static_cast<long long>(c.id), c.cell.type.c_str(), p.x(), p.y(), p.z(),
                  c.radius_um, c.cell.mean_grey, c.cell.manual ? "(manual)" : c.selection.c_str());
    }
    std::printf("%s:", s.name.c_str());
    std::size_t total = 0;
    for (const auto& [type, n] : per_type) {
      std::printf(" %zu %s", n, type.c_str());
      total += n;
    }
    std::printf("%s%zu cells\n", per_type.empty() ? " " : ", ", total);
    return 0;
  }
  if (a.action == "remove") {
    Expected<std::size_t> n = std::size_t{0};
    if (a.all) {
      n = s.project.clear_cells(s.state.id);
    } else if (!a.selection.empty()) {
      n = s.project.clear_cells(s.state.id, a.selection);
    } else if (!a.ids.empty()) {
      std::vector<std::int64_t> ids;
      for (const auto& item : split_list(a.ids)) {
        auto v = parse_number(item, "--id");
        if (!v) return report(v.error());
        ids.push_back(static_cast<std::int64_t>(*v));
      }
      n = s.project.remove_cells(s.state.id, ids);
    } else {
      return report(make_error(ErrorCode::kInvalidArgument, "cells remove", "which cells?",
                               "--id 3,4,5, --selection S or --all"));
    }
    if (!n) return report(n.error());
    std::printf("removed %zu cells from %s\n", *n, s.name.c_str());
    return 0;
  }
  return report(make_error(ErrorCode::kInvalidArgument, "cells", "unknown action '" + a.action + "'",
                           "place, list or remove"));
}

}  // namespace

void register_cells(CLI::App& root, Registry& registry) {
  auto args = std::make_shared<CellsArgs>();
  auto* cmd = root.add_subcommand("cells", "Place cells by hand, list and remove a state's cells.");
  cmd->add_option("action", args->action, "place, list or remove")->required();
  add_state_options(cmd, args->state);
  cmd->add_option("--type", args->type, "place: the cell type; list: only this type");
  cmd->add_option("--at", args->at, "place: position x,y,z in LPS (bare numbers µm)");
  cmd->add_option("--voxel", args->voxel, "place: at this voxel of the state's cloud");
  cmd->add_option("--radius", args->radius, "place: radius (needed for a new type)");
  cmd->add_option("--particles", args->particles, "place: particles per cell of a new type")
      ->capture_default_str();
  cmd->add_option("--id", args->ids, "remove: cell ids, comma-separated");
  cmd->add_option("--selection", args->selection, "remove: the cells populated from a selection");
  cmd->add_flag("--all", args->all, "remove: every cell of the state");
  cmd->add_flag("--json", args->json, "print JSON");
  cmd->footer(
      "Examples:\n"
      "  boodle cells place --project p --series phantom --index 0 --type epithelium --at 120,90,0.1mm\n"
      "  boodle cells place --project p --series phantom --index 0 --type marker --radius 10um --voxel 42\n"
      "  boodle cells list --project p --series phantom --index 0 [--type mesenchyme] [--json]\n"
      "  boodle cells remove --project p --series phantom --index 0 --id 3,4\n"
      "  boodle cells remove --project p --series phantom --index 0 --selection tissue");
  registry.add(cmd, [args]() -> int { return run(*args); });
}

}  // namespace boodle::cli
