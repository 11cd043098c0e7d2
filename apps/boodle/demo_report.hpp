#pragma once
// The counts of the demo project, printed by `boodle demo` and `boodle demo-project`.

#include <cstdio>

#include "boodle/demo/demo.hpp"

namespace boodle::cli {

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
