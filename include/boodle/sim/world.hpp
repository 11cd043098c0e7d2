#pragma once
/// The mutable state of a cell simulation: structure-of-arrays particles, cells as contiguous
/// particle ranges with stable {index, generation} handles, cohesion bonds, morphogen fields and
/// the solver's reusable scratch. Everything is reserved at make_world so stepping does not
/// allocate (up to Model::max_cells).

#include <cstdint>
#include <limits>
#include <vector>

#include "boodle/core/hash.hpp"
#include "boodle/sim/model.hpp"

namespace boodle::sim {

/// Most neighbouring cells (bounding spheres in contact) tracked per cell.
inline constexpr std::uint32_t kMaxCellNeighbours = 48;
inline constexpr std::uint32_t kNoIndex = std::numeric_limits<std::uint32_t>::max();

/// A stable reference to a cell: valid while the cell exists, across divisions and deaths of
/// other cells. On division the mother's handle passes to daughter A; daughter B gets a new one.
struct CellHandle {
  std::uint32_t index = kNoIndex;
  std::uint32_t generation = 0;
  friend bool operator==(const CellHandle&, const CellHandle&) = default;
};

/// Particle state, one entry per particle. x: position, p: position at the start of the
/// substep, v: velocity. Masses are per particle (a cell's mass / N).
struct Particles {
  std::vector<float> x, y, z;
  std::vector<float> px, py, pz;
  std::vector<float> vx, vy, vz;
  std::vector<float> inv_mass;      ///< 1/pg
  std::vector<float> radius_um;     ///< contact radius
  std::vector<std::uint32_t> cell;  ///< dense cell index
  [[nodiscard]] std::size_t size() const { return x.size(); }
};

/// What the world's bookkeeping (reserve, reorder, hash) needs to know of one column of
/// Particles or Bonds.
struct StateColumn {
  bool hashed;  ///< part of state_hash (false: rebuilt from the others every substep)
};

/// Calls f(column, StateColumn) for every particle column, in declaration order: the one list
/// that reserve, the cell reorder and state_hash follow (push_particle takes every value).
/// `P` is Particles or const Particles.
template <class P, class F>
void for_each_particle_column(P& p, F&& f) {
  constexpr StateColumn kHashed{true}, kPrevious{false};
  f(p.x, kHashed), f(p.y, kHashed), f(p.z, kHashed);
  f(p.px, kPrevious), f(p.py, kPrevious), f(p.pz, kPrevious);
  f(p.vx, kHashed), f(p.vy, kHashed), f(p.vz, kHashed);
  f(p.inv_mass, kHashed), f(p.radius_um, kHashed);
  f(p.cell, kHashed);
}

/// Cell state, one entry per live cell, in particle order (cell i's particles precede cell i+1's).
struct Cells {
  std::vector<std::uint32_t> begin, count, type, slot;
  std::vector<float> scale_um;  ///< rest shell radius (growth raises it)
  std::vector<float> rest_volume_um3;
  std::vector<float> volume_um3;      ///< measured (shell polyhedron, or sphere for N = 1)
  std::vector<float> cx, cy, cz;      ///< centre of mass
  std::vector<float> stress;          ///< 1 + mean signed edge strain-equivalent (1 = rest)
  std::vector<float> tensile_stress;  ///< 1 + peak tensile edge strain-equivalent
  std::vector<float> pressure;        ///< volume multiplier as a pressure, pg/(um s^2)
  /// Collider contact force of the last substep, sum over the cell's particles of
  /// m |dx_collider| / h^2 (pg um/s^2; a cell resting on a floor under gravity shows its weight).
  /// Refreshed at the end of every step; cells born in the step read 0.
  std::vector<float> collider_force;
  std::vector<float> field_value;  ///< morphogen sampled at the centre
  std::vector<float> last_division_s;
  std::vector<std::uint16_t> bond_count;
  /// Neighbouring cells of the contact broadphase in the last step (StepScratch::
  /// neighbour_count, kept for the next step's contact begin events; not hashed). New cells: 0.
  std::vector<std::uint16_t> neighbours_last;
  /// Behaviour attributes, Model::attribute_stride per cell (row i: cell i), laid out by
  /// BehaviourInstance::attribute_offset.
  std::vector<float> attributes;
  [[nodiscard]] std::size_t size() const { return begin.size(); }
};

/// What one per-cell column's two daughters take at a division. Daughter A keeps the mother's
/// row (and handle); daughter B is a new row, made as for a new cell first.
enum class ColumnOnDivision : std::uint8_t {
  kCopy,        ///< both keep the mother's value
  kSplit,       ///< both get half of it (an amount)
  kResetB,      ///< A keeps the mother's value, B starts at the column's initial value
  kResetBoth,   ///< both start at the initial value
  kDivision,    ///< written by the division itself (placement, size, time, handle)
  kBehaviours,  ///< attribute rows: each attribute's own OnDivision rule (behaviour.hpp)
};

/// What the world's bookkeeping needs to know of one per-cell column: creation (the initial
/// value), division, reserve, reorder (deaths, spatial sort) and state_hash.
struct CellColumn {
  float initial;  ///< a new cell's value, before add_cell writes its placement and size
  ColumnOnDivision on_division;
  bool hashed;                  ///< part of state_hash (false: an output recomputed each step)
  bool attribute_rows = false;  ///< Model::attribute_stride values per cell, not one
};

/// Calls f(column, CellColumn) for every per-cell column of Cells, in declaration order: the
/// one list that cell creation, division, death compaction, the spatial reorder, reserve and
/// state_hash follow, so that a new per-cell quantity is one line here (tests/unit/
/// sim_order_test.cpp checks that every column of Cells is listed). `C` is Cells or const Cells.
template <class C, class F>
void for_each_cell_column(C& c, F&& f) {
  using D = ColumnOnDivision;
  f(c.begin, CellColumn{0, D::kDivision, true});
  f(c.count, CellColumn{0, D::kCopy, true});
  f(c.type, CellColumn{0, D::kCopy, true});
  f(c.slot, CellColumn{0, D::kDivision, true});
  f(c.scale_um, CellColumn{0, D::kDivision, true});
  f(c.rest_volume_um3, CellColumn{0, D::kDivision, true});
  f(c.volume_um3, CellColumn{0, D::kSplit, false});
  f(c.cx, CellColumn{0, D::kDivision, false});
  f(c.cy, CellColumn{0, D::kDivision, false});
  f(c.cz, CellColumn{0, D::kDivision, false});
  f(c.stress, CellColumn{1, D::kResetBoth, true});
  f(c.tensile_stress, CellColumn{1, D::kResetBoth, true});
  f(c.pressure, CellColumn{0, D::kResetB, false});
  f(c.collider_force, CellColumn{0, D::kSplit, false});
  f(c.field_value, CellColumn{0, D::kCopy, false});
  // New cells are not refractory; a division sets both daughters' time.
  f(c.last_division_s, CellColumn{-1e30f, D::kDivision, true});
  f(c.bond_count, CellColumn{0, D::kResetB, false});
  // Both daughters had the mother's neighbours in the step of the division.
  f(c.neighbours_last, CellColumn{0, D::kCopy, false});
  f(c.attributes, CellColumn{0, D::kBehaviours, true, true});
}

/// Cohesion bonds: a distance constraint between one particle of each of two cells.
struct Bonds {
  std::vector<std::uint32_t> cell_a, cell_b;    ///< dense cell indices, cell_a < cell_b
  std::vector<std::uint16_t> local_a, local_b;  ///< particle within each cell
  std::vector<float> tension;                   ///< last substep's force, pg um/s^2 (>0 pulls)
  [[nodiscard]] std::size_t size() const { return cell_a.size(); }
};

/// Calls f(column, StateColumn) for every bond column, in declaration order (reserve,
/// compact_bonds, state_hash). `B` is Bonds or const Bonds.
template <class B, class F>
void for_each_bond_column(B& b, F&& f) {
  f(b.cell_a, StateColumn{true}), f(b.cell_b, StateColumn{true});
  f(b.local_a, StateColumn{true}), f(b.local_b, StateColumn{true});
  f(b.tension, StateColumn{false});
}

/// Dynamic rigid bodies (dynamic sphere and box colliders), in collider order. Translation
/// only: a frictionless contact on a sphere passes through its centre and exerts no torque; a
/// box stays axis-aligned (docs/model.md). Masses stay in the Model (Collider::mass_pg).
struct Bodies {
  std::vector<std::uint32_t> collider;  ///< index into Model::colliders
  std::vector<float> x, y, z;           ///< centre, um
  std::vector<float> px, py, pz;        ///< centre at the start of the substep
  std::vector<float> vx, vy, vz;        ///< um/s
  std::vector<std::uint32_t> contacts;  ///< particle contacts of the last substep
  [[nodiscard]] std::size_t size() const { return x.size(); }
};

/// One morphogen grid's values (amount per voxel), x fastest.
struct FieldState {
  std::vector<double> value;
  std::vector<double> scratch;
};

/// Reusable buffers of the step. Sized at make_world and grown only while warming up.
struct StepScratch {
  // contact candidates (CSR per particle), built by the two-level broadphase
  std::vector<std::uint32_t> nbr_start, nbr;
  std::vector<std::vector<std::uint32_t>> chunk_nbr;  ///< per cell chunk: its particles' lists
  std::vector<float> cell_radius;                     ///< bounding sphere of each cell
  std::vector<float> cell_sorted_sphere;              ///< (x, y, z, r) per cell in bucket order
  std::uint32_t contact_overflow = 0;                 ///< neighbour cells dropped (should be 0)
  std::vector<float> dx, dy, dz;
  std::vector<std::uint16_t> active_prev, active_next;  ///< contact averaging counts
  // colliders: per-particle contact force (last substep, summed per cell into
  // Cells::collider_force); rigid-body sums per particle chunk x collider (dx, dy, dz,
  // contacts), added in chunk order
  std::vector<float> collider_force;
  std::vector<std::uint16_t> mesh_skip;  ///< per particle: bit k = far from mesh collider k
  std::vector<double> body_sums;
  // cell-centre spatial hash (contacts, then bond formation)
  std::vector<std::uint64_t> cell_key;
  std::vector<std::uint32_t> cell_bucket_start, cell_sorted;
  std::vector<std::uint32_t> partner;  ///< cells x kMaxBondsPerCell
  struct Candidate {
    float d2;
    std::uint32_t other;
  };
  std::vector<Candidate> candidates;
  // biology; cell reordering (deaths, spatial sort)
  std::vector<std::uint32_t> divide, remove_flag, remap;
  std::vector<std::uint32_t> order, old_begin, new_begin;
  // behaviour graphs: the cells of the type being run, their registers (register-major: the
  // value of register r for the j-th cell at r * cells + j) and, in the act phase, each cell's
  // role in a division of this step (0 none, 1 mother, 2 daughter)
  std::vector<std::uint32_t> graph_cells;
  std::vector<double> graph_registers;
  std::vector<std::uint8_t> division_role;
  // per cell, for behaviour graphs: this step's CellEvent bits (bonds formed and broken,
  // contact begin), the neighbouring cells of the contact broadphase (bounding spheres within
  // the contact margin, at most kMaxCellNeighbours) and a pending change of type (kNoIndex:
  // none), applied at the end of the biology stage. Carried through divisions and deaths like
  // division_role.
  std::vector<std::uint8_t> cell_events;
  std::vector<std::uint16_t> neighbour_count;
  std::vector<std::uint32_t> change_type;
  struct SortKey {
    std::uint64_t key;
    std::uint32_t cell;
  };
  std::vector<SortKey> sort_keys;
  std::vector<float> tmp_f;  ///< one array's old values while it is reordered
  std::vector<std::uint32_t> tmp_u;
  std::vector<std::uint16_t> tmp_h;
  std::vector<double> chunk_sum;
};

/// Bits of StepScratch::cell_events: what happened to a cell in this step before the biology.
/// kContactBeganEvent: the cell has a neighbour in the contact broadphase (neighbour_count > 0)
/// and had none in the step before (Cells::neighbours_last == 0).
enum CellEvent : std::uint8_t {
  kBondFormedEvent = 1,
  kBondBrokenEvent = 2,
  kContactBeganEvent = 4
};

/// The mutable world. Plain data; the functions below and step() keep it consistent.
struct World {
  Particles particles;
  Cells cells;
  Bonds bonds;
  Bodies bodies;
  std::vector<FieldState> fields;
  double time_s = 0;
  std::uint64_t step_index = 0;
  std::uint64_t seed = 1;
  std::uint64_t divisions = 0, deaths = 0, bonds_formed = 0, bonds_broken = 0;
  // handle table
  std::vector<std::uint32_t> slot_generation, slot_dense, free_slots;
  StepScratch scratch;
};

/// Builds a world holding the model's initial cells. `seed` keys every random draw.
[[nodiscard]] World make_world(const Model& model, std::uint64_t seed);

/// Appends a cell of `type` centred at `center_um` (rest radius `radius_um`, 0 = the type's).
/// Returns its handle, or an invalid handle when Model::max_cells is reached.
CellHandle add_cell(const Model& model, World& world, std::uint32_t type, Vec3f center_um,
                    Vec3f velocity_um_per_s = {0, 0, 0}, float radius_um = 0);

/// Dense index of a live cell, or kNoIndex when the handle is stale.
[[nodiscard]] std::uint32_t dense_index(const World& world, CellHandle handle);
[[nodiscard]] CellHandle handle_of(const World& world, std::uint32_t dense);

/// Recomputes centres and measured volumes of all cells (step() does this every step).
void update_cell_geometry(const Model& model, World& world);

/// Total linear momentum (pg um/s), summed in double in particle order.
[[nodiscard]] std::array<double, 3> linear_momentum(const World& world);
/// Total linear momentum of the particles and the dynamic bodies (pg um/s).
[[nodiscard]] std::array<double, 3> linear_momentum(const Model& model, const World& world);
/// Kinetic energy (pg um^2/s^2).
[[nodiscard]] double kinetic_energy(const World& world);
/// Elastic energy of shell edges, 1/2 C^2 / alpha (pg um^2/s^2).
[[nodiscard]] double elastic_energy(const Model& model, const World& world);

/// Hash of everything that evolves: particles, cells, bonds, rigid bodies, fields, time.
[[nodiscard]] Hash128 state_hash(const World& world);

}  // namespace boodle::sim
