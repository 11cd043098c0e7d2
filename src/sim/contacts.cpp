/// Neighbour finding: a uniform grid hashed into a power-of-two bucket table and filled by a
/// counting sort (Teschner et al. 2003, "Optimized Spatial Hashing for Collision Detection of
/// Deformable Objects"; the counting-sort layout of Green 2008, "Particle Simulation using CUDA").
/// Nothing here allocates once the scratch vectors have reached their working size.

#include <algorithm>
#include <atomic>
#include <cmath>

#include "internal.hpp"
#include "kernels/geometry.hpp"

namespace boodle::sim::detail {

namespace {

constexpr std::int64_t kGridBias = 1 << 20;

std::uint64_t pack(std::int64_t ix, std::int64_t iy, std::int64_t iz) {
  const auto m = [](std::int64_t v) {
    return static_cast<std::uint64_t>(std::clamp<std::int64_t>(v + kGridBias, 0, (1 << 21) - 1));
  };
  return m(ix) | (m(iy) << 21) | (m(iz) << 42);
}
std::uint32_t bucket_of(std::int64_t ix, std::int64_t iy, std::int64_t iz, std::uint32_t mask) {
  const auto h = static_cast<std::uint32_t>(ix * 73856093) ^
                 static_cast<std::uint32_t>(iy * 19349663) ^
                 static_cast<std::uint32_t>(iz * 83492791);
  return h & mask;
}
/// Grid coordinate of a position; NaN and far-away positions clamp into the biased range.
std::int64_t grid_coord(float v, float inv_cell) {
  const float g = std::floor(v * inv_cell);
  if (!(g > -static_cast<float>(kGridBias - 2))) return -(kGridBias - 2);
  if (g > static_cast<float>(kGridBias - 2)) return kGridBias - 2;
  return static_cast<std::int64_t>(g);
}
std::uint32_t table_size(std::size_t n) {
  std::uint32_t t = 1024;
  while (t < 2 * n) t <<= 1;
  return t;
}

/// A uniform grid over points: dense (bounded domains: buckets are the grid cells themselves, so
/// neighbouring x cells are one contiguous range) or hashed (sparse domains).
struct Grid {
  float inv_cell = 1;
  bool dense = false;
  std::int64_t lo[3] = {0, 0, 0};
  std::int64_t n[3] = {1, 1, 1};
  std::uint32_t mask = 0;
};

/// Counting sort of n points into the buckets of a grid of edge 1/inv_cell. Stable: within a
/// bucket, points keep their index order.
template <class GetPos>
Grid build_grid(std::size_t n, float inv_cell, std::vector<std::uint64_t>& keys,
                std::vector<std::uint32_t>& bucket_start, std::vector<std::uint32_t>& sorted,
                const ParallelFor& pool, GetPos pos) {
  Grid g;
  g.inv_cell = inv_cell;
  keys.resize(n);
  sorted.resize(n);
  std::int64_t lo[3] = {kGridBias, kGridBias, kGridBias},
               hi[3] = {-kGridBias, -kGridBias, -kGridBias};
  for (std::size_t i = 0; i < n; ++i) {
    float x[3];
    pos(i, x[0], x[1], x[2]);
    for (int a = 0; a < 3; ++a) {
      const std::int64_t c = grid_coord(x[a], inv_cell);
      lo[a] = std::min(lo[a], c);
      hi[a] = std::max(hi[a], c);
    }
  }
  std::uint64_t cells = 1;
  for (int a = 0; a < 3; ++a) {
    g.lo[a] = n ? lo[a] : 0;
    g.n[a] = n ? hi[a] - lo[a] + 1 : 1;
    cells *= static_cast<std::uint64_t>(g.n[a]);
  }
  g.dense = cells <= std::max<std::uint64_t>(4 * n, 4096);
  std::uint32_t table = 0;
  if (g.dense) {
    table = static_cast<std::uint32_t>(cells);
  } else {
    table = table_size(n);
    g.mask = table - 1;
  }
  bucket_start.assign(table + 1, 0);
  // keys[i] is the point's bucket.
  parallel(pool, n, kParticleGrain, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) {
      float x, y, z;
      pos(i, x, y, z);
      const std::int64_t ix = grid_coord(x, inv_cell), iy = grid_coord(y, inv_cell),
                         iz = grid_coord(z, inv_cell);
      keys[i] = g.dense ? static_cast<std::uint64_t>((iz - g.lo[2]) * g.n[1] * g.n[0] +
                                                     (iy - g.lo[1]) * g.n[0] + (ix - g.lo[0]))
                        : (static_cast<std::uint64_t>(bucket_of(ix, iy, iz, g.mask)) << 32) |
                              (pack(ix, iy, iz) & 0xffffffffu);
    }
  });
  auto bucket = [&](std::size_t i) {
    return static_cast<std::uint32_t>(g.dense ? keys[i] : keys[i] >> 32);
  };
  for (std::size_t i = 0; i < n; ++i) ++bucket_start[bucket(i) + 1];
  for (std::uint32_t b = 0; b < table; ++b) bucket_start[b + 1] += bucket_start[b];
  // Scatter in point order (stable): each start advances to the end of its bucket...
  for (std::size_t i = 0; i < n; ++i)
    sorted[bucket_start[bucket(i)]++] = static_cast<std::uint32_t>(i);
  // ...so shift the starts back.
  for (std::uint32_t b = table; b > 0; --b) bucket_start[b] = bucket_start[b - 1];
  bucket_start[0] = 0;
  if (!g.dense) {
    // Hashed mode checks the full cell key: different cells may share a bucket.
    parallel(pool, n, kParticleGrain, [&](std::size_t b, std::size_t e) {
      for (std::size_t i = b; i < e; ++i) {
        float x, y, z;
        pos(i, x, y, z);
        keys[i] = pack(grid_coord(x, inv_cell), grid_coord(y, inv_cell), grid_coord(z, inv_cell));
      }
    });
  }
  return g;
}

