#include "boodle/demo/demo.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "boodle/landmarks/io.hpp"
#include "boodle/landmarks/voxel_index.hpp"
#include "boodle/population/populate.hpp"
#include "boodle/store/project.hpp"

namespace boodle::demo {
namespace fs = std::filesystem;

population::PopulationRules demo_rules(const phantom::GreyLevels& grey, double radius_um) {
  population::PopulationRules rules;
  rules.cell_types = {{"epithelium", radius_um, 64, nlohmann::json::object()},
                      {"mesenchyme", radius_um, 64, nlohmann::json::object()}};
  const double split = 0.5 * (grey.epithelium + grey.mesenchyme);
  population::GreyRange low;
  low.max_grey = split;
  low.type = "epithelium";
  population::GreyRange high;
  high.min_grey = split;
  high.type = "mesenchyme";
  rules.ranges = {low, high};
  return rules;
}

double radius_for_cell_count(double tissue_volume_um3, double cells) {
  // cell_volume_um3(r) = (π/6)·r³/φ  ⇒  r = ∛(6·φ·V / (π·N)).
  return std::cbrt(6.0 * population::kRsaSaturationDensity * tissue_volume_um3 /
                   (std::numbers::pi * cells));
}

namespace {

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

}  // namespace

Expected<DemoResult> build_demo_project(const DemoOptions& options, Progress* progress) {
  NullProgress quiet;
  Progress* out = progress != nullptr ? progress : &quiet;
  DemoResult result;
  result.phantom_dir = options.out / "phantom";
  result.project_dir = options.out / "project";
  auto manifest = phantom_for(options, result.phantom_dir, result.phantom_reused, progress);
  if (!manifest) return manifest.error();
  if (result.phantom_reused) out->note("phantom: reusing " + result.phantom_dir.string());
  const std::string series(kSeries);

  for (const auto& stage : manifest->stages) {
    scans::ImportRequest request;
    request.source = result.phantom_dir / stage.path;
    request.project = result.project_dir;
    request.series = series;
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

  auto project = store::Project::open(result.project_dir, store::OpenMode::kOpenExisting);
  if (!project) return project.error();
  std::optional<landmarks::LandmarkSet> stage0_set;
  std::optional<preprocess::ProcessedScan> stage0_scan;
  for (auto& row : result.stages) {
    auto set = landmarks::read_landmarks(result.phantom_dir / row.stage.landmarks_path);
    if (!set) return set.error();
    set->name = std::string(kLandmarkSet);
    auto scan = scans::load_scan(*project, series, row.stage.index);
    if (!scan) return scan.error();
    row.landmarks = set->size();
    row.landmark_warnings =
        landmarks::check_inside(*set, landmarks::bounds_of(scan->grey.geometry)).size();
    if (auto r = project->save_landmark_set(row.import.state_id, *set, /*replace=*/true); !r)
      return r.error();

    landmarks::SelectionSpec spec;
    spec.mode = landmarks::SelectionSpec::Mode::kSphere;
    spec.radius_um = options.near_radius_um;
    const landmarks::VoxelIndex index(scan->cloud);
    auto near = landmarks::evaluate(spec, index, *set);
    if (!near) return near.error();
    row.near = landmarks::selection_stats(*near, scan->cloud);
    store::StoredSelection stored{std::string(kNearSelection), set->name, spec, *near, row.near, {}};
    if (auto r = project->save_selection(row.import.state_id, stored, /*replace=*/true); !r)
      return r.error();
    if (row.stage.index == 0) {
      stage0_set = std::move(*set);
      stage0_scan = std::move(*scan);
    }
  }
  if (!stage0_scan) return result;

  // Stage 0: a sphere about the landmarks that covers the whole tissue, filled with two cell
  // types whose radius makes the whole stage-0 tissue hold the paper's 219 cells.
  const auto& s0 = result.stages.front();
  const auto& cloud = stage0_scan->cloud;
  result.formula_radius_um =
      radius_for_cell_count(s0.stage.tissue_volume_um3, phantom::kPaperCellCounts[0]);
  result.cell_radius_um = result.formula_radius_um;
  landmarks::SelectionSpec spec;
  spec.mode = landmarks::SelectionSpec::Mode::kSphere;
  spec.radius_um = covering_radius(cloud, *stage0_set, stage0_scan->grey.geometry.spacing_um.maxCoeff());
  const landmarks::VoxelIndex index(cloud);
  auto tissue = landmarks::evaluate(spec, index, *stage0_set);
  if (!tissue) return tissue.error();
  const auto stats = landmarks::selection_stats(*tissue, cloud);
  result.tissue_voxels = stats.voxel_count;
  store::StoredSelection stored{std::string(kTissueSelection), stage0_set->name, spec, *tissue,
                                stats, {}};
  if (auto r = project->save_selection(s0.import.state_id, stored, /*replace=*/true); !r)
    return r.error();
  // The formula holds for regions many cells wide; the stage-0 body is only a few cells thick,
  // where boundary cells claim less. A few secant-like steps on r, from the formula's value,
  // bring the placed count to the paper's (deterministic: same seed, same steps).
  population::PopulateOptions popts;
  popts.seed = options.population_seed;
  const double target = phantom::kPaperCellCounts[0];
  auto rules = demo_rules(manifest->grey, result.cell_radius_um);
  auto populated = population::populate(cloud, *tissue, rules, popts);
  if (!populated) return populated.error();
  // The count is a random function of r, so keep the closest of the tries.
  auto miss = [&](const population::PopulateResult& p) {
    return std::abs(static_cast<double>(p.population.cells.size()) / target - 1.0);
  };
  double radius = result.cell_radius_um;
  for (int step = 0; step < 8 && miss(*populated) > 0.01; ++step) {
    const double n = static_cast<double>(populated->population.cells.size());
    if (n == 0.0) break;
    radius *= std::cbrt(n / target);
    auto next_rules = demo_rules(manifest->grey, radius);
    auto next = population::populate(cloud, *tissue, next_rules, popts);
    if (!next) return next.error();
    if (miss(*next) < miss(*populated)) {
      populated = std::move(next);
      rules = std::move(next_rules);
      result.cell_radius_um = radius;
    }
  }
  const double voxel_um3 = stage0_scan->grey.geometry.voxel_volume_um3();
  result.expected_cells = population::expected_cell_count(
      static_cast<double>(stats.voxel_count) * voxel_um3, rules.gather_radius());
  std::vector<store::StoredCell> cells;
  for (const auto& c : populated->population.cells) {
    const auto* type = rules.find(c.type);
    cells.push_back({0, c, type->radius_um, type->particle_count, std::string(kTissueSelection)});
    ++result.cells_per_type[c.type];
  }
  result.cells = cells.size();
  if (auto r = project->add_cells(s0.import.state_id, rules.cell_types, cells,
                                  std::string(kTissueSelection));
      !r)
    return r.error();
  return result;
}

}  // namespace boodle::demo
