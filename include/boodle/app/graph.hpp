#pragma once
/// Behaviour graphs in the workflow layer (docs/graphs.md): check a graph file and summarise its
/// compiled program, or draw it for Graphviz. `boodle graph check | dot` and the server call
/// these.

#include <array>
#include <cstdint>
#include <filesystem>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>
#include <vector>

#include "boodle/core/error.hpp"

namespace boodle::app {

/// What check_graph found: the first error (with the node id it names, where it names one), or
/// a summary of the compiled program.
struct GraphCheck {
  std::string file;
  std::optional<Error> error;
  std::string error_node;  ///< the id of the node the error names ("" when none)
  std::string name;
  std::string kind = "behaviour";  ///< "behaviour" or "population"
  std::size_t nodes = 0, edges = 0;
  std::size_t instructions = 0;
  std::array<std::size_t, 4> phase_instructions{};  ///< grow, decide, propagate, act
  std::size_t registers = 0, states = 0;
  /// Each gene: "NODE/PARAM" with its range and bits.
  struct Gene {
    std::string name;
    double min = 0, max = 1;
    std::int64_t bits = 8;
  };
  std::vector<Gene> genes;
  [[nodiscard]] bool ok() const { return !error; }
};

/// Reads and compiles the graph file, of either kind. A behaviour graph is compiled for one cell
/// type named "cell" with no fields (a graph naming a field or another type is checked against a
/// scene when it runs); the built-in behaviours are known. A population graph is compiled for
/// the cell types it names (checked against the rules' types when it populates). Only an
/// unreadable file is an Expected error: a graph's own errors are the result's `error`.
[[nodiscard]] Expected<GraphCheck> check_graph(const std::filesystem::path& file);

/// {"file", "ok", "error": {"where", "what", "expected", "node"}} or {"file", "ok", "name", "kind",
/// "nodes", "edges", "instructions", "phases": {"grow", ...}, "registers", "states", "genes":
/// [{"name", "min", "max", "bits"}]}.
[[nodiscard]] nlohmann::json to_json(const GraphCheck& check);

/// The graph as a Graphviz digraph: a node per graph node ("id\ntype", parameters below), an
/// edge per edge labelled "from_port -> to_port". Errors: the reader's (the shape only; a graph
/// that does not compile is still drawn).
[[nodiscard]] Expected<std::string> graph_dot(const std::filesystem::path& file);

}  // namespace boodle::app
