#pragma once
/// Internal: the math and logic instructions of compiled graphs, shared by the behaviour
/// executor (graph_exec.cpp, a batch of cells) and the population-rule evaluator
/// (graph_population.cpp, one candidate), so both kinds of graph compute the same bits.

#include <cstddef>
#include <cstdint>

#include "boodle/sim/graph.hpp"
#include "graph_ops.hpp"

namespace boodle::sim::detail {

/// Registers of a program over a batch of `n` items: register k of item j is regs[k * n + j].
struct GraphRegisters {
  double* regs = nullptr;  ///< not owned
  std::size_t n = 0;
  std::uint32_t registers = 0;  ///< registers of the program (an index beyond: unconnected)
  [[nodiscard]] double* r(std::uint16_t reg) const { return regs + std::size_t{reg} * n; }
};

/// Runs `in` when it is a math, logic, copy or vector instruction; false when `op` is not one.
bool run_graph_math(const GraphRegisters& regs, const GraphInstr& in, GraphOp op);

}  // namespace boodle::sim::detail
