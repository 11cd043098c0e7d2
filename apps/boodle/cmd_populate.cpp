// boodle populate: fill a stored selection with virtual cells (the paper's algorithm).
#include <cstdio>

#include "boodle/app/cells.hpp"
#include "boodle/app/json.hpp"
#include "commands.hpp"
#include "state_args.hpp"

namespace boodle::cli {
namespace {

struct PopulateArgs {
  StateArgs state;
  std::string selection, rules, rules_graph, radius = "10um", type = "cell";
  std::optional<std::size_t> count;
  std::uint64_t seed = 0;
  std::uint32_t particles = 64;
  bool keep = false, json = false;
};

int run(const PopulateArgs& a) {
  // --radius counts only without --rules.
  auto radius = a.rules.empty() ? parse_length_um(a.radius, "--radius") : Expected<double>(0.0);
  if (!radius) return report(radius.error());
  const app::PopulateRequest r{.state = state_ref(a.state),
                               .selection = a.selection,
                               .rules = std::nullopt,
                               .rules_file = a.rules,
                               .rules_graph = std::nullopt,
                               .rules_graph_file = a.rules_graph,
                               .radius_um = *radius,
                               .type = a.type,
                               .particles = a.particles,
                               .count = a.count,
                               .seed = a.seed,
                               .keep = a.keep};
  auto result = app::populate_selection(r);
  if (!result) return report(result.error());
  if (a.json) {
    print_json(app::to_json(*result));
    return 0;
  }
  std::printf("populated selection '%s' of %s: %zu cells (region volume / cell volume: %.0f)\n",
              a.selection.c_str(), result->state_name.c_str(), result->ids.size(),
              result->expected_cells);
  for (const auto& [type, n] : result->per_type) std::printf("  %-16s %6zu\n", type.c_str(), n);
  std::printf("  %zu voxels in cells, %zu skipped%s\n", result->assigned_voxels,
              result->skipped_voxels, result->covered ? "" : " (stopped at --count)");
  return 0;
}

}  // namespace

// The --help footer.
constexpr const char* kExamples = R"(Examples:
  boodle populate --project p --series phantom --index 0 --selection tissue --radius 18um
  boodle populate --project p --series phantom --index 0 --selection tissue --rules rules.json --seed 7
  boodle populate --project p --series phantom --index 0 --selection bud --count 50 --json
  boodle populate --project p --series phantom --index 0 --selection tissue --rules rules.json \
    --rules-graph scenes/graphs/population_bud.json
rules.json: {"cell_types": [{"name": "epithelium", "radius_um": 18}, {"name": "mesenchyme",
  "radius_um": 18}], "ranges": [{"max_grey": 1900, "type": "epithelium"}, {"min_grey": 1900,
  "type": "mesenchyme"}], "default": "skip"}   (ranges are [min, max); overlaps are an error))";

void register_populate(CLI::App& root, Registry& registry) {
  auto args = std::make_shared<PopulateArgs>();
  auto* cmd = add_command(
      root, registry, args, run, kExamples, "populate",
      "Fill a stored selection with virtual cells (grey-value rules pick the types).");
  add_state_options(cmd, args->state);
  cmd->add_option("--selection", args->selection, "the stored selection to fill");
  cmd->add_option("--rules", args->rules, "population rules JSON (cell types and grey ranges)");
  cmd->add_option("--rules-graph", args->rules_graph,
                  "population-rule graph (\"kind\": \"population\", docs/graphs.md): picks "
                  "among the types instead of the grey ranges");
  cmd->add_option("--count", args->count, "stop after this many cells");
  cmd->add_option("--seed", args->seed, "random seed (same seed, same cells)")->capture_default_str();
  cmd->add_option("--radius", args->radius, "without --rules: the cell radius")->capture_default_str();
  cmd->add_option("--type", args->type, "without --rules: the cell type's name")
      ->capture_default_str();
  cmd->add_option("--particles", args->particles, "without --rules: particles per cell")
      ->capture_default_str();
  cmd->add_flag("--keep", args->keep, "keep the cells populated from this selection before");
  cmd->add_flag("--json", args->json, "print JSON");
}

}  // namespace boodle::cli
