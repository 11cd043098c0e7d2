#pragma once
/// The experiment file (JSON, docs/optimise.md "Experiment files"): the initial state, the
/// targets at preset times, the scene and the genome, the GA settings and the fitness settings.
/// read_experiment checks the file's shape and values (errors name the file and the JSON
/// pointer); the states it names are looked up in a project by the workflow layer
/// (app/optimise.hpp), so one experiment file serves any copy of a project.

#include <cstdint>
#include <filesystem>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>
#include <vector>

#include "boodle/core/error.hpp"
#include "boodle/optimize/ga.hpp"
#include "boodle/optimize/genome.hpp"
#include "boodle/sim/spec.hpp"

namespace boodle::optimize {

/// A stored state by series and index.
struct StateName {
  std::string series;
  std::int64_t index = 0;
};

/// One target: a stored state's segmented tissue (or a named selection of it) at a time.
struct TargetSpec {
  StateName state;
  std::optional<std::string> selection;  ///< nullopt: every segmented voxel of the state
  double time_s = 0;                     ///< simulation time of the comparison, > 0, increasing
  double weight = 1;                     ///< in the weighted mean over targets, >= 0
  std::optional<std::int64_t> cells;     ///< expected cell count (the cell-count objective)
};

/// How the per-target shape values F_i become one number: the weighted mean
/// sum(w_i F_i) / sum(w_i), the minimum (the worst target), or the last target's F.
enum class Aggregation : std::uint8_t { kWeightedMean, kMin, kLast };

enum class Objective : std::uint8_t { kShape, kCellCount };

struct FitnessSettings {
  int samples = 2000;  ///< M points on each hull
  Aggregation aggregation = Aggregation::kWeightedMean;
  std::vector<Objective> objectives{Objective::kShape};
  /// A genome diverges when its cell count reaches this factor times the next target's
  /// expected count (without one: when it reaches the scene's max_cells).
  double divergence_factor = 4;
  int segments = 64;  ///< shortest-distance segments kept per target (reports)
  /// Weight of a person's rating (0..1) in the scalar fitness: (1 - w) F + w rating.
  double rating_weight = 0.5;
};

/// A Table 1 key or a full parameter path frozen to a value.
struct FrozenGene {
  std::string key;  ///< "emission_rate" (every genome type) or "cell_types/<type>/<key>"
  double value = 0;
};

/// An extra gene: a parameter path of sim::optimisable_parameters, its bits and optionally a
/// narrower range.
struct ExtraGene {
  std::string path;
  int bits = 8;
  std::optional<double> min, max;
};

struct GenomeSettings {
  /// Cell types that carry Table 1 genes (empty: every type of the scene).
  std::vector<std::string> table1_types;
  std::vector<FrozenGene> frozen;
  std::vector<ExtraGene> extra;  ///< further genes by path (behaviour parameters)
};

struct Experiment {
  std::string origin;  ///< the file name, for errors
  std::string name, description;
  std::filesystem::path scene;  ///< resolved against the experiment file's folder
  StateName initial;
  bool tissue_collider = false;  ///< keep the cells inside the initial state's tissue surface
  std::vector<TargetSpec> targets;
  GenomeSettings genome;
  GaSettings ga;
  FitnessSettings fitness;
};

/// Reads and checks an experiment file. Errors (kInvalidArgument / kFormat / kIo) name the file
/// and the JSON pointer: unknown keys, wrong types, missing required keys, targets out of time
/// order, settings out of range.
[[nodiscard]] Expected<Experiment> read_experiment(const std::filesystem::path& file);
/// The same from JSON already parsed; `origin` names it in errors, `base_dir` resolves "scene".
[[nodiscard]] Expected<Experiment> parse_experiment(const nlohmann::json& j, std::string origin,
                                                    const std::filesystem::path& base_dir);

/// The GA settings' checks (optimize::check at `where` + "#/ga") and what the algorithm needs of
/// the rest: NSGA-II takes the objectives ["shape", "cell_count"] and at least one target with an
/// expected cell count. parse_experiment calls it; so does the workflow after command-line
/// overrides, with `where` naming them.
[[nodiscard]] Expected<void> check_algorithm(const Experiment& experiment, std::string_view where);

/// The genotype of an experiment over its scene: Table 1 genes per genome type (frozen where the
/// experiment freezes them), then the extra genes (kind and default range from
/// sim::optimisable_parameters of `scene`). Errors name the experiment's "#/genome" fields: an
/// unknown type or path, a frozen key that is no gene, and every make_genotype check (a frozen
/// value out of range, bits that do not fit).
[[nodiscard]] Expected<Genotype> make_experiment_genotype(const Experiment& experiment,
                                                          const sim::SceneSpec& scene);

}  // namespace boodle::optimize
