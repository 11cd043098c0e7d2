#include "boodle/app/demo_project.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "boodle/app/cells.hpp"
#include "boodle/landmarks/io.hpp"
#include "boodle/landmarks/voxel_index.hpp"
#include "boodle/population/populate.hpp"
#include "boodle/store/project.hpp"

namespace boodle::app {
namespace {

namespace fs = std::filesystem;
using demo::DemoOptions;
using demo::DemoResult;

constexpr std::string_view kDemo = "demo project";

Expected<phantom::PhantomManifest> phantom_for(const DemoOptions& options, const fs::path& dir,
                                               bool& reused, Progress* progress) {
  phantom::PhantomOptions po;
  po.size = options.size;
  po.stages = options.stages;
  po.seed = options.seed;
  if (fs::exists(dir / "phantom.json")) {
    auto m = phantom::read_manifest(dir / "phantom.json");
    if (m && m->seed == po.seed && m->size == po.size &&
        static_cast<int>(m->stages.size()) == po.stages) {
      reused = true;
      m->root = dir;
      return m;
    }
  }
  reused = false;
  return phantom::write_phantom(dir, po, progress);
}

// The smallest radius about the landmarks that reaches every voxel of the cloud (plus a margin).
double covering_radius(const preprocess::VoxelCloud& cloud, const landmarks::LandmarkSet& set,
                       double margin_um) {
  double worst = 0.0;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3d p(cloud.x_um[i], cloud.y_um[i], cloud.z_um[i]);
    double best = std::numeric_limits<double>::infinity();
    for (const auto& l : set.landmarks) best = std::min(best, (l.position_um() - p).norm());
    worst = std::max(worst, best);
  }
  return worst + margin_um;
}

// Step 1: every phantom stage imported as a state of series "phantom".
Expected<void> import_stages(const DemoOptions& options, const phantom::PhantomManifest& manifest,
                             DemoResult& result, Progress* progress, Progress* out) {
  for (const auto& stage : manifest.stages) {
    if (auto c = check_stop(out, kDemo, "importing stage " + std::to_string(stage.index)); !c)
      return c.error();
    scans::ImportRequest request;
    request.source = result.phantom_dir / stage.path;
    request.project = result.project_dir;
    request.series = std::string(demo::kSeries);
    request.index = stage.index;
    request.time_h = stage.time_h;
    request.label = "t" + std::to_string(stage.index);
    request.params.downsample = options.downsample;
    request.params.segment.tissue_classes = 2;  // epithelium and mesenchyme
    request.params.threads = options.threads;
    // The demo owns its project: after a pipeline upgrade the states point at the new scans.
    request.replace = true;
    out->note("import stage " + std::to_string(stage.index) + " (" + stage.path + ")");
    auto outcome = scans::import_scan(request, progress);
    if (!outcome) return outcome.error();
    result.stages.push_back({stage, *outcome, 0, 0, {}});
  }
  return ok();
}

// A sphere selection about the set's landmarks, stored under `name`.
Expected<landmarks::Selection> store_sphere(store::Project& project, std::int64_t state_id,
                                            const std::string& name,
                                            const landmarks::LandmarkSet& set,
                                            const preprocess::VoxelCloud& cloud, double radius_um,
                                            landmarks::SelectionStats& stats) {
  landmarks::SelectionSpec spec;
  spec.mode = landmarks::SelectionSpec::Mode::kSphere;
  spec.radius_um = radius_um;
  const landmarks::VoxelIndex index(cloud);
  auto selection = landmarks::evaluate(spec, index, set);
  if (!selection) return selection.error();
  stats = landmarks::selection_stats(*selection, cloud);
  store::StoredSelection stored{name, set.name, spec, *selection, stats, {}};
  if (auto r = project.save_selection(state_id, stored, /*replace=*/true); !r) return r.error();
  return selection;
}

// Stage 0's landmarks and scan, kept for the population.
struct Stage0 {
  landmarks::LandmarkSet set;
  preprocess::ProcessedScan scan;
};

// Step 2: each stage's landmarks as set "anatomy" and the selection near them.
Expected<std::optional<Stage0>> landmarks_and_selections(store::Project& project,
                                                         const DemoOptions& options,
                                                         DemoResult& result, Progress* out) {
  std::optional<Stage0> stage0;
  for (auto& row : result.stages) {
    if (auto c = check_stop(out, kDemo, "the landmarks of stage " + std::to_string(row.stage.index));
        !c)
      return c.error();
    auto set = landmarks::read_landmarks(result.phantom_dir / row.stage.landmarks_path);
    if (!set) return set.error();
    set->name = std::string(demo::kLandmarkSet);
    auto scan = scans::load_scan(project, std::string(demo::kSeries), row.stage.index);
    if (!scan) return scan.error();
    row.landmarks = set->size();
    row.landmark_warnings =
        landmarks::check_inside(*set, landmarks::bounds_of(scan->grey.geometry)).size();
    if (auto r = project.save_landmark_set(row.import.state_id, *set, /*replace=*/true); !r)
      return r.error();
    auto near = store_sphere(project, row.import.state_id, std::string(demo::kNearSelection), *set,
                             scan->cloud, options.near_radius_um, row.near);
    if (!near) return near.error();
    if (row.stage.index == 0) stage0 = Stage0{std::move(*set), std::move(*scan)};
  }
  return stage0;
}

// The stage-0 population and the rules that placed it.
struct Populated {
  population::PopulationRules rules;
  population::PopulateResult placed;
  double radius_um = 0.0;
};

// Step 3: the formula holds for regions many cells wide; the stage-0 body is only a few cells
// thick, where boundary cells claim less. A few secant-like steps on r, from the formula's value,
// bring the placed count to the paper's (deterministic: same seed, same steps). The count is a
// random function of r, so the closest of the tries is kept.
Expected<Populated> populate_to_paper_count(const preprocess::VoxelCloud& cloud,
                                            const landmarks::Selection& tissue,
                                            const phantom::GreyLevels& grey, double radius_um,
                                            std::uint64_t seed, Progress* out) {
  population::PopulateOptions popts;
  popts.seed = seed;
  const double target = phantom::kPaperCellCounts[0];
  auto rules = demo::demo_rules(grey, radius_um);
  auto first = population::populate(cloud, tissue, rules, popts);
  if (!first) return first.error();
  Populated best{std::move(rules), std::move(*first), radius_um};
  auto miss = [&](const population::PopulateResult& p) {
    return std::abs(static_cast<double>(p.population.cells.size()) / target - 1.0);
  };
  double radius = radius_um;
  for (int step = 0; step < 8 && miss(best.placed) > 0.01; ++step) {
    if (auto c = check_stop(out, kDemo, "populating stage 0"); !c) return c.error();
    const double n = static_cast<double>(best.placed.population.cells.size());
    if (n == 0.0) break;
    // Each step scales the last tried radius, whichever try is kept.
    radius *= std::cbrt(n / target);
    auto next_rules = demo::demo_rules(grey, radius);
    auto next = population::populate(cloud, tissue, next_rules, popts);
    if (!next) return next.error();
    if (miss(*next) < miss(best.placed)) best = {std::move(next_rules), std::move(*next), radius};
  }
  return best;
}

}  // namespace