/// Visits the points in the 27 grid cells around position (x, y, z): visit(t) with t the
/// point's slot in `sorted` (the point is sorted[t]), in a fixed order. Dense grids visit each
/// row of three x cells as one contiguous slot range.
template <class Visit>
void for_neighbours(const Grid& g, float x, float y, float z, const std::uint64_t* keys,
                    const std::uint32_t* bucket_start, const std::uint32_t* sorted, Visit&& visit) {
  const std::int64_t ix = grid_coord(x, g.inv_cell), iy = grid_coord(y, g.inv_cell),
                     iz = grid_coord(z, g.inv_cell);
  if (g.dense) {
    const std::int64_t x0 = std::max<std::int64_t>(ix - 1, g.lo[0]) - g.lo[0];
    const std::int64_t x1 = std::min<std::int64_t>(ix + 1, g.lo[0] + g.n[0] - 1) - g.lo[0];
    if (x0 > x1) return;
    for (std::int64_t cz = std::max<std::int64_t>(iz - 1, g.lo[2]);
         cz <= std::min<std::int64_t>(iz + 1, g.lo[2] + g.n[2] - 1); ++cz) {
      for (std::int64_t cy = std::max<std::int64_t>(iy - 1, g.lo[1]);
           cy <= std::min<std::int64_t>(iy + 1, g.lo[1] + g.n[1] - 1); ++cy) {
        const std::int64_t row = ((cz - g.lo[2]) * g.n[1] + (cy - g.lo[1])) * g.n[0];
        const std::uint32_t s0 = bucket_start[row + x0], s1 = bucket_start[row + x1 + 1];
        for (std::uint32_t t = s0; t < s1; ++t) visit(t);
      }
    }
    return;
  }
  for (std::int64_t dz = -1; dz <= 1; ++dz) {
    for (std::int64_t dy = -1; dy <= 1; ++dy) {
      for (std::int64_t dx = -1; dx <= 1; ++dx) {
        const std::uint64_t key = pack(ix + dx, iy + dy, iz + dz);
        const std::uint32_t b = bucket_of(ix + dx, iy + dy, iz + dz, g.mask);
        for (std::uint32_t t = bucket_start[b]; t < bucket_start[b + 1]; ++t) {
          if (keys[sorted[t]] == key) visit(t);
        }
      }
    }
  }
}

