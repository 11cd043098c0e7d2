#pragma once
/// Behaviour graphs: the paper's Blueprints (Fig. 2) as a node-graph language. A graph is JSON
/// (`"boodle_graph": 1`, docs/graphs.md): nodes with a stable id, a type, parameters and an
/// editor position, and edges from output port to input port. A scene's cell type names one
/// (`"graph": "graphs/NAME.json"` or inline); compile (spec.hpp) checks it and compiles it into a
/// GraphProgram, a flat instruction list over per-cell registers that the biology stage runs
/// batched over every cell of the type, in the registry's phases (behaviour.hpp).
///
/// GraphSpec is the editable value (Spec), GraphProgram the compiled one (in CellType).
///
/// A second kind, population-rule graphs (`"kind": "population"`), maps a candidate cell of
/// `populate` (the mean grey value of its gathered voxels, its position, its voxel count) to a
/// cell type or to "skip" (population_graph.hpp).

#include <array>
#include <cstdint>
#include <filesystem>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "boodle/core/error.hpp"

namespace boodle::sim {

/// A parameter's gene annotation: the optimiser may set it within [min, max] with `bits` bits.
struct GraphGene {
  double min = 0, max = 1;
  std::int64_t bits = 8;
};

/// One parameter of a node, as the graph writes it: a number (switches are 0 or 1) or a text
/// (a choice such as a compare operator, a field name).
struct GraphParam {
  std::string name;
  double value = 0;
  std::optional<std::string> text;  ///< set for text parameters
  bool boolean = false;             ///< written as true / false
  std::optional<GraphGene> gene;
};

struct GraphNodeSpec {
  std::string id;  ///< stable, unique in the graph (editors and errors name it)
  std::string type;
  std::int64_t version = 1;
  std::vector<GraphParam> params;
  std::array<double, 2> position{0, 0};  ///< editor layout only

  [[nodiscard]] const GraphParam* param(std::string_view name) const;
  [[nodiscard]] GraphParam* param(std::string_view name);
};

/// An edge from output port `from_port` of node `from_node` to input `to_port` of `to_node`.
struct GraphEdgeSpec {
  std::string from_node, from_port, to_node, to_port;
};

/// What a graph is for: a cell type's behaviour (the default), or population rules.
enum class GraphKind : std::uint8_t { kBehaviour, kPopulation };

struct GraphSpec {
  /// The file it came from, relative to the scene's folder ("graphs/table1.json"); empty for an
  /// inline graph. A graph given by path only (nodes not read yet) is read by compile, through
  /// CompileOptions::base_dir; read_scene_spec_file and load_scene read it at once.
  std::string path;
  bool loaded = false;  ///< nodes and edges hold the graph (false: only `path` is known)
  GraphKind kind = GraphKind::kBehaviour;  ///< `"kind"`: "behaviour" (default) or "population"
  std::string name, description;
  std::vector<GraphNodeSpec> nodes;
  std::vector<GraphEdgeSpec> edges;

  [[nodiscard]] const GraphNodeSpec* node(std::string_view id) const;
  [[nodiscard]] GraphNodeSpec* node(std::string_view id);
};

/// Whether a type's graph runs beside the behaviours its Table 1 keys enable, or instead of them
/// (the Table 1 values are still checked; the "behaviours" list runs in both modes).
enum class GraphMode : std::uint8_t { kAdd, kReplace };

/// Reads a parsed graph (shape only: JSON types, unknown keys, the version). Errors at
/// `where` + "#" + `pointer` + "/nodes/3/params/rate" (`pointer`: where the graph sits in a
/// larger document, e.g. "/rules_graph" in a request body).
[[nodiscard]] Expected<GraphSpec> read_graph(const nlohmann::json& graph, std::string_view where,
                                             std::string_view pointer = {});
/// Reads a graph file (errors at the file's name); sets path to `path` as given.
[[nodiscard]] Expected<GraphSpec> read_graph_file(const std::filesystem::path& path);

/// The type of a port. An event fires (1) or not (0) per cell and step; it connects only to
/// event inputs. A cell type is a type index.
enum class PortType : std::uint8_t { kNumber, kBool, kVec3, kCellType, kEvent };

/// One instruction of a compiled graph. Registers are per cell (double, as the built-in
/// behaviours' double arithmetic; parameters are rounded to float like theirs), `out` and `in`
/// index them (a vec3 takes three consecutive registers).
struct GraphInstr {
  std::uint16_t op = 0;  ///< GraphOp (graph_ops.hpp, internal)
  std::uint16_t out = 0;
  std::array<std::uint16_t, 3> in{};
  std::array<double, 2> k{};  ///< constants (parameters)
  std::uint32_t aux = 0;      ///< a field, a cause, an attribute offset, a compare operator
  std::uint64_t key = 0;      ///< random streams: the stream's key
};

/// A compiled graph: one instruction list per phase (behaviour.hpp's Phase), topologically
/// ordered, over `registers` per-cell registers, and the per-cell state registers it keeps in the
/// cell's attribute row (after the behaviours' attributes). A population graph's program is its
/// first list alone, over per-candidate registers.
struct GraphProgram {
  GraphKind kind = GraphKind::kBehaviour;
  std::array<std::vector<GraphInstr>, 4> phases;
  std::uint32_t registers = 0;  ///< most registers any phase uses
  struct State {
    std::string node;  ///< the state node's id
    float initial = 0;
    bool reset_on_division = false;  ///< daughter B starts at `initial` (else both copy)
  };
  std::vector<State> states;
  std::uint32_t state_offset = 0;  ///< first state register in the attribute row
  std::uint32_t nodes = 0;         ///< nodes of the source graph
  bool samples_grey = false;       ///< a `grey` node reads Model::grey
  [[nodiscard]] bool empty() const { return nodes == 0; }
  [[nodiscard]] std::size_t instructions() const {
    return phases[0].size() + phases[1].size() + phases[2].size() + phases[3].size();
  }
};

/// Largest graph compile accepts (nodes; edges are limited to 4x this), and most registers.
inline constexpr std::size_t kMaxGraphNodes = 4096;
inline constexpr std::size_t kMaxGraphRegisters = 60000;

}  // namespace boodle::sim
