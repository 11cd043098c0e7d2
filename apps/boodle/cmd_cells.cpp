// boodle cells: place cells by hand, list and remove the cells of a state.
#include <cstdio>

#include "boodle/app/cells.hpp"
#include "boodle/app/json.hpp"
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

int place(const CellsArgs& a) {
  auto radius = optional_length(a.radius, "--radius");
  if (!radius) return report(radius.error());
  app::PlaceCellRequest r{.state = state_ref(a.state), .type = a.type, .at_um = std::nullopt,
                          .voxel = a.voxel, .radius_um = *radius, .particles = a.particles};
  if (!a.voxel && !a.at.empty()) {
    auto p = parse_point_um(a.at, "--at");
    if (!p) return report(p.error());
    r.at_um = *p;
  }
  auto placed = app::place_cell(r);
  if (!placed) return report(placed.error());
  const auto& p = placed->cell.cell.position_um;
  std::printf("placed cell %lld (%s) at %.1f,%.1f,%.1f in %s\n",
              static_cast<long long>(placed->cell.id), a.type.c_str(), p.x(), p.y(), p.z(),
              placed->state_name.c_str());
  return 0;
}

int list(const CellsArgs& a) {
  auto cells = app::list_cells({state_ref(a.state), a.type});
  if (!cells) return report(cells.error());
  if (a.json) {
    print_json(app::to_json(*cells));
    return 0;
  }
  std::printf("%6s %-14s %10s %10s %10s %8s %9s %-12s\n", "id", "type", "x", "y", "z", "radius",
              "grey", "selection");
  for (const auto& c : cells->cells) {
    const auto& p = c.cell.position_um;
    std::printf("%6lld %-14s %10.1f %10.1f %10.1f %8.1f %9.1f %-12s\n",
                static_cast<long long>(c.id), c.cell.type.c_str(), p.x(), p.y(), p.z(),
                c.radius_um, c.cell.mean_grey, c.cell.manual ? "(manual)" : c.selection.c_str());
  }
  std::printf("%s:", cells->state_name.c_str());
  std::size_t total = 0;
  for (const auto& [type, n] : cells->per_type) {
    std::printf(" %zu %s", n, type.c_str());
    total += n;
  }
  std::printf("%s%zu cells\n", cells->per_type.empty() ? " " : ", ", total);
  return 0;
}

int remove(const CellsArgs& a) {
  app::RemoveCellsRequest r;
  r.state = state_ref(a.state);
  r.all = a.all;
  r.selection = a.selection;
  for (const auto& item : split_list(a.ids)) {
    auto v = parse_number(item, "--id");
    if (!v) return report(v.error());
    r.ids.push_back(static_cast<std::int64_t>(*v));
  }
  auto removed = app::remove_cells(r);
  if (!removed) return report(removed.error());
  std::printf("removed %zu cells from %s\n", removed->removed, removed->state_name.c_str());
  return 0;
}

int run(const CellsArgs& a) {
  if (a.action == "place") return place(a);
  if (a.action == "list") return list(a);
  if (a.action == "remove") return remove(a);
  return report(make_error(ErrorCode::kInvalidArgument, "cells", "unknown action '" + a.action + "'",
                           "place, list or remove"));
}

}  // namespace

// The --help footer.
constexpr const char* kExamples = R"(Examples:
  boodle cells place --project p --series phantom --index 0 --type epithelium --at 120,90,0.1mm
  boodle cells place --project p --series phantom --index 0 --type marker --radius 10um --voxel 42
  boodle cells list --project p --series phantom --index 0 [--type mesenchyme] [--json]
  boodle cells remove --project p --series phantom --index 0 --id 3,4
  boodle cells remove --project p --series phantom --index 0 --selection tissue)";

void register_cells(CLI::App& root, Registry& registry) {
  auto args = std::make_shared<CellsArgs>();
  auto* cmd = add_command(
      root, registry, args, run, kExamples, "cells",
      "Place cells by hand, list and remove a state's cells.");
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
}

}  // namespace boodle::cli
