#include "boodle/landmarks/voxel_index.hpp"

#include <Eigen/Dense>  // volume.hpp (via processed_scan.hpp) uses inverse()
#include <algorithm>
#include <cmath>
#include <nanoflann.hpp>
#include <utility>

#include "boodle/preprocess/processed_scan.hpp"

namespace boodle::landmarks {

namespace {

/// nanoflann's view of the (subset of the) cloud, structure of arrays.
struct CloudView {
  const preprocess::VoxelCloud* cloud = nullptr;
  const std::vector<std::uint32_t>* subset = nullptr;  // null: all voxels

  [[nodiscard]] std::size_t kdtree_get_point_count() const {
    return subset ? subset->size() : cloud->size();
  }
  [[nodiscard]] float kdtree_get_pt(std::size_t i, std::size_t dim) const {
    const std::size_t c = subset ? (*subset)[i] : i;
    return dim == 0 ? cloud->x_um[c] : dim == 1 ? cloud->y_um[c] : cloud->z_um[c];
  }
  template <class Bbox>
  bool kdtree_get_bbox(Bbox&) const {
    return false;
  }
};

using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, CloudView>,
                                                 CloudView, 3, std::uint32_t>;
constexpr std::size_t kLeafSize = 16;
/// Up to this k, ask the tree for k neighbours directly.
constexpr std::size_t kDirectKnn = 64;

}  // namespace

struct VoxelIndex::Impl {
  const preprocess::VoxelCloud* cloud;
  std::vector<std::uint32_t> subset;
  bool has_subset = false;
  CloudView view;
  std::unique_ptr<Tree> tree;

  Impl(const preprocess::VoxelCloud& c, std::span<const std::uint32_t> s, bool use_subset)
      : cloud(&c), subset(s.begin(), s.end()), has_subset(use_subset) {
    view.cloud = cloud;
    view.subset = has_subset ? &subset : nullptr;
    tree = std::make_unique<Tree>(
        3, view,
        nanoflann::KDTreeSingleIndexAdaptorParams(
            kLeafSize, nanoflann::KDTreeSingleIndexAdaptorFlags::SkipInitialBuildIndex));
    if (view.kdtree_get_point_count() > 0) tree->buildIndex();
  }

  [[nodiscard]] std::uint32_t cloud_of(std::uint32_t local) const {
    return has_subset ? subset[local] : local;
  }
  [[nodiscard]] double dist2(std::uint32_t local, const Eigen::Vector3d& p) const {
    const std::uint32_t c = cloud_of(local);
    const double dx = static_cast<double>(cloud->x_um[c]) - p.x();
    const double dy = static_cast<double>(cloud->y_um[c]) - p.y();
    const double dz = static_cast<double>(cloud->z_um[c]) - p.z();
    return dx * dx + dy * dy + dz * dz;
  }
};

VoxelIndex::VoxelIndex(const preprocess::VoxelCloud& cloud)
    : impl_(std::make_unique<Impl>(cloud, std::span<const std::uint32_t>(), false)) {}

VoxelIndex::VoxelIndex(const preprocess::VoxelCloud& cloud, std::span<const std::uint32_t> subset)
    : impl_(std::make_unique<Impl>(cloud, subset, true)) {}

VoxelIndex::~VoxelIndex() = default;
VoxelIndex::VoxelIndex(VoxelIndex&&) noexcept = default;
VoxelIndex& VoxelIndex::operator=(VoxelIndex&&) noexcept = default;

std::size_t VoxelIndex::size() const { return impl_->view.kdtree_get_point_count(); }
const preprocess::VoxelCloud& VoxelIndex::cloud() const { return *impl_->cloud; }
std::uint32_t VoxelIndex::cloud_index(std::uint32_t local) const { return impl_->cloud_of(local); }

void VoxelIndex::within_radius(const Eigen::Vector3d& centre_um, double radius_um,
                               std::vector<std::uint32_t>& out) const {
  out.clear();
  if (size() == 0 || !(radius_um >= 0.0)) return;
  // The tree measures in float; search a little wider and decide in double.
  const double margin = 1e-5 * (radius_um + centre_um.cwiseAbs().maxCoeff()) + 1e-6;
  const double search = radius_um + margin;
  const float q[3] = {static_cast<float>(centre_um.x()), static_cast<float>(centre_um.y()),
                      static_cast<float>(centre_um.z())};
  std::vector<std::pair<std::uint32_t, float>> hits;
  nanoflann::SearchParams params;
  params.sorted = false;
  impl_->tree->radiusSearch(q, static_cast<float>(search * search), hits, params);
  const double r2 = radius_um * radius_um;
  out.reserve(hits.size());
  for (const auto& h : hits)
    if (impl_->dist2(h.first, centre_um) <= r2) out.push_back(h.first);
  std::sort(out.begin(), out.end());
}

void VoxelIndex::nearest(const Eigen::Vector3d& centre_um, std::size_t k,
                         std::vector<std::uint32_t>& out) const {
  out.clear();
  const std::size_t n = size();
  k = std::min(k, n);
  if (k == 0) return;
  const float q[3] = {static_cast<float>(centre_um.x()), static_cast<float>(centre_um.y()),
                      static_cast<float>(centre_um.z())};
  std::vector<std::pair<double, std::uint32_t>> ranked;
  if (k <= kDirectKnn) {
    // Ask the float tree for a few spare neighbours, then rank them in double with index
    // tie-breaks, so the k chosen do not depend on float rounding at the boundary.
    const std::size_t want = std::min(n, k + 8);
    std::vector<std::uint32_t> idx(want);
    std::vector<float> d2(want);
    const std::size_t found = impl_->tree->knnSearch(q, want, idx.data(), d2.data());
    for (std::size_t i = 0; i < found; ++i)
      ranked.emplace_back(impl_->dist2(idx[i], centre_um), idx[i]);
  } else {
    // nanoflann's k-NN result set inserts in O(k), so large k is quadratic. Instead: estimate
    // the radius holding k voxels from the distance of the kDirectKnn-th, grow it until it
    // holds at least k, and keep the k nearest of those (exact: everything outside the
    // radius is farther than everything inside).
    std::uint32_t idx[kDirectKnn];
    float d2[kDirectKnn];
    const std::size_t found = impl_->tree->knnSearch(q, kDirectKnn, idx, d2);
    double radius = std::sqrt(impl_->dist2(idx[found - 1], centre_um)) *
                    std::cbrt(static_cast<double>(k) / static_cast<double>(found)) * 1.1;
    radius = std::max(radius, 1e-3);
    std::vector<std::uint32_t> inside;
    for (;;) {
      within_radius(centre_um, radius, inside);
      if (inside.size() >= k) break;
      radius *= inside.empty() ? 2.0
                               : std::max(1.1, std::cbrt(1.2 * static_cast<double>(k) /
                                                         static_cast<double>(inside.size())));
    }
    ranked.reserve(inside.size());
    for (auto i : inside) ranked.emplace_back(impl_->dist2(i, centre_um), i);
    std::nth_element(ranked.begin(), ranked.begin() + static_cast<std::ptrdiff_t>(k - 1),
                     ranked.end());
    ranked.resize(k);
  }
  std::sort(ranked.begin(), ranked.end());
  out.reserve(k);
  for (std::size_t i = 0; i < std::min(k, ranked.size()); ++i) out.push_back(ranked[i].second);
}

}  // namespace boodle::landmarks
