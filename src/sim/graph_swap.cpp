/// Hot swap of behaviour graphs (graph_swap.hpp): a type's compiled graph replaced between two
/// steps, its cells' state registers carried over by node id.

#include "boodle/sim/graph_swap.hpp"

#include <algorithm>
#include <string>

#include "graph_compile.hpp"

namespace boodle::sim {

namespace {

/// For each state of `to`, the index of the state of `from` with the same node id (-1: none).
std::vector<int> match_states(const GraphProgram& from, const GraphProgram& to) {
  std::vector<int> match(to.states.size(), -1);
  for (std::size_t k = 0; k < to.states.size(); ++k) {
    for (std::size_t j = 0; j < from.states.size(); ++j)
      if (from.states[j].node == to.states[k].node) match[k] = static_cast<int>(j);
  }
  return match;
}

}  // namespace

Expected<GraphProgram> compile_graph_for(const Model& model, std::uint32_t type,
                                         const GraphSpec& graph) {
  if (type >= model.types.size())
    return make_error(ErrorCode::kInvalidArgument, "type", "no cell type " + std::to_string(type),
                      "a type index below " + std::to_string(model.types.size()));
  std::vector<std::string> names;
  std::vector<int> particles;
  for (const CellType& t : model.types) {
    names.push_back(t.name);
    particles.push_back(t.particles);
  }
  const CellType& t = model.types[type];
  const detail::GraphEnv env{model.fields, t.field < model.fields.size() ? t.field : kNoField,
                             names,        model.behaviours,
                             particles,    type};
  auto program = detail::compile_graph(graph, env);
  if (!program) return program.error();
  // make_world reserves the registers for max_cells cells (8 bytes each).
  if (std::uint64_t{program->registers} * model.max_cells > (std::uint64_t{1} << 27))
    return make_error(ErrorCode::kInvalidArgument, "",
                      std::to_string(program->registers) + " registers per cell for " +
                          std::to_string(model.max_cells) + " cells",
                      "registers * max_cells <= 134217728 (1 GiB of registers)");
  return program;
}

Expected<void> swap_graph(Model& model, World& world, std::uint32_t type, GraphProgram program) {
  if (type >= model.types.size())
    return make_error(ErrorCode::kInvalidArgument, "type", "no cell type " + std::to_string(type),
                      "a type index below " + std::to_string(model.types.size()));
  if (std::uint64_t{program.registers} * model.max_cells > (std::uint64_t{1} << 27))
    return make_error(ErrorCode::kInvalidArgument, "", "too many registers per cell",
                      "registers * max_cells <= 134217728");
  CellType& t = model.types[type];
  const GraphProgram old = std::move(t.graph);
  const std::vector<int> match = match_states(old, program);
  const std::uint32_t base = t.attribute_count - static_cast<std::uint32_t>(old.states.size());
  program.state_offset = base;
  t.attribute_count = base + static_cast<std::uint32_t>(program.states.size());
  std::uint32_t stride = 0;
  for (const CellType& x : model.types) stride = std::max(stride, x.attribute_count);
  // The rows again, at the new stride: other types' and the behaviours' values as they were.
  Cells& c = world.cells;
  const std::size_t old_stride = model.attribute_stride;
  std::vector<float> rows(c.size() * stride, 0.0f);
  for (std::size_t i = 0; i < c.size(); ++i) {
    const float* from = c.attributes.data() + i * old_stride;
    float* to = rows.data() + i * stride;
    if (c.type[i] != type) {
      std::copy_n(from, model.types[c.type[i]].attribute_count, to);
      continue;
    }
    std::copy_n(from, base, to);
    for (std::size_t k = 0; k < program.states.size(); ++k)
      to[base + k] = match[k] < 0 ? program.states[k].initial
                                  : from[old.state_offset + static_cast<std::size_t>(match[k])];
  }
  model.attribute_stride = stride;
  rows.reserve(std::size_t{model.max_cells} * stride);  // no allocation while stepping
  c.attributes = std::move(rows);
  StepScratch& s = world.scratch;
  s.tmp_f.reserve(std::size_t{model.max_cells} * stride);
  s.graph_registers.reserve(std::size_t{model.max_cells} * program.registers);
  t.graph = std::move(program);
  return ok();
}

}  // namespace boodle::sim
