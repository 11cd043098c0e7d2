#pragma once
/// A k-d tree (nanoflann) over the voxel centres of a VoxelCloud, or over a subset of them.
/// Distances are Euclidean in µm. Results are exact in double precision: the tree's float search
/// gathers candidates with a small margin and each is re-checked against the double distance.

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

namespace boodle::preprocess {
struct VoxelCloud;
}

namespace boodle::landmarks {

class VoxelIndex {
 public:
  /// Indexes every voxel. The cloud must outlive the index and stay unchanged.
  explicit VoxelIndex(const preprocess::VoxelCloud& cloud);
  /// Indexes the voxels `subset` (indices into the cloud). "Local" indices below are positions
  /// in `subset`; the subset is copied.
  VoxelIndex(const preprocess::VoxelCloud& cloud, std::span<const std::uint32_t> subset);
  ~VoxelIndex();
  VoxelIndex(VoxelIndex&&) noexcept;
  VoxelIndex& operator=(VoxelIndex&&) noexcept;
  VoxelIndex(const VoxelIndex&) = delete;
  VoxelIndex& operator=(const VoxelIndex&) = delete;

  [[nodiscard]] std::size_t size() const;
  [[nodiscard]] const preprocess::VoxelCloud& cloud() const;
  /// The cloud index of a local index (the identity without a subset).
  [[nodiscard]] std::uint32_t cloud_index(std::uint32_t local) const;

  /// Local indices of the voxels with |p − centre| <= radius_um, ascending, into `out` (cleared).
  void within_radius(const Eigen::Vector3d& centre_um, double radius_um,
                     std::vector<std::uint32_t>& out) const;
  /// Local indices of exactly min(k, size()) nearest voxels, nearest first; ties go to the lower
  /// index.
  void nearest(const Eigen::Vector3d& centre_um, std::size_t k,
               std::vector<std::uint32_t>& out) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace boodle::landmarks
