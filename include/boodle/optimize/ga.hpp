#pragma once
/// The paper's binary genetic algorithm (Goldberg & Holland 1988) over fixed-length bit strings:
/// selection (tournament or rank), crossover (one-point, two-point or uniform), bit-flip
/// mutation and elitism. Every random draw is a CounterRng keyed by (seed, generation, purpose,
/// slot), so the next generation is a pure function of (settings, generation, population,
/// fitness): no hidden generator state, which makes checkpoints a plain copy of the population
/// and results independent of how the genomes were evaluated (threads, MPI ranks, resumed runs).

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "boodle/core/error.hpp"
#include "boodle/optimize/genome.hpp"

namespace boodle::optimize {

/// kTournament: tournament_size contestants drawn with replacement, the fittest wins. kRank:
/// linear ranking (Baker 1985), the genome at rank r (0 = best) of m has weight m - r.
enum class Selection : std::uint8_t { kTournament, kRank };
/// kOnePoint: the tails after one cut are swapped; kTwoPoint: one segment is swapped; kUniform:
/// each bit is swapped with chance 1/2.
enum class Crossover : std::uint8_t { kOnePoint, kTwoPoint, kUniform };

/// kBinary: the paper's binary GA (this header); kNsga2, kCmaes: pagmo2's NSGA-II over (shape,
/// cell-count error) and CMA-ES over the scalar fitness, on one real per free gene
/// (search.hpp, pagmo_adapter.hpp).
enum class Algorithm : std::uint8_t { kBinary, kNsga2, kCmaes };

/// "binary", "nsga2" or "cmaes".
[[nodiscard]] std::string_view algorithm_name(Algorithm algorithm);

struct GaSettings {
  Algorithm algorithm = Algorithm::kBinary;
  int population = 16;   ///< genomes per generation, >= 2 (kNsga2: a multiple of 4, >= 8; kCmaes: >= 5)
  int generations = 10;  ///< generations to evaluate (generation 0 is the random start)
  Selection selection = Selection::kTournament;
  int tournament_size = 3;       ///< kTournament: contestants per pick, 2..population
  Crossover crossover = Crossover::kUniform;
  double crossover_rate = 0.9;   ///< chance that a pair of parents recombines, [0, 1] (kNsga2: [0, 1))
  double mutation_rate = -1;     ///< chance per bit of a flip, [0, 1]; < 0: 1 / bit count
                                 ///< (kNsga2: per free gene; < 0: 1 / free genes)
  int elitism = 1;               ///< best genomes copied unchanged, 0..population - 1
  double eta_c = 10;   ///< kNsga2: SBX crossover distribution index, [1, 100]
  double eta_m = 50;   ///< kNsga2: polynomial mutation distribution index, [1, 100]
  double sigma0 = 0.5;  ///< kCmaes: initial step, a fraction of each gene's range, (0, 1]
  std::uint64_t seed = 1;
};

/// Checks the settings; errors name `where` + "/<key>" (JSON pointer of the ga object), and
/// `where` + "/algorithm" for a pagmo algorithm in a build without pagmo2.
[[nodiscard]] Expected<void> check(const GaSettings& settings, std::string_view where);

/// Generation 0: `settings.population` uniform random genomes of `bit_count` bits.
[[nodiscard]] std::vector<Bits> initial_population(const GaSettings& settings, int bit_count);

/// The next generation from `population` (generation `generation`) and its scalar fitness (one
/// per genome, higher is better; ties broken by index). The elite come first, best first, then
/// the offspring, `settings.population` genomes in all (NaN fitness ranks last). Deterministic
/// in all arguments.
[[nodiscard]] std::vector<Bits> next_generation(const GaSettings& settings,
                                                std::int64_t generation,
                                                std::span<const Bits> population,
                                                std::span<const double> fitness);

/// '0'/'1' text of a genome (the run history's and the checkpoint's form), and back. from_text
/// errors (kFormat) on other characters or a length other than `bit_count`.
[[nodiscard]] std::string to_text(std::span<const std::uint8_t> bits);
[[nodiscard]] Expected<Bits> from_text(std::string_view text, int bit_count);

}  // namespace boodle::optimize
