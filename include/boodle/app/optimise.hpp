#pragma once
/// Workflow operations of the optimiser (`boodle optimise`, `boodle runs`, the server): prepare
/// an experiment on a project (its initial state, target hulls and genotype), run or resume a
/// GA run with a checkpoint in the project store every generation, and list and show runs.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "boodle/core/progress.hpp"
#include "boodle/optimize/evaluate.hpp"
#include "boodle/optimize/experiment.hpp"
#include "boodle/optimize/run.hpp"
#include "boodle/store/project.hpp"

namespace boodle::app {

/// Command-line overrides of an experiment's settings.
struct ExperimentOverrides {
  std::optional<optimize::Algorithm> algorithm;  ///< "binary", "nsga2" or "cmaes"
  std::optional<int> generations, population;
  std::optional<std::uint64_t> seed;
  std::optional<std::int64_t> particles;  ///< every type's particles (1: centre-based screening)
};

/// An experiment ready to evaluate on a project.
struct PreparedExperiment {
  optimize::Experiment experiment;  ///< with the overrides applied
  optimize::EvalSetup setup;
  std::string experiment_hash;  ///< of the experiment file's and the scene file's bytes
  std::string initial_name;     ///< "series #index"
  std::string run;              ///< the run's name (prepare_run)
};

/// Reads the experiment, applies the overrides, and prepares it on `project`: the initial
/// state's cells join the scene, each target's hull is built from its segmented voxels (or its
/// selection) and sampled, and the genotype is laid out. Errors name the experiment file and
/// field: an unknown series or index, a target without segmented voxels, a missing selection,
/// the genome's checks.
[[nodiscard]] Expected<PreparedExperiment> prepare_experiment(
    const std::filesystem::path& experiment_file, const std::filesystem::path& project,
    const ExperimentOverrides& overrides = {}, Progress* progress = nullptr);

struct OptimiseRequest {
  std::filesystem::path experiment;  ///< the experiment file (ignored on resume: the run's)
  std::filesystem::path project;
  std::string run;  ///< the run's name ("" : the experiment's name and the time)
  ExperimentOverrides overrides;
  bool resume = false;  ///< continue run `run` from its checkpoint
  bool replace = false;  ///< a new run replaces a stored run of the same name
  int threads = 0;      ///< evaluator threads (0: all cores)
  /// The evaluator to use instead of threads (the MPI master's); not owned.
  optimize::Evaluator* evaluator = nullptr;
  /// Called after each stored generation (live progress, the server's plots).
  std::function<void(const optimize::GenerationReport&, const PreparedExperiment&)> on_generation;
  /// Called on the run's thread when a generation has been evaluated, before it is bred: a
  /// person's ratings of its genomes (index -> [0, 1]) that optimize::breed weighs in (the
  /// human in the loop; app::RatingBook collects them from another thread). May be empty.
  std::function<optimize::Ratings(const optimize::GenerationReport&)> ratings;
};

struct OptimiseResult {
  std::string run;
  std::int64_t generations = 0;  ///< stored generations in all
  std::int64_t evaluated = 0;    ///< generations evaluated by this call
  /// The best genome over every stored generation (app::best_genome's choice).
  double best_fitness = 0;
  std::string best_bits;
  std::vector<double> best_values;  ///< decoded, in genotype order
  double wall_s = 0;
};

/// What a request will run, without touching the store: a new run's experiment (its name: --run,
/// else the experiment's name, else the file's stem), or a stored run's experiment as it
/// began (its settings from the store; an experiment or scene file changed since is kConflict).
/// The MPI workers call it to build the same EvalSetup as the master.
[[nodiscard]] Expected<PreparedExperiment> prepare_run(const OptimiseRequest& request,
                                                       Progress* progress = nullptr);

/// Runs (or resumes) a GA run: every generation is evaluated, stored with its history and the
/// next checkpoint in one transaction, then reported. `progress` shows the genomes of a
/// generation and may stop the run between generations (kCancelled; the run resumes later).
/// Resume errors: no such run, or an experiment or scene file changed since the run began
/// (nothing in the store changes).
[[nodiscard]] Expected<OptimiseResult> optimise(const OptimiseRequest& request,
                                                Progress* progress = nullptr);

/// The runs of a project.
[[nodiscard]] Expected<std::vector<store::RunRecord>> list_runs(
    const std::filesystem::path& project);

/// A run as `boodle runs show --json` prints it: the run's record, the experiment, the gene
/// table (path, min, max, bits, frozen) and "generations", one history entry per generation.
[[nodiscard]] Expected<nlohmann::json> show_run(const std::filesystem::path& project,
                                                std::string_view run);

}  // namespace boodle::app
