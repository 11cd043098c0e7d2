// boodle import: read a scan, preprocess it once, store it as a simulation state.
#include <cstdio>

#include "boodle/app/json.hpp"
#include "boodle/app/scans.hpp"
#include "commands.hpp"
#include "state_args.hpp"

namespace boodle::cli {
namespace {

struct ImportArgs {
  std::string path, project, series = "default", label, dicom_series, spacing, filter = "median",
                        outliers = "radius", thresholds;
  int index = -1, filter_radius = 1, filter_iterations = 3, classes = 1, threads = 0;
  std::optional<double> time_h, max_memory_gb;
  double downsample = 1.5, min_component_fraction = 0.05;
  std::int64_t min_component = 64, max_triangles = 200000;
  bool replace = false, explain = false, json = false, no_mesh = false;
};

// Fills the request from the flags. The target (path, project, index) is checked first, so
// its errors come before those of the other flags.
Expected<scans::ImportRequest> to_request(const ImportArgs& a) {
  scans::ImportRequest r;
  r.source = a.path;
  r.project = a.project;
  r.series = a.series;
  r.index = a.index;
  if (auto t = app::check_import_target(r); !t) return t.error();
  r.time_h = a.time_h;
  r.label = a.label;
  r.replace = a.replace;
  r.read.dicom_series = a.dicom_series;
  if (a.max_memory_gb) {
    auto budget = volume::memory_budget_from_gb(*a.max_memory_gb);
    if (!budget) return budget.error();
    r.read.memory_budget_bytes = *budget;
  }
  if (!a.spacing.empty()) {
    std::vector<double> parts;
    std::stringstream ss(a.spacing);
    std::string item;
    while (std::getline(ss, item, ',')) {
      auto v = parse_length_um(item, "--spacing");
      if (!v) return v.error();
      parts.push_back(*v);
    }
    if (parts.size() == 1) parts = {parts[0], parts[0], parts[0]};
    if (parts.size() != 3) {
      return make_error(ErrorCode::kInvalidArgument, "--spacing", "needs one or three lengths",
                        "e.g. 4um or 4um,4um,8um");
    }
    r.read.spacing_um = Eigen::Vector3d(parts[0], parts[1], parts[2]);
  }
  auto& p = r.params;
  p.downsample = a.downsample;
  p.threads = a.threads;
  auto filter = app::parse_noise_filter(a.filter);
  if (!filter) return filter.error();
  p.filter.kind = *filter;
  p.filter.radius_voxels = a.filter_radius;
  p.filter.iterations = a.filter_iterations;
  p.segment.tissue_classes = a.classes;
  if (!a.thresholds.empty()) {
    p.segment.method = preprocess::SegmentMethod::kThresholds;
    std::stringstream ss(a.thresholds);
    std::string item;
    while (std::getline(ss, item, ',')) {
      try {
        p.segment.thresholds.push_back(std::stod(item));
      } catch (const std::exception&) {
        return make_error(ErrorCode::kInvalidArgument, "--thresholds",
                          "'" + item + "' is not a number", "ascending grey values: 900,1900");
      }
    }
  }
  p.components.min_voxels = a.min_component;
  p.components.min_fraction_of_largest = a.min_component_fraction;
  auto outliers = app::parse_outlier_method(a.outliers);
  if (!outliers) return outliers.error();
  p.cloud_outliers.method = *outliers;
  p.mesh.enabled = !a.no_mesh;
  p.mesh.max_triangles = a.max_triangles;
  return r;
}

int run(const ImportArgs& a) {
  if (a.explain) {
    std::fputs(preprocess::explain().c_str(), stdout);
    return 0;
  }
  auto request = to_request(a);
  if (!request) return report(request.error());
  auto progress = make_console_progress(stderr);
  auto result = app::import_scan(*request, progress.get());
  if (!result) return report(result.error());
  if (a.json) {
    print_json(app::to_json(*result));
    return 0;
  }
  const auto& o = result->outcome;
  const auto& s = o.stats;
  std::printf("%s %s #%d: %lld voxels -> %lld kept, %lld triangles, %.2f s%s\n",
              o.cached ? "cached" : "imported", a.series.c_str(), a.index,
              static_cast<long long>(s.input_voxels), static_cast<long long>(s.kept_voxels),
              static_cast<long long>(s.mesh_triangles), o.seconds,
              o.already_present ? " (state already present)" : "");
  return 0;
}

}  // namespace

// The --help footer.
constexpr const char* kExamples = R"(Examples:
  boodle import --explain
  boodle import scans/e3_dicom --project chick --series hh18 --index 0 --time-h 0
  boodle import scans/e4.nii.gz --project chick --series hh18 --index 1 --downsample 2.0
  boodle import stack.tif --project p --index 0 --spacing 4um --classes 2
  boodle import big_scan.nrrd --project p --index 2 --max-memory 96
Importing the same file with the same parameters again reuses the cached result.)";

