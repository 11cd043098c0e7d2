#pragma once
/// One generation of a GA run: evaluate a population (an Evaluator: threads here, MPI ranks in
/// mpi.hpp), rank it, breed the next. A run's state between generations is a GaCheckpoint (the
/// generation to evaluate next and its genomes); since next_generation is a pure function, a
/// run resumed from a checkpoint continues exactly as if it had never stopped. The history JSON
/// of a generation is what `boodle runs show --json` lists (docs/optimise.md, "Runs").

#include <cstdint>
#include <functional>
#include <map>
#include <nlohmann/json_fwd.hpp>
#include <span>
#include <vector>

#include "boodle/core/error.hpp"
#include "boodle/core/parallel.hpp"
#include "boodle/optimize/evaluate.hpp"
#include "boodle/optimize/ga.hpp"

namespace boodle::optimize {

/// Evaluates the genomes of a generation. Result i belongs to genomes[i], whatever the order in
/// which they finished, so the run does not depend on the evaluator.
class Evaluator {
 public:
  virtual ~Evaluator() = default;
  /// `done(i)` is called once per finished genome, never concurrently (progress).
  virtual std::vector<Evaluation> evaluate(const EvalSetup& setup, std::span<const Bits> genomes,
                                           const std::function<void(std::size_t)>& done) = 0;
};

/// Genomes in parallel on one machine, each in its own world on one thread. Load balancing is
/// dynamic (a genome per task), because genomes differ in cost by orders of magnitude.
class ThreadEvaluator final : public Evaluator {
 public:
  explicit ThreadEvaluator(int threads) : pool_(threads) {}
  std::vector<Evaluation> evaluate(const EvalSetup& setup, std::span<const Bits> genomes,
                                   const std::function<void(std::size_t)>& done) override;
  [[nodiscard]] int threads() const { return pool_.threads(); }

 private:
  ParallelFor pool_;
};

/// A run between generations.
struct GaCheckpoint {
  std::int64_t generation = 0;  ///< the generation to evaluate next
  std::vector<Bits> population;
};

/// {"generation", "population": ["0101...", ...]}.
[[nodiscard]] nlohmann::json to_json(const GaCheckpoint& checkpoint);
/// Errors (kFormat) at `where`: a malformed checkpoint or genomes of another length.
[[nodiscard]] Expected<GaCheckpoint> checkpoint_from_json(const nlohmann::json& j, int bit_count,
                                                          std::string_view where);

/// A person's ratings of genomes of the current generation (index -> rating in [0, 1]), the
/// human in the loop of interactive evolution: a rated genome's scalar fitness becomes
/// (1 - w) fitness + w rating, w = FitnessSettings::rating_weight.
using Ratings = std::map<std::size_t, double>;

/// One evaluated generation.
struct GenerationReport {
  std::int64_t generation = 0;
  std::vector<Bits> genomes;
  std::vector<Evaluation> evaluations;
  std::vector<double> fitness;  ///< the scalar ranked (ratings included once bred)
  Ratings ratings;
  std::size_t best = 0;         ///< index of the best genome (lowest index among ties)
  double best_fitness = 0, mean_fitness = 0;
  double wall_s = 0;  ///< timing
};

/// Evaluates `checkpoint`'s population. `done` as in Evaluator::evaluate. The report's fitness
/// is each evaluation's scalar, without ratings.
[[nodiscard]] GenerationReport evaluate_generation(
    const EvalSetup& setup, const GaCheckpoint& checkpoint, Evaluator& evaluator,
    const std::function<void(std::size_t)>& done = {});

/// Weighs `ratings` into the report's fitness (and its best and mean) and keeps them in the
/// report. Errors (kInvalidArgument): a rating of a genome the generation lacks, or outside [0, 1].
[[nodiscard]] Expected<void> apply_ratings(double rating_weight, GenerationReport& report,
                                           const Ratings& ratings);

/// Weighs `ratings` into the report's fitness (apply_ratings), then breeds the next
/// generation: the checkpoint to evaluate next. Errors (kInvalidArgument): a rating of a genome
/// the generation lacks, or outside [0, 1].
[[nodiscard]] Expected<GaCheckpoint> breed(const GaSettings& ga, double rating_weight,
                                           GenerationReport& report, const Ratings& ratings = {});

/// The history entry of a generation: {"generation", "best_fitness", "mean_fitness", "best",
/// "wall_s", "genomes": [{"bits", "fitness", "shape", "count_error", "diverged",
/// "diverged_at_s", "steps", "wall_s", "values", "rating" (when rated), "targets": [{"time_s", "reached", "cells",
/// "d_um", "size_um", "f", "count_error"}]}]}. Only the "wall_s" fields are timing. `values` are
/// the decoded gene values, in genotype order.
[[nodiscard]] nlohmann::json history_json(const GenerationReport& report, const Genotype& genotype);

}  // namespace boodle::optimize
