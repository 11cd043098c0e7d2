// boodle demo-project: build the demo project (phantom stages, landmarks, selections, cells).
#include <cstdio>

#include "boodle/demo/demo.hpp"
#include "commands.hpp"
#include "demo_report.hpp"

namespace boodle::cli {

void register_demo_project(CLI::App& root, Registry& registry) {
  auto args = std::make_shared<demo::DemoOptions>();
  auto* cmd = root.add_subcommand(
      "demo-project",
      "Build the demo project: the phantom's four stages, their landmarks, selections and stage 0 "
      "populated with two cell types (about 219 cells).");
  cmd->add_option("--out", args->out, "output folder (phantom/ and project/ inside)")
      ->capture_default_str();
  cmd->add_option("--size", args->size, "phantom grid size (voxels per axis)")->capture_default_str();
  cmd->add_option("--stages", args->stages, "phantom stages")->capture_default_str();
  cmd->add_option("--seed", args->seed, "phantom noise seed")->capture_default_str();
  cmd->add_option("--downsample", args->downsample, "down-sampling rate 1.2..2.2")
      ->capture_default_str();
  cmd->add_option("--population-seed", args->population_seed, "seed of the cell population")
      ->capture_default_str();
  cmd->add_option("--threads", args->threads, "threads (0: all cores)")->capture_default_str();
  cmd->footer(
      "Examples:\n"
      "  boodle demo-project --out demo-out          # demo-out/phantom, demo-out/project\n"
      "  boodle demo-project --out /tmp/d --size 64\n"
      "  boodle cells list --project demo-out/project --series phantom --index 0\n"
      "Reruns reuse the phantom and the import cache and give the same project.");
  registry.add(cmd, [args]() -> int {
    auto progress = make_console_progress(stderr);
    auto result = demo::build_demo_project(*args, progress.get());
    if (!result) return report(result.error());
    std::printf("demo project: %s (%zu stages, series '%s')\n", result->project_dir.string().c_str(),
                result->stages.size(), std::string(demo::kSeries).c_str());
    print_demo_counts(*result);
    return 0;
  });
}

}  // namespace boodle::cli