/// Cells per chunk of the contact pass: about kParticleGrain particles, from the mean cell
/// size (so the chunking depends only on the world, never on the thread count).
std::size_t contact_grain(std::size_t particles, std::size_t cells) {
  const std::size_t mean = std::max<std::size_t>(1, particles / std::max<std::size_t>(1, cells));
  return std::clamp<std::size_t>(kParticleGrain / mean, kCellGrain, 1024);
}

/// Centre and bounding radius (particle radius included) of every cell: the cell level of the
/// broadphase. The centres go to Cells (cx, cy, cz), the radii to scratch.cell_radius.
void bounding_spheres(World& world, const ParallelFor& pool) {
  const Particles& p = world.particles;
  Cells& c = world.cells;
  StepScratch& s = world.scratch;
  s.cell_radius.resize(c.size());
  parallel(pool, c.size(), kCellGrain * 4, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) {
      const std::uint32_t pb = c.begin[i], cnt = c.count[i];
      const auto [cx, cy, cz] = kernels::cell_centre<kernels::CentreSum::kFloat>(
          p.x.data(), p.y.data(), p.z.data(), pb, cnt);
      float r2 = 0, rp = 0;
      for (std::uint32_t k = pb; k < pb + cnt; ++k) {
        const float ex = p.x[k] - cx, ey = p.y[k] - cy, ez = p.z[k] - cz;
        r2 = std::max(r2, ex * ex + ey * ey + ez * ez);
        rp = std::max(rp, p.radius_um[k]);
      }
      c.cx[i] = cx, c.cy[i] = cy, c.cz[i] = cz;
      s.cell_radius[i] = std::sqrt(r2) + rp;
    }
  });
}

/// The grid of cell centres (built in scratch), for contacts and bond formation.
Grid cell_grid(World& world, float inv_cell, const ParallelFor& pool) {
  const Cells& c = world.cells;
  StepScratch& s = world.scratch;
  return build_grid(c.size(), inv_cell, s.cell_key, s.cell_bucket_start, s.cell_sorted, pool,
                    [&c](std::size_t i, float& x, float& y, float& z) {
                      x = c.cx[i];
                      y = c.cy[i];
                      z = c.cz[i];
                    });
}

/// One cell's contact candidates, given the grid of bounding spheres: its neighbouring cells,
/// then the narrow phase between its particles and theirs. Reads the world only.
struct CandidateScan {
  const Particles& p;
  const Cells& c;
  const StepScratch& s;
  const Grid& grid;
  float margin;

  /// Cells whose bounding spheres come within the margin of cell i's, in visit order (at most
  /// kMaxCellNeighbours; the rest are counted in `overflow`). Returns their count.
  std::uint32_t neighbours(std::size_t i, std::uint32_t* nb,
                           std::atomic<std::uint32_t>& overflow) const {
    std::uint32_t k = 0;
    const float cx = c.cx[i], cy = c.cy[i], cz = c.cz[i], ri = s.cell_radius[i];
    for_neighbours(grid, cx, cy, cz, s.cell_key.data(), s.cell_bucket_start.data(),
                   s.cell_sorted.data(), [&](std::uint32_t t) {
                     const float* q = &s.cell_sorted_sphere[4 * t];
                     const float ex = cx - q[0], ey = cy - q[1], ez = cz - q[2];
                     const float rr = ri + q[3] + margin;
                     if (ex * ex + ey * ey + ez * ez >= rr * rr) return;
                     const std::uint32_t j = s.cell_sorted[t];
                     if (j == i) return;
                     if (k < kMaxCellNeighbours) {
                       nb[k++] = j;
                     } else {
                       overflow.fetch_add(1, std::memory_order_relaxed);
                     }
                   });
    return k;
  }

