#pragma once
/// Scans in a project: import (read → preprocess → store, with the cache), load and export.
/// This is the library API behind `boodle import`, `boodle export-scan` and the server.

#include <filesystem>
#include <optional>
#include <string>

#include "boodle/core/error.hpp"
#include "boodle/core/progress.hpp"
#include "boodle/preprocess/pipeline.hpp"
#include "boodle/store/project.hpp"
#include "boodle/volume/io.hpp"

namespace boodle::scans {

struct ImportRequest {
  std::filesystem::path source;      ///< file or folder to import
  std::filesystem::path project;     ///< project folder, created on first use
  std::string series = "default";    ///< the paper's "project name"
  int index = 0;                     ///< order of the scan within its series
  std::optional<double> time_h;      ///< developmental time, when known
  std::string label;
  bool replace = false;              ///< re-point an occupied index at this scan
  volume::ReadOptions read;          ///< DICOM series choice, spacing override
  preprocess::PipelineParams params;
};

struct ImportOutcome {
  bool cached = false;           ///< the scan was found in the cache: no processing done
  bool already_present = false;  ///< the state already referenced this scan: nothing changed
  std::string cache_key;
  std::string content_hash;
  std::int64_t scan_id = 0;
  std::int64_t state_id = 0;
  preprocess::ScanStats stats;   ///< from the processing run, or as stored
  double seconds = 0.0;
};

/// Imports one scan. Errors leave the project exactly as it was (it is not even created).
[[nodiscard]] Expected<ImportOutcome> import_scan(const ImportRequest& request,
                                                  Progress* progress = nullptr);

/// The cache key: (content hash of the input, canonical parameters, pipeline version).
[[nodiscard]] std::string cache_key(const std::string& content_hash,
                                    const preprocess::PipelineParams& params);

/// Loads the processed scan of a state (grids from NRRD, mesh from PLY, cloud rebuilt).
[[nodiscard]] Expected<preprocess::ProcessedScan> load_scan(const store::Project& project,
                                                           const std::string& series, int index);

/// What a viewer needs of a state's scan to frame and draw it, without the grey grid or the mesh.
struct ScanCloud {
  volume::Geometry grid;            ///< the processed grid
  preprocess::VoxelCloud cloud;     ///< as load_scan rebuilds it
  std::size_t mesh_vertices = 0, mesh_triangles = 0;  ///< of the mesh load_scan reads
};
/// load_scan's grid geometry, cloud and mesh sizes, the same values, read cheaply: the label
/// grid, the stored cloud's grey values (the cloud PLY written at import from the grey grid the
/// store keeps) and the mesh PLY's header. A scan without those blobs, or with blobs of another
/// kind, is read with load_scan.
[[nodiscard]] Expected<ScanCloud> load_scan_cloud(const store::Project& project,
                                                  const std::string& series, int index);

enum class ExportFormat { kPly, kVtp, kBoth };
/// Writes cloud.ply/.vtp, mesh.ply/.vtp and the processed grids (grey.nrrd, labels.nrrd).
[[nodiscard]] Expected<std::vector<std::filesystem::path>> export_scan(
    const store::Project& project, const std::string& series, int index,
    const std::filesystem::path& out_dir, ExportFormat format);

/// ScanStats ↔ JSON, as stored in the catalogue.
[[nodiscard]] nlohmann::json stats_to_json(const preprocess::ScanStats& stats);
[[nodiscard]] preprocess::ScanStats stats_from_json(const nlohmann::json& j);

}  // namespace boodle::scans
