#pragma once
/// Population rules as data: cell types and the grey-value thresholds that choose among them.
/// JSON now (a node graph in a later issue):
///   {
///     "cell_types": [{"name": "mesenchyme", "radius_um": 20, "particles": 64,
///                     "parameters": {...}}, ...],
///     "ranges": [{"min_grey": 0, "max_grey": 120, "type": "mesenchyme"},
///                {"min_grey": 120, "type": "epithelium"}],     // half-open [min, max)
///     "default": "skip",                // or a type name: for a mean grey in no range
///     "gather_radius_um": 20            // optional, see PopulationRules
///   }
/// min_grey/max_grey may be omitted for −∞/+∞ (a finite bound lies within ±1e30). "default"
/// absent means skip, except for one cell type without ranges, which then takes every voxel.
/// Overlapping ranges, unknown types, duplicate names, non-positive radii and unknown keys are
/// errors (kFormat, with a JSON pointer).
///
/// The ranges and default are a shorthand for a population-rule graph (sim/population_graph.hpp,
/// docs/graphs.md): `rules_graph` writes them as one, and populate runs the compiled graph. A
/// rules value may carry its own graph instead (`graph`, from `boodle populate --rules-graph`).

#include <cstdint>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "boodle/core/error.hpp"
#include "boodle/sim/graph.hpp"

namespace boodle::population {

/// The name reserved for "place no cell".
inline constexpr std::string_view kSkip = "skip";

/// A kind of virtual cell, as a project stores it: the one description of a stored cell type,
/// shared by population, the store and the simulation's stored-state path (which reads
/// `parameters` as the keys of a scene's cell_types entry, sim::read_cell_type_spec).
struct CellType {
  std::string name;
  double radius_um = 0.0;        ///< the cell's radius: the paper's "cell radius parameter"
  std::uint32_t particles = 64;  ///< shell particles per cell in the simulation (scene "particles")
  nlohmann::json parameters = nlohmann::json::object();  ///< behaviour parameters (opaque here)
};

/// Mean grey values in [min_grey, max_grey) get `type`.
struct GreyRange {
  double min_grey = -std::numeric_limits<double>::infinity();
  double max_grey = std::numeric_limits<double>::infinity();
  std::string type;
};

struct PopulationRules {
  std::vector<CellType> cell_types;
  std::vector<GreyRange> ranges;            ///< ascending, non-overlapping (validated)
  std::optional<std::string> default_type;  ///< nullopt: skip voxels whose mean is in no range
  /// The radius of the neighbourhood whose mean grey value picks the type (step 2 of the
  /// algorithm). nullopt: the smallest cell-type radius. When the chosen type's radius differs,
  /// the cell then takes the unassigned voxels within its own radius.
  std::optional<double> gather_radius_um;
  /// A population-rule graph (`"kind": "population"`) that picks the types instead of `ranges`
  /// and `default_type` (which it replaces). Not part of the rules' JSON: it has its own file.
  std::optional<sim::GraphSpec> graph;

  [[nodiscard]] const CellType* find(std::string_view name) const;
  /// The type the ranges and default give a mean grey value; nullptr means skip. (populate runs
  /// the compiled graph, compile_rules; tests hold the two equal.)
  [[nodiscard]] const CellType* classify(double mean_grey) const;
  [[nodiscard]] double gather_radius() const;
};

/// One cell type, every voxel → it (what `boodle populate` uses without --rules).
[[nodiscard]] PopulationRules single_type_rules(double radius_um, std::string name = "cell",
                                                std::uint32_t particles = 64);

/// The rules' ranges and default as a population graph: a `select_type` chain, first range
/// outermost, over `compare` nodes of the candidate's mean grey (>= min_grey, < max_grey).
[[nodiscard]] sim::GraphSpec rules_graph(const PopulationRules& rules);
/// The program populate runs: `rules.graph`, or else rules_graph(rules), compiled for the rules'
/// cell types (type index = position in cell_types). Errors: the graph's, at its file's name
/// (or "population rules graph") + "#/nodes/…".
[[nodiscard]] Expected<sim::GraphProgram> compile_rules(const PopulationRules& rules);

/// Checks the invariants listed above; `where` names the source in errors.
[[nodiscard]] Expected<void> validate(const PopulationRules& rules, std::string_view where);

[[nodiscard]] nlohmann::json to_json(const PopulationRules& rules);
/// {"name", "radius_um", "particles", "parameters"}: a rules file's cell_types entry, and how a
/// project stores a type.
[[nodiscard]] nlohmann::json to_json(const CellType& type);
[[nodiscard]] Expected<PopulationRules> rules_from_json(const nlohmann::json& j,
                                                        std::string_view where);
/// Reads a rules file (JSON; syntax errors give the line).
[[nodiscard]] Expected<PopulationRules> read_rules(const std::filesystem::path& path);

}  // namespace boodle::population
