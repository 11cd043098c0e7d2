#pragma once
// Shared by `boodle demo` and `boodle demo-project`: their options and the demo project's counts.

#include <CLI/CLI.hpp>
#include <cstdio>

#include "boodle/demo/demo.hpp"

namespace boodle::cli {

/// --out, --size, --stages, --seed, --downsample and --threads of the demo project.
inline void add_demo_options(CLI::App* cmd, demo::DemoOptions& o) {
  cmd->add_option("--out", o.out, "output folder (phantom/ and project/ inside)")
      ->capture_default_str();
  cmd->add_option("--size", o.size, "phantom grid size (voxels per axis)")->capture_default_str();
  cmd->add_option("--stages", o.stages, "phantom stages")->capture_default_str();
  cmd->add_option("--seed", o.seed, "phantom noise seed")->capture_default_str();
  cmd->add_option("--downsample", o.downsample, "down-sampling rate 1.2..2.2")
      ->capture_default_str();
  cmd->add_option("--threads", o.threads, "threads (0: all cores)")->capture_default_str();
}

inline void print_demo_counts(const demo::DemoResult& r) {
  std::printf("\nLandmarks and selections (set '%s', selection '%s': spheres of the landmarks)\n\n",
              std::string(demo::kLandmarkSet).c_str(), std::string(demo::kNearSelection).c_str());
  std::printf("%5s %10s %10s %12s %10s\n", "stage", "landmarks", "outside", "sel voxels",
              "mean grey");
  for (const auto& s : r.stages)
    std::printf("%5d %10zu %10zu %12zu %10.1f\n", s.stage.index, s.landmarks, s.landmark_warnings,
                s.near.voxel_count, s.near.mean_grey);
  std::printf("\nStage 0 populated: selection '%s' (%zu voxels), cell radius %.1f um (formula: "
              "%.1f um)\n",
              std::string(demo::kTissueSelection).c_str(), r.tissue_voxels, r.cell_radius_um,
              r.formula_radius_um);
  for (const auto& [type, n] : r.cells_per_type) std::printf("  %-12s %6zu cells\n", type.c_str(), n);
  std::printf("  %-12s %6zu cells (paper: 219; region volume / cell volume: %.0f)\n", "total",
              r.cells, r.expected_cells);
}

}  // namespace boodle::cli
