#pragma once
/// A finished (or running) optimisation run looked back at (`boodle report`, `boodle export
/// --best`, the server): the best genome of its stored history, re-evaluated to recover what the
/// history does not store (the hulls, the shortest-distance segments), a self-contained HTML
/// report with SVG plots, and the best phenotype's ParaView series (docs/optimise.md, "Reports").

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>

#include "boodle/app/optimise.hpp"
#include "boodle/app/simulate.hpp"
#include "boodle/core/progress.hpp"
#include "boodle/optimize/evaluate.hpp"

namespace boodle::app {

/// Where a run's best genome sits in its history.
struct BestGenome {
  std::int64_t generation = 0;
  std::size_t index = 0;  ///< in its generation's "genomes"
  std::string bits;       ///< '0'/'1' text
  double fitness = 0;     ///< the scalar the GA ranked, as stored (ratings included)
};

/// The best genome of `generations` (show_run's "generations" list): the highest stored
/// "fitness" over every genome of every generation; ties go to the earliest generation, then the
/// lowest index. Errors at `where`: an empty list (kNotFound: "no generations yet"), entries
/// without genomes (kFormat).
[[nodiscard]] Expected<BestGenome> best_genome(const nlohmann::json& generations,
                                               std::string_view where);

/// The multi-objective run's pick (the bar for the mock's t3): of the last generation's
/// NSGA-II "front" in `generations`, the member with the best shape F among those whose cell
/// count at the last target is within +-20 % of `expected_last_cells`; ties go to the first
/// listed. Its index in that front, or nullopt: no front, no expected count (<= 0), or no member
/// in the band.
[[nodiscard]] std::optional<std::size_t> chosen_front_member(const nlohmann::json& generations,
                                                             std::int64_t expected_last_cells);

/// A run's best phenotype, re-evaluated.
struct BestPhenotype {
  PreparedExperiment prepared;  ///< the run's experiment as it began (prepare_run, resume)
  nlohmann::json run;           ///< show_run's JSON: the record, settings and "generations"
  BestGenome best;
  optimize::Bits bits;
  optimize::Evaluation evaluation;  ///< evaluate(prepared.setup, bits) now
  /// Whether the re-evaluation gives the stored numbers: the shape, the count error, the
  /// scalar fitness (when the genome was not rated), and each target's cells and F, bit for bit.
  /// Evaluation is deterministic, so false means the engine changed since the run.
  bool reproduced = false;
};

/// Loads run `run` of `project` (the experiment and scene files must be as they were when the
/// run began: prepare_run's resume check), finds its best genome and re-evaluates it. Errors: no
/// such project or run (kNotFound, listing the runs), a run with no generations yet (kNotFound),
/// changed experiment files (kConflict), a stored genome that does not fit the genotype.
[[nodiscard]] Expected<BestPhenotype> best_phenotype(const std::filesystem::path& project,
                                                     std::string_view run,
                                                     Progress* progress = nullptr);

/// A stored genome of a run: its generation and its index in that generation's "genomes".
struct GenomeRef {
  std::int64_t generation = 0;
  std::size_t index = 0;
};

/// As best_phenotype, for any stored genome of the run (the optimise gallery's thumbnail of each
/// phenotype): `best` names that genome, not the run's best. Errors: best_phenotype's, and a
/// generation the history does not hold or an index past its genomes (kNotFound, saying what
/// there is).
[[nodiscard]] Expected<BestPhenotype> genome_phenotype(const std::filesystem::path& project,
                                                       std::string_view run, GenomeRef genome,
                                                       Progress* progress = nullptr);

/// The report of a best phenotype as one self-contained XHTML page (inline CSS and SVG, no
/// external scripts, fonts or images): a header (the run, its experiment and settings, the best
/// F and cells per target), fitness over generations, the best genome's cell count over time
/// against the targets' expected counts, per target the simulated hull against the target hull
/// in two projections with the shortest-distance segments (the paper's Fig. 8), and the decoded
/// Table 1 values per cell type. Deterministic in the run: the page carries the run's dates, not
/// the time it was written. Each plot is an <svg id="..."> that stands alone (presentation
/// attributes only), so it can be cut out as an .svg file.
[[nodiscard]] std::string report_html(const BestPhenotype& best);

struct ReportResult {
  std::filesystem::path html;
  BestGenome best;
  double reevaluated_fitness = 0;
  bool reproduced = false;
};

/// best_phenotype, then report_html written atomically to `out_html`. The output's folder must
/// exist (kIo otherwise, checked before any evaluation).
[[nodiscard]] Expected<ReportResult> write_report(const std::filesystem::path& project,
                                                  std::string_view run,
                                                  const std::filesystem::path& out_html,
                                                  Progress* progress = nullptr);

/// What `boodle export NAME --best` writes.
struct ExportBestRequest {
  std::filesystem::path project;
  std::string run;
  std::filesystem::path out;  ///< created if missing: sim.pvd, its frames and stats.csv
  std::int64_t every = 10;    ///< a frame every this many steps (and the last)
  int threads = 0;            ///< 0: all cores (the result does not depend on it)
};

struct ExportBestResult {
  BestGenome best;
  SimulateResult simulation;
};

/// The best genome's phenotype (phenotype_scene, compile) run from the initial state with the
/// run's world seed to the last target time, the steps the evaluation takes (round(t / dt)),
/// with app::simulate's frames. No re-evaluation. Errors: best_phenotype's (but the
/// evaluation), `every` < 1 (kInvalidArgument), an output folder that cannot be made (kIo).
[[nodiscard]] Expected<ExportBestResult> export_best(const ExportBestRequest& request,
                                                     Progress* progress = nullptr);

}  // namespace boodle::app
