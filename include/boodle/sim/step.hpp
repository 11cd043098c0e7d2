#pragma once
/// The step: XPBD substeps (Macklin, Mueller & Chentanez 2016; Macklin et al. 2019, "Small Steps
/// in Physics Simulation"), then the biology stage, then the morphogen fields.

#include <cstdint>
#include <vector>

#include "boodle/core/parallel.hpp"
#include "boodle/sim/model.hpp"
#include "boodle/sim/world.hpp"

namespace boodle::sim {

/// Per-call context: the injected parallel-for (not owned) and counters of the last step.
struct StepContext {
  const ParallelFor* pool = nullptr;  ///< required
  // filled by step()
  std::uint32_t divisions = 0;
  std::uint32_t deaths = 0;
  std::uint32_t bonds_formed = 0;
  std::uint32_t bonds_broken = 0;
  std::uint64_t contact_candidates = 0;
};

/// Advances the world by model.dt_s.
void step(const Model& model, World& world, StepContext& ctx);

/// Summary of a world for stats.csv.
struct StepStats {
  std::uint64_t step = 0;
  double time_s = 0;
  std::uint32_t cells = 0;
  std::uint64_t particles = 0;
  double mean_stress = 0, max_stress = 0;  ///< tensile stress (equivalent stretch, 1 = rest)
  double total_volume_um3 = 0;
  std::uint64_t bonds = 0;
  double kinetic_energy = 0, elastic_energy = 0;
  std::vector<double> field_total;  ///< sum over the voxels of each field, in Model::fields order
};
/// The stats of `world`.
[[nodiscard]] StepStats compute_stats(const Model& model, const World& world);
/// The same into `out`, reusing its field_total storage (no allocation once it has room for
/// every field), for callers that take stats every step.
void compute_stats(const Model& model, const World& world, StepStats& out);

}  // namespace boodle::sim
