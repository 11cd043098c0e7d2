// boodle import: read a scan, preprocess it once, store it as a simulation state.
#include <cstdio>
#include <iostream>
#include <sstream>

#include "boodle/core/units.hpp"
#include "boodle/scans/scans.hpp"
#include "commands.hpp"

namespace boodle::cli {
namespace {

struct ImportArgs {
  std::string path, project, series = "default", label, dicom_series, spacing, filter = "median",
                        outliers = "radius", thresholds;
  int index = -1, filter_radius = 1, filter_iterations = 3, classes = 1, threads = 0;
  std::optional<double> time_h;
  double downsample = 1.5, min_component_fraction = 0.05;
  std::int64_t min_component = 64, max_triangles = 200000;
  bool replace = false, explain = false, json = false, no_mesh = false;
};

Expected<scans::ImportRequest> to_request(const ImportArgs& a) {
  scans::ImportRequest r;
  r.source = a.path;
  r.project = a.project;
  r.series = a.series;
  r.index = a.index;
  r.time_h = a.time_h;
  r.label = a.label;
  r.replace = a.replace;
  r.read.dicom_series = a.dicom_series;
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
  if (a.filter == "median") p.filter.kind = preprocess::NoiseFilter::kMedian;
  else if (a.filter == "curvature-flow") p.filter.kind = preprocess::NoiseFilter::kCurvatureFlow;
  else if (a.filter == "none") p.filter.kind = preprocess::NoiseFilter::kNone;
  else return make_error(ErrorCode::kInvalidArgument, "--filter", "unknown filter '" + a.filter + "'",
                         "median, curvature-flow or none");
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
  if (a.outliers == "radius") p.cloud_outliers.method = preprocess::CloudOutlierMethod::kRadius;
  else if (a.outliers == "statistical")
    p.cloud_outliers.method = preprocess::CloudOutlierMethod::kStatistical;
  else if (a.outliers == "none") p.cloud_outliers.method = preprocess::CloudOutlierMethod::kNone;
  else return make_error(ErrorCode::kInvalidArgument, "--outliers",
                         "unknown method '" + a.outliers + "'", "radius, statistical or none");
  p.mesh.enabled = !a.no_mesh;
  p.mesh.max_triangles = a.max_triangles;
  return r;
}

}  // namespace

void register_import(CLI::App& root, Registry& registry) {
  auto args = std::make_shared<ImportArgs>();
  auto* cmd = root.add_subcommand(
      "import", "Import a CT / micro-CT scan as a simulation state: read, preprocess once, cache.");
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
  cmd->footer(
      "Examples:\n"
      "  boodle import --explain\n"
      "  boodle import scans/e3_dicom --project chick --series hh18 --index 0 --time-h 0\n"
      "  boodle import scans/e4.nii.gz --project chick --series hh18 --index 1 --downsample 2.0\n"
      "  boodle import stack.tif --project p --index 0 --spacing 4um --classes 2\n"
      "Importing the same file with the same parameters again reuses the cached result.");
  registry.add(cmd, [args]() -> int {
    if (args->explain) {
      std::fputs(preprocess::explain().c_str(), stdout);
      return 0;
    }
    if (args->path.empty()) {
      return report(make_error(ErrorCode::kInvalidArgument, "import", "no PATH given",
                               "a scan file or folder (see boodle import --help)"));
    }
    if (args->project.empty()) {
      return report(make_error(ErrorCode::kInvalidArgument, "--project", "missing",
                               "a project folder"));
    }
    if (args->index < 0) {
      return report(make_error(ErrorCode::kInvalidArgument, "--index", "missing or negative",
                               "the scan's order in its series: 0, 1, ..."));
    }
    auto request = to_request(*args);
    if (!request) return report(request.error());
    auto progress = make_console_progress(stderr);
    auto outcome = scans::import_scan(*request, progress.get());
    if (!outcome) return report(outcome.error());
    const auto& s = outcome->stats;
    if (args->json) {
      nlohmann::json j = scans::stats_to_json(s);
      j["cached"] = outcome->cached;
      j["already_present"] = outcome->already_present;
      j["cache_key"] = outcome->cache_key;
      j["content_hash"] = outcome->content_hash;
      j["scan_id"] = outcome->scan_id;
      j["state_id"] = outcome->state_id;
      j["series"] = args->series;
      j["index"] = args->index;
      j["seconds"] = outcome->seconds;
      std::cout << j.dump(2) << "\n";
    } else {
      std::printf("%s %s #%d: %lld voxels -> %lld kept, %lld triangles, %.2f s%s\n",
                  outcome->cached ? "cached" : "imported", args->series.c_str(), args->index,
                  static_cast<long long>(s.input_voxels), static_cast<long long>(s.kept_voxels),
                  static_cast<long long>(s.mesh_triangles), outcome->seconds,
                  outcome->already_present ? " (state already present)" : "");
    }
    return 0;
  });
}

}  // namespace boodle::cli
