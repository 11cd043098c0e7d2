#pragma once
/// Stages of the step and world bookkeeping shared by the sim's .cpp files (not public API).

#include <cstdint>

#include "boodle/core/parallel.hpp"
#include "boodle/sim/model.hpp"
#include "boodle/sim/step.hpp"
#include "boodle/sim/world.hpp"

namespace boodle::sim::detail {

/// Particle grain of parallel loops: chunk boundaries depend only on it, never on threads.
inline constexpr std::size_t kParticleGrain = 4096;
inline constexpr std::size_t kCellGrain = 64;

/// Runs body(begin, end) over [0, n) without allocating (the lambda is passed by reference).
template <class Body>
void parallel(const ParallelFor& pool, std::size_t n, std::size_t grain, Body&& body) {
  pool.run(n, grain, std::ref(body));
}

/// Actions shared by the built-in behaviours (behaviour.cpp) and behaviour graphs
/// (graph_exec.cpp), so both do the same arithmetic in the same order.
/// Growth: rest volume *= exp(rate dt); the shell scale, particle radii and masses follow.
void grow_cell(const Model& model, World& world, std::uint32_t cell, float rate_per_s,
               double dt_s);
/// Bi-directional division: a cell dividing by stress takes its most tense bond's partner.
void divide_bond_partner(const BehaviourContext& ctx, std::uint32_t cell);
/// Chemotaxis: an acceleration along (attraction) or against the gradient of field f.
void chemotaxis_cell(const Model& model, World& world, std::uint32_t cell, std::size_t f,
                     bool attraction, float accel_um_per_s2, double dt_s);
/// Migration: the velocity change per step that moves a free cell at `speed_um_per_s` along the
/// unit direction d against the medium's drag (the built-in `migration`'s pull).
void migrate_cell(const Model& model, World& world, std::uint32_t cell, const float d[3],
                  float speed_um_per_s);
/// Emission: `rate` added to field f at the cell's centre (nothing when rate <= 0).
void emit_cell(const Model& model, World& world, std::uint32_t cell, std::size_t f, float rate);
/// The biology stage's graph programs of `phase` for every cell type that has one
/// (graph_exec.cpp), after the phase's registered behaviours.
void run_graph_phase(const Model& model, World& world, Phase phase);

std::uint32_t alloc_slot(World& world);
/// Appends the cell record (not its particles) for particles [begin, begin + count): every
/// column of for_each_cell_column at its initial value, the given placement and size, and the
/// attribute row at the behaviours' initial values.
void push_cell_record(const Model& model, World& world, std::uint32_t type, std::uint32_t slot,
                      std::uint32_t begin, std::uint32_t count, float scale_um,
                      float rest_volume_um3);
/// Division bookkeeping: applies each column's ColumnOnDivision rule to mother/daughter A (row
/// a) and daughter B (row b, already made by push_cell_record). The kDivision columns and the
/// attribute rows are the caller's.
void split_cell_columns(Cells& cells, std::uint32_t a, std::uint32_t b);
/// Sets cell's attribute row to its type's initial values (behaviour attributes, graph states;
/// 0 elsewhere): a new cell's, or one whose type changed.
void reset_attribute_row(const Model& model, World& world, std::uint32_t cell);
void push_particle(World& world, float x, float y, float z, float vx, float vy, float vz,
                   float inv_mass, float radius_um, std::uint32_t cell);

/// Keeps the bonds k for which keep(k) holds, in their order; keep(k) sees bond k before any
/// later bond moves. Every column of for_each_bond_column follows. Returns the bonds dropped.
template <class Keep>
std::size_t compact_bonds(Bonds& b, Keep&& keep) {
  const std::size_t n = b.size();
  std::size_t out = 0;
  for (std::size_t k = 0; k < n; ++k) {
    if (!keep(k)) continue;
    if (out != k) for_each_bond_column(b, [&](auto& v, StateColumn) { v[out] = v[k]; });
    ++out;
  }
  for_each_bond_column(b, [out](auto& v, StateColumn) { v.resize(out); });
  return n - out;
}

/// The bond of `cell` with the largest tension above 0, the first of equal ones, among those
/// whose other cell passes usable(other); kNoIndex when none (division axes, bi-directional
/// division).
template <class Usable>
std::uint32_t most_tense_bond(const Bonds& b, std::uint32_t cell, Usable&& usable) {
  float best = 0;
  std::uint32_t found = kNoIndex;
  for (std::size_t k = 0; k < b.size(); ++k) {
    if ((b.cell_a[k] != cell && b.cell_b[k] != cell) || b.tension[k] <= best) continue;
    if (!usable(b.cell_a[k] == cell ? b.cell_b[k] : b.cell_a[k])) continue;
    best = b.tension[k];
    found = static_cast<std::uint32_t>(k);
  }
  return found;
}
/// most_tense_bond over every bond of `cell`.
inline std::uint32_t most_tense_bond(const Bonds& b, std::uint32_t cell) {
  return most_tense_bond(b, cell, [](std::uint32_t) { return true; });
}

/// Moves cells order[0..m) (old dense indices) to dense 0..m-1 with their particles (kept
/// contiguous, in the new order), attributes (`stride` per cell), handles, bonds (renumbered,
/// cell_a < cell_b, bond order kept; bonds to cells left out are dropped) and contact averaging
/// counts. Cells left out are dropped; their slots are the caller's to free. Fills
/// scratch.remap (old -> new, kNoIndex for dropped).
void reorder_cells(World& world, std::size_t stride, const std::uint32_t* order, std::size_t m);
/// Reorders the cells by type, then by the grid cell of their centre (grid of about a cell
/// diameter, row-major z, y, x), so that cells near in space are near in memory and same-type
/// cells stay in runs (the shell solver's lanes); ties keep their order. Returns false (and moves
/// nothing) when the order is already sorted.
bool sort_cells_spatially(const Model& model, World& world);

/// Contact candidates: spatial hash (counting sort into buckets) and per-particle CSR lists of
/// particles of other cells within ri + rj + margin. Returns the candidate count.
std::uint64_t build_contacts(const Model& model, World& world, const ParallelFor& pool);
/// Forms bonds between cells whose centres are within the cohesion distance (deterministic order,
/// at most max_clusters per cell). Returns bonds formed.
std::uint32_t form_bonds(const Model& model, World& world);
/// Removes bonds stretched past their threshold. Returns bonds broken.
std::uint32_t break_bonds(const Model& model, World& world);
/// Rest length of a bond: the two particles just touch.
float bond_rest_um(const World& world, std::uint32_t bond);

/// Growth, apoptosis, division, chemotaxis and emission.
void run_biology(const Model& model, World& world, StepContext& ctx);

}  // namespace boodle::sim::detail
