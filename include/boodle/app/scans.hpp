#pragma once
/// Workflow operations on scans: import (with progress and cancellation) and export.

#include <filesystem>
#include <initializer_list>
#include <utility>
#include <nlohmann/json.hpp>
#include <string_view>
#include <vector>

#include "boodle/app/state.hpp"
#include "boodle/core/progress.hpp"
#include "boodle/scans/scans.hpp"

namespace boodle::app {

/// What an import did, with the state it went to.
struct ImportResult {
  scans::ImportOutcome outcome;
  std::string series;
  int index = 0;
};

/// The checks a front end wants before it parses the rest: a source, a project and an index.
[[nodiscard]] Expected<void> check_import_target(const scans::ImportRequest& request);

/// Imports one scan: read, preprocess once (cached), store as a state. Stages report to
/// `progress` (may be null), which can stop the import between stages: the error is then
/// kCancelled and the project is left as it was (not even created).
[[nodiscard]] Expected<ImportResult> import_scan(const scans::ImportRequest& request,
                                                 Progress* progress = nullptr);

/// The value named `name` among `choices` (name, value); else an error at `flag`: "unknown
/// <what> 'name'", expecting "a, b or c".
template <class T>
[[nodiscard]] Expected<T> parse_choice(std::string_view name, std::string_view flag,
                                       std::string_view what,
                                       std::initializer_list<std::pair<std::string_view, T>> choices) {
  std::string names;
  std::size_t i = 0;
  for (const auto& [n, value] : choices) {
    if (n == name) return value;
    if (i > 0) names += i + 1 == choices.size() ? " or " : ", ";
    names += n;
    ++i;
  }
  return make_error(ErrorCode::kInvalidArgument, std::string(flag),
                    "unknown " + std::string(what) + " '" + std::string(name) + "'", names);
}

/// "median", "curvature-flow" or "none"; errors name --filter.
[[nodiscard]] Expected<preprocess::NoiseFilter> parse_noise_filter(std::string_view name);
/// "radius", "statistical" or "none"; errors name --outliers.
[[nodiscard]] Expected<preprocess::CloudOutlierMethod> parse_outlier_method(std::string_view name);

struct ExportScanRequest {
  StateRef state;
  std::filesystem::path out;  ///< folder, created when missing
  scans::ExportFormat format = scans::ExportFormat::kBoth;
};

/// The files written, in order.
struct ExportScanResult {
  std::vector<std::filesystem::path> files;
};

/// Writes a state's cloud, mesh and grids for ParaView / MeshLab / Slicer.
[[nodiscard]] Expected<ExportScanResult> export_scan(const ExportScanRequest& request);

/// "ply", "vtp" or "both"; errors name --format.
[[nodiscard]] Expected<scans::ExportFormat> parse_export_format(std::string_view name);

}  // namespace boodle::app
