#pragma once
/// Pure reaction kernel: the exact solution, over one time step, of the mass-action reaction
/// a + b -> p in a well-mixed voxel, da/dt = db/dt = -k a b, dp/dt = +k a b.
///
/// a - b = d is conserved. With m the smaller and M the larger amount at the start,
/// dm/dt = -k m (m + d), a logistic equation whose solution after h is
///   m(h) = m d / (M e^{k d h} - m) = m / (1 + k h M phi(k d h)),  phi(x) = (e^x - 1) / x,
/// (phi(0) = 1 gives the equal-amounts case m / (1 + k h m)). The extent x = m - m(h) lies in
/// [0, m] for any k h >= 0, so no amount goes negative however large the rate, and a + p and
/// b + p are conserved exactly in exact arithmetic (Lie operator splitting with diffusion; e.g.
/// Hundsdorfer & Verwer, "Numerical Solution of Time-Dependent Advection-Diffusion-Reaction
/// Equations", Springer 2003, Sec. IV.1).

#include <algorithm>
#include <cmath>
#include <cstddef>

namespace boodle::sim::kernels {

/// Amount of a (and of b) that reacts in one voxel over a step with k h = `kh` (>= 0).
inline double mass_action_extent(double a, double b, double kh) {
  const double m = std::min(a, b), big = std::max(a, b);
  if (!(m > 0) || !(kh > 0)) return 0;
  const double x = kh * (big - m);
  const double phi = x > 0 ? std::expm1(x) / x : 1.0;  // +inf for a huge x: everything reacts
  const double left = m / (1.0 + kh * big * phi);
  return m - left;  // rounding keeps it in [0, m]: m - left is monotone in left >= 0
}

/// Applies a + b -> p over voxels [begin, end). `p` may be null (no product). a, b and p are
/// distinct arrays.
inline void react_mass_action(std::size_t begin, std::size_t end, double kh, double* __restrict a,
                              double* __restrict b, double* __restrict p) {
  for (std::size_t i = begin; i < end; ++i) {
    const double x = mass_action_extent(a[i], b[i], kh);
    a[i] -= x;
    b[i] -= x;
    if (p) p[i] += x;
  }
}

}  // namespace boodle::sim::kernels
