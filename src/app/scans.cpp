#include "boodle/app/scans.hpp"

namespace boodle::app {

Expected<void> check_import_target(const scans::ImportRequest& r) {
  if (r.source.empty())
    return make_error(ErrorCode::kInvalidArgument, "import", "no PATH given",
                      "a scan file or folder (see boodle import --help)");
  if (r.project.empty())
    return make_error(ErrorCode::kInvalidArgument, "--project", "missing", "a project folder");
  if (r.index < 0)
    return make_error(ErrorCode::kInvalidArgument, "--index", "missing or negative",
                      "the scan's order in its series: 0, 1, ...");
  return ok();
}

Expected<ImportResult> import_scan(const scans::ImportRequest& request, Progress* progress) {
  if (auto r = check_import_target(request); !r) return r.error();
  auto outcome = scans::import_scan(request, progress);
  if (!outcome) return outcome.error();
  return ImportResult{std::move(*outcome), request.series, request.index};
}

Expected<preprocess::NoiseFilter> parse_noise_filter(std::string_view name) {
  using F = preprocess::NoiseFilter;
  return parse_choice<F>(name, "--filter", "filter",
                         {{"median", F::kMedian}, {"curvature-flow", F::kCurvatureFlow},
                          {"none", F::kNone}});
}

Expected<preprocess::CloudOutlierMethod> parse_outlier_method(std::string_view name) {
  using M = preprocess::CloudOutlierMethod;
  return parse_choice<M>(name, "--outliers", "method",
                         {{"radius", M::kRadius}, {"statistical", M::kStatistical},
                          {"none", M::kNone}});
}

Expected<ExportScanResult> export_scan(const ExportScanRequest& request) {
  auto project = store::Project::open(request.state.project, store::OpenMode::kOpenExisting);
  if (!project) return project.error();
  auto files = scans::export_scan(*project, request.state.series, request.state.index,
                                  request.out, request.format);
  if (!files) return files.error();
  return ExportScanResult{std::move(*files)};
}

Expected<scans::ExportFormat> parse_export_format(std::string_view name) {
  using F = scans::ExportFormat;
  return parse_choice<F>(name, "--format", "format",
                         {{"ply", F::kPly}, {"vtp", F::kVtp}, {"both", F::kBoth}});
}

}  // namespace boodle::app
