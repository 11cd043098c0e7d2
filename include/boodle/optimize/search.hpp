#pragma once
/// A GA run's algorithm between generations (docs/optimise.md, "Algorithms" and "Multi-objective
/// mode"): the paper's binary GA (ga.hpp) or one of pagmo2's NSGA-II and CMA-ES
/// (pagmo_adapter.hpp). Every algorithm hands out a generation of genomes, which the run
/// evaluates with its own Evaluator (threads or MPI ranks, run.hpp), and takes them back scored:
/// so evaluation, ratings, the history and the checkpoints are the same for all.
///
/// pagmo's algorithms search one real per free gene, in the gene's range; a vector becomes a
/// genome by quantising each real to the nearest of its gene's 2^bits codes (Genotype::encode).
/// NSGA-II minimises (-shape, count_error), CMA-ES -fitness (the scalar the binary GA ranks). A
/// person's rating weighs into the shape (NSGA-II) or the scalar (CMA-ES) as in the binary GA.

#include <memory>
#include <nlohmann/json_fwd.hpp>
#include <string_view>
#include <vector>

#include "boodle/core/error.hpp"
#include "boodle/optimize/evaluate.hpp"
#include "boodle/optimize/ga.hpp"
#include "boodle/optimize/run.hpp"

namespace boodle::optimize {

class Search {
 public:
  virtual ~Search() = default;
  /// The generation to evaluate next, with its genomes.
  [[nodiscard]] virtual const GaCheckpoint& next() const = 0;
  /// Takes `report` (next() evaluated), weighs `ratings` into it (apply_ratings' errors), and
  /// moves on to the generation after it.
  [[nodiscard]] virtual Expected<void> tell(GenerationReport& report, const Ratings& ratings) = 0;
  /// Adds what the algorithm keeps of the generation just told to its history entry
  /// (history_json's): nothing for the binary GA; for pagmo's, "algorithm", each genome's "x"
  /// (its decision vector) and "objectives" (what pagmo minimised), and for NSGA-II "front", the
  /// population's first non-dominated front after the generation: [{"bits", "shape",
  /// "count_error", "fitness", "cells"}], by shape, best first ("cells": per target).
  virtual void annotate(nlohmann::json& history) const = 0;
  /// Continues a stored run from its stored checkpoint (null: none yet) and history entries (in
  /// generation order). The binary GA reads the checkpoint; pagmo's replay the history (each
  /// generation told its stored objectives, nothing evaluated), since pagmo's state has no
  /// stable form of our own to store, and check that the replay draws the stored genomes and
  /// the checkpoint. Errors (kFormat / kConflict) at `where`.
  [[nodiscard]] virtual Expected<void> resume(const nlohmann::json& checkpoint,
                                              const std::vector<nlohmann::json>& history,
                                              std::string_view where) = 0;
};

/// The checkpoint stored after a told generation: to_json(search.next()).
[[nodiscard]] nlohmann::json checkpoint_json(const Search& search);

/// `ga.algorithm`'s search over `setup.genotype`, at generation 0 (its genomes: the binary GA's
/// initial_population for every algorithm, so runs of the same seed start alike). Errors: pagmo's
/// (a build without it, an empty genotype, settings it refuses).
[[nodiscard]] Expected<std::unique_ptr<Search>> make_search(const EvalSetup& setup,
                                                            const GaSettings& ga,
                                                            double rating_weight);

}  // namespace boodle::optimize
