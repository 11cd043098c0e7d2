#pragma once
/// Shape matching of one cell, as an XPBD constraint per particle.
///
/// References:
///  [SM]    M. Mueller, B. Heidelberger, M. Teschner, M. Gross. "Meshless Deformations Based on
///          Shape Matching". SIGGRAPH 2005. Eq. 7 (A_pq), Sec. 3.3 (R from the polar
///          decomposition of A_pq), eq. 3 (goal positions g_i = R q_i + c).
///  [XPBD]  Macklin, Mueller & Chentanez 2016: each particle is pulled to its goal by a
///          zero-rest-length constraint C_i = x_i - g_i of compliance alpha, with g held fixed:
///          dx_i = -C_i w / (w + alpha / h^2).

#include <Eigen/Core>
#include <Eigen/LU>
#include <Eigen/SVD>
#include <cstddef>
#include <cstdint>

#include "boodle/sim/model.hpp"

namespace boodle::sim::kernels {

/// Pulls the particles [b, b + n) of one cell (equal inverse masses w) toward the best rigid
/// placement of the rest shape scale * (u_k - mean u). The goals' centroid is the particles'
/// centroid and the rest offsets sum to zero, so the corrections sum to zero: linear momentum is
/// conserved. Returns the mean distance to the goals before the correction (um).
inline float shape_match(const ShellTemplate& t, float scale, float w, float alpha_tilde,
                         std::uint32_t b, std::uint32_t n, float* __restrict x,
                         float* __restrict y, float* __restrict z) {
  double cx = 0, cy = 0, cz = 0, ux = 0, uy = 0, uz = 0;
  for (std::uint32_t k = 0; k < n; ++k) {
    cx += x[b + k], cy += y[b + k], cz += z[b + k];
    ux += t.ux[k], uy += t.uy[k], uz += t.uz[k];
  }
  const double inv_n = 1.0 / static_cast<double>(n);
  cx *= inv_n, cy *= inv_n, cz *= inv_n, ux *= inv_n, uy *= inv_n, uz *= inv_n;
  Eigen::Matrix3d apq = Eigen::Matrix3d::Zero();  // [SM] eq. 7, equal masses
  for (std::uint32_t k = 0; k < n; ++k) {
    const Eigen::Vector3d p(x[b + k] - cx, y[b + k] - cy, z[b + k] - cz);
    const Eigen::Vector3d q(t.ux[k] - ux, t.uy[k] - uy, t.uz[k] - uz);
    apq += p * q.transpose();
  }
  // R = U V^T, with the smallest singular direction flipped when A_pq reflects.
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(apq, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d u = svd.matrixU();
  const Eigen::Matrix3d v = svd.matrixV();
  if ((u * v.transpose()).determinant() < 0) u.col(2) = -u.col(2);
  const Eigen::Matrix3d r = u * v.transpose() * static_cast<double>(scale);
  const double beta = w + alpha_tilde > 0 ? w / (w + alpha_tilde) : 0.0;
  double dist = 0;
  for (std::uint32_t k = 0; k < n; ++k) {
    const Eigen::Vector3d q(t.ux[k] - ux, t.uy[k] - uy, t.uz[k] - uz);
    const Eigen::Vector3d g = r * q + Eigen::Vector3d(cx, cy, cz);
    const double ex = g[0] - x[b + k], ey = g[1] - y[b + k], ez = g[2] - z[b + k];
    dist += std::sqrt(ex * ex + ey * ey + ez * ez);
    x[b + k] += static_cast<float>(beta * ex);
    y[b + k] += static_cast<float>(beta * ey);
    z[b + k] += static_cast<float>(beta * ez);
  }
  return static_cast<float>(dist * inv_n);
}

}  // namespace boodle::sim::kernels