  /// Narrow phase: for each neighbour j, the particles of j reaching into i's sphere (set Sj)
  /// against the particles of i reaching into j's sphere. emit(a, q) in a fixed order.
  template <class Emit>
  void narrow(std::size_t i, const std::uint32_t* nb, std::uint32_t k, Emit&& emit) const {
    std::uint32_t sj[kMaxShellParticles];
    const float cx = c.cx[i], cy = c.cy[i], cz = c.cz[i], ri = s.cell_radius[i];
    const std::uint32_t pb = c.begin[i], cnt = c.count[i];
    for (std::uint32_t u = 0; u < k; ++u) {
      const std::uint32_t j = nb[u];
      if (cnt == 1 && c.count[j] == 1) {
        // Two centre-based cells: the cell-level test above was exactly the particle test
        // (centre = particle, bounding radius = particle radius), so the pair is a candidate.
        emit(pb, c.begin[j]);
        continue;
      }
      const float cj[3] = {c.cx[j], c.cy[j], c.cz[j]};
      const float rj = s.cell_radius[j];
      std::uint32_t ns = 0;
      for (std::uint32_t q = c.begin[j]; q < c.begin[j] + c.count[j]; ++q) {
        const float ex = p.x[q] - cx, ey = p.y[q] - cy, ez = p.z[q] - cz;
        const float rr = ri + p.radius_um[q] + margin;
        if (ex * ex + ey * ey + ez * ez < rr * rr) sj[ns++] = q;
      }
      if (ns == 0) continue;
      for (std::uint32_t a = pb; a < pb + cnt; ++a) {
        const float xa = p.x[a], ya = p.y[a], za = p.z[a], ra = p.radius_um[a];
        const float ex = xa - cj[0], ey = ya - cj[1], ez = za - cj[2];
        const float rr = rj + ra + margin;
        if (ex * ex + ey * ey + ez * ez >= rr * rr) continue;
        for (std::uint32_t t = 0; t < ns; ++t) {
          const std::uint32_t q = sj[t];
          const float fx = xa - p.x[q], fy = ya - p.y[q], fz = za - p.z[q];
          const float r2 = ra + p.radius_um[q] + margin;
          if (fx * fx + fy * fy + fz * fz < r2 * r2) emit(a, q);
        }
      }
    }
  }

  /// Appends cell i's particles' candidate lists to `out`, particle by particle, and writes
  /// each particle's list length to start[particle + 1]. Returns the neighbouring cells.
  std::uint32_t candidates(std::size_t i, std::vector<std::uint32_t>& out, std::uint32_t* start,
                           std::atomic<std::uint32_t>& overflow) const {
    std::uint32_t nb[kMaxCellNeighbours];  // neighbouring cells, in visit order
    const std::uint32_t k = neighbours(i, nb, overflow);
    const std::uint32_t pb = c.begin[i], cnt = c.count[i];
    if (cnt == 1) {  // one list: emitted in order
      const std::size_t before = out.size();
      narrow(i, nb, k, [&](std::uint32_t, std::uint32_t q) { out.push_back(q); });
      start[pb + 1] = static_cast<std::uint32_t>(out.size() - before);
      return k;
    }
    // A shell: count per particle, then place each particle's list (same order as emitted).
    std::uint32_t count[kMaxShellParticles];
    std::fill_n(count, cnt, 0u);
    narrow(i, nb, k, [&](std::uint32_t a, std::uint32_t) { ++count[a - pb]; });
    std::uint32_t total = 0;
    for (std::uint32_t a = 0; a < cnt; ++a) {
      start[pb + a + 1] = count[a];
      const std::uint32_t m = count[a];
      count[a] = total;
      total += m;
    }
    const std::size_t base = out.size();
    out.resize(base + total);
    narrow(i, nb, k, [&](std::uint32_t a, std::uint32_t q) { out[base + count[a - pb]++] = q; });
    return k;
  }
};

