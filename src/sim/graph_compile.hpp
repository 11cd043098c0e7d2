#pragma once
/// Internal: the behaviour-graph compiler that compile (spec_compile.cpp) runs for each cell
/// type with a graph (docs/graphs.md).

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "boodle/core/error.hpp"
#include "boodle/sim/behaviour.hpp"
#include "boodle/sim/graph.hpp"
#include "boodle/sim/model.hpp"

namespace boodle::sim::detail {

/// What a graph may name: the scene's fields, cell types and behaviours.
struct GraphEnv {
  const std::vector<FieldSpec>& fields;
  std::uint32_t type_field = kNoField;  ///< the type's field: a morphogen node's default
  std::vector<std::string> type_names;
  const std::vector<Behaviour>& behaviours;
  std::vector<int> type_particles;  ///< per type (change_type keeps the shell)
  std::uint32_t type = 0;           ///< the type whose graph this is
  GraphKind kind = GraphKind::kBehaviour;  ///< the kind of graph expected here
};

/// The name a kTypeOrSkip parameter gives "place no cell".
inline constexpr std::string_view kSkip = "skip";

/// Checks `graph` and compiles it into a program. Errors name a pointer relative to the graph
/// ("/nodes/3", "/nodes/3/params/level", "/edges/2/to") in `where`, and the node id and port in
/// `what` ("node 'grow1', port 'rate': ...").
[[nodiscard]] Expected<GraphProgram> compile_graph(const GraphSpec& graph, const GraphEnv& env);

}  // namespace boodle::sim::detail
