// boodle demo-project: build the demo project (phantom stages, landmarks, selections, cells).
#include <cstdio>

#include "boodle/app/demo_project.hpp"
#include "commands.hpp"
#include "demo_report.hpp"

namespace boodle::cli {

void register_demo_project(CLI::App& root, Registry& registry) {
  auto args = std::make_shared<demo::DemoOptions>();
  auto* cmd = root.add_subcommand(
      "demo-project",
      "Build the demo project: the phantom's four stages, their landmarks, selections and stage 0 "
      "populated with two cell types (about 219 cells).");
  add_demo_options(cmd, *args);
  cmd->add_option("--population-seed", args->population_seed, "seed of the cell population")
      ->capture_default_str();
  cmd->footer(
      "Examples:\n"
      "  boodle demo-project --out demo-out          # demo-out/phantom, demo-out/project\n"
      "  boodle demo-project --out /tmp/d --size 64\n"
      "  boodle cells list --project demo-out/project --series phantom --index 0\n"
      "Reruns reuse the phantom and the import cache and give the same project.");
  registry.add(cmd, [args]() -> int {
    auto progress = make_console_progress(stderr);
    auto result = app::build_demo_project(*args, progress.get());
    if (!result) return report(result.error());
    std::printf("demo project: %s (%zu stages, series '%s')\n", result->project_dir.string().c_str(),
                result->stages.size(), std::string(demo::kSeries).c_str());
    print_demo_counts(*result);
    return 0;
  });
}

}  // namespace boodle::cli