/// The chunks' lists into the CSR arrays: start[] becomes the prefix sum of the lengths, and
/// each chunk's buffer is copied to its place. Also seeds the averaging counts (see below).
std::uint64_t place_candidates(World& world, std::size_t grain, const ParallelFor& pool) {
  const Cells& c = world.cells;
  StepScratch& s = world.scratch;
  const std::size_t n = world.particles.size();
  std::uint32_t* start = s.nbr_start.data();
  // Averaging counts for the first substep: last step's when the particles are the same ones,
  // else the candidate counts (an upper bound).
  if (s.active_prev.size() != n) {
    s.active_prev.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      s.active_prev[i] = static_cast<std::uint16_t>(std::min<std::uint32_t>(start[i + 1], 65535));
    }
  }
  s.active_next.resize(n);
  for (std::size_t i = 0; i < n; ++i) start[i + 1] += start[i];
  s.nbr.resize(start[n]);
  std::uint32_t* nbr = s.nbr.data();
  parallel(pool, c.size(), grain, [&](std::size_t b, std::size_t) {
    const std::vector<std::uint32_t>& in = s.chunk_nbr[b / grain];
    std::copy(in.begin(), in.end(), nbr + start[c.begin[b]]);
  });
  return start[n];
}

}  // namespace

// Two-level broadphase: cells are hashed by centre (bounding spheres), then for each pair of
// overlapping cell spheres only the particles of each cell that reach into the other's sphere
// are tested pairwise. One pass per chunk of cells finds a cell's neighbours and runs its narrow
// phase at once, writing the chunk's candidate lists, in particle order, to the chunk's own
// buffer; a prefix sum then places the buffers in the CSR arrays. A cell's particles are a
// contiguous range after the previous cell's (world invariant), so a chunk's particles are too.
// Each chunk writes only its own particles' lists, so the result does not depend on the thread
// count.
std::uint64_t build_contacts(const Model& model, World& world, const ParallelFor& pool) {
  Particles& p = world.particles;
  Cells& c = world.cells;
  StepScratch& s = world.scratch;
  const std::size_t n = p.size(), nc = c.size();
  // Every entry below is written before it is read: no clearing.
  s.nbr_start.resize(n + 1);
  s.dx.resize(n);
  s.dy.resize(n);
  s.dz.resize(n);
  s.nbr_start[0] = 0;
  // A new step's events (bonds formed below, broken after the substeps) and neighbour counts.
  s.cell_events.assign(nc, 0);
  s.neighbour_count.assign(nc, 0);
  if (n == 0) {
    s.nbr.clear();
    return 0;
  }
  const float margin = model.contact_margin_um;
  bounding_spheres(world, pool);
  float max_r = 0;
  for (float r : s.cell_radius) max_r = std::max(max_r, r);
  const Grid grid = cell_grid(world, 1.0f / (2 * max_r + margin), pool);
  // Bounding spheres in bucket order: the neighbour scan reads them contiguously.
  s.cell_sorted_sphere.resize(4 * nc);
  parallel(pool, nc, kCellGrain * 16, [&](std::size_t b, std::size_t e) {
    for (std::size_t t = b; t < e; ++t) {
      const std::uint32_t j = s.cell_sorted[t];
      float* q = &s.cell_sorted_sphere[4 * t];
      q[0] = c.cx[j], q[1] = c.cy[j], q[2] = c.cz[j], q[3] = s.cell_radius[j];
    }
  });
  const std::size_t grain = contact_grain(n, nc);
  const std::size_t chunks = (nc + grain - 1) / grain;
  if (s.chunk_nbr.size() < chunks) s.chunk_nbr.resize(chunks);
  const CandidateScan scan{p, c, s, grid, margin};
  std::atomic<std::uint32_t> overflow{0};
  parallel(pool, nc, grain, [&](std::size_t b, std::size_t e) {
    std::vector<std::uint32_t>& out = s.chunk_nbr[b / grain];
    out.clear();
    for (std::size_t i = b; i < e; ++i) {
      const auto count =
          static_cast<std::uint16_t>(scan.candidates(i, out, s.nbr_start.data(), overflow));
      s.neighbour_count[i] = count;
      // Contact begin: a neighbour now, none in the step before.
      if (count > 0 && c.neighbours_last[i] == 0) s.cell_events[i] |= kContactBeganEvent;
      c.neighbours_last[i] = count;
    }
    // Headroom, so that small changes in the contact count do not reallocate every step.
    if (out.capacity() < out.size() + out.size() / 4) out.reserve(out.size() + out.size() / 2);
  });
  s.contact_overflow = overflow.load();
  return place_candidates(world, grain, pool);
}

