#pragma once
// A uniform grid over a set of points (CSR layout: points sorted by cell), for the fixed-radius
// queries of the population algorithm. Voxel clouds are grid-like, so this beats a k-d tree
// there: O(n) to build, and a query visits the few cells that overlap the sphere.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace boodle::population::detail {

class UniformGrid {
 public:
  /// Points are (x[i], y[i], z[i]) for i in [0, n); `cell_um` > 0.
  UniformGrid(const std::vector<double>& x, const std::vector<double>& y,
              const std::vector<double>& z, double cell_um)
      : x_(x), y_(y), z_(z) {
    const std::size_t n = x.size();
    lo_ = {x.empty() ? 0 : *std::min_element(x.begin(), x.end()),
           y.empty() ? 0 : *std::min_element(y.begin(), y.end()),
           z.empty() ? 0 : *std::min_element(z.begin(), z.end())};
    Eigen::Vector3d hi{x.empty() ? 0 : *std::max_element(x.begin(), x.end()),
                       y.empty() ? 0 : *std::max_element(y.begin(), y.end()),
                       z.empty() ? 0 : *std::max_element(z.begin(), z.end())};
    // Keep the dense grid within a few cells per point, however sparse the cloud.
    cell_ = cell_um;
    for (;;) {
      for (int a = 0; a < 3; ++a)
        dims_[a] = static_cast<std::int64_t>(std::floor((hi[a] - lo_[a]) / cell_)) + 1;
      if (dims_[0] * dims_[1] * dims_[2] <= static_cast<std::int64_t>(4 * n + 64)) break;
      cell_ *= 1.5;
    }
    const auto cells = static_cast<std::size_t>(dims_[0] * dims_[1] * dims_[2]);
    start_.assign(cells + 1, 0);
    std::vector<std::uint32_t> cell_of(n);
    for (std::size_t i = 0; i < n; ++i) {
      cell_of[i] =
          static_cast<std::uint32_t>(linear(coord(x[i], 0), coord(y[i], 1), coord(z[i], 2)));
      ++start_[cell_of[i] + 1];
    }
    for (std::size_t c = 0; c < cells; ++c) start_[c + 1] += start_[c];
    items_.resize(n);
    std::vector<std::uint32_t> fill(start_.begin(), start_.end() - 1);
    for (std::size_t i = 0; i < n; ++i) items_[fill[cell_of[i]]++] = static_cast<std::uint32_t>(i);
  }

  /// Calls f(i) for every point with |p_i − c| <= r (in double), cell by cell, ascending i in
  /// each cell.
  template <class F>
  void for_each_within(const Eigen::Vector3d& c, double r, F&& f) const {
    std::int64_t lo[3], hi[3];
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::max<std::int64_t>(0, coord(c[a] - r, a));
      hi[a] = std::min<std::int64_t>(dims_[a] - 1, coord(c[a] + r, a));
    }
    const double r2 = r * r;
    for (std::int64_t k = lo[2]; k <= hi[2]; ++k)
      for (std::int64_t j = lo[1]; j <= hi[1]; ++j)
        for (std::int64_t i = lo[0]; i <= hi[0]; ++i) {
          const auto cell = static_cast<std::size_t>(linear(i, j, k));
          for (std::uint32_t s = start_[cell]; s < start_[cell + 1]; ++s) {
            const std::uint32_t p = items_[s];
            const double dx = x_[p] - c.x(), dy = y_[p] - c.y(), dz = z_[p] - c.z();
            if (dx * dx + dy * dy + dz * dz <= r2) f(p);
          }
        }
  }

 private:
  [[nodiscard]] std::int64_t coord(double v, int axis) const {
    return static_cast<std::int64_t>(std::floor((v - lo_[axis]) / cell_));
  }
  [[nodiscard]] std::int64_t linear(std::int64_t i, std::int64_t j, std::int64_t k) const {
    return i + dims_[0] * (j + dims_[1] * k);
  }

  const std::vector<double>& x_;
  const std::vector<double>& y_;
  const std::vector<double>& z_;
  Eigen::Vector3d lo_;
  double cell_ = 1.0;
  std::int64_t dims_[3] = {1, 1, 1};
  std::vector<std::uint32_t> start_;
  std::vector<std::uint32_t> items_;
};

}  // namespace boodle::population::detail
