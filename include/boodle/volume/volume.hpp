#pragma once
/// Volumes: a 3D grid of grey values with its physical placement. All lengths are micrometres in
/// the LPS world frame of ITK and DICOM (3D Slicer shows the same points in mm, RAS: x and y
/// negated). world = origin + direction * (spacing ⊙ index), index (0,0,0) is the first voxel's
/// centre.

#include <Eigen/Core>
#include <Eigen/LU>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace boodle::volume {

/// Grid size and physical placement.
struct Geometry {
  std::array<std::int64_t, 3> size{0, 0, 0};        ///< voxels along i, j, k
  Eigen::Vector3d spacing_um{1.0, 1.0, 1.0};         ///< voxel size along i, j, k
  Eigen::Vector3d origin_um{0.0, 0.0, 0.0};          ///< world position of voxel (0,0,0)'s centre
  Eigen::Matrix3d direction = Eigen::Matrix3d::Identity();  ///< columns: world axes of i, j, k

  [[nodiscard]] std::int64_t voxel_count() const { return size[0] * size[1] * size[2]; }
  [[nodiscard]] double voxel_volume_um3() const {
    return spacing_um.prod() * std::abs(direction.determinant());
  }
  /// Linear index with i fastest (ITK / NRRD order).
  [[nodiscard]] std::int64_t linear(std::int64_t i, std::int64_t j, std::int64_t k) const {
    return i + size[0] * (j + size[1] * k);
  }
  [[nodiscard]] Eigen::Vector3d index_to_world(const Eigen::Vector3d& index) const {
    return origin_um + direction * spacing_um.cwiseProduct(index);
  }
  [[nodiscard]] Eigen::Vector3d world_to_index(const Eigen::Vector3d& world_um) const {
    return (direction.inverse() * (world_um - origin_um)).cwiseQuotient(spacing_um);
  }
  [[nodiscard]] bool same_grid(const Geometry& other, double tol_um = 1e-6) const;
};

/// The pixel type a file stored, before conversion to float grey values.
enum class PixelType { kUInt8, kInt8, kUInt16, kInt16, kUInt32, kInt32, kFloat32, kFloat64 };
[[nodiscard]] const char* to_string(PixelType t);

/// A grey-value volume. Values are float after any rescale the file declares (DICOM
/// RescaleSlope/Intercept, NIfTI scl_slope/scl_inter), so CT data is in HU.
struct Volume {
  Geometry geometry;
  std::vector<float> values;  ///< voxel_count() values, i fastest
  PixelType source_pixel_type = PixelType::kFloat32;

  [[nodiscard]] float at(std::int64_t i, std::int64_t j, std::int64_t k) const {
    return values[static_cast<std::size_t>(geometry.linear(i, j, k))];
  }
  float& at(std::int64_t i, std::int64_t j, std::int64_t k) {
    return values[static_cast<std::size_t>(geometry.linear(i, j, k))];
  }
};

/// A label map on a grid: 0 is background, 1..K tissue classes.
struct LabelVolume {
  Geometry geometry;
  std::vector<std::uint8_t> labels;
};

}  // namespace boodle::volume
