#pragma once
/// Time-dependent evaluation of one genome (von Mammen & Däschinger 2015; docs/optimise.md,
/// "Evaluation"): the genome's values are written into the experiment's scene, the scene is
/// compiled, and the world runs from the initial state through the target times. At each target
/// time the cells' convex hull is compared with the target's hull (fitness.hpp). A phenotype
/// that clearly diverges stops early with a penalty: its cell count passes the divergence
/// factor times the next target's expected count (or reaches the scene's max_cells), a position turns
/// NaN, or every cell dies. The remaining targets then score F = 0 and a cell-count error equal
/// to the divergence factor. Nothing here is shared mutably, so genomes evaluate in parallel.

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "boodle/optimize/experiment.hpp"
#include "boodle/optimize/fitness.hpp"
#include "boodle/optimize/genome.hpp"
#include "boodle/sim/spec.hpp"
#include "boodle/sim/world.hpp"

namespace boodle::optimize {

/// A target prepared for scoring: its hull and its sample, computed once per run.
struct PreparedTarget {
  std::string name;  ///< "phantom #1" or "phantom #1 / selection"
  double time_s = 0;
  double weight = 1;
  std::int64_t expected_cells = 0;  ///< 0: unknown
  std::size_t voxels = 0;           ///< points the hull was built from
  Hull hull;
  std::vector<Point3> sample;
  double size_um = 0;  ///< L
};

/// Everything an evaluation reads. Immutable while a generation is evaluated.
struct EvalSetup {
  sim::SceneSpec scene;  ///< the experiment's scene with the initial state's cells (and collider)
  Genotype genotype;
  std::vector<PreparedTarget> targets;
  FitnessSettings fitness;
  std::optional<std::int64_t> particles;  ///< overrides every type's particles (1: centre-based)
  std::uint64_t seed = 1;                 ///< the world's seed, the same for every genome
  std::int64_t initial_cells = 0;
};

/// One target's score.
struct TargetScore {
  double time_s = 0;
  bool reached = false;  ///< false: the genome diverged before this target
  std::int64_t cells = 0;
  double d_um = 0, size_um = 0, f = 0;
  double count_error = 0;  ///< |cells - expected| / expected (0 without an expected count)
  std::vector<Segment> segments;
  std::vector<Point3> hull_vertices;  ///< of the simulated cells (reports)
  std::vector<std::array<std::uint32_t, 3>> hull_triangles;
};

struct Evaluation {
  std::vector<TargetScore> targets;
  std::string diverged;  ///< "" (ran through), "cells", "nan", "extinct" or "invalid: <why>"
  double diverged_at_s = 0;
  double shape = 0;        ///< the targets' F aggregated (FitnessSettings::aggregation)
  double count_error = 0;  ///< weighted mean count error over targets with expected counts
  double fitness = 0;      ///< the scalar the binary GA ranks: shape, / (1 + count_error) when
                           ///< the cell-count objective is on
  std::vector<std::int64_t> cells_per_s;  ///< cell count at 0, 1, 2, ... s
  std::int64_t steps = 0;
  double wall_s = 0;  ///< timing: the only field two runs with the same seed may differ in
};

/// The scene a genome describes: setup.scene with the genome's values and the particle override.
[[nodiscard]] Expected<sim::SceneSpec> phenotype_scene(const EvalSetup& setup,
                                                       std::span<const std::uint8_t> bits);

/// The points whose hull stands for a world's cells: every particle, and for centre-based
/// cells (one particle) the six points at +-radius along the axes.
[[nodiscard]] std::vector<Point3> cell_surface_points(const sim::World& world);

/// Evaluates one genome. Never fails: a spec that does not compile is "invalid", with F = 0.
[[nodiscard]] Evaluation evaluate(const EvalSetup& setup, std::span<const std::uint8_t> bits);

}  // namespace boodle::optimize