void register_import(CLI::App& root, Registry& registry) {
  auto args = std::make_shared<ImportArgs>();
  auto* cmd = add_command(
      root, registry, args, run, kExamples, "import",
      "Import a CT / micro-CT scan as a simulation state: read, preprocess once, cache.");
  cmd->add_option("path", args->path,
                  "DICOM series folder, .nrrd/.nhdr, .nii/.nii.gz, .mha/.mhd, .tif stack, or a "
                  "folder of numbered .tif slices");
  cmd->add_option("--project", args->project, "project folder (created on first use)");
  cmd->add_option("--series", args->series, "series name (the paper's project name)")
      ->capture_default_str();
  cmd->add_option("--index", args->index, "order of this scan within its series (0, 1, ...)");
  cmd->add_option("--time-h", args->time_h, "developmental time in hours");
  cmd->add_option("--label", args->label, "free-text label of the state");
  cmd->add_option("--downsample", args->downsample, "the paper's down-sampling rate, 1.2..2.2")
      ->capture_default_str();
  cmd->add_flag("--replace", args->replace, "re-point an occupied index at this scan");
  cmd->add_option("--dicom-series", args->dicom_series,
                  "SeriesInstanceUID (or prefix) when a folder holds several series");
  cmd->add_option("--max-memory", args->max_memory_gb,
                  "memory budget in GB for reading and processing the scan (default: half of "
                  "this machine's memory)");
  cmd->add_option("--spacing", args->spacing,
                  "override the voxel size: 4um or 4um,4um,8um (for TIFF without metadata)");
  cmd->add_option("--filter", args->filter, "noise filter: median, curvature-flow or none")
      ->capture_default_str();
  cmd->add_option("--filter-radius", args->filter_radius, "median radius in voxels")
      ->capture_default_str();
  cmd->add_option("--filter-iterations", args->filter_iterations, "curvature-flow iterations")
      ->capture_default_str();
  cmd->add_option("--classes", args->classes, "tissue classes above background (Otsu), 1..4")
      ->capture_default_str();
  cmd->add_option("--thresholds", args->thresholds, "fixed ascending grey thresholds: 900,1900");
  cmd->add_option("--min-component", args->min_component, "smallest tissue piece kept, voxels")
      ->capture_default_str();
  cmd->add_option("--min-component-fraction", args->min_component_fraction,
                  "smallest tissue piece kept, as a share of the largest")
      ->capture_default_str();
  cmd->add_option("--outliers", args->outliers, "cloud outlier removal: radius, statistical, none")
      ->capture_default_str();
  cmd->add_option("--max-triangles", args->max_triangles, "decimate the display mesh above this")
      ->capture_default_str();
  cmd->add_flag("--no-mesh", args->no_mesh, "skip the display mesh");
  cmd->add_option("--threads", args->threads, "threads (0: all cores)")->capture_default_str();
  cmd->add_flag("--explain", args->explain, "print the pipeline stages and their defaults");
  cmd->add_flag("--json", args->json, "print the result as JSON");
}

}  // namespace boodle::cli
