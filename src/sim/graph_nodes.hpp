#pragma once
/// Internal: the node library of behaviour graphs (docs/graphs.md, "Node library"): each node
/// type's ports, parameters and the instructions it compiles to. One table drives the compiler's
/// checks, its code generation and (through docs/graphs.md) the documentation.

#include <cstdint>
#include <string>
#include <vector>

#include "boodle/sim/behaviour.hpp"
#include "boodle/sim/graph.hpp"
#include "graph_ops.hpp"

namespace boodle::sim::detail {

/// What an input takes when no edge reaches it.
enum class InputDefault : std::uint8_t {
  kRequired,  ///< an error: "unconnected required input"
  kParam,     ///< the node's parameter of the same name (a number), else an error
  kTrue,      ///< fires / holds for every cell (an action's trigger and condition)
};

struct PortDef {
  std::string name;
  PortType type = PortType::kNumber;
  InputDefault fallback = InputDefault::kRequired;  ///< inputs only
  double min = -1e30, max = 1e30;                   ///< inputs given as parameters: their range
  GraphOp op = GraphOp::kCopy;                      ///< outputs: the instruction that computes it
  std::uint16_t component = 0;  ///< outputs of kCopy: which register of the first input
};

enum class ParamType : std::uint8_t {
  kNumber,
  kBool,
  kChoice,      ///< a text among `choices`; the value is its index
  kField,       ///< a morphogen field by name (absent: the cell type's field)
  kTypeName,    ///< a cell type by name
  kBehaviour,   ///< a registered behaviour by name (a random node shares its stream)
  kTypeOrSkip,  ///< a cell type by name, or "skip" (value kSkipTypeValue)
};

/// The value of a kTypeOrSkip parameter (and of a cell type register) that means "skip".
inline constexpr double kSkipTypeValue = -1;

/// Which graph kinds may use a node type (NodeDef::kinds).
inline constexpr std::uint8_t kInBehaviour = 1, kInPopulation = 2, kInBoth = 3;

struct ParamDef {
  std::string name;
  ParamType type = ParamType::kNumber;
  double min = -1e30, max = 1e30, default_value = 0;
  std::vector<std::string> choices;
};

struct NodeDef {
  std::string type;
  std::string family;  ///< events, inputs, math, state, actions, population
  std::int64_t version = 1;
  std::vector<PortDef> inputs, outputs;
  std::vector<ParamDef> params;
  GraphOp op = GraphOp::kCopy;  ///< actions and state nodes: the sink instruction
  int phase = -1;               ///< actions: the Phase they run in; -1 for the others
  std::uint32_t aux = 0;        ///< the instructions' aux unless a parameter sets it
  /// Only in Phase::kAct (division events exist once the engine has divided the cells).
  bool act_only = false;
  std::uint8_t kinds = kInBehaviour;  ///< the graph kinds it may appear in
  [[nodiscard]] bool allowed_in(GraphKind kind) const {
    return (kinds & (kind == GraphKind::kPopulation ? kInPopulation : kInBehaviour)) != 0;
  }
};

/// Every node type, in documentation order.
[[nodiscard]] const std::vector<NodeDef>& node_library();
/// The node type named `type`, or nullptr.
[[nodiscard]] const NodeDef* find_node_def(std::string_view type);

}  // namespace boodle::sim::detail