float bond_rest_um(const World& world, std::uint32_t bond) {
  const Bonds& b = world.bonds;
  const std::uint32_t p = world.cells.begin[b.cell_a[bond]] + b.local_a[bond];
  const std::uint32_t q = world.cells.begin[b.cell_b[bond]] + b.local_b[bond];
  return world.particles.radius_um[p] + world.particles.radius_um[q];
}

namespace {

/// Largest cohesion distance among the types that bond (0 when none does).
float max_cohesion_distance(const Model& model) {
  float max_d = 0;
  bool any = false;
  for (const CellType& t : model.types) {
    if (t.max_clusters > 0) {
      max_d = std::max(max_d, t.cohesion_distance_um);
      any = true;
    }
  }
  return any ? max_d : 0;
}

/// Partner table and bond counts, rebuilt from the bond list: duplicate checks without a hash
/// set.
void rebuild_partners(World& world) {
  Cells& c = world.cells;
  StepScratch& s = world.scratch;
  const Bonds& bonds = world.bonds;
  s.partner.assign(c.size() * kMaxBondsPerCell, kNoIndex);
  for (std::size_t i = 0; i < c.size(); ++i) c.bond_count[i] = 0;
  for (std::size_t k = 0; k < bonds.size(); ++k) {
    const std::uint32_t a = bonds.cell_a[k], b = bonds.cell_b[k];
    s.partner[a * kMaxBondsPerCell + c.bond_count[a]++] = b;
    s.partner[b * kMaxBondsPerCell + c.bond_count[b]++] = a;
  }
}

/// The particle of `cell` nearest (tx, ty, tz), the first of equal ones: a bond attaches the
/// particles that face each other.
std::uint16_t nearest_particle(const World& world, std::uint32_t cell, float tx, float ty,
                               float tz) {
  const Cells& c = world.cells;
  const Particles& p = world.particles;
  std::uint16_t best = 0;
  float best_d2 = 3.4e38f;
  for (std::uint32_t k = 0; k < c.count[cell]; ++k) {
    const std::uint32_t q = c.begin[cell] + k;
    const float ex = p.x[q] - tx, ey = p.y[q] - ty, ez = p.z[q] - tz;
    const float d2 = ex * ex + ey * ey + ez * ez;
    if (d2 < best_d2) {
      best_d2 = d2;
      best = static_cast<std::uint16_t>(k);
    }
  }
  return best;
}

/// Bonds cell i to cell j (i < j) between their facing particles.
void add_bond(World& world, std::uint32_t i, std::uint32_t j) {
  Cells& c = world.cells;
  Bonds& bonds = world.bonds;
  StepScratch& s = world.scratch;
  bonds.cell_a.push_back(i);
  bonds.cell_b.push_back(j);
  bonds.local_a.push_back(nearest_particle(world, i, c.cx[j], c.cy[j], c.cz[j]));
  bonds.local_b.push_back(nearest_particle(world, j, c.cx[i], c.cy[i], c.cz[i]));
  bonds.tension.push_back(0);
  s.partner[i * kMaxBondsPerCell + c.bond_count[i]++] = j;
  s.partner[j * kMaxBondsPerCell + c.bond_count[j]++] = i;
}

}  // namespace

