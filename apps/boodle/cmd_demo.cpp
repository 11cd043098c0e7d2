// boodle demo: the main job on the embedded demo data. Generates the phantom series, imports its
// stages into a demo project (cached on reruns) and prints a summary table.
#include <cstdio>
#include <filesystem>

#include "boodle/phantom/phantom.hpp"
#include "boodle/scans/scans.hpp"
#include "commands.hpp"

namespace boodle::cli {
namespace fs = std::filesystem;

void register_demo(CLI::App& root, Registry& registry) {
  struct Args {
    std::string out = "demo-out";
    int size = 128, stages = 4, threads = 0;
    std::uint64_t seed = 1;
    double downsample = 1.5;
  };
  auto args = std::make_shared<Args>();
  auto* cmd = root.add_subcommand(
      "demo", "Run the usage cycle on the embedded demo phantom: generate, import, summarise.");
  cmd->add_option("--out", args->out, "output folder (phantom/ and project/ inside)")
      ->capture_default_str();
  cmd->add_option("--size", args->size, "phantom grid size (voxels per axis)")->capture_default_str();
  cmd->add_option("--stages", args->stages, "phantom stages")->capture_default_str();
  cmd->add_option("--seed", args->seed, "phantom noise seed")->capture_default_str();
  cmd->add_option("--downsample", args->downsample, "down-sampling rate 1.2..2.2")
      ->capture_default_str();
  cmd->add_option("--threads", args->threads, "threads (0: all cores)")->capture_default_str();
  cmd->footer(
      "Examples:\n"
      "  boodle demo                      # demo-out/phantom, demo-out/project\n"
      "  boodle demo --out /tmp/d --size 96\n"
      "Run it twice: the second run finds every scan in the cache.");
  registry.add(cmd, [args]() -> int {
    auto progress = make_console_progress(stderr);
    const fs::path out = args->out;
    const fs::path phantom_dir = out / "phantom";
    phantom::PhantomOptions options;
    options.size = args->size;
    options.stages = args->stages;
    options.seed = args->seed;
    Expected<phantom::PhantomManifest> manifest =
        make_error(ErrorCode::kNotFound, phantom_dir.string(), "no phantom");
    if (fs::exists(phantom_dir / "phantom.json")) {
      manifest = phantom::read_manifest(phantom_dir / "phantom.json");
      if (manifest && (manifest->seed != options.seed || manifest->size != options.size ||
                       static_cast<int>(manifest->stages.size()) != options.stages)) {
        manifest = make_error(ErrorCode::kConflict, phantom_dir.string(), "other options");
      }
    }
    if (manifest) {
      progress->note("phantom: reusing " + phantom_dir.string());
    } else {
      manifest = phantom::write_phantom(phantom_dir, options, progress.get());
      if (!manifest) return report(manifest.error());
    }
    struct Row {
      phantom::StageRecord stage;
      scans::ImportOutcome outcome;
    };
    std::vector<Row> rows;
    for (const auto& stage : manifest->stages) {
      scans::ImportRequest request;
      request.source = phantom_dir / stage.path;
      request.project = out / "project";
      request.series = "phantom";
      request.index = stage.index;
      request.time_h = stage.time_h;
      request.label = "t" + std::to_string(stage.index);
      request.params.downsample = args->downsample;
      request.params.segment.tissue_classes = 2;  // epithelium and mesenchyme
      request.params.threads = args->threads;
      progress->note("import stage " + std::to_string(stage.index) + " (" + stage.path + ")");
      auto outcome = scans::import_scan(request, progress.get());
      if (!outcome) return report(outcome.error());
      rows.push_back({stage, *outcome});
    }
    std::printf("\nBoodle demo: phantom series imported into %s\n\n",
                (out / "project").string().c_str());
    std::printf("%5s %-7s %10s %10s %10s %12s %8s %8s %7s\n", "stage", "format", "voxels",
                "kept", "triangles", "volume err", "time s", "cached", "cells*");
    for (const auto& r : rows) {
      const auto& s = r.outcome.stats;
      const double err = r.stage.tissue_volume_um3 > 0.0
                             ? (s.tissue_volume_um3 / r.stage.tissue_volume_um3 - 1.0) * 100.0
                             : 0.0;
      std::printf("%5d %-7s %10lld %10lld %10lld %11.1f%% %8.2f %8s %7d\n", r.stage.index,
                  volume::to_string(r.stage.format), static_cast<long long>(s.input_voxels),
                  static_cast<long long>(s.kept_voxels), static_cast<long long>(s.mesh_triangles),
                  err, r.outcome.seconds, r.outcome.cached ? "yes" : "no", r.stage.expected_cells);
    }
    std::printf("\nvolume err: kept tissue volume vs the phantom's ground truth. cells*: the "
                "paper's cell counts the stages are sized for.\n");
    std::printf("Next: boodle info --project %s   |   boodle export-scan --project %s --series "
                "phantom --index 0 --out %s\n",
                (out / "project").string().c_str(), (out / "project").string().c_str(),
                (out / "export0").string().c_str());
    return 0;
  });
}

}  // namespace boodle::cli
