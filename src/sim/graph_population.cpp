/// Population-rule graphs (population_graph.hpp): the compiler's entry for the population kind,
/// and the per-candidate evaluator. The math is the behaviour executor's (graph_math.hpp) over a
/// batch of one, so both kinds of graph compute the same bits.

#include <cassert>
#include <cmath>

#include "boodle/core/rng.hpp"
#include "boodle/sim/population_graph.hpp"
#include "graph_compile.hpp"
#include "graph_math.hpp"
#include "graph_nodes.hpp"

namespace boodle::sim {

Expected<GraphProgram> compile_population_graph(const GraphSpec& graph,
                                                const std::vector<std::string>& type_names) {
  const std::vector<FieldSpec> no_fields;
  const std::vector<Behaviour> no_behaviours;
  detail::GraphEnv env{
      no_fields, kNoField, type_names, no_behaviours, {}, 0, GraphKind::kPopulation};
  return detail::compile_graph(graph, env);
}

PopulationGraphRunner::PopulationGraphRunner(const GraphProgram& program, std::uint64_t seed)
    : program_(&program), seed_(seed), registers_(program.registers, 0.0) {
  assert(program.kind == GraphKind::kPopulation);
}

std::int32_t PopulationGraphRunner::classify(const PopulationCandidate& c) {
  using detail::GraphOp;
  const detail::GraphRegisters regs{registers_.data(), 1, program_->registers};
  double outcome = detail::kSkipTypeValue;
  for (const GraphInstr& in : program_->phases[0]) {
    const auto op = static_cast<GraphOp>(in.op);
    double* o = regs.r(in.out);
    switch (op) {
      case GraphOp::kConst:
        *o = in.k[0];
        break;
      case GraphOp::kCandidateGrey:
        *o = c.mean_grey;
        break;
      case GraphOp::kCandidatePosition:
        for (std::size_t a = 0; a < 3; ++a) o[a] = c.position_um[a];
        break;
      case GraphOp::kCandidateVoxels:
        *o = c.voxel_count;
        break;
      case GraphOp::kRandom:
        // Keyed by the candidate, not by the order of evaluation.
        *o = CounterRng(seed_, c.key, hash_key(in.aux, in.key)).uniform();
        break;
      case GraphOp::kPlace:
        outcome = *regs.r(in.in[0]);
        break;
      default: {
        [[maybe_unused]] const bool known = detail::run_graph_math(regs, in, op);
        assert(known && "the compiler emits only population and math instructions here");
      }
    }
  }
  // Cell type values are the compiler's type indices or kSkipTypeValue.
  if (!(outcome >= 0) || !std::isfinite(outcome)) return kSkipCandidate;
  return static_cast<std::int32_t>(outcome);
}

}  // namespace boodle::sim
