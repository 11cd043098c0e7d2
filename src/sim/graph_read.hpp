#pragma once
/// Internal: the graph reader over an object reader, so a scene reads an inline graph with its
/// errors at the scene's pointers ("scene.json#/cell_types/0/graph/nodes/3/params/rate").

#include "boodle/core/json_reader.hpp"
#include "boodle/sim/graph.hpp"

namespace boodle::sim::detail {

/// Reads the graph object `r` reads (the first error stays in r's error).
[[nodiscard]] GraphSpec read_graph_object(JsonReader& r);

}  // namespace boodle::sim::detail
