#pragma once
/// Workflow operations on a state's virtual cells: populate a stored selection (the paper's
/// algorithm), place one by hand, list and remove them, and list the cell types.

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "boodle/app/scan_cache.hpp"
#include "boodle/app/state.hpp"
#include "boodle/core/progress.hpp"
#include "boodle/population/populate.hpp"

namespace boodle::app {

/// The cells of a population as stored in a state.
struct StoredPopulation {
  std::vector<std::int64_t> ids;                  ///< in population order
  std::map<std::string, std::size_t> per_type;   ///< cells per type name
};

/// Stores `population` (placed with `rules`) as cells of a state, each with its type's radius
/// and particle count and tagged with `selection`. With `replace`, the automatic cells populated
/// from `selection` before are removed first, in the same transaction. The one place where a
/// population becomes stored cells: `populate_selection` and the demo project use it.
[[nodiscard]] Expected<StoredPopulation> store_population(
    store::Project& project, std::int64_t state_id, const population::PopulationRules& rules,
    const population::Population& population, const std::string& selection, bool replace);

/// Fill a stored selection with cells. The rules: `rules` when set, else read from `rules_file`
/// when given, else one type (`type`, `radius_um`, `particles`). A population-rule graph
/// (`rules_graph`, else read from `rules_graph_file`) then picks among the rules' types instead
/// of their grey ranges and default (docs/graphs.md).
struct PopulateRequest {
  StateRef state;
  std::string selection;
  std::optional<population::PopulationRules> rules;
  std::filesystem::path rules_file;
  std::optional<sim::GraphSpec> rules_graph;
  std::filesystem::path rules_graph_file;
  double radius_um = 10.0;
  std::string type = "cell";
  std::uint32_t particles = 64;
  std::optional<std::size_t> count;  ///< stop after this many cells
  std::uint64_t seed = 0;            ///< same seed, same cells
  bool keep = false;                 ///< keep the cells populated from this selection before
  ScanCache* cache = nullptr;  ///< where the state's scan is read from (not owned); null: loaded
};

struct PopulateResult {
  std::string state_name, selection;
  std::vector<std::int64_t> ids;
  std::map<std::string, std::size_t> per_type;
  std::size_t assigned_voxels = 0, skipped_voxels = 0;
  bool covered = true;             ///< false: stopped at `count`
  double gather_radius_um = 0.0;
  double expected_cells = 0.0;     ///< region volume / cell volume
  std::uint64_t seed = 0;
};

/// Populates and stores. `progress` may stop it before the population or before storing
/// (kCancelled; the state's cells are then unchanged).
[[nodiscard]] Expected<PopulateResult> populate_selection(const PopulateRequest& request,
                                                          Progress* progress = nullptr);

/// A population computed as populate_selection does, not stored (the UI's preview): the summary
/// (`summary.ids` empty; per_type counts the cells), the cells with their types and positions,
/// and the rules' cell types.
struct PopulationPreview {
  PopulateResult summary;
  population::Population population;
  std::vector<population::CellType> cell_types;
};
/// Same request, same seed: the same cells populate_selection would store. `progress` may stop it
/// before the population (kCancelled).
[[nodiscard]] Expected<PopulationPreview> preview_population(const PopulateRequest& request,
                                                             Progress* progress = nullptr);

/// Place one cell by hand, at a position or at a voxel of the state's cloud. The type must be
/// stored already, or `radius_um` makes it (and overrides a stored type's radius).
struct PlaceCellRequest {
  StateRef state;
  std::string type;
  std::optional<Eigen::Vector3d> at_um;  ///< LPS µm
  std::optional<std::uint32_t> voxel;    ///< index into the state's voxel cloud
  std::optional<double> radius_um;
  std::uint32_t particles = 64;          ///< for a new type
};
struct PlaceCellResult {
  std::string state_name;
  store::StoredCell cell;  ///< with its new id
};
[[nodiscard]] Expected<PlaceCellResult> place_cell(const PlaceCellRequest& request);

/// Which cells to remove: all, those populated from a selection, or by id (all or nothing).
struct RemoveCellsRequest {
  StateRef state;
  bool all = false;
  std::string selection;
  std::vector<std::int64_t> ids;
};
struct RemoveCellsResult {
  std::string state_name;
  std::size_t removed = 0;
};
[[nodiscard]] Expected<RemoveCellsResult> remove_cells(const RemoveCellsRequest& request);

struct ListCellsRequest {
  StateRef state;
  std::string type;  ///< empty: every type
};
struct CellList {
  std::string state_name;
  std::vector<store::StoredCell> cells;         ///< in id order
  std::map<std::string, std::size_t> per_type;  ///< of the listed cells
};
[[nodiscard]] Expected<CellList> list_cells(const ListCellsRequest& request);

struct CellTypeList {
  std::string state_name;
  std::vector<population::CellType> types;
};
[[nodiscard]] Expected<CellTypeList> list_cell_types(const StateRef& state);

}  // namespace boodle::app
