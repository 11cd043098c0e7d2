// Exact ray picking against a state's voxels: the ray walks the processed grid's cells in order
// (Amanatides & Woo, "A Fast Voxel Traversal Algorithm for Ray Tracing", Eurographics 1987) and
// stops at the first tissue cell. The grid is walked in index space, where each voxel is the unit
// cell [i, i+1) (its centre at i + ½); the map from world to index space is affine, so the ray
// parameter t stays the world distance along the unit world direction.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>

#include "boodle/app/view.hpp"

namespace boodle::app {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// The part [t_enter, t_exit] of the ray o + t v (t >= 0) inside the box [0, size) in index
/// space; none when it misses.
bool clip_to_grid(const Eigen::Vector3d& o, const Eigen::Vector3d& v,
                  const std::array<std::int64_t, 3>& size, double& t_enter, double& t_exit) {
  t_enter = 0;
  t_exit = kInf;
  for (int a = 0; a < 3; ++a) {
    const double hi = static_cast<double>(size[a]);
    if (v[a] == 0) {
      if (o[a] < 0 || o[a] >= hi) return false;
      continue;
    }
    double t0 = (0 - o[a]) / v[a], t1 = (hi - o[a]) / v[a];
    if (t0 > t1) std::swap(t0, t1);
    t_enter = std::max(t_enter, t0);
    t_exit = std::min(t_exit, t1);
  }
  return t_enter <= t_exit;
}

/// Where the walk stands: the cell, and the t of the next cell boundary along each axis.
struct Walk {
  std::array<std::int64_t, 3> cell{};
  std::array<std::int64_t, 3> step{};
  Eigen::Vector3d t_next, t_delta;
};

Walk start_walk(const Eigen::Vector3d& o, const Eigen::Vector3d& v, double t,
                const std::array<std::int64_t, 3>& size) {
  Walk w;
  const Eigen::Vector3d p = o + t * v;
  for (int a = 0; a < 3; ++a) {
    // At the entry face the point may round to just outside: clamp into the grid.
    w.cell[a] =
        std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor(p[a])), 0, size[a] - 1);
    w.step[a] = v[a] > 0 ? 1 : (v[a] < 0 ? -1 : 0);
    w.t_delta[a] = v[a] != 0 ? 1.0 / std::abs(v[a]) : kInf;
    const double boundary = static_cast<double>(w.cell[a] + (v[a] > 0 ? 1 : 0));
    w.t_next[a] = v[a] != 0 ? (boundary - o[a]) / v[a] : kInf;
  }
  return w;
}

/// The rank of linear grid index `at` among the tissue voxels: its index in the voxel cloud,
/// which lists them in grid order (preprocess::cloud_from_grids).
std::uint32_t cloud_rank(const std::vector<std::uint8_t>& labels, std::int64_t at) {
  std::uint32_t rank = 0;
  for (std::int64_t i = 0; i < at; ++i) rank += labels[static_cast<std::size_t>(i)] != 0 ? 1 : 0;
  return rank;
}

}  // namespace

Expected<PickResult> pick_voxel(const preprocess::ProcessedScan& scan,
                                const Eigen::Vector3d& origin_um,
                                const Eigen::Vector3d& direction) {
  if (!origin_um.allFinite())
    return make_error(ErrorCode::kInvalidArgument, "origin_um", "not finite", "[x, y, z] in µm");
  if (!direction.allFinite() || direction.norm() == 0)
    return make_error(ErrorCode::kInvalidArgument, "direction", "zero or not finite",
                      "a non-zero [x, y, z]");
  const auto& g = scan.labels.geometry;
  const Eigen::Matrix3d to_index = g.spacing_um.cwiseInverse().asDiagonal() * g.direction.inverse();
  const Eigen::Vector3d d = direction.normalized();
  const Eigen::Vector3d o = to_index * (origin_um - g.origin_um) + Eigen::Vector3d::Constant(0.5);
  const Eigen::Vector3d v = to_index * d;
  PickResult out;
  double t = 0, t_exit = 0;
  if (g.voxel_count() == 0 || !clip_to_grid(o, v, g.size, t, t_exit)) return out;
  Walk w = start_walk(o, v, t, g.size);
  while (true) {
    const std::int64_t at = g.linear(w.cell[0], w.cell[1], w.cell[2]);
    if (scan.labels.labels[static_cast<std::size_t>(at)] != 0) {
      out.hit = true;
      out.voxel = cloud_rank(scan.labels.labels, at);
      // The cloud's own position and grey, so the answer matches the cloud the viewer shows.
      const auto& c = scan.cloud;
      out.position_um = Eigen::Vector3d(c.x_um[out.voxel], c.y_um[out.voxel], c.z_um[out.voxel]);
      out.grey = c.grey[out.voxel];
      out.entry_um = origin_um + t * d;
      out.distance_um = t;
      return out;
    }
    int a = 0;
    if (w.t_next[1] < w.t_next[a]) a = 1;
    if (w.t_next[2] < w.t_next[a]) a = 2;
    t = w.t_next[a];
    w.cell[a] += w.step[a];
    w.t_next[a] += w.t_delta[a];
    if (w.cell[a] < 0 || w.cell[a] >= g.size[a] || t > t_exit) return out;
  }
}

}  // namespace boodle::app
