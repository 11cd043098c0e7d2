#pragma once
/// Scenes shared by the cell-engine benchmarks (bench_sim, bench_sim_scaling).

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "boodle/sim/scene.hpp"

namespace boodle::bench {

/// A block of cells on a jittered grid (0.3 um): 64-particle cells packed at 0.96 diameters with
/// cohesion; centre-based cells (N = 1) touching at `n1_spacing_um` (10 um = one diameter: a
/// tissue at rest, whose per-cell work does not depend on the block's size), no cohesion.
/// `confine`: an inside box collider half a spacing beyond the outer cells holds the block at its
/// spacing (below one diameter: a uniformly compressed tissue, the same at every size).
inline sim::Model block_scene(int particles_per_cell, long long cells, int substeps, int nx = 0,
                              int ny = 0, int nz = 0, double n1_spacing_um = 10.0,
                              bool confine = false) {
  if (nx == 0) {
    const int side = static_cast<int>(std::ceil(std::cbrt(static_cast<double>(cells))));
    nx = ny = nz = side;
    while (static_cast<long long>(nx) * ny * (nz - 1) >= cells && nz > 1) --nz;
  }
  const double spacing = particles_per_cell == 1 ? n1_spacing_um : 9.6;
  const std::string text = fmt::format(
      R"({{
    "boodle_scene": 1, "substeps": {}, "damping_per_s": 5, "max_cells": {},
    "cell_types": [{{"name": "a", "particles": {}, "radius_um": 5, "stiffness": 0.3,
                     "max_clusters": {}}}],
    "populate": [{{"type": "a", "shape": "grid", "origin_um": [0, 0, 0], "spacing_um": {},
                   "counts": [{}, {}, {}], "jitter_um": 0.3}}]{}
  }})",
      substeps, static_cast<long long>(nx) * ny * nz + 16, particles_per_cell,
      particles_per_cell == 1 ? 0 : 6, spacing, nx, ny, nz,
      confine ? fmt::format(R"(,
    "colliders": [{{"type": "box", "min_um": [{}, {}, {}], "max_um": [{}, {}, {}],
                    "inside": true}}])",
                            -spacing / 2, -spacing / 2, -spacing / 2, (nx - 0.5) * spacing,
                            (ny - 0.5) * spacing, (nz - 0.5) * spacing)
              : std::string());
  auto m = sim::parse_scene(text, "bench");
  if (!m) throw std::runtime_error(m.error().message());
  return std::move(m).value();
}

}  // namespace boodle::bench
