/// The behaviour-graph executor: a type's compiled program (graph.hpp), one phase at a time,
/// batched over every cell of the type: the outer loop runs over instructions, the inner loop
/// over cells, so there is no virtual call per node per cell, and the registers live in the
/// world's reserved scratch (no allocation per step). Cells run in dense order within a type and
/// types in type order; random draws are keyed by (seed, step, cell slot, node), so results do
/// not depend on threads. The actions call the same functions as the built-in behaviours
/// (internal.hpp), so a graph that asks for what a built-in does gets the same bits.

#include <algorithm>
#include <cmath>

#include "boodle/core/rng.hpp"
#include "boodle/sim/fields.hpp"
#include "graph_math.hpp"
#include "graph_ops.hpp"
#include "internal.hpp"

namespace boodle::sim::detail {

namespace {

/// One program run over the cells of one type.
struct Batch {
  const Model& model;
  World& world;
  const GraphProgram& program;
  const std::uint32_t* cells;  ///< dense indices, ascending
  std::size_t n;
  double* regs;

  [[nodiscard]] double* r(std::uint16_t reg) const { return regs + std::size_t{reg} * n; }
  [[nodiscard]] GraphRegisters view() const { return {regs, n, program.registers}; }
  [[nodiscard]] Vec3f centre(std::uint32_t i) const {
    const Cells& c = world.cells;
    return {c.cx[i], c.cy[i], c.cz[i]};
  }
  [[nodiscard]] bool has_field(std::uint32_t f) const { return f < model.fields.size(); }
  [[nodiscard]] float& state(std::uint32_t cell, std::uint32_t k) const {
    return world.cells.attributes[cell * model.attribute_stride + program.state_offset + k];
  }
};

/// out[j] = f(cell j) for every cell of the batch.
template <class F>
void each(const Batch& b, double* out, F&& f) {
  for (std::size_t j = 0; j < b.n; ++j) out[j] = f(b.cells[j]);
}

/// The per-cell inputs; false when `op` is not one.
bool run_input(const Batch& b, const GraphInstr& in, GraphOp op) {
  const Cells& c = b.world.cells;
  double* o = b.r(in.out);
  switch (op) {
    case GraphOp::kConst:
      std::fill(o, o + b.n, in.k[0]);
      return true;
    case GraphOp::kDivisionRole:
      each(b, o, [&](std::uint32_t i) { return b.world.scratch.division_role[i] == in.aux; });
      return true;
    case GraphOp::kStress:
    case GraphOp::kTensileStress:
    case GraphOp::kVolume:
    case GraphOp::kRestVolume: {
      const std::vector<float>& v = op == GraphOp::kStress          ? c.stress
                                    : op == GraphOp::kTensileStress ? c.tensile_stress
                                    : op == GraphOp::kVolume        ? c.volume_um3
                                                                    : c.rest_volume_um3;
      each(b, o, [&](std::uint32_t i) { return v[i]; });
      return true;
    }
    case GraphOp::kAge:
      each(b, o, [&](std::uint32_t i) { return b.world.time_s - double{c.last_division_s[i]}; });
      return true;
    case GraphOp::kType:
      each(b, o, [&](std::uint32_t i) { return c.type[i]; });
      return true;
    case GraphOp::kBondCount:
      each(b, o, [&](std::uint32_t i) { return c.bond_count[i]; });
      return true;
    case GraphOp::kNeighbourCount:
      each(b, o, [&](std::uint32_t i) { return b.world.scratch.neighbour_count[i]; });
      return true;
    case GraphOp::kCellEvent:
      each(b, o, [&](std::uint32_t i) { return (b.world.scratch.cell_events[i] & in.aux) != 0; });
      return true;
    case GraphOp::kTime:
      std::fill(o, o + b.n, b.world.time_s);
      return true;
    case GraphOp::kDt:
      std::fill(o, o + b.n, b.model.dt_s);
      return true;
    case GraphOp::kStateLoad:
      each(b, o, [&](std::uint32_t i) { return b.state(i, in.aux); });
      return true;
    default:
      return false;
  }
}

/// Inputs over the cell's surroundings, vectors and random draws; false when `op` is not one.
bool run_sampled(const Batch& b, const GraphInstr& in, GraphOp op) {
  const Cells& c = b.world.cells;
  double* o = b.r(in.out);
  auto vec3 = [&](auto f) {
    for (std::size_t j = 0; j < b.n; ++j) {
      const Vec3f v = f(b.cells[j]);
      for (std::size_t a = 0; a < 3; ++a) o[a * b.n + j] = v[a];
    }
  };
  const std::uint32_t f = in.aux;
  switch (op) {
    case GraphOp::kPosition:
      vec3([&](std::uint32_t i) { return b.centre(i); });
      return true;
    case GraphOp::kMorphogen:
      if (!b.has_field(f)) return std::fill(o, o + b.n, 0.0), true;
      each(b, o, [&](std::uint32_t i) {
        return sample(b.model.fields[f], b.world.fields[f], b.centre(i));
      });
      return true;
    case GraphOp::kGradient:
      if (!b.has_field(f)) return std::fill(o, o + 3 * b.n, 0.0), true;
      vec3([&](std::uint32_t i) {
        return gradient(b.model.fields[f], b.world.fields[f], b.centre(i));
      });
      return true;
    case GraphOp::kGrey:
      if (!b.model.grey) return std::fill(o, o + b.n, 0.0), true;
      each(b, o, [&](std::uint32_t i) { return b.model.grey->sample(b.centre(i)); });
      return true;
    case GraphOp::kRandom:
      // The stream of a built-in behaviour (BehaviourContext::rng) or the node's own.
      each(b, o, [&](std::uint32_t i) {
        return CounterRng(b.world.seed, b.world.step_index, hash_key(c.slot[i], in.aux, in.key))
            .uniform();
      });
      return true;
    default:
      return false;
  }
}

/// out[j] = f(a[j], b[j], c[j]) over the instruction's inputs.
template <class F>
void map3(const GraphRegisters& b, const GraphInstr& in, F&& f) {
  double* o = b.r(in.out);
  const double* x = b.r(in.in[0]);
  const double* y = in.in[1] < b.registers ? b.r(in.in[1]) : x;
  const double* z = in.in[2] < b.registers ? b.r(in.in[2]) : x;
  for (std::size_t j = 0; j < b.n; ++j) o[j] = f(x[j], y[j], z[j]);
}

double smoothstep(double x, double e0, double e1) {
  if (e1 == e0) return x < e0 ? 0.0 : 1.0;
  const double t = std::clamp((x - e0) / (e1 - e0), 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}

bool compare(std::uint32_t op, double a, double b) {
  switch (op) {
    case kLess:
      return a < b;
    case kLessEqual:
      return a <= b;
    case kGreater:
      return a > b;
    case kGreaterEqual:
      return a >= b;
    case kEqual:
      return a == b;
    default:
      return a != b;
  }
}

}  // namespace

/// Math and logic (bools are 0 and 1); false when `op` is not one.
bool run_graph_math(const GraphRegisters& b, const GraphInstr& in, GraphOp op) {
  using D = double;
  switch (op) {
    case GraphOp::kLength: {
      const double *x = b.r(in.in[0]), *y = x + b.n, *z = y + b.n;
      double* o = b.r(in.out);
      for (std::size_t j = 0; j < b.n; ++j)
        o[j] = std::sqrt(x[j] * x[j] + y[j] * y[j] + z[j] * z[j]);
      return true;
    }
    case GraphOp::kCopy:
      std::copy(b.r(in.in[0]), b.r(in.in[0]) + b.n, b.r(in.out));
      return true;
    case GraphOp::kAdd:
      return map3(b, in, [](D x, D y, D) { return x + y; }), true;
    case GraphOp::kSub:
      return map3(b, in, [](D x, D y, D) { return x - y; }), true;
    case GraphOp::kMul:
      return map3(b, in, [](D x, D y, D) { return x * y; }), true;
    case GraphOp::kDiv:
      return map3(b, in, [](D x, D y, D) { return x / y; }), true;
    case GraphOp::kMin:
      return map3(b, in, [](D x, D y, D) { return std::min(x, y); }), true;
    case GraphOp::kMax:
      return map3(b, in, [](D x, D y, D) { return std::max(x, y); }), true;
    case GraphOp::kCompare:
      return map3(b, in, [&](D x, D y, D) { return D{compare(in.aux, x, y) ? 1.0 : 0.0}; }), true;
    case GraphOp::kAnd:
      return map3(b, in, [](D x, D y, D) { return D{x != 0 && y != 0 ? 1.0 : 0.0}; }), true;
    case GraphOp::kOr:
      return map3(b, in, [](D x, D y, D) { return D{x != 0 || y != 0 ? 1.0 : 0.0}; }), true;
    case GraphOp::kNot:
      return map3(b, in, [](D x, D, D) { return D{x == 0 ? 1.0 : 0.0}; }), true;
    case GraphOp::kSelect:
      return map3(b, in, [](D c, D x, D y) { return c != 0 ? x : y; }), true;
    case GraphOp::kClamp:
      return map3(b, in, [](D x, D lo, D hi) { return std::min(std::max(x, lo), hi); }), true;
    case GraphOp::kSmoothstep:
      return map3(b, in, [](D x, D e0, D e1) { return smoothstep(x, e0, e1); }), true;
    case GraphOp::kIsType:
      return map3(b, in, [&](D t, D, D) { return D{t == D(in.aux) ? 1.0 : 0.0}; }), true;
    default:
      return false;
  }
}

namespace {

/// A value an action takes, within the range of the built-in doing the same (NaN: 0).
float within(double v, double lo, double hi) {
  return static_cast<float>(v != v ? 0.0 : std::min(std::max(v, lo), hi));
}

/// Migration of the j-th cell: along its direction (in[2], normalised; nothing when it is 0 or
/// not finite) at the speed of register aux, within [0, 1000] um/s as the built-in's.
void migrate(const Batch& b, const GraphInstr& in, std::size_t j) {
  const double* d = b.r(in.in[2]);
  const double x = d[j], y = d[b.n + j], z = d[2 * b.n + j];
  const double len = std::sqrt(x * x + y * y + z * z);
  if (!(len > 1e-12) || !std::isfinite(len)) return;
  const float u[3] = {static_cast<float>(x / len), static_cast<float>(y / len),
                      static_cast<float>(z / len)};
  migrate_cell(b.model, b.world, b.cells[j], u, within(b.r(static_cast<std::uint16_t>(in.aux))[j], 0, 1000));
}

/// The actions, for each cell whose trigger and condition hold, through the built-ins' paths.
void run_action(const Batch& b, const GraphInstr& in, GraphOp op) {
  const BehaviourContext ctx{b.model, b.world, b.model.dt_s, {}, {}, 0};
  const double* trigger = in.in[0] == kAlways ? nullptr : b.r(in.in[0]);
  const double* cond = in.in[1] == kAlways ? nullptr : b.r(in.in[1]);
  const bool takes_value = op != GraphOp::kDie && op != GraphOp::kDivide &&
                           op != GraphOp::kDividePartner && op != GraphOp::kChangeType;
  const double* v = in.in[2] == kAlways || !takes_value ? nullptr : b.r(in.in[2]);
  const std::uint32_t f = in.aux;
  for (std::size_t j = 0; j < b.n; ++j) {
    if ((trigger && trigger[j] == 0) || (cond && cond[j] == 0)) continue;
    const std::uint32_t i = b.cells[j];
    switch (op) {
      case GraphOp::kGrow:
        grow_cell(b.model, b.world, i, within(v[j], -10, 10), b.model.dt_s);
        break;
      case GraphOp::kDie:
        request_removal(ctx, i);
        break;
      case GraphOp::kDivide:
        request_division(ctx, i, in.aux);
        break;
      case GraphOp::kDividePartner:
        divide_bond_partner(ctx, i);
        break;
      case GraphOp::kEmit:
        if (b.has_field(f)) emit_cell(b.model, b.world, i, f, within(v[j], 0, 127));
        break;
      case GraphOp::kChemotaxis:
        if (b.has_field(f))
          chemotaxis_cell(b.model, b.world, i, f, in.k[0] != 0, within(v[j], 0, 1e6), b.model.dt_s);
        break;
      case GraphOp::kStateStore:
        b.state(i, in.aux) = static_cast<float>(v[j]);
        break;
      case GraphOp::kMigrate:
        migrate(b, in, j);
        break;
      case GraphOp::kChangeType:
        b.world.scratch.change_type[i] = in.aux;
        break;
      default:
        break;
    }
  }
}

void run_program(const Batch& b, const std::vector<GraphInstr>& code) {
  for (const GraphInstr& in : code) {
    const auto op = static_cast<GraphOp>(in.op);
    if (run_input(b, in, op) || run_sampled(b, in, op) || run_graph_math(b.view(), in, op))
      continue;
    run_action(b, in, op);
  }
}

}  // namespace

void run_graph_phase(const Model& model, World& world, Phase phase) {
  StepScratch& s = world.scratch;
  const Cells& c = world.cells;
  for (std::size_t t = 0; t < model.types.size(); ++t) {
    const GraphProgram& program = model.types[t].graph;
    const std::vector<GraphInstr>& code = program.phases[static_cast<std::size_t>(phase)];
    if (code.empty()) continue;
    s.graph_cells.clear();
    for (std::uint32_t i = 0; i < c.size(); ++i)
      if (c.type[i] == t) s.graph_cells.push_back(i);
    if (s.graph_cells.empty()) continue;
    // Within the capacity make_world reserved (registers x max_cells).
    s.graph_registers.resize(std::size_t{program.registers} * s.graph_cells.size());
    run_program({model, world, program, s.graph_cells.data(), s.graph_cells.size(),
                 s.graph_registers.data()},
                code);
  }
}

}  // namespace boodle::sim::detail
