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
  std::string selection, rules, radius = "10um", type = "cell";
  std::optional<std::size_t> count;
  std::uint64_t seed = 0;
  std::uint32_t particles = 64;
  bool keep = false, json = false;
};

int run(const PopulateArgs& a) {
  app::PopulateRequest r;
  r.state = state_ref(a.state);
  r.selection = a.selection;
  r.rules_file = a.rules;
  if (a.rules.empty()) {
    auto radius = parse_length_um(a.radius, "--radius");
    if (!radius) return report(radius.error());
    r.radius_um = *radius;
  }
  r.type = a.type;
  r.particles = a.particles;
  r.count = a.count;
  r.seed = a.seed;
  r.keep = a.keep;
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