std::uint32_t form_bonds(const Model& model, World& world) {
  Cells& c = world.cells;
  StepScratch& s = world.scratch;
  const std::size_t n = c.size();
  if (n < 2) return 0;
  const float max_d = max_cohesion_distance(model);
  if (max_d <= 0) return 0;
  rebuild_partners(world);
  ParallelFor serial(1);
  const Grid grid = cell_grid(world, 1.0f / max_d, serial);
  std::uint32_t formed = 0;
  for (std::uint32_t i = 0; i < n; ++i) {
    const CellType& ti = model.types[c.type[i]];
    if (c.bond_count[i] >= ti.max_clusters) continue;
    // Candidates: later cells with room for a bond within both types' cohesion distance.
    s.candidates.clear();
    for_neighbours(grid, c.cx[i], c.cy[i], c.cz[i], s.cell_key.data(), s.cell_bucket_start.data(),
                   s.cell_sorted.data(), [&](std::uint32_t t) {
                     const std::uint32_t j = s.cell_sorted[t];
                     if (j <= i) return;
                     const CellType& tj = model.types[c.type[j]];
                     if (c.bond_count[j] >= tj.max_clusters) return;
                     const float d = std::min(ti.cohesion_distance_um, tj.cohesion_distance_um);
                     const float ex = c.cx[i] - c.cx[j], ey = c.cy[i] - c.cy[j],
                                 ez = c.cz[i] - c.cz[j];
                     const float d2 = ex * ex + ey * ey + ez * ez;
                     if (d2 < d * d) s.candidates.push_back({d2, j});
                   });
    // Nearest first (then by index): deterministic.
    std::sort(s.candidates.begin(), s.candidates.end(), [](const auto& a, const auto& b) {
      return a.d2 < b.d2 || (a.d2 == b.d2 && a.other < b.other);
    });
    for (const auto& cand : s.candidates) {
      const std::uint32_t j = cand.other;
      if (c.bond_count[i] >= ti.max_clusters) break;
      if (c.bond_count[j] >= model.types[c.type[j]].max_clusters) continue;
      const std::uint32_t* pi = &s.partner[i * kMaxBondsPerCell];
      if (std::find(pi, pi + c.bond_count[i], j) != pi + c.bond_count[i]) continue;
      add_bond(world, i, j);
      s.cell_events[i] |= kBondFormedEvent;
      s.cell_events[j] |= kBondFormedEvent;
      ++formed;
    }
  }
  return formed;
}

std::uint32_t break_bonds(const Model& model, World& world) {
  const Bonds& b = world.bonds;
  const Particles& p = world.particles;
  const Cells& c = world.cells;
  std::vector<std::uint8_t>& events = world.scratch.cell_events;
  return static_cast<std::uint32_t>(compact_bonds(world.bonds, [&](std::size_t k) {
    const std::uint32_t ca = b.cell_a[k], cb = b.cell_b[k];
    const std::uint32_t pa = c.begin[ca] + b.local_a[k], pb = c.begin[cb] + b.local_b[k];
    const float ex = p.x[pa] - p.x[pb], ey = p.y[pa] - p.y[pb], ez = p.z[pa] - p.z[pb];
    const float d = std::sqrt(ex * ex + ey * ey + ez * ez);
    const float threshold = std::min(model.types[c.type[ca]].cohesion_threshold_um,
                                     model.types[c.type[cb]].cohesion_threshold_um);
    const bool keep = !(d - bond_rest_um(world, static_cast<std::uint32_t>(k)) > threshold);
    if (!keep) {
      events[ca] |= kBondBrokenEvent;
      events[cb] |= kBondBrokenEvent;
    }
    return keep;
  }));
}

}  // namespace boodle::sim::detail
