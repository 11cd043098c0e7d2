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

struct GaSettings {
  int population = 16;   ///< genomes per generation, >= 2
  int generations = 10;  ///< generations to evaluate (generation 0 is the random start)
  Selection selection = Selection::kTournament;
  int tournament_size = 3;       ///< kTournament: contestants per pick, 2..population
  Crossover crossover = Crossover::kUniform;
  double crossover_rate = 0.9;   ///< chance that a pair of parents recombines, [0, 1]
  double mutation_rate = -1;     ///< chance per bit of a flip, [0, 1]; < 0: 1 / bit count
  int elitism = 1;               ///< best genomes copied unchanged, 0..population - 1
  std::uint64_t seed = 1;
};

/// Checks the settings; errors name `where` + "/<key>" (JSON pointer of the ga object).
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
