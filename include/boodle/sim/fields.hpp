#pragma once
/// Morphogen grids: emission (trilinear deposit), diffusion (explicit FTCS with CFL-limited
/// substeps, zero-flux boundaries, so mass is conserved), first-order decay, zero-order
/// production, and mass-action reactions between fields on one grid (exact per voxel).

#include "boodle/core/parallel.hpp"
#include "boodle/sim/model.hpp"
#include "boodle/sim/world.hpp"

namespace boodle::sim {

/// Sizes `state` for `spec` and zeroes it.
void init_field(const FieldSpec& spec, FieldState& state);
/// Diffuses, decays and produces the field over dt_s. Deterministic for any thread count.
void advance_field(const FieldSpec& spec, FieldState& state, double dt_s, const ParallelFor& pool);
/// Number of explicit substeps advance_field uses for dt_s (D dt / h^2 <= kFieldCfl per substep).
[[nodiscard]] int field_substeps(const FieldSpec& spec, double dt_s);
inline constexpr double kFieldCfl = 0.15;  ///< stability needs <= 1/6 in 3D
/// Most substeps a scene may need per step (bounds the work: D dt / h^2 <= 1500).
inline constexpr int kMaxFieldSubsteps = 10000;
/// Applies the reactions, in order, to every voxel over dt_s (the exact solution of each
/// a + b -> p, so amounts stay >= 0 for any rate). Every field a reaction names must have the
/// same voxel count (one grid: the scene validator checks it). In place, allocation-free, and
/// deterministic for any thread count (voxels are independent).
void react_fields(const std::vector<Reaction>& reactions, std::vector<FieldState>& fields,
                  double dt_s, const ParallelFor& pool);
inline constexpr std::size_t kReactionGrain = 4096;  ///< voxels per parallel chunk
/// Adds `amount` at a world position, split trilinearly over the 8 nearest voxels (clamped).
void deposit(const FieldSpec& spec, FieldState& state, Vec3f position_um, double amount);
/// Trilinear sample (amount per voxel), clamped to the grid.
[[nodiscard]] float sample(const FieldSpec& spec, const FieldState& state, Vec3f position_um);
/// Central-difference gradient (per um), clamped to the grid.
[[nodiscard]] Vec3f gradient(const FieldSpec& spec, const FieldState& state, Vec3f position_um);
/// Sum over all voxels.
[[nodiscard]] double field_total(const FieldState& state);

}  // namespace boodle::sim
