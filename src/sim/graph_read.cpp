/// Graph JSON -> GraphSpec (docs/graphs.md). The reader checks the shape only: JSON types,
/// unknown keys, missing required keys and the format version, each error naming the JSON
/// pointer ("table1.json#/nodes/3/params/rate") and the expected form, as the scene reader's
/// do. Node types, ports, ranges and cycles are the compiler's (graph_compile.cpp).

#include "graph_read.hpp"

#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "boodle/core/fs.hpp"
#include "boodle/core/json_reader.hpp"
#include "boodle/sim/graph.hpp"
#include "boodle/sim/spec.hpp"

namespace boodle::sim {

namespace {

using json = nlohmann::json;
using Reader = JsonReader;

/// A gene annotation: {"range": [lo, hi], "bits": n}.
GraphGene read_gene(Reader& r) {
  GraphGene g;
  if (const json* range = r.array("range", true)) {
    if (range->size() != 2 || !(*range)[0].is_number() || !(*range)[1].is_number())
      r.fail(r.at("range"), "is not 2 numbers", "[min, max]");
    else
      g = {(*range)[0].get<double>(), (*range)[1].get<double>(), g.bits};
  }
  r.integer("bits", g.bits);
  r.finish("range, bits");
  return g;
}

/// One parameter: a number, true / false, a text, or {"value": ..., "gene": {...}}.
GraphParam read_param(Reader& node, const std::string& name, const json& v) {
  GraphParam p;
  p.name = name;
  const std::string at = node.at("params") + "/" + json_detail::escape_pointer(name);
  auto scalar = [&](const json& x, const std::string& pointer) {
    if (x.is_boolean()) {
      p.boolean = true;
      p.value = x.get<bool>() ? 1 : 0;
    } else if (x.is_number()) {
      p.value = x.get<double>();
    } else if (x.is_string()) {
      p.text = x.get<std::string>();
    } else {
      node.fail(pointer, "is " + std::string(x.type_name()),
                "a number, true / false, a string or {\"value\": ..., \"gene\": {...}}");
    }
  };
  if (!v.is_object()) {
    scalar(v, at);
    return p;
  }
  Reader r = node.child(v, at);
  if (const json* value = r.get("value"))
    scalar(*value, at + "/value");
  else
    r.fail(at + "/value", "missing", "the parameter's value");
  if (const json* gene = r.get("gene")) {
    Reader g = r.child(*gene, at + "/gene");
    p.gene = read_gene(g);
  }
  r.finish("value, gene");
  return p;
}

GraphNodeSpec read_node(Reader& r) {
  GraphNodeSpec n;
  r.string("id", n.id, true);
  r.string("type", n.type, true);
  r.integer("version", n.version);
  if (const json* pos = r.get("position")) {
    if (!pos->is_array() || pos->size() != 2 || !(*pos)[0].is_number() || !(*pos)[1].is_number())
      r.fail(r.at("position"), "is not 2 numbers", "[x, y] (the editor's layout)");
    else
      n.position = {(*pos)[0].get<double>(), (*pos)[1].get<double>()};
  }
  if (const json* params = r.get("params")) {
    if (!params->is_object()) {
      r.fail(r.at("params"), "is " + std::string(params->type_name()),
             "an object of parameters by name");
    } else {
      for (auto it = params->begin(); it != params->end(); ++it)
        n.params.push_back(read_param(r, it.key(), it.value()));
    }
  }
  r.finish("id, type, version, params, position");
  return n;
}

/// One end of an edge: [node id, port name].
void read_end(Reader& r, const char* key, std::string& node, std::string& port) {
  const json* end = r.array(key, true);
  if (!end) return;
  if (end->size() != 2 || !(*end)[0].is_string() || !(*end)[1].is_string())
    return r.fail(r.at(key), "is not [node id, port]", "[\"node id\", \"port name\"]");
  node = (*end)[0].get<std::string>();
  port = (*end)[1].get<std::string>();
}

GraphEdgeSpec read_edge(Reader& r) {
  GraphEdgeSpec e;
  read_end(r, "from", e.from_node, e.from_port);
  read_end(r, "to", e.to_node, e.to_port);
  r.finish("from, to");
  return e;
}

}  // namespace

namespace {

/// The element of `list` whose `key` is `name`, or nullptr (const or not, as `list`).
template <class List, class Key>
auto find_by(List& list, Key key, std::string_view name) -> decltype(&list[0]) {
  for (auto& x : list) {
    if (x.*key == name) return &x;
  }
  return nullptr;
}

}  // namespace

const GraphParam* GraphNodeSpec::param(std::string_view name) const {
  return find_by(params, &GraphParam::name, name);
}
GraphParam* GraphNodeSpec::param(std::string_view name) {
  return find_by(params, &GraphParam::name, name);
}
const GraphNodeSpec* GraphSpec::node(std::string_view id) const {
  return find_by(nodes, &GraphNodeSpec::id, id);
}
GraphNodeSpec* GraphSpec::node(std::string_view id) {
  return find_by(nodes, &GraphNodeSpec::id, id);
}

GraphSpec detail::read_graph_object(JsonReader& top) {
  GraphSpec g;
  g.loaded = true;
  std::int64_t version = 0;
  if (!top.has("boodle_graph"))
    top.fail(top.at("boodle_graph"), "missing", "1 (the format version)");
  top.integer("boodle_graph", version);
  if (top.has("boodle_graph") && !top.failed() && version != 1)
    top.fail(top.at("boodle_graph"), "version " + std::to_string(version) + " is not supported",
             "1 (the format version)");
  std::string kind = "behaviour";
  top.string("kind", kind);
  if (kind == "population")
    g.kind = GraphKind::kPopulation;
  else if (kind != "behaviour" && !top.failed())
    top.fail(top.at("kind"), "unknown graph kind '" + kind + "'",
             "\"behaviour\" (the default) or \"population\"");
  top.string("name", g.name);
  top.string("description", g.description);
  top.each("nodes", true, [&](Reader& r) { g.nodes.push_back(read_node(r)); });
  top.each("edges", false, [&](Reader& r) { g.edges.push_back(read_edge(r)); });
  top.finish("boodle_graph, kind, name, description, nodes, edges");
  return g;
}

Expected<GraphSpec> read_graph(const json& graph, std::string_view where,
                               std::string_view pointer) {
  std::optional<Error> error;
  Reader top(graph, std::string(pointer), where, error);
  GraphSpec g = detail::read_graph_object(top);
  if (error) return *error;
  return g;
}

Expected<GraphSpec> read_graph_file(const std::filesystem::path& path) {
  auto text = read_file(path);
  if (!text) return text.error();
  auto j = parse_json(*text, path.string(), "a JSON behaviour graph");
  if (!j) return j.error();
  auto g = read_graph(*j, path.string());
  if (g) g->path = path.string();
  return g;
}

Expected<void> load_graph_files(SceneSpec& spec, const std::filesystem::path& base_dir) {
  for (CellTypeSpec& t : spec.cell_types) {
    if (!t.graph || t.graph->loaded) continue;
    const std::filesystem::path file = base_dir / t.graph->path;
    auto g = read_graph_file(file);
    if (!g) return g.error();
    g->path = t.graph->path;
    t.graph = std::move(*g);
  }
  return ok();
}

}  // namespace boodle::sim
