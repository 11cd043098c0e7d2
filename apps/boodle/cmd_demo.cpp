// boodle demo: the main job on the embedded demo data. Builds the demo project (phantom series,
// import cached on reruns, landmarks, selections, stage 0 populated) and prints summary tables.
#include <cstdio>
#include <filesystem>

#include "boodle/app/demo_project.hpp"
#include "boodle/app/simulate.hpp"
#include "boodle/sim/step.hpp"
#include "commands.hpp"
#include "demo_report.hpp"

namespace boodle::cli {
namespace fs = std::filesystem;

namespace {

// The paper's Fig. 3 in brief: cells on a growing sphere divide under tensile stress. The run
// is app::simulate's (stats.csv in `out`, no frames); this only prints a row each quarter.
int run_scene_briefly(const fs::path& path, int steps, int threads, const fs::path& out) {
  if (!fs::exists(path)) {
    std::printf("\n(scene %s not found: run the demo from the repository root to include it)\n",
                path.string().c_str());
    return 0;
  }
  auto built = app::build_model({.scene = path});
  if (!built) return report(built.error());
  const sim::Model& model = built->model;
  std::printf("\nCell engine: %s, %d steps of %.3g s\n\n", path.filename().string().c_str(),
              steps, model.dt_s);
  std::printf("%6s %8s %7s %11s %11s %7s\n", "step", "time s", "cells", "mean stress",
              "max stress", "bonds");
  long long first_division = -1;
  const long long every = steps / 4 > 0 ? steps / 4 : 1;
  app::SimulateRequest request{.out = out, .steps = steps, .threads = threads, .frames = false};
  request.on_step = [&](const sim::Model& m, const sim::World& world) {
    const auto st = sim::compute_stats(m, world);
    if (first_division < 0 && world.divisions > 0) first_division = static_cast<long long>(st.step);
    if (st.step % static_cast<std::uint64_t>(every) != 0) return;
    std::printf("%6llu %8.2f %7u %11.3f %11.3f %7llu\n",
                static_cast<unsigned long long>(st.step), st.time_s, st.cells, st.mean_stress,
                st.max_stress, static_cast<unsigned long long>(st.bonds));
  };
  auto run = app::simulate(model, request);
  if (!run) return report(run.error());
  std::printf("first division at step %lld; %.1f steps/s. Full run with ParaView output: boodle "
              "simulate %s --steps 600 --out out/fig3\n",
              first_division, run->steps_per_s, path.string().c_str());
  return 0;
}

}  // namespace

void register_demo(CLI::App& root, Registry& registry) {
  auto args = std::make_shared<demo::DemoOptions>();
  auto scene = std::make_shared<std::string>("scenes/fig3-growing-sphere.json");
  auto scene_steps = std::make_shared<int>(400);
  auto* cmd = root.add_subcommand(
      "demo", "Run the usage cycle on the embedded demo phantom: generate, import, summarise.");
  add_demo_options(cmd, *args);
  cmd->add_option("--scene", *scene, "cell-engine scene to run briefly (skipped if missing)")
      ->capture_default_str();
  cmd->add_option("--scene-steps", *scene_steps, "steps of the scene run (0: skip)")
      ->capture_default_str();
  cmd->footer(
      "Examples:\n"
      "  boodle demo                      # demo-out/phantom, demo-out/project\n"
      "  boodle demo --out /tmp/d --size 96\n"
      "Run it twice: the second run finds every scan in the cache.");
  registry.add(cmd, [args, scene, scene_steps]() -> int {
    auto progress = make_console_progress(stderr);
    const fs::path out = args->out;
    auto result = app::build_demo_project(*args, progress.get());
    if (!result) return report(result.error());
    const auto& rows = result->stages;
    std::printf("\nBoodle demo: phantom series imported into %s\n\n",
                (out / "project").string().c_str());
    std::printf("%5s %-7s %10s %10s %10s %12s %8s %8s %7s\n", "stage", "format", "voxels",
                "kept", "triangles", "volume err", "time s", "cached", "cells*");
    for (const auto& r : rows) {
      const auto& s = r.import.stats;
      const double err = r.stage.tissue_volume_um3 > 0.0
                             ? (s.tissue_volume_um3 / r.stage.tissue_volume_um3 - 1.0) * 100.0
                             : 0.0;
      std::printf("%5d %-7s %10lld %10lld %10lld %11.1f%% %8.2f %8s %7d\n", r.stage.index,
                  volume::to_string(r.stage.format), static_cast<long long>(s.input_voxels),
                  static_cast<long long>(s.kept_voxels), static_cast<long long>(s.mesh_triangles),
                  err, r.import.seconds, r.import.cached ? "yes" : "no", r.stage.expected_cells);
    }
    std::printf("\nvolume err: kept tissue volume vs the phantom's ground truth. cells*: the "
                "paper's cell counts the stages are sized for.\n");
    print_demo_counts(*result);
    if (*scene_steps > 0) {
      if (int rc = run_scene_briefly(*scene, *scene_steps, args->threads, out / "fig3");
          rc != 0)
        return rc;
    }
    std::printf("Next: boodle info --project %s   |   boodle export-scan --project %s --series "
                "phantom --index 0 --out %s\n",
                (out / "project").string().c_str(), (out / "project").string().c_str(),
                (out / "export0").string().c_str());
    std::printf("      boodle simulate scenes/tissue.json --project %s --series phantom --index 0 "
                "--tissue-collider --steps 300 --out %s   (stage 0's cells)\n",
                (out / "project").string().c_str(), (out / "tissue").string().c_str());
    return 0;
  });
}

}  // namespace boodle::cli
