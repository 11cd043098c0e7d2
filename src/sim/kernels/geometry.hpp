#pragma once
/// Geometry of cells and shells shared by the scene reader, the shell templates, the step and
/// the biology: one home for each formula. Pure functions over flat arrays; no allocation.
///
/// References:
///  [Fib]  A. Gonzalez. "Measurement of areas on a sphere using Fibonacci and latitude-longitude
///         lattices". Math. Geosci. 42, 2010. Points y_k = 1 - 2 (k + 1/2) / n at the golden
///         angle phi_k = pi (3 - sqrt 5) k.
///  [Vol]  The signed volume of a closed, outward-oriented triangle mesh is the sum over its
///         faces of a . (b x c) / 6, a, b, c taken from any common origin (divergence theorem).

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <numbers>
#include <type_traits>

#include "boodle/sim/model.hpp"

namespace boodle::sim::kernels {

/// Point k of n on the Fibonacci sphere of `radius` around the origin ([Fib]): nearly uniform,
/// deterministic. The shell templates (radius 1) and the scene's sphere_surface population
/// both use it; radius * cos(phi) * r is rounded in this order (a radius of 1 changes no bit).
inline std::array<double, 3> fibonacci_sphere_point(std::size_t k, std::size_t n,
                                                    double radius = 1.0) {
  const double golden = std::numbers::pi * (3.0 - std::sqrt(5.0));
  const double y = 1.0 - 2.0 * (static_cast<double>(k) + 0.5) / static_cast<double>(n);
  const double r = std::sqrt(std::max(0.0, 1.0 - y * y));
  const double phi = golden * static_cast<double>(k);
  return {radius * std::cos(phi) * r, radius * y, radius * std::sin(phi) * r};
}

/// Six times the signed volume ([Vol]) of the shell t of the particles [b, b + t.particles),
/// from origin (ox, oy, oz), in double. The step's solver keeps its own float sum, fused with
/// the volume gradient (xpbd.hpp solve_shell_lanes).
inline double shell_six_volume(const ShellTemplate& t, const float* x, const float* y,
                               const float* z, std::uint32_t b, double ox, double oy, double oz) {
  double six_v = 0;
  for (std::size_t f = 0; f < t.tri_a.size(); ++f) {
    const std::uint32_t ia = b + t.tri_a[f], ib = b + t.tri_b[f], ic = b + t.tri_c[f];
    const double ax = x[ia] - ox, ay = y[ia] - oy, az = z[ia] - oz;
    const double bx = x[ib] - ox, by = y[ib] - oy, bz = z[ib] - oz;
    const double cx = x[ic] - ox, cy = y[ic] - oy, cz = z[ic] - oz;
    six_v += ax * (by * cz - bz * cy) + ay * (bz * cx - bx * cz) + az * (bx * cy - by * cx);
  }
  return six_v;
}

/// Measured volume of a cell (um^3): its shell polyhedron from origin (ox, oy, oz), or for a
/// centre-based cell (no triangles) the sphere of its particle's radius r, r^3 volume_unit.
inline double measured_volume_um3(const ShellTemplate& t, const float* x, const float* y,
                                  const float* z, const float* radius_um, std::uint32_t b,
                                  double ox, double oy, double oz) {
  if (t.tri_a.empty()) return std::pow(static_cast<double>(radius_um[b]), 3) * t.volume_unit;
  return shell_six_volume(t, x, y, z, b, ox, oy, oz) / 6.0;
}

/// How cell_centre sums. Each rounding is part of recorded results (state hashes, figures), so
/// the three stay distinct, side by side here:
enum class CentreSum {
  kDouble,     ///< sum in double, divided by n (make_world, update_cell_geometry)
  kFloat,      ///< sum in float, times 1/n (the contact stage's bounding spheres)
  kFromFirst,  ///< float offsets from the first particle, times 1/n (end of step: precise
               ///< far from the origin)
};

/// The centre of mass of the n equal-mass particles [b, b + n): double for kDouble, else float.
template <CentreSum kSum>
inline auto cell_centre(const float* x, const float* y, const float* z, std::uint32_t b,
                        std::uint32_t n) {
  if constexpr (kSum == CentreSum::kDouble) {
    double sx = 0, sy = 0, sz = 0;
    for (std::uint32_t k = b; k < b + n; ++k) sx += x[k], sy += y[k], sz += z[k];
    return std::array<double, 3>{sx / n, sy / n, sz / n};
  } else if constexpr (kSum == CentreSum::kFloat) {
    float sx = 0, sy = 0, sz = 0;
    for (std::uint32_t k = b; k < b + n; ++k) sx += x[k], sy += y[k], sz += z[k];
    const float inv = 1.0f / static_cast<float>(n);
    return std::array<float, 3>{sx * inv, sy * inv, sz * inv};
  } else {
    float sx = 0, sy = 0, sz = 0;
    const float ox = x[b], oy = y[b], oz = z[b];
    for (std::uint32_t k = b; k < b + n; ++k) sx += x[k] - ox, sy += y[k] - oy, sz += z[k] - oz;
    const float inv = 1.0f / static_cast<float>(n);
    return std::array<float, 3>{ox + sx * inv, oy + sy * inv, oz + sz * inv};
  }
}

}  // namespace boodle::sim::kernels
