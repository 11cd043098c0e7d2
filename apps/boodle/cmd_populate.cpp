// boodle populate: fill a stored selection with virtual cells (the paper's algorithm).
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

struct PopulateArgs {
  StateArgs state;
  std::string selection, rules, radius = "10um", type = "cell";
  std::optional<std::size_t> count;
  std::uint64_t seed = 0;
  std::uint32_t particles = 64;
  bool keep = false, json = false;
};

int run(const PopulateArgs& a) {
  if (a.selection.empty())
    return report(make_error(ErrorCode::kInvalidArgument, "--selection", "missing",
                             "a stored selection (see boodle select list)"));
  auto opened = open_state(a.state);
  if (!opened) return report(opened.error());
  auto& s = *opened;
  population::PopulationRules rules;
  if (!a.rules.empty()) {
    auto r = population::read_rules(a.rules);
    if (!r) return report(r.error());
    rules = std::move(*r);
  } else {
    auto r = parse_length_um(a.radius, "--radius");
    if (!r) return report(r.error());
    rules = population::single_type_rules(*r, a.type, a.particles);
    if (auto v = population::validate(rules, "--radius/--type"); !v) return report(v.error());
  }
  auto sel = s.project.load_selection(s.state.id, a.selection);
  if (!sel) return report(sel.error());
  if (sel->result.empty())
    return report(make_error(ErrorCode::kInvalidArgument,
                             "selection '" + a.selection + "' of " + s.name,
                             "the selection is empty, so no cells were placed",
                             "a selection with at least one voxel"));
  auto scan = scans::load_scan(s.project, a.state.series, a.state.index);
  if (!scan) return report(scan.error());
  population::PopulateOptions options;
  options.seed = a.seed;
  options.target_count = a.count;
  auto result = population::populate(scan->cloud, sel->result, rules, options);
  if (!result) return report(result.error());
  std::vector<store::StoredCell> cells;
  std::map<std::string, std::size_t> per_type;
  for (const auto& c : result->population.cells) {
    const auto* t = rules.find(c.type);
    cells.push_back({0, c, t->radius_um, t->particle_count, a.selection});
    ++per_type[c.type];
  }
  // Repopulating a selection replaces its automatic cells, unless --keep.
  auto ids = s.project.add_cells(s.state.id, rules.cell_types, cells,
                                 a.keep ? std::nullopt : std::optional<std::string>(a.selection));
  if (!ids) return report(ids.error());
  const double voxel_um3 = scan->grey.geometry.voxel_volume_um3();
  const double expected = population::expected_cell_count(
      static_cast<double>(sel->result.size()) * voxel_um3, rules.gather_radius());
  if (a.json) {
    nlohmann::json j = {{"selection", a.selection},
                        {"cells", cells.size()},
                        {"per_type", per_type},
                        {"assigned_voxels", result->assigned_voxels},
                        {"skipped_voxels", result->skipped_voxels},
                        {"covered", result->covered},
                        {"gather_radius_um", rules.gather_radius()},
                        {"expected_cells", expected},
                        {"seed", a.seed}};
    std::cout << j.dump(2) << "\n";
  } else {
    std::printf("populated selection '%s' of %s: %zu cells (region volume / cell volume: %.0f)\n",
                a.selection.c_str(), s.name.c_str(), cells.size(), expected);
    for (const auto& [type, n] : per_type) std::printf("  %-16s %6zu\n", type.c_str(), n);
    std::printf("  %zu voxels in cells, %zu skipped%s\n", result->assigned_voxels,
                result->skipped_voxels, result->covered ? "" : " (stopped at --count)");
  }
  return 0;
}

}  // namespace

void register_populate(CLI::App& root, Registry& registry) {
  auto args = std::make_shared<PopulateArgs>();
  auto* cmd = root.add_subcommand(
      "populate", "Fill a stored selection with virtual cells (grey-value rules pick the types).");
  add_state_options(cmd, args->state);
  cmd->add_option("--selection", args->selection, "the stored selection to fill");
  cmd->add_option("--rules", args->rules, "population rules JSON (cell types and grey ranges)");
  cmd->add_option("--count", args->count, "stop after this many cells");
  cmd->add_option("--seed", args->seed, "random seed (same seed, same cells)")->capture_default_str();
  cmd->add_option("--radius", args->radius, "without --rules: the cell radius")->capture_default_str();
  cmd->add_option("--type", args->type, "without --rules: the cell type's name")
      ->capture_default_str();
  cmd->add_option("--particles", args->particles, "without --rules: particles per cell")
      ->capture_default_str();
  cmd->add_flag("--keep", args->keep, "keep the cells populated from this selection before");
  cmd->add_flag("--json", args->json, "print JSON");
  cmd->footer(
      "Examples:\n"
      "  boodle populate --project p --series phantom --index 0 --selection tissue --radius 18um\n"
      "  boodle populate --project p --series phantom --index 0 --selection tissue --rules rules.json --seed 7\n"
      "  boodle populate --project p --series phantom --index 0 --selection bud --count 50 --json\n"
      "rules.json: {\"cell_types\": [{\"name\": \"epithelium\", \"radius_um\": 18}, {\"name\": \"mesenchyme\",\n"
      "  \"radius_um\": 18}], \"ranges\": [{\"max_grey\": 1900, \"type\": \"epithelium\"}, {\"min_grey\": 1900,\n"
      "  \"type\": \"mesenchyme\"}], \"default\": \"skip\"}   (ranges are [min, max); overlaps are an error)");
  registry.add(cmd, [args]() -> int { return run(*args); });
}

}  // namespace boodle::cli
