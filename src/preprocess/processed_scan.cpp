#include "boodle/preprocess/processed_scan.hpp"

#include <Eigen/Geometry>
#include <array>
#include <optional>

namespace boodle::preprocess {

void VoxelCloud::reserve(std::size_t n) {
  x_um.reserve(n);
  y_um.reserve(n);
  z_um.reserve(n);
  grey.reserve(n);
  label.reserve(n);
}

void VoxelCloud::push_back(float x, float y, float z, float g, std::uint8_t l) {
  x_um.push_back(x);
  y_um.push_back(y);
  z_um.push_back(z);
  grey.push_back(g);
  label.push_back(l);
}

namespace {
/// The corners of triangle `t` in double precision.
std::array<Eigen::Vector3d, 3> corners(const TriangleMesh& mesh,
                                       const std::array<std::uint32_t, 3>& t) {
  std::array<Eigen::Vector3d, 3> p;
  for (int i = 0; i < 3; ++i) p[i] = Eigen::Vector3f(mesh.vertices_um[t[i]].data()).cast<double>();
  return p;
}
}  // namespace

double TriangleMesh::area_um2() const {
  double area = 0.0;
  for (const auto& t : triangles) {
    const auto [a, b, c] = corners(*this, t);
    area += 0.5 * (b - a).cross(c - a).norm();
  }
  return area;
}

double TriangleMesh::enclosed_volume_um3() const {
  double volume = 0.0;
  for (const auto& t : triangles) {
    const auto [a, b, c] = corners(*this, t);
    volume += a.dot(b.cross(c)) / 6.0;
  }
  return volume;
}

namespace {
/// The tissue voxels of `labels` in grid order, each with grey_of(linear index, cloud rank).
template <class GreyOf>
VoxelCloud cloud_of(const volume::LabelVolume& labels, GreyOf grey_of) {
  VoxelCloud cloud;
  const auto& g = labels.geometry;
  std::size_t n = 0;
  for (auto l : labels.labels) n += l != 0 ? 1 : 0;
  cloud.reserve(n);
  std::size_t at = 0;
  for (std::int64_t k = 0; k < g.size[2]; ++k) {
    for (std::int64_t j = 0; j < g.size[1]; ++j) {
      for (std::int64_t i = 0; i < g.size[0]; ++i, ++at) {
        const auto l = labels.labels[at];
        if (l == 0) continue;
        const Eigen::Vector3d p = g.index_to_world(
            {static_cast<double>(i), static_cast<double>(j), static_cast<double>(k)});
        cloud.push_back(static_cast<float>(p[0]), static_cast<float>(p[1]),
                        static_cast<float>(p[2]), grey_of(at, cloud.size()), l);
      }
    }
  }
  return cloud;
}
}  // namespace

VoxelCloud cloud_from_grids(const volume::Volume& grey, const volume::LabelVolume& labels) {
  return cloud_of(labels, [&](std::size_t at, std::size_t) { return grey.values[at]; });
}

std::optional<VoxelCloud> cloud_from_labels(const volume::LabelVolume& labels,
                                            const VoxelCloud& stored) {
  std::size_t n = 0;
  for (auto l : labels.labels) n += l != 0 ? 1 : 0;
  if (n != stored.size() || stored.grey.size() != n) return std::nullopt;
  VoxelCloud cloud = cloud_of(labels, [&](std::size_t, std::size_t rank) { return stored.grey[rank]; });
  if (cloud.label != stored.label) return std::nullopt;
  return cloud;
}

}  // namespace boodle::preprocess
