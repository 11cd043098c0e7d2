/// The behaviour-graph compiler: GraphSpec -> GraphProgram (docs/graphs.md, "The compiler").
/// It checks node types and versions, parameters (known, typed, finite, in range, genes inside
/// the range), edges (ports that exist, matching types, one edge per input), unconnected required
/// inputs and cycles (allowed only through a state node), then schedules each phase: the
/// input cone of the phase's actions in topological order, then the actions in node order.
/// Every check is iterative, so deep chains and large graphs cannot exhaust the stack.

#include "graph_compile.hpp"

#include <algorithm>
#include <cmath>
#include <optional>

#include "graph_nodes.hpp"
#include "spec_check.hpp"

namespace boodle::sim::detail {

namespace {

constexpr std::uint16_t kNoRegister = 0xfffe;

struct Source {
  int node = -1;
  int port = -1;
};

struct NodeState {
  const NodeDef* def = nullptr;
  std::vector<Source> inputs;    ///< per def->inputs
  std::vector<double> params;    ///< per def->params: the resolved value (choices: the index)
  std::vector<double> fallback;  ///< per def->inputs: a kParam input's value (NaN: none)
  int state = -1;                ///< state nodes: the index of its register
};

std::string list_names(const std::vector<PortDef>& ports) {
  std::string s;
  for (const PortDef& p : ports) s += (s.empty() ? "" : ", ") + p.name;
  return s.empty() ? "(none)" : s;
}

const char* type_name(PortType t) {
  static const char* const kNames[] = {"number", "bool", "vec3", "cell type", "event"};
  return kNames[static_cast<std::size_t>(t)];
}

/// "a number", "an event".
std::string a_type(PortType t) {
  const std::string n = type_name(t);
  return (n[0] == 'e' ? "an " : "a ") + n;
}

const char* kind_name(GraphKind k) {
  return k == GraphKind::kPopulation ? "population" : "behaviour";
}

const char* phase_name(int p) {
  static const char* const kNames[] = {"grow", "decide", "propagate", "act"};
  return kNames[p];
}

template <class List>
int index_of(const List& list, std::string_view name) {
  for (std::size_t k = 0; k < list.size(); ++k) {
    if (list[k].name == name) return static_cast<int>(k);
  }
  return -1;
}

/// A 64-bit FNV-1a hash of a node id: the substream of its random draws.
std::uint64_t id_key(std::string_view id) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (char ch : id) h = (h ^ static_cast<unsigned char>(ch)) * 0x100000001b3ULL;
  return h;
}

class GraphCompiler {
 public:
  GraphCompiler(const GraphSpec& g, const GraphEnv& env) : g_(g), env_(env) {}

  Expected<GraphProgram> run() {
    if (g_.nodes.size() > kMaxGraphNodes || g_.edges.size() > 4 * kMaxGraphNodes)
      fail("/nodes",
           std::to_string(g_.nodes.size()) + " nodes and " + std::to_string(g_.edges.size()) +
               " edges",
           "at most " + std::to_string(kMaxGraphNodes) + " nodes and 4 edges per node");
    if (!error_ && g_.kind != env_.kind)
      fail("/kind",
           std::string("a ") + kind_name(g_.kind) + " graph where a " + kind_name(env_.kind) +
               " graph belongs",
           std::string("\"kind\": \"") + kind_name(env_.kind) + "\"");
    if (!error_) resolve_nodes();
    if (!error_ && g_.kind == GraphKind::kPopulation) check_place();
    if (!error_) resolve_edges();
    if (!error_) check_inputs();
    if (!error_) order();
    for (int p = 0; p < kPhaseCount && !error_; ++p) schedule(p);
    if (error_) return *error_;
    prog_.nodes = static_cast<std::uint32_t>(g_.nodes.size());
    prog_.kind = g_.kind;
    return std::move(prog_);
  }

