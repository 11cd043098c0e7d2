#pragma once
/// Behaviour graphs against a compiled model: compile a graph for one of its cell types, and
/// swap a type's graph between two steps of a running world (the paper's constraints changing
/// at run time, docs/graphs.md "Hot swap").

#include <cstdint>

#include "boodle/core/error.hpp"
#include "boodle/sim/graph.hpp"
#include "boodle/sim/model.hpp"
#include "boodle/sim/world.hpp"

namespace boodle::sim {

/// Checks and compiles `graph` for cell type `type` of `model`, naming the model's fields, cell
/// types and behaviours (as compile does for a scene's graph). Errors as compile's, with `where`
/// relative to the graph ("/nodes/3/params/rate").
[[nodiscard]] Expected<GraphProgram> compile_graph_for(const Model& model, std::uint32_t type,
                                                       const GraphSpec& graph);

/// Replaces type `type`'s graph with `program` (from compile_graph_for) between two steps. Every
/// cell of the type keeps the value of each state register whose node id the new graph has too;
/// a new state starts at its initial value. The attribute rows are laid out again when the
/// type's row grows or shrinks (behaviours' attributes keep their values); the type's behaviours
/// stay as compiled. Allocates (grows reserves) when the new program needs more room.
/// Errors: a type out of range, registers x max_cells above 2^27.
[[nodiscard]] Expected<void> swap_graph(Model& model, World& world, std::uint32_t type,
                                        GraphProgram program);

}  // namespace boodle::sim
