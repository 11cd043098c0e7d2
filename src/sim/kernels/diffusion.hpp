#pragma once
/// Pure diffusion kernel: one explicit FTCS step of du/dt = D lap(u) on a regular grid with
/// zero-flux (mirror) boundaries, over z-slices [z_begin, z_end). Stable for r = D dt / h^2 <=
/// 1/6 (von Neumann analysis of the 7-point stencil; e.g. LeVeque, "Finite Difference Methods
/// for Ordinary and Partial Differential Equations", SIAM 2007, Sec. 9.2). Each interior flux is
/// added to one voxel and subtracted from its neighbour, so the total is conserved exactly in
/// exact arithmetic. Decay and production (du/dt = P - k u) are then applied exactly over the
/// substep: u <- u e^{-k dt} + `source`, with source = P (1 - e^{-k dt}) / k (P dt when k = 0).

#include <cstddef>

namespace boodle::sim::kernels {

inline void diffuse_ftcs(std::size_t z_begin, std::size_t z_end, int nx, int ny, int nz, double r,
                         double decay, double source, const double* __restrict in,
                         double* __restrict out) {
  const std::size_t sx = 1, sy = static_cast<std::size_t>(nx),
                    sz = static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny);
  for (std::size_t k = z_begin; k < z_end; ++k) {
    for (int j = 0; j < ny; ++j) {
      for (int i = 0; i < nx; ++i) {
        const std::size_t c =
            k * sz + static_cast<std::size_t>(j) * sy + static_cast<std::size_t>(i);
        const double u = in[c];
        double lap = 0;
        if (i > 0) lap += in[c - sx] - u;
        if (i + 1 < nx) lap += in[c + sx] - u;
        if (j > 0) lap += in[c - sy] - u;
        if (j + 1 < ny) lap += in[c + sy] - u;
        if (k > 0) lap += in[c - sz] - u;
        if (static_cast<int>(k) + 1 < nz) lap += in[c + sz] - u;
        out[c] = (u + r * lap) * decay + source;
      }
    }
  }
}

}  // namespace boodle::sim::kernels
