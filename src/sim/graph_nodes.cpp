/// The node library of behaviour graphs, family by family (docs/graphs.md). Ranges of values
/// that an action takes from a parameter are those of the built-in behaviour doing the same
/// (behaviour.cpp), so a graph and a scene's Table 1 keys accept the same values.

#include "graph_nodes.hpp"

#include "boodle/sim/world.hpp"

namespace boodle::sim::detail {

namespace {

using P = PortType;
using D = InputDefault;
using Op = GraphOp;

PortDef out(std::string name, PortType type, GraphOp op, std::uint16_t component = 0) {
  return {std::move(name), type, D::kRequired, -1e30, 1e30, op, component};
}
PortDef in(std::string name, PortType type, InputDefault fallback = D::kRequired, double lo = -1e30,
           double hi = 1e30) {
  return {std::move(name), type, fallback, lo, hi, Op::kCopy, 0};
}
/// An action's trigger (an event) and condition, both true when unconnected.
std::vector<PortDef> when(std::vector<PortDef> more = {}) {
  std::vector<PortDef> v{in("trigger", P::kEvent, D::kTrue), in("when", P::kBool, D::kTrue)};
  for (PortDef& p : more) v.push_back(std::move(p));
  return v;
}
ParamDef choice(std::string name, std::vector<std::string> choices) {
  return {std::move(name),   ParamType::kChoice, 0, static_cast<double>(choices.size() - 1), 0,
          std::move(choices)};
}
ParamDef field() { return {"field", ParamType::kField, 0, 0, 0, {}}; }

NodeDef node(std::string type, std::string family, std::vector<PortDef> inputs,
             std::vector<PortDef> outputs, std::vector<ParamDef> params = {}) {
  NodeDef d;
  d.type = std::move(type);
  d.family = std::move(family);
  d.inputs = std::move(inputs);
  d.outputs = std::move(outputs);
  d.params = std::move(params);
  return d;
}

void events_and_inputs(std::vector<NodeDef>& v) {
  v.push_back(node("on_tick", "events", {}, {out("out", P::kEvent, Op::kConst)}, {}));
  NodeDef division = node("on_division", "events", {}, {out("out", P::kEvent, Op::kDivisionRole)},
                          {choice("role", {"mother", "daughter"})});
  division.act_only = true;
  v.push_back(division);
  auto event = [&](const char* type, std::uint32_t bit) {
    NodeDef d = node(type, "events", {}, {out("out", P::kEvent, Op::kCellEvent)}, {});
    d.aux = bit;
    v.push_back(d);
  };
  event("on_bond_formed", kBondFormedEvent);
  event("on_bond_broken", kBondBrokenEvent);
  event("on_contact_begin", kContactBeganEvent);
  v.push_back(node(
      "cell", "inputs", {},
      {out("stress", P::kNumber, Op::kStress),
       out("tensile_stress", P::kNumber, Op::kTensileStress),
       out("volume", P::kNumber, Op::kVolume), out("rest_volume", P::kNumber, Op::kRestVolume),
       out("age", P::kNumber, Op::kAge), out("type", P::kCellType, Op::kType),
       out("bond_count", P::kNumber, Op::kBondCount), out("position", P::kVec3, Op::kPosition),
       out("neighbour_count", P::kNumber, Op::kNeighbourCount)}));
  v.push_back(node("grey", "inputs", {}, {out("value", P::kNumber, Op::kGrey)}));
  v.push_back(node(
      "morphogen", "inputs", {},
      {out("concentration", P::kNumber, Op::kMorphogen), out("gradient", P::kVec3, Op::kGradient)},
      {field()}));
  v.push_back(node("time", "inputs", {},
                   {out("time_s", P::kNumber, Op::kTime), out("dt_s", P::kNumber, Op::kDt)}));
  v.push_back(node("constant", "inputs", {}, {out("out", P::kNumber, Op::kConst)},
                   {{"value", ParamType::kNumber, -1e30, 1e30, 0, {}}}));
  v.push_back(node("switch", "inputs", {}, {out("out", P::kBool, Op::kConst)},
                   {{"value", ParamType::kBool, 0, 1, 0, {}}}));
}

void math(std::vector<NodeDef>& v) {
  auto binary = [&](const char* type, GraphOp op) {
    v.push_back(node(type, "math", {in("a", P::kNumber, D::kParam), in("b", P::kNumber, D::kParam)},
                     {out("out", P::kNumber, op)}, {}));
  };
  binary("add", Op::kAdd);
  binary("sub", Op::kSub);
  binary("mul", Op::kMul);
  binary("div", Op::kDiv);
  binary("min", Op::kMin);
  binary("max", Op::kMax);
  v.push_back(node(
      "compare", "math", {in("a", P::kNumber, D::kParam), in("b", P::kNumber, D::kParam)},
      {out("out", P::kBool, Op::kCompare)}, {choice("op", {"<", "<=", ">", ">=", "==", "!="})}));
  NodeDef threshold =
      node("threshold", "math", {in("x", P::kNumber), in("level", P::kNumber, D::kParam)},
           {out("out", P::kBool, Op::kCompare)}, {});
  threshold.aux = kGreaterEqual;
  v.push_back(threshold);
  v.push_back(node("and", "math", {in("a", P::kBool), in("b", P::kBool)},
                   {out("out", P::kBool, Op::kAnd)}, {}));
  v.push_back(node("or", "math", {in("a", P::kBool), in("b", P::kBool)},
                   {out("out", P::kBool, Op::kOr)}, {}));
  v.push_back(node("not", "math", {in("a", P::kBool)}, {out("out", P::kBool, Op::kNot)}, {}));
  v.push_back(
      node("select", "math",
           {in("cond", P::kBool), in("a", P::kNumber, D::kParam), in("b", P::kNumber, D::kParam)},
           {out("out", P::kNumber, Op::kSelect)}, {}));
  v.push_back(
      node("clamp", "math",
           {in("x", P::kNumber), in("lo", P::kNumber, D::kParam), in("hi", P::kNumber, D::kParam)},
           {out("out", P::kNumber, Op::kClamp)}, {}));
  v.push_back(node(
      "smoothstep", "math",
      {in("x", P::kNumber), in("edge0", P::kNumber, D::kParam), in("edge1", P::kNumber, D::kParam)},
      {out("out", P::kNumber, Op::kSmoothstep)}, {}));
  v.push_back(node("random", "math", {}, {out("out", P::kNumber, Op::kRandom)},
                   {{"stream_of", ParamType::kBehaviour, 0, 0, 0, {}}}));
  v.push_back(node("vec3_split", "math", {in("v", P::kVec3)},
                   {out("x", P::kNumber, Op::kCopy, 0), out("y", P::kNumber, Op::kCopy, 1),
                    out("z", P::kNumber, Op::kCopy, 2)},
                   {}));
  v.push_back(
      node("length", "math", {in("v", P::kVec3)}, {out("out", P::kNumber, Op::kLength)}, {}));
  v.push_back(node("is_type", "math", {in("type", P::kCellType)},
                   {out("out", P::kBool, Op::kIsType)},
                   {{"type", ParamType::kTypeName, 0, 0, 0, {}}}));
}

void state_and_actions(std::vector<NodeDef>& v) {
  NodeDef state =
      node("state", "state", {in("value", P::kNumber), in("trigger", P::kEvent, D::kTrue)},
           {out("out", P::kNumber, Op::kStateLoad)},
           {{"initial", ParamType::kNumber, -1e30, 1e30, 0, {}},
            choice("on_division", {"copy", "reset"})});
  state.op = Op::kStateStore;
  state.phase = static_cast<int>(Phase::kAct);
  v.push_back(state);
  auto action = [&](const char* type, GraphOp op, Phase phase, std::vector<PortDef> inputs,
                    std::vector<ParamDef> params) {
    NodeDef d = node(type, "actions", when(std::move(inputs)), {}, std::move(params));
    d.op = op;
    d.phase = static_cast<int>(phase);
    v.push_back(std::move(d));
  };
  action("grow", Op::kGrow, Phase::kGrow, {in("rate", P::kNumber, D::kParam, -10, 10)}, {});
  action("die", Op::kDie, Phase::kDecide, {}, {});
  action("divide", Op::kDivide, Phase::kDecide, {},
         {choice("cause", {"other", "stress", "signal"}),
          choice("axis", {"stress", "random", "gradient"}), field()});
  action("divide_partner", Op::kDividePartner, Phase::kPropagate, {}, {});
  action("emit", Op::kEmit, Phase::kAct, {in("rate", P::kNumber, D::kParam, 0, 127)}, {field()});
  action("chemotaxis", Op::kChemotaxis, Phase::kAct,
         {in("accel_um_per_s2", P::kNumber, D::kParam, 0, 1e6)},
         {field(), {"attraction", ParamType::kBool, 0, 1, 1, {}}});
  action("migrate", Op::kMigrate, Phase::kAct,
         {in("direction", P::kVec3), in("speed_um_per_s", P::kNumber, D::kParam, 0, 1000)}, {});
  action("change_type", Op::kChangeType, Phase::kAct, {},
         {{"type", ParamType::kTypeName, 0, 0, 0, {}}});
}

/// Population-rule graphs: the candidate cell's inputs, cell type values, and the outcome.
void population(std::vector<NodeDef>& v) {
  auto pop = [&](NodeDef d) {
    d.kinds = kInPopulation;
    v.push_back(std::move(d));
  };
  pop(node("candidate", "population", {},
           {out("mean_grey", P::kNumber, Op::kCandidateGrey),
            out("position", P::kVec3, Op::kCandidatePosition),
            out("voxel_count", P::kNumber, Op::kCandidateVoxels)}));
  pop(node("cell_type", "population", {}, {out("out", P::kCellType, Op::kConst)},
           {{"type", ParamType::kTypeOrSkip, 0, 0, 0, {}}}));
  pop(node("select_type", "population",
           {in("cond", P::kBool), in("a", P::kCellType), in("b", P::kCellType)},
           {out("out", P::kCellType, Op::kSelect)}));
  NodeDef place = node("place", "population", {in("type", P::kCellType)}, {});
  place.op = Op::kPlace;
  place.phase = 0;  // a population program is one instruction list
  pop(std::move(place));
}

std::vector<NodeDef> make_library() {
  std::vector<NodeDef> v;
  events_and_inputs(v);
  math(v);
  state_and_actions(v);
  // Constants and math serve both kinds of graph.
  for (NodeDef& d : v)
    if (d.family == "math" || d.type == "constant" || d.type == "switch") d.kinds = kInBoth;
  population(v);
  return v;
}

}  // namespace

const std::vector<NodeDef>& node_library() {
  static const std::vector<NodeDef> library = make_library();
  return library;
}

const NodeDef* find_node_def(std::string_view type) {
  for (const NodeDef& d : node_library()) {
    if (d.type == type) return &d;
  }
  return nullptr;
}

}  // namespace boodle::sim::detail
