#pragma once
/// The result of preprocessing one scan: the tissue voxel cloud, the processed grids and a display
/// mesh. Positions are micrometres in the LPS world frame.

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include "boodle/volume/volume.hpp"

namespace boodle::preprocess {

/// Foreground (tissue) voxel centres with their grey values and tissue labels, structure of
/// arrays. Order: grid order of the processed grid (i fastest), so it is deterministic.
struct VoxelCloud {
  std::vector<float> x_um, y_um, z_um;
  std::vector<float> grey;
  std::vector<std::uint8_t> label;  ///< 1..K tissue class
  [[nodiscard]] std::size_t size() const { return x_um.size(); }
  void reserve(std::size_t n);
  void push_back(float x, float y, float z, float g, std::uint8_t l);
};

/// A triangle surface in µm.
struct TriangleMesh {
  std::vector<std::array<float, 3>> vertices_um;
  std::vector<std::array<std::uint32_t, 3>> triangles;
  [[nodiscard]] double area_um2() const;
  /// Signed enclosed volume (positive for outward-facing triangles of a closed surface).
  [[nodiscard]] double enclosed_volume_um3() const;
};

/// Counts and timings of one pipeline run.
struct StageTiming {
  std::string stage;
  double seconds = 0.0;
};
struct ScanStats {
  std::int64_t input_voxels = 0;
  std::int64_t segmented_voxels = 0;     ///< tissue voxels after segmentation (full resolution)
  std::int64_t components_found = 0;
  std::int64_t components_removed = 0;
  std::int64_t component_voxels_removed = 0;
  std::int64_t processed_grid_voxels = 0;  ///< voxels of the downsampled grid
  std::int64_t cloud_outliers_removed = 0;
  std::int64_t kept_voxels = 0;            ///< tissue voxels in the final cloud
  std::int64_t mesh_triangles = 0;
  std::vector<double> thresholds;          ///< grey thresholds between classes, ascending
  std::vector<StageTiming> timings;
  double tissue_volume_um3 = 0.0;
};

struct ProcessedScan {
  volume::Volume grey;          ///< filtered, downsampled grey values
  volume::LabelVolume labels;   ///< 0 background, 1..K tissue classes; outliers cleared
  VoxelCloud cloud;             ///< tissue voxels of `labels`
  TriangleMesh mesh;            ///< decimated display surface of the tissue
  ScanStats stats;
};

/// Rebuilds the voxel cloud from the grids (used after loading a cached scan).
[[nodiscard]] VoxelCloud cloud_from_grids(const volume::Volume& grey,
                                          const volume::LabelVolume& labels);

/// The same cloud cloud_from_grids builds, without the grey grid: positions and labels from
/// `labels`, grey values from `stored`, a cloud of the same grids in cloud order (the store's
/// cloud PLY, written at import from the grey grid the store keeps). nullopt when `stored` is
/// not the cloud of `labels` (another voxel count or other labels).
[[nodiscard]] std::optional<VoxelCloud> cloud_from_labels(const volume::LabelVolume& labels,
                                                          const VoxelCloud& stored);

}  // namespace boodle::preprocess
