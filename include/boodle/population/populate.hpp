#pragma once
/// Filling a selection with virtual cells: by hand, or automatically with the paper's algorithm
/// ("Populating Volumes with Virtual Cells"):
///   repeat
///     1. choose a random voxel among the unassigned voxels of the target selection;
///     2. gather the unassigned selection voxels within the gather radius (distance <= r);
///     3. their mean grey value picks the cell type through the rules (or "skip");
///     4. place the cell at the centroid of the gathered voxels and mark them assigned
///        (skipped voxels are marked too, so they are not drawn again);
///   until every voxel is assigned or the target count of cells is reached.
/// Gathering is restricted to the selection (voxels outside it never belong to a cell) and to
/// unassigned voxels, so cells never share a voxel. Draws come from CounterRng(seed), so the
/// result depends on the seed only, not on threads or timing.
///
/// Cell count. Each seed voxel is unassigned when drawn, so seeds are more than r apart, and
/// drawing stops when every voxel is within r of a seed: the seeds are a saturated random
/// sequential packing of spheres of diameter r. Its saturation density is φ = 0.3841 (Torquato,
/// Uche & Stillinger 2006, Phys. Rev. E 74, 061308), so a cell claims on average
///   V_cell = (π/6)·r³ / φ ≈ 0.326 · (4/3)π r³,
/// about a third of its gathering sphere, so a region holds about 3× region volume / (4/3)π r³
/// cells. `cell_volume_um3` returns V_cell; expected cells = region volume / V_cell (tested within
/// 10 % on grids where r spans 4 to 6 voxels and the region is > 12 r wide). On coarser grids the
/// lattice spreads seeds further and the count falls (−20 % at r = 3 voxels); in regions only a
/// few cells wide, boundary cells claim less and the count rises.

#include <Eigen/Core>
#include <cstdint>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "boodle/core/error.hpp"
#include "boodle/landmarks/selection.hpp"
#include "boodle/population/rules.hpp"

namespace boodle::preprocess {
struct VoxelCloud;
}

namespace boodle::population {

/// One virtual cell to create in a simulation state.
struct PlacedCell {
  std::string type;
  Eigen::Vector3d position_um{0.0, 0.0, 0.0};  ///< LPS µm
  double mean_grey = 0.0;         ///< of the gathered voxels (manual: of the picked voxel, or 0)
  std::uint32_t voxel_count = 0;  ///< voxels assigned to the cell (manual: 0)
  std::optional<std::uint32_t> seed_voxel;  ///< cloud index: the drawn or picked voxel
  bool manual = false;

  friend bool operator==(const PlacedCell&, const PlacedCell&) = default;
};

/// The cells of one state, in placement order.
struct Population {
  std::vector<PlacedCell> cells;
  friend bool operator==(const Population&, const Population&) = default;
};

struct PopulateOptions {
  std::uint64_t seed = 0;
  std::optional<std::size_t> target_count;  ///< stop after this many cells (skips not counted)
};

/// Owner codes for voxels without a cell.
inline constexpr std::int32_t kUnassigned = -1;
inline constexpr std::int32_t kSkipped = -2;

struct PopulateResult {
  Population population;
  /// Per selection voxel (aligned with selection.voxels): the index of its cell in
  /// population.cells, kSkipped, or kUnassigned (only when the target count stopped early).
  std::vector<std::int32_t> owner;
  std::size_t assigned_voxels = 0;  ///< voxels in cells
  std::size_t skipped_voxels = 0;   ///< voxels whose neighbourhood mapped to "skip"
  bool covered = false;             ///< every selection voxel was assigned or skipped
};

/// The paper's automatic population. An empty selection is kInvalidArgument and places nothing.
[[nodiscard]] Expected<PopulateResult> populate(const preprocess::VoxelCloud& cloud,
                                                const landmarks::Selection& selection,
                                                const PopulationRules& rules,
                                                const PopulateOptions& options = {});

/// A manual cell at a position (LPS µm). Unknown type: kNotFound.
[[nodiscard]] Expected<PlacedCell> place_cell(const PopulationRules& rules, std::string_view type,
                                              const Eigen::Vector3d& position_um);
/// A manual cell at a picked voxel's centre.
[[nodiscard]] Expected<PlacedCell> place_cell_at_voxel(const preprocess::VoxelCloud& cloud,
                                                       std::uint32_t voxel,
                                                       const PopulationRules& rules,
                                                       std::string_view type);

/// Saturation density of random sequential packing of equal spheres in 3D.
inline constexpr double kRsaSaturationDensity = 0.3841;
/// Mean volume one automatically placed cell claims for gather radius r (see above).
[[nodiscard]] double cell_volume_um3(double gather_radius_um);
/// region volume / cell_volume_um3(r).
[[nodiscard]] double expected_cell_count(double region_volume_um3, double gather_radius_um);

// JSON: {"cells": [{"type", "position_um": [x,y,z], "mean_grey", "voxel_count", "seed_voxel"?,
// "manual"}]}
[[nodiscard]] nlohmann::json to_json(const Population& population);
[[nodiscard]] Expected<Population> population_from_json(const nlohmann::json& j,
                                                        std::string_view where);

}  // namespace boodle::population
