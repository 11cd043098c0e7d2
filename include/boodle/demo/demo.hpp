#pragma once
/// The demo project: the phantom series imported as simulation states, with its landmarks, a
/// selection around them per stage and stage 0 populated with two cell types (about the paper's
/// 219 cells). This header holds its facts (names, options, rules, result);
/// app::build_demo_project (boodle/app/demo_project.hpp) builds it, for `boodle demo-project`,
/// `boodle demo`, the tests, the mock experiment and the UI.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "boodle/core/error.hpp"
#include "boodle/landmarks/selection.hpp"
#include "boodle/phantom/phantom.hpp"
#include "boodle/population/rules.hpp"
#include "boodle/scans/scans.hpp"

namespace boodle::demo {

/// Names used inside the demo project.
inline constexpr std::string_view kSeries = "phantom";
inline constexpr std::string_view kLandmarkSet = "anatomy";
inline constexpr std::string_view kNearSelection = "near_landmarks";  ///< every stage
inline constexpr std::string_view kTissueSelection = "tissue";        ///< stage 0, populated

struct DemoOptions {
  std::filesystem::path out = "demo-out";  ///< phantom/ and project/ are made inside
  int size = 128;                          ///< phantom grid size
  int stages = 4;
  std::uint64_t seed = 1;
  double downsample = 1.5;
  int threads = 0;                         ///< 0: all cores
  double near_radius_um = 40.0;            ///< radius of the per-stage selection
  std::uint64_t population_seed = 1;
};

/// One stage of the demo project.
struct DemoStage {
  phantom::StageRecord stage;
  scans::ImportOutcome import;
  std::size_t landmarks = 0;
  std::size_t landmark_warnings = 0;  ///< landmarks outside the volume (kept)
  landmarks::SelectionStats near;     ///< the kNearSelection selection
};

struct DemoResult {
  std::filesystem::path phantom_dir, project_dir;
  bool phantom_reused = false;
  std::vector<DemoStage> stages;
  double formula_radius_um = 0.0;  ///< radius_for_cell_count(stage-0 tissue volume, 219)
  double cell_radius_um = 0.0;     ///< the radius used (gather radius = both types' radius)
  double expected_cells = 0.0;     ///< population::expected_cell_count at cell_radius_um
  std::size_t tissue_voxels = 0;  ///< voxels of the stage-0 tissue selection
  std::map<std::string, std::size_t> cells_per_type;
  std::size_t cells = 0;
};

/// The two-type rules of the demo: mean grey below the midpoint of the epithelium and
/// mesenchyme grey levels → "epithelium", above → "mesenchyme"; both of radius `radius_um`.
[[nodiscard]] population::PopulationRules demo_rules(const phantom::GreyLevels& grey,
                                                     double radius_um);

/// The radius for which expected_cell_count(tissue_volume_um3, r) == cells. The demo starts from
/// it and tries up to eight steps r·∛(placed/219), keeping the try closest to 219 cells, since a
/// body a few cells thick holds more cells than the formula (boundary cells claim less).
[[nodiscard]] double radius_for_cell_count(double tissue_volume_um3, double cells);

}  // namespace boodle::demo
