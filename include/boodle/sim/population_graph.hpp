#pragma once
/// Population-rule graphs (docs/graphs.md, "Population-rule graphs"): the second kind of graph
/// (`"kind": "population"`). It maps a candidate cell of the paper's population algorithm (the
/// mean grey value of the gathered voxels, their centroid and their count) to a cell type or to
/// "skip", replacing the grey-value ranges of population rules (which compile to such a graph,
/// population/rules.hpp). It compiles into the same kind of flat program as behaviour graphs,
/// evaluated per candidate without allocation.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "boodle/core/error.hpp"
#include "boodle/sim/graph.hpp"

namespace boodle::sim {

/// Checks and compiles a population graph whose `cell_type` and `is_type` nodes name
/// `type_names` (index = position). Errors as a behaviour graph's: `where` relative to the graph
/// ("/nodes/3/params/type"), `what` naming the node and the port. A behaviour graph, a node of
/// the behaviour library, no `place` node or two are errors.
[[nodiscard]] Expected<GraphProgram> compile_population_graph(
    const GraphSpec& graph, const std::vector<std::string>& type_names);

/// A candidate cell: what the population algorithm knows when it picks a type.
struct PopulationCandidate {
  double mean_grey = 0;                 ///< of the gathered voxels
  std::array<double, 3> position_um{};  ///< their centroid (LPS µm)
  double voxel_count = 0;               ///< gathered voxels
  std::uint64_t key = 0;                ///< keys the random draws (the seed voxel)
};

/// What a population graph picked for a candidate: "skip".
inline constexpr std::int32_t kSkipCandidate = -1;

/// Evaluates a compiled population program, one candidate at a time. The registers are
/// allocated once, here; classify allocates nothing. A `random` node draws from
/// CounterRng(seed, candidate key, node), so the outcome depends on the seed and the candidate
/// only (never on threads or the order of evaluation).
class PopulationGraphRunner {
 public:
  /// `program` must outlive the runner; it must be a population program (asserted).
  PopulationGraphRunner(const GraphProgram& program, std::uint64_t seed);
  /// The index of the cell type the graph picks (into the compile's type_names), or
  /// kSkipCandidate.
  [[nodiscard]] std::int32_t classify(const PopulationCandidate& candidate);

 private:
  const GraphProgram* program_;
  std::uint64_t seed_;
  std::vector<double> registers_;
};

}  // namespace boodle::sim