Expected<DemoResult> build_demo_project(const DemoOptions& options, Progress* progress) {
  NullProgress quiet;
  Progress* out = progress != nullptr ? progress : &quiet;
  DemoResult result;
  result.phantom_dir = options.out / "phantom";
  result.project_dir = options.out / "project";
  if (auto c = check_stop(out, kDemo, "the phantom"); !c) return c.error();
  auto manifest = phantom_for(options, result.phantom_dir, result.phantom_reused, progress);
  if (!manifest) return manifest.error();
  if (result.phantom_reused) out->note("phantom: reusing " + result.phantom_dir.string());
  if (auto r = import_stages(options, *manifest, result, progress, out); !r) return r.error();
  auto project = store::Project::open(result.project_dir, store::OpenMode::kOpenExisting);
  if (!project) return project.error();
  auto stage0 = landmarks_and_selections(*project, options, result, out);
  if (!stage0) return stage0.error();
  if (!*stage0) return result;

  // Stage 0: a sphere about the landmarks that covers the whole tissue, filled with two cell
  // types whose radius makes the whole stage-0 tissue hold the paper's 219 cells.
  const auto& s0 = result.stages.front();
  const auto& cloud = (*stage0)->scan.cloud;
  const auto& geometry = (*stage0)->scan.grey.geometry;
  result.formula_radius_um =
      demo::radius_for_cell_count(s0.stage.tissue_volume_um3, phantom::kPaperCellCounts[0]);
  landmarks::SelectionStats stats;
  auto tissue = store_sphere(*project, s0.import.state_id, std::string(demo::kTissueSelection),
                             (*stage0)->set, cloud,
                             covering_radius(cloud, (*stage0)->set, geometry.spacing_um.maxCoeff()),
                             stats);
  if (!tissue) return tissue.error();
  result.tissue_voxels = stats.voxel_count;
  auto populated = populate_to_paper_count(cloud, *tissue, manifest->grey,
                                           result.formula_radius_um, options.population_seed, out);
  if (!populated) return populated.error();
  result.cell_radius_um = populated->radius_um;
  result.expected_cells = population::expected_cell_count(
      static_cast<double>(stats.voxel_count) * geometry.voxel_volume_um3(),
      populated->rules.gather_radius());
  if (auto c = check_stop(out, kDemo, "storing the cells"); !c) return c.error();
  auto stored = store_population(*project, s0.import.state_id, populated->rules,
                                 populated->placed.population, std::string(demo::kTissueSelection),
                                 /*replace=*/true);
  if (!stored) return stored.error();
  result.cells_per_type = std::move(stored->per_type);
  result.cells = populated->placed.population.cells.size();
  return result;
}

}  // namespace boodle::app
