#pragma once
/// pagmo2's NSGA-II (Deb et al. 2002) and CMA-ES (Hansen & Ostermeier 2001) behind an ask/tell
/// interface of our own (docs/optimise.md, "Multi-objective mode"): the caller asks for the
/// decision vectors of the next generation, evaluates them with its own evaluator (threads or
/// MPI ranks), and tells their objectives. pagmo never evaluates anything and never starts a
/// thread: its islands and thread_bfe are not used, and TBB is never entered.
///
/// How: ask() evolves a copy of the algorithm and its population by one generation with a
/// problem (CMA-ES) or batch evaluator (NSGA-II) that only records the vectors it is handed;
/// tell() evolves the original by the same generation with one that answers them. Both start
/// from the same state (the random engine included), so they draw the same vectors; tell checks
/// that they do. Every pagmo include lives in src/optimize/pagmo_adapter.cpp; this header exists
/// in every build, and make_pagmo_algorithm fails where BOODLE_HAVE_PAGMO is not defined (CMake
/// BOODLE_WITH_PAGMO and pagmo2 found).
///
/// Objectives are minimised, as pagmo minimises: NSGA-II takes two per vector, CMA-ES one.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "boodle/core/error.hpp"

namespace boodle::optimize {

/// Which pagmo algorithm and its settings. The decision vector has one real per entry of
/// `lower` / `upper` (the box bounds, finite, lower < upper).
struct PagmoSettings {
  enum class Kind : std::uint8_t { kNsga2, kCmaes } kind = Kind::kNsga2;
  int population = 8;  ///< kNsga2: a multiple of 4, >= 8; kCmaes: >= 5
  double crossover_rate = 0.9;  ///< kNsga2: SBX chance per pair, [0, 1)
  double mutation_rate = 0.1;   ///< kNsga2: polynomial mutation chance per real, [0, 1]
  double eta_c = 10, eta_m = 50;  ///< kNsga2: distribution indices, [1, 100]
  double sigma0 = 0.5;  ///< kCmaes: initial step, a fraction of each bound's width, (0, 1]
  std::uint32_t seed = 1;  ///< the algorithm's random engine
  std::vector<double> lower, upper;
};

using DecisionVector = std::vector<double>;
using Objectives = std::vector<double>;

/// One pagmo algorithm with its population, between generations.
class PagmoAlgorithm {
 public:
  ~PagmoAlgorithm();
  PagmoAlgorithm(PagmoAlgorithm&&) noexcept;
  PagmoAlgorithm& operator=(PagmoAlgorithm&&) noexcept;

  /// Objectives per vector: 2 (NSGA-II) or 1 (CMA-ES).
  [[nodiscard]] std::size_t objective_count() const;
  /// Generation 0: the population (settings.population vectors) with their objectives.
  [[nodiscard]] Expected<void> start(const std::vector<DecisionVector>& x,
                                     const std::vector<Objectives>& f);
  /// The vectors of the next generation, to be evaluated (settings.population of them). Asking
  /// twice without a tell gives the same vectors.
  [[nodiscard]] Expected<std::vector<DecisionVector>> ask();
  /// Their objectives, in ask's order: the algorithm moves on by one generation. Errors
  /// (kInternal): no ask before, a count other than ask's, or pagmo drawing other vectors than
  /// it did when asked.
  [[nodiscard]] Expected<void> tell(const std::vector<Objectives>& f);
  /// The population now (NSGA-II: the survivors; CMA-ES: the last generation's samples).
  [[nodiscard]] std::vector<DecisionVector> population_x() const;
  [[nodiscard]] std::vector<Objectives> population_f() const;
  /// Indices in the population of its first non-dominated front (pagmo's fast non-dominated
  /// sorting), ascending.
  [[nodiscard]] std::vector<std::size_t> first_front() const;

 private:
  struct State;
  explicit PagmoAlgorithm(std::unique_ptr<State> state);
  friend Expected<PagmoAlgorithm> make_pagmo_algorithm(const PagmoSettings& settings);
  std::unique_ptr<State> state_;
};

/// Whether this build has pagmo2.
[[nodiscard]] bool have_pagmo();

/// The algorithm, before generation 0. Errors: settings pagmo refuses, with its message, or an
/// empty decision vector (kInvalidArgument); a build without pagmo2 (kUnsupported).
[[nodiscard]] Expected<PagmoAlgorithm> make_pagmo_algorithm(const PagmoSettings& settings);

}  // namespace boodle::optimize