 private:
  void fail(std::string where, std::string what, std::string expected) {
    if (!error_)
      error_ = make_error(ErrorCode::kInvalidArgument, std::move(where), std::move(what),
                          std::move(expected));
  }
  std::string node_at(std::size_t i) const { return "/nodes/" + std::to_string(i); }
  std::string who(std::size_t i, std::string_view port = {}) const {
    std::string s = "node '" + g_.nodes[i].id + "'";
    if (!port.empty()) s += ", port '" + std::string(port) + "'";
    return s + ": ";
  }
  void fail_node(std::size_t i, std::string_view port, std::string what, std::string expected,
                 std::string sub = {}) {
    fail(node_at(i) + sub, who(i, port) + what, std::move(expected));
  }

  void resolve_nodes();
  void resolve_params(std::size_t i);
  double text_param(std::size_t i, const ParamDef& d, const GraphParam& p, const std::string& at);
  double number_param(std::size_t i, const GraphParam& p, double lo, double hi, bool want_bool,
                      const std::string& at);
  void check_gene(std::size_t i, const GraphParam& p, double lo, double hi, const std::string& at);
  void check_change_type(std::size_t i);
  void check_place();
  void resolve_edges();
  void check_inputs();
  void order();
  void schedule(int phase);
  std::vector<char> cone(int phase);
  void fill(std::size_t i, GraphInstr& ins) const;
  void emit_outputs(std::size_t i, int phase);
  std::uint16_t input_register(std::size_t i, std::size_t k, int phase);
  std::uint16_t alloc(std::uint16_t n);
  void emit_sink(std::size_t i, int phase);

