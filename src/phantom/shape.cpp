#include "shape.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <limits>

namespace boodle::phantom::detail {
namespace {

/// Local frame of a part whose long axis follows the spine tangent (0, ty, tz): columns x̂, the
/// normal in the sagittal plane, the tangent. Right-handed.
Eigen::Matrix3d frame_along(const Eigen::Vector3d& tangent) {
  Eigen::Matrix3d r;
  r.col(0) = Eigen::Vector3d::UnitX();
  r.col(2) = tangent.normalized();
  r.col(1) = r.col(2).cross(r.col(0));
  return r;
}

/// A part ready for evaluation: q² = dᵀ Q d with d = p - centre, and its influence box.
struct CompiledPart {
  double cx, cy, cz;
  double qxx, qyy, qzz, qxy, qxz, qyz;
  Eigen::Vector3d half_extent;  ///< axis-aligned half size of the F >= 1 influence region
};

std::vector<CompiledPart> compile(const BodyShape& shape, double scale) {
  const auto m = static_cast<double>(shape.parts.size());
  // F >= 1 needs one term >= 1/M, i.e. q² <= 1 + ln(M)/β: the parts inflated by this factor
  // contain the whole body.
  const double inflate = std::sqrt(1.0 + std::log(std::max(m, 1.0)) / kMetaballBeta);
  std::vector<CompiledPart> parts;
  parts.reserve(shape.parts.size());
  for (const auto& e : shape.parts) {
    const Eigen::Vector3d a = e.semi_axes * scale;
    const Eigen::Vector3d inv_a2 = a.cwiseProduct(a).cwiseInverse();
    const Eigen::Matrix3d q = e.rotation * inv_a2.asDiagonal() * e.rotation.transpose();
    const Eigen::Vector3d c = e.centre * scale;
    Eigen::Vector3d half;
    for (int axis = 0; axis < 3; ++axis) {
      // Half extent of a rotated ellipsoid along a world axis: |row of R·diag(a)|.
      half[axis] = inflate * (e.rotation.row(axis).transpose().cwiseProduct(a)).norm();
    }
    parts.push_back(
        {c.x(), c.y(), c.z(), q(0, 0), q(1, 1), q(2, 2), q(0, 1), q(0, 2), q(1, 2), half});
  }
  return parts;
}

/// Whether the metaball field reaches 1 at (x, y, z).
bool inside(const std::vector<CompiledPart>& parts, double x, double y, double z) {
  // Terms with β (q² - 1) beyond this add less than 1e-13 and cannot change the verdict.
  constexpr double kCutoff = 1.0 + 30.0 / kMetaballBeta;
  double field = 0.0;
  for (const auto& p : parts) {
    const double dx = x - p.cx;
    const double dy = y - p.cy;
    const double dz = z - p.cz;
    const double q2 = p.qxx * dx * dx + p.qyy * dy * dy + p.qzz * dz * dz +
                      2.0 * (p.qxy * dx * dy + p.qxz * dx * dz + p.qyz * dy * dz);
    if (q2 <= 1.0) return true;
    if (q2 < kCutoff) {
      field += std::exp(-kMetaballBeta * (q2 - 1.0));
      if (field >= 1.0) return true;
    }
  }
  return false;
}

}  // namespace

BodyShape body_shape(double tau) {
  // Normalised units: the grid spans 1 along each axis. LPS axes: x left, y posterior (dorsal),
  // z superior (cranial). The trunk elongates (half-length h) and its ends bend ventrally (-y),
  // like the embryo's flexure; the buds grow out laterally; the ridge runs dorsally.
  const double h = 0.105 + 0.016 * tau;
  const double bend = 0.025 * tau;
  const auto spine = [&](double t) { return Eigen::Vector3d(0.0, -bend * t * t, h * t); };
  const auto tangent = [&](double t) {
    return Eigen::Vector3d(0.0, -2.0 * bend * t, h).normalized();
  };

  BodyShape shape;
  const Eigen::Vector3d top_axes(0.080, 0.080, 0.095);
  const Eigen::Vector3d mid_axes(0.095, 0.095, 0.110 + 0.010 * tau);
  const Eigen::Vector3d bottom_axes(0.085, 0.085, 0.100);
  shape.parts.push_back({spine(1.0), frame_along(tangent(1.0)), top_axes});
  shape.parts.push_back({spine(0.0), Eigen::Matrix3d::Identity(), mid_axes});
  shape.parts.push_back({spine(-1.0), frame_along(tangent(-1.0)), bottom_axes});

  const double bud_r = 0.030 + 0.016 * tau;
  const Eigen::Vector3d bud_axes(bud_r * (1.0 + 0.12 * tau), bud_r, bud_r);
  const double bud_x = 0.065 + 0.7 * bud_axes.x();
  const Eigen::Vector3d bud_root = spine(0.25);
  const Eigen::Vector3d left_bud = bud_root + Eigen::Vector3d(bud_x, 0.0, 0.0);
  const Eigen::Vector3d right_bud = bud_root - Eigen::Vector3d(bud_x, 0.0, 0.0);
  shape.parts.push_back({left_bud, Eigen::Matrix3d::Identity(), bud_axes});
  shape.parts.push_back({right_bud, Eigen::Matrix3d::Identity(), bud_axes});

  const Eigen::Vector3d ridge_axes(0.030, 0.035, 0.6 * h + 0.04);
  const Eigen::Vector3d ridge = spine(0.0) + Eigen::Vector3d(0.0, 0.082, 0.0);
  shape.parts.push_back({ridge, Eigen::Matrix3d::Identity(), ridge_axes});

  // Landmarks sit at normalised radius q <= 0.6 of one part, so they are inside the body at any
  // scale.
  shape.landmarks = {
      {"apex", spine(1.0) + 0.6 * top_axes.z() * tangent(1.0)},
      {"base", spine(-1.0) - 0.6 * bottom_axes.z() * tangent(-1.0)},
      {"left_bud", left_bud + Eigen::Vector3d(0.4 * bud_axes.x(), 0.0, 0.0)},
      {"right_bud", right_bud - Eigen::Vector3d(0.4 * bud_axes.x(), 0.0, 0.0)},
      {"core", spine(0.0)},
      {"dorsal_ridge", ridge + Eigen::Vector3d(0.0, 0.5 * ridge_axes.y(), 0.0)},
  };
  return shape;
}

std::int64_t rasterise(const BodyShape& shape, double scale, int n,
                       std::vector<std::uint8_t>* mask) {
  const auto parts = compile(shape, scale);
  const auto nn = static_cast<std::size_t>(n);
  if (mask != nullptr) mask->assign(nn * nn * nn, 0);
  // Index range of the union of the influence boxes; u = (index - (n-1)/2) / n.
  std::array<int, 3> lo{n, n, n};
  std::array<int, 3> hi{-1, -1, -1};
  const double half_n = 0.5 * (n - 1);
  for (const auto& p : parts) {
    const std::array<double, 3> c{p.cx, p.cy, p.cz};
    for (int a = 0; a < 3; ++a) {
      const int l = static_cast<int>(std::floor((c[a] - p.half_extent[a]) * n + half_n));
      const int h = static_cast<int>(std::ceil((c[a] + p.half_extent[a]) * n + half_n));
      lo[a] = std::min(lo[a], std::max(l, 0));
      hi[a] = std::max(hi[a], std::min(h, n - 1));
    }
  }
  std::int64_t count = 0;
  const double inv_n = 1.0 / n;
  for (int k = lo[2]; k <= hi[2]; ++k) {
    const double z = (k - half_n) * inv_n;
    for (int j = lo[1]; j <= hi[1]; ++j) {
      const double y = (j - half_n) * inv_n;
      for (int i = lo[0]; i <= hi[0]; ++i) {
        const double x = (i - half_n) * inv_n;
        if (!inside(parts, x, y, z)) continue;
        ++count;
        if (mask != nullptr) {
          (*mask)[static_cast<std::size_t>(i) +
                  nn * (static_cast<std::size_t>(j) + nn * static_cast<std::size_t>(k))] = 1;
        }
      }
    }
  }
  return count;
}

double calibrate_scale(const BodyShape& shape, int n, double target_voxels) {
  assert(target_voxels >= 1.0);
  const double tolerance = std::max(1.0, 5e-4 * target_voxels);
  double scale = 1.0;
  double lo = 0.0;                                      // largest scale known to be too small
  double hi = std::numeric_limits<double>::infinity();  // smallest scale known to be too large
  double best = scale;
  double best_error = std::numeric_limits<double>::infinity();
  for (int iteration = 0; iteration < 60; ++iteration) {
    const auto count = static_cast<double>(rasterise(shape, scale, n, nullptr));
    const double error = std::abs(count - target_voxels);
    if (error < best_error) {
      best_error = error;
      best = scale;
    }
    if (error <= tolerance) break;
    if (count < target_voxels) {
      lo = std::max(lo, scale);
    } else {
      hi = std::min(hi, scale);
    }
    // Volume grows like scale³; the voxel count is a step function, so fall back to bisection
    // when the secant step leaves the bracket.
    double next = scale * std::cbrt(target_voxels / std::max(count, 1.0));
    if (lo > 0.0 && std::isfinite(hi) && (next <= lo || next >= hi)) next = 0.5 * (lo + hi);
    scale = next;
  }
  return best;
}

std::vector<float> squared_distance_to_background(const std::vector<std::uint8_t>& mask, int n) {
  const auto nn = static_cast<std::size_t>(n);
  assert(mask.size() == nn * nn * nn);
  // Larger than any squared distance on the grid, small enough that differences stay exact.
  constexpr double kFar = 1e12;
  std::vector<double> dist(mask.size());
  for (std::size_t v = 0; v < mask.size(); ++v) dist[v] = mask[v] != 0 ? kFar : 0.0;

  std::vector<double> f(nn);
  std::vector<double> d(nn);
  std::vector<int> hull(nn);
  std::vector<double> bound(nn + 1);
  // One 1D pass: the lower envelope of the parabolas (q - p)² + f(p).
  const auto pass = [&](std::size_t start, std::size_t stride) {
    for (std::size_t q = 0; q < nn; ++q) f[q] = dist[start + q * stride];
    int k = 0;
    hull[0] = 0;
    bound[0] = -std::numeric_limits<double>::infinity();
    bound[1] = std::numeric_limits<double>::infinity();
    for (int q = 1; q < n; ++q) {
      double s = 0.0;
      while (true) {
        const int p = hull[static_cast<std::size_t>(k)];
        s = ((f[static_cast<std::size_t>(q)] + static_cast<double>(q) * q) -
             (f[static_cast<std::size_t>(p)] + static_cast<double>(p) * p)) /
            (2.0 * (q - p));
        if (s > bound[static_cast<std::size_t>(k)] || k == 0) break;
        --k;
      }
      ++k;
      hull[static_cast<std::size_t>(k)] = q;
      bound[static_cast<std::size_t>(k)] = s;
      bound[static_cast<std::size_t>(k) + 1] = std::numeric_limits<double>::infinity();
    }
    k = 0;
    for (int q = 0; q < n; ++q) {
      while (bound[static_cast<std::size_t>(k) + 1] < q) ++k;
      const int p = hull[static_cast<std::size_t>(k)];
      d[static_cast<std::size_t>(q)] =
          static_cast<double>(q - p) * (q - p) + f[static_cast<std::size_t>(p)];
    }
    for (std::size_t q = 0; q < nn; ++q) dist[start + q * stride] = d[q];
  };
  for (std::size_t k = 0; k < nn; ++k) {
    for (std::size_t j = 0; j < nn; ++j) pass(nn * (j + nn * k), 1);
  }
  for (std::size_t k = 0; k < nn; ++k) {
    for (std::size_t i = 0; i < nn; ++i) pass(i + nn * nn * k, nn);
  }
  for (std::size_t j = 0; j < nn; ++j) {
    for (std::size_t i = 0; i < nn; ++i) pass(i + nn * j, nn * nn);
  }
  std::vector<float> out(mask.size());
  for (std::size_t v = 0; v < mask.size(); ++v) out[v] = static_cast<float>(dist[v]);
  return out;
}

}  // namespace boodle::phantom::detail