  const GraphSpec& g_;
  const GraphEnv& env_;
  std::vector<NodeState> n_;
  std::vector<std::vector<std::uint16_t>> out_reg_;  ///< per node, per output: this phase's
  std::vector<std::vector<char>> used_;              ///< per node, per output: read in this phase
  std::vector<std::size_t> topo_;
  std::uint32_t regs_ = 0;
  GraphProgram prog_;
  std::optional<Error> error_;
};

void GraphCompiler::resolve_nodes() {
  n_.resize(g_.nodes.size());
  for (std::size_t i = 0; i < g_.nodes.size() && !error_; ++i) {
    const GraphNodeSpec& s = g_.nodes[i];
    if (s.id.empty())
      return fail(node_at(i) + "/id", "node " + std::to_string(i) + " has no id",
                  "a non-empty id, unique in the graph");
    for (std::size_t j = 0; j < i; ++j) {
      if (g_.nodes[j].id == s.id)
        return fail_node(i, {}, "duplicate id (node " + std::to_string(j) + " has it)",
                         "a unique id", "/id");
    }
    const NodeDef* d = find_node_def(s.type);
    if (!d || !d->allowed_in(g_.kind)) {
      std::string all;
      for (const NodeDef& x : node_library())
        if (x.allowed_in(g_.kind)) all += (all.empty() ? "" : ", ") + x.type;
      const std::string what =
          !d ? "unknown node type '" + s.type + "'"
             : "a '" + s.type + "' node has no place in a " + kind_name(g_.kind) + " graph";
      return fail_node(i, {}, what, "one of: " + all, "/type");
    }
    if (s.version != d->version)
      return fail_node(i, {}, "type '" + s.type + "' has no version " + std::to_string(s.version),
                       "version " + std::to_string(d->version), "/version");
    n_[i].def = d;
    n_[i].inputs.assign(d->inputs.size(), Source{});
    resolve_params(i);
    if (!error_ && d->type == "change_type") check_change_type(i);
    if (d->type == "state") {
      n_[i].state = static_cast<int>(prog_.states.size());
      prog_.states.push_back({s.id, static_cast<float>(n_[i].params[0]), n_[i].params[1] != 0});
    }
  }
}

/// Each parameter: one of the node's, or a value for an input of fallback kParam.
void GraphCompiler::resolve_params(std::size_t i) {
  const NodeDef& d = *n_[i].def;
  NodeState& ns = n_[i];
  ns.params.clear();
  for (const ParamDef& p : d.params)
    ns.params.push_back(p.type == ParamType::kField ? env_.type_field : p.default_value);
  ns.fallback.assign(d.inputs.size(), std::nan(""));
  const GraphNodeSpec& s = g_.nodes[i];
  for (const GraphParam& p : s.params) {
    const std::string at = "/params/" + escape_pointer(p.name);
    if (std::count_if(s.params.begin(), s.params.end(),
                      [&](const GraphParam& q) { return q.name == p.name; }) > 1)
      return fail_node(i, p.name, "parameter given twice", "each parameter once", at);
    const int k = index_of(d.params, p.name);
    const int port = index_of(d.inputs, p.name);
    if (k >= 0) {
      const ParamDef& def = d.params[static_cast<std::size_t>(k)];
      const bool numeric = def.type == ParamType::kNumber || def.type == ParamType::kBool;
      ns.params[static_cast<std::size_t>(k)] =
          numeric ? number_param(i, p, def.min, def.max, def.type == ParamType::kBool, at)
                  : text_param(i, def, p, at);
    } else if (port >= 0 &&
               d.inputs[static_cast<std::size_t>(port)].fallback == InputDefault::kParam) {
      const PortDef& def = d.inputs[static_cast<std::size_t>(port)];
      ns.fallback[static_cast<std::size_t>(port)] = number_param(i, p, def.min, def.max, false, at);
    } else {
      std::string known;
      for (const ParamDef& x : d.params) known += (known.empty() ? "" : ", ") + x.name;
      for (const PortDef& x : d.inputs)
        if (x.fallback == InputDefault::kParam) known += (known.empty() ? "" : ", ") + x.name;
      return fail_node(i, p.name, "unknown parameter of a '" + d.type + "' node",
                       "one of: " + (known.empty() ? std::string("(none)") : known), at);
    }
    if (error_) return;
  }
  // A cell type value has no sensible default: the first type would be a silent guess.
  for (const ParamDef& p : d.params)
    if (p.type == ParamType::kTypeOrSkip && !s.param(p.name))
      return fail_node(i, p.name, "missing parameter", "a cell type name or \"skip\"", "/params");
}

/// A number or switch parameter: finite, in [lo, hi], its gene inside; rounded to float, as the
/// built-in behaviours' parameters are.
double GraphCompiler::number_param(std::size_t i, const GraphParam& p, double lo, double hi,
                                   bool want_bool, const std::string& at) {
  if (p.text || (want_bool && !p.boolean && p.value != 0 && p.value != 1)) {
    fail_node(i, p.name, p.text ? "is a text" : "is not a switch",
              want_bool ? "true or false" : "a number", at);
    return 0;
  }
  if (!std::isfinite(p.value) || p.value < lo || p.value > hi) {
    fail_node(i, p.name, "value " + fmt_num(p.value) + " is out of range",
              "a finite number in [" + fmt_num(lo) + ", " + fmt_num(hi) + "]", at);
    return 0;
  }
  if (p.gene) check_gene(i, p, lo, hi, at);
  // Population rules compare grey values in double, as the JSON rules' ranges do.
  if (g_.kind == GraphKind::kPopulation) return p.value;
  return static_cast<double>(static_cast<float>(p.value));
}

double GraphCompiler::text_param(std::size_t i, const ParamDef& d, const GraphParam& p,
                                 const std::string& at) {
  if (!p.text || p.gene) {
    fail_node(i, p.name, p.gene ? "a text parameter cannot be a gene" : "is a number", "a string",
              at);
    return 0;
  }
  const std::string& t = *p.text;
  auto lookup = [&](auto names, const std::string& what) -> double {
    std::string all;
    for (std::size_t k = 0; k < names.size(); ++k) {
      if (names[k] == t) return static_cast<double>(k);
      all += (all.empty() ? "" : ", ") + names[k];
    }
    fail_node(i, p.name, "no " + what + " '" + t + "'", "one of: " + all, at);
    return 0;
  };
  std::vector<std::string> names;
  switch (d.type) {
    case ParamType::kChoice:
      return lookup(d.choices, "choice");
    case ParamType::kField:
      for (const FieldSpec& f : env_.fields) names.push_back(f.name);
      return lookup(names, "field");
    case ParamType::kTypeName:
      return lookup(env_.type_names, "cell type");
    case ParamType::kBehaviour:
      for (const Behaviour& b : env_.behaviours) names.push_back(b.name);
      if (names.empty()) {
        fail_node(i, p.name, "a " + std::string(kind_name(g_.kind)) + " graph has no behaviours",
                  "no '" + p.name + "' parameter (the node's own stream)", at);
        return 0;
      }
      return lookup(names, "behaviour");
    case ParamType::kTypeOrSkip:
      if (t == kSkip) return kSkipTypeValue;
      return lookup(env_.type_names, "cell type");
    default:
      return 0;
  }
}

void GraphCompiler::check_gene(std::size_t i, const GraphParam& p, double lo, double hi,
                               const std::string& at) {
  const GraphGene& g = *p.gene;
  if (!std::isfinite(g.min) || !std::isfinite(g.max) || g.min > g.max || g.min < lo || g.max > hi)
    return fail_node(
        i, p.name, "gene range [" + fmt_num(g.min) + ", " + fmt_num(g.max) + "] is invalid",
        "min <= max within [" + fmt_num(lo) + ", " + fmt_num(hi) + "]", at + "/gene/range");
  if (p.value < g.min || p.value > g.max)
    return fail_node(i, p.name, "value " + fmt_num(p.value) + " is outside its gene range",
                     "a value in [" + fmt_num(g.min) + ", " + fmt_num(g.max) + "]", at);
  if (g.bits < 1 || g.bits > 32)
    fail_node(i, p.name, "gene bits " + std::to_string(g.bits) + " is out of range",
              "an integer in [1, 32]", at + "/gene/bits");
}

/// A cell changes type in place, keeping its shell: the new type needs the same particle count.
void GraphCompiler::check_change_type(std::size_t i) {
  const auto to = static_cast<std::size_t>(n_[i].params[0]);
  if (to >= env_.type_particles.size() || env_.type >= env_.type_particles.size()) return;
  const int have = env_.type_particles[env_.type], want = env_.type_particles[to];
  if (have != want)
    fail_node(i, "type",
              "cell type '" + env_.type_names[to] + "' has " + std::to_string(want) +
                  " particles, this type " + std::to_string(have),
              "a cell type with the same particle count", "/params/type");
}

/// A population graph has one outcome: exactly one `place` node.
void GraphCompiler::check_place() {
  int first = -1;
  for (std::size_t i = 0; i < n_.size(); ++i) {
    if (n_[i].def->op != GraphOp::kPlace) continue;
    if (first >= 0)
      return fail_node(i, {},
                       "a second 'place' node (node '" +
                           g_.nodes[static_cast<std::size_t>(first)].id + "' is the first)",
                       "one 'place' node: the graph's outcome");
    first = static_cast<int>(i);
  }
  if (first < 0)
    fail("/nodes", "a population graph without a 'place' node",
         "one 'place' node, whose input is the cell type (or skip) of the candidate");
}

void GraphCompiler::resolve_edges() {
  auto find = [&](const std::string& id) {
    for (std::size_t i = 0; i < g_.nodes.size(); ++i)
      if (g_.nodes[i].id == id) return static_cast<int>(i);
    return -1;
  };
  for (std::size_t k = 0; k < g_.edges.size() && !error_; ++k) {
    const GraphEdgeSpec& e = g_.edges[k];
    const std::string at = "/edges/" + std::to_string(k);
    const int a = find(e.from_node), b = find(e.to_node);
    if (a < 0) return fail(at + "/from", "no node '" + e.from_node + "'", "the id of a node");
    if (b < 0) return fail(at + "/to", "no node '" + e.to_node + "'", "the id of a node");
    const NodeDef& da = *n_[static_cast<std::size_t>(a)].def;
    const NodeDef& db = *n_[static_cast<std::size_t>(b)].def;
    const int pa = index_of(da.outputs, e.from_port), pb = index_of(db.inputs, e.to_port);
    if (pa < 0)
      return fail(at + "/from", "node '" + e.from_node + "' has no output '" + e.from_port + "'",
                  "one of: " + list_names(da.outputs));
    if (pb < 0)
      return fail(at + "/to", "node '" + e.to_node + "' has no input '" + e.to_port + "'",
                  "one of: " + list_names(db.inputs));
    const auto bi = static_cast<std::size_t>(b);
    const PortType ta = da.outputs[static_cast<std::size_t>(pa)].type;
    const PortType tb = db.inputs[static_cast<std::size_t>(pb)].type;
    if (ta != tb)
      return fail_node(bi, e.to_port,
                       a_type(ta) + " output ('" + e.from_node + "." + e.from_port + "', edge " +
                           std::to_string(k) + ") is connected to " + a_type(tb) + " input",
                       a_type(tb) + " output");
    Source& s = n_[bi].inputs[static_cast<std::size_t>(pb)];
    if (s.node >= 0)
      return fail_node(bi, e.to_port,
                       "has two edges (edge " + std::to_string(k) + " is the second)",
                       "one edge per input");
    if (!std::isnan(n_[bi].fallback[static_cast<std::size_t>(pb)]))
      return fail_node(bi, e.to_port, "is connected and given a parameter value",
                       "an edge or a parameter, not both");
    s = {a, pa};
  }
}

void GraphCompiler::check_inputs() {
  for (std::size_t i = 0; i < n_.size(); ++i) {
    const NodeDef& d = *n_[i].def;
    for (std::size_t k = 0; k < d.inputs.size(); ++k) {
      if (n_[i].inputs[k].node >= 0) continue;
      if (d.inputs[k].fallback == InputDefault::kRequired)
        return fail_node(i, d.inputs[k].name, "unconnected required input",
                         "an edge from " + a_type(d.inputs[k].type) + " output");
      if (d.inputs[k].fallback == InputDefault::kParam && std::isnan(n_[i].fallback[k]))
        return fail_node(i, d.inputs[k].name, "unconnected required input",
                         "an edge, or the parameter '" + d.inputs[k].name + "'");
    }
  }
}

/// Kahn's algorithm in node order. A state node's input does not order it: its output is the
/// value stored at the end of the last step, so cycles through state nodes are allowed.
void GraphCompiler::order() {
  const std::size_t n = n_.size();
  std::vector<std::uint32_t> indegree(n, 0);
  std::vector<std::vector<std::uint32_t>> users(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (n_[i].state >= 0) continue;
    for (const Source& s : n_[i].inputs) {
      if (s.node < 0) continue;
      ++indegree[i];
      users[static_cast<std::size_t>(s.node)].push_back(static_cast<std::uint32_t>(i));
    }
  }
  for (std::size_t i = 0; i < n; ++i)
    if (indegree[i] == 0) topo_.push_back(i);
  for (std::size_t h = 0; h < topo_.size(); ++h) {
    for (std::uint32_t u : users[topo_[h]])
      if (--indegree[u] == 0) topo_.push_back(u);
  }
  if (topo_.size() == n) return;
  for (std::size_t i = 0; i < n; ++i) {
    if (indegree[i] == 0) continue;
    for (std::size_t k = 0; k < n_[i].inputs.size(); ++k) {
      const int src = n_[i].inputs[k].node;
      if (src >= 0 && indegree[static_cast<std::size_t>(src)] > 0)
        return fail_node(
            i, n_[i].def->inputs[k].name,
            "is on a cycle (through node '" + g_.nodes[static_cast<std::size_t>(src)].id + "')",
            "an acyclic graph; a cycle must pass through a state node");
    }
  }
}

/// The nodes whose outputs phase `phase` reads: the input cone of its sinks (actions, and in
/// the act phase the state nodes' stores). A state node read as a source is a load only: its
/// own input belongs to its store.
std::vector<char> GraphCompiler::cone(int phase) {
  const std::size_t n = n_.size();
  std::vector<char> needed(n, 0);
  used_.assign(n, {});
  for (std::size_t i = 0; i < n; ++i) used_[i].assign(n_[i].def->outputs.size(), 0);
  std::vector<Source> stack;
  auto push_inputs = [&](std::size_t i) {
    for (const Source& s : n_[i].inputs)
      if (s.node >= 0) stack.push_back(s);
  };
  for (std::size_t i = 0; i < n; ++i)
    if (n_[i].def->phase == phase) push_inputs(i);
  while (!stack.empty()) {
    const Source s = stack.back();
    stack.pop_back();
    const auto i = static_cast<std::size_t>(s.node);
    used_[i][static_cast<std::size_t>(s.port)] = 1;
    if (needed[i]) continue;
    needed[i] = 1;
    if (n_[i].state < 0) push_inputs(i);
  }
  return needed;
}

std::uint16_t GraphCompiler::alloc(std::uint16_t n) {
  if (regs_ + n > kMaxGraphRegisters) {
    fail("/nodes", "needs more than " + std::to_string(kMaxGraphRegisters) + " registers",
         "a smaller graph");
    return 0;
  }
  const auto r = static_cast<std::uint16_t>(regs_);
  regs_ += n;
  prog_.registers = std::max(prog_.registers, regs_);
  return r;
}

/// The register that input k of node i reads in this phase (a constant is emitted for an input
/// given as a parameter; kAlways for an unconnected trigger or condition).
std::uint16_t GraphCompiler::input_register(std::size_t i, std::size_t k, int phase) {
  const Source s = n_[i].inputs[k];
  if (s.node >= 0)
    return out_reg_[static_cast<std::size_t>(s.node)][static_cast<std::size_t>(s.port)];
  if (n_[i].def->inputs[k].fallback == InputDefault::kTrue) return kAlways;
  GraphInstr c;
  c.op = static_cast<std::uint16_t>(GraphOp::kConst);
  c.out = alloc(1);
  c.k[0] = n_[i].fallback[k];
  prog_.phases[static_cast<std::size_t>(phase)].push_back(c);
  return c.out;
}

/// The instruction fields a node's parameters set (aux, constants, the random key).
void GraphCompiler::fill(std::size_t i, GraphInstr& ins) const {
  const NodeState& ns = n_[i];
  const NodeDef& d = *ns.def;
  auto param = [&](const char* name) {
    const int k = index_of(d.params, name);
    return k < 0 ? 0.0 : ns.params[static_cast<std::size_t>(k)];
  };
  ins.aux = d.aux;
  switch (static_cast<GraphOp>(ins.op)) {
    case GraphOp::kConst:
      ins.k[0] = d.type == "on_tick" ? 1.0 : d.type == "cell_type" ? param("type") : param("value");
      break;
    case GraphOp::kDivisionRole:
      ins.aux = static_cast<std::uint32_t>(param("role")) + 1;
      break;
    case GraphOp::kCompare:
      if (d.type == "compare") ins.aux = static_cast<std::uint32_t>(param("op"));
      break;
    case GraphOp::kRandom: {
      const GraphParam* p = g_.nodes[i].param("stream_of");
      ins.aux = p ? static_cast<std::uint32_t>(0x100 + param("stream_of"))
                  : static_cast<std::uint32_t>(kGraphRandomStream);
      ins.key = p ? 0 : id_key(g_.nodes[i].id);
      break;
    }
    case GraphOp::kStateLoad:
    case GraphOp::kStateStore:
      ins.aux = static_cast<std::uint32_t>(ns.state);
      break;
    case GraphOp::kIsType:
    case GraphOp::kChangeType:
      ins.aux = static_cast<std::uint32_t>(param("type"));
      break;
    case GraphOp::kDivide: {
      static const DivisionCause kCauses[] = {kDivisionByOther, kDivisionByStress,
                                              kDivisionBySignal};
      const std::uint32_t cause = kCauses[static_cast<std::size_t>(param("cause"))];
      const double axis = param("axis");  // stress, random, gradient
      ins.aux = axis == 2   ? division_gradient_cause(cause, static_cast<std::uint32_t>(param("field")))
                : axis == 1 ? cause | kDivisionRandomAxis
                            : cause;
      break;
    }
    case GraphOp::kChemotaxis:
      ins.k[0] = param("attraction");
      [[fallthrough]];
    case GraphOp::kMorphogen:
    case GraphOp::kGradient:
    case GraphOp::kEmit:
      ins.aux = static_cast<std::uint32_t>(param("field"));
      break;
    default:
      break;
  }
}

void GraphCompiler::emit_outputs(std::size_t i, int phase) {
  const NodeDef& d = *n_[i].def;
  std::array<std::uint16_t, 3> in{};
  const bool state = n_[i].state >= 0;  // a load: its input is the store's
  for (std::size_t k = 0; k < d.inputs.size() && k < 3 && !state; ++k)
    in[k] = input_register(i, k, phase);
  for (std::size_t o = 0; o < d.outputs.size(); ++o) {
    if (!used_[i][o]) continue;
    const PortDef& port = d.outputs[o];
    GraphInstr ins;
    ins.op = static_cast<std::uint16_t>(port.op);
    ins.out = alloc(port.type == PortType::kVec3 ? 3 : 1);
    ins.in = in;
    prog_.samples_grey = prog_.samples_grey || port.op == GraphOp::kGrey;
    if (port.op == GraphOp::kCopy) ins.in[0] = static_cast<std::uint16_t>(in[0] + port.component);
    fill(i, ins);
    out_reg_[i][o] = ins.out;
    prog_.phases[static_cast<std::size_t>(phase)].push_back(ins);
  }
}

void GraphCompiler::emit_sink(std::size_t i, int phase) {
  const NodeDef& d = *n_[i].def;
  GraphInstr ins;
  ins.op = static_cast<std::uint16_t>(d.op);
  if (n_[i].state >= 0) {
    ins.in = {input_register(i, 1, phase), kAlways, input_register(i, 0, phase)};
  } else {
    for (std::size_t k = 0; k < d.inputs.size() && k < 3; ++k)
      ins.in[k] = input_register(i, k, phase);
  }
  fill(i, ins);
  if (d.op == GraphOp::kMigrate) ins.aux = input_register(i, 3, phase);  // the speed
  prog_.phases[static_cast<std::size_t>(phase)].push_back(ins);
}

void GraphCompiler::schedule(int phase) {
  const std::vector<char> needed = cone(phase);
  regs_ = 0;
  out_reg_.assign(n_.size(), {});
  for (std::size_t i = 0; i < n_.size(); ++i)
    out_reg_[i].assign(n_[i].def->outputs.size(), kNoRegister);
  for (std::size_t i : topo_) {
    if (!needed[i] || error_) continue;
    if (n_[i].def->act_only && phase != static_cast<int>(Phase::kAct))
      return fail_node(i, n_[i].def->outputs[0].name,
                       std::string("division events exist only in the act phase, but it feeds "
                                   "an action of the ") +
                           phase_name(phase) + " phase",
                       "an action of the act phase (emit, chemotaxis, a state node)");
    emit_outputs(i, phase);
  }
  for (std::size_t i = 0; i < n_.size() && !error_; ++i)
    if (n_[i].def->phase == phase) emit_sink(i, phase);
}

}  // namespace

Expected<GraphProgram> compile_graph(const GraphSpec& graph, const GraphEnv& env) {
  return GraphCompiler(graph, env).run();
}

}  // namespace boodle::sim::detail
