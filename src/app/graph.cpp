/// Behaviour graphs in the workflow layer (graph.hpp): check and draw a graph file.

#include "boodle/app/graph.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <nlohmann/json.hpp>

#include "boodle/core/fs.hpp"
#include "boodle/population/rules.hpp"
#include "boodle/sim/graph.hpp"
#include "boodle/sim/graph_swap.hpp"
#include "boodle/sim/population_graph.hpp"

namespace boodle::app {

namespace {

/// The node an error's pointer names ("…#/nodes/3/params/rate" or "/nodes/3"), or "".
std::string node_named(const sim::GraphSpec* g, const std::string& where) {
  const auto at = where.find("/nodes/");
  if (!g || at == std::string::npos) return {};
  std::size_t k = 0, p = at + 7;
  if (p >= where.size() || !std::isdigit(static_cast<unsigned char>(where[p]))) return {};
  for (; p < where.size() && std::isdigit(static_cast<unsigned char>(where[p])); ++p)
    k = k * 10 + static_cast<std::size_t>(where[p] - '0');
  return k < g->nodes.size() ? g->nodes[k].id : std::string();
}

void summarise(const sim::GraphSpec& g, const sim::GraphProgram& p, GraphCheck& c) {
  c.name = g.name;
  c.instructions = p.instructions();
  for (std::size_t k = 0; k < 4; ++k) c.phase_instructions[k] = p.phases[k].size();
  c.registers = p.registers;
  c.states = p.states.size();
  for (const sim::GraphNodeSpec& n : g.nodes)
    for (const sim::GraphParam& q : n.params)
      if (q.gene) c.genes.push_back({n.id + "/" + q.name, q.gene->min, q.gene->max, q.gene->bits});
}

std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (char ch : s) {
    if (ch == '"' || ch == '\\') out += '\\';
    out += ch == '\n' ? ' ' : ch;
  }
  return out + "\"";
}

std::string param_text(const sim::GraphParam& p) {
  if (p.text) return p.name + " = " + *p.text;
  if (p.boolean) return p.name + " = " + (p.value != 0 ? "true" : "false");
  return p.name + " = " + fmt::format("{}", p.value) + (p.gene ? " (gene)" : "");
}

/// The cell types a population graph names (its cell_type and is_type nodes), in node order.
std::vector<std::string> named_types(const sim::GraphSpec& g) {
  std::vector<std::string> names;
  for (const sim::GraphNodeSpec& n : g.nodes) {
    const sim::GraphParam* p = n.param("type");
    if (!p || !p->text || *p->text == population::kSkip || n.type == "place") continue;
    if (std::find(names.begin(), names.end(), *p->text) == names.end()) names.push_back(*p->text);
  }
  return names;
}

/// A graph compiled without its scene or rules: a behaviour graph for one cell type named
/// "cell" with no fields; a population graph for the types it names.
Expected<sim::GraphProgram> compile_alone(const sim::GraphSpec& g) {
  if (g.kind == sim::GraphKind::kPopulation)
    return sim::compile_population_graph(g, named_types(g));
  sim::Model model;
  model.types.push_back(sim::CellType{});
  model.types[0].name = "cell";
  return sim::compile_graph_for(model, 0, g);
}

}  // namespace

Expected<GraphCheck> check_graph(const std::filesystem::path& file) {
  GraphCheck c;
  c.file = file.string();
  auto text = read_file(file);
  if (!text) return text.error();
  auto g = sim::read_graph_file(file);
  if (!g) {
    c.error = g.error();
    return c;
  }
  c.nodes = g->nodes.size();
  c.edges = g->edges.size();
  c.kind = g->kind == sim::GraphKind::kPopulation ? "population" : "behaviour";
  auto program = compile_alone(*g);
  if (!program) {
    c.error = program.error();
    c.error->where = c.file + "#" + c.error->where;
    c.error_node = node_named(&*g, program.error().where);
    return c;
  }
  summarise(*g, *program, c);
  return c;
}

nlohmann::json to_json(const GraphCheck& c) {
  nlohmann::json j = {{"file", c.file}, {"ok", c.ok()}};
  if (c.error) {
    j["error"] = {{"where", c.error->where},
                  {"what", c.error->what},
                  {"expected", c.error->expected},
                  {"node", c.error_node}};
    return j;
  }
  j["name"] = c.name;
  j["kind"] = c.kind;
  j["nodes"] = c.nodes;
  j["edges"] = c.edges;
  j["instructions"] = c.instructions;
  j["phases"] = {{"grow", c.phase_instructions[0]},
                 {"decide", c.phase_instructions[1]},
                 {"propagate", c.phase_instructions[2]},
                 {"act", c.phase_instructions[3]}};
  j["registers"] = c.registers;
  j["states"] = c.states;
  j["genes"] = nlohmann::json::array();
  for (const GraphCheck::Gene& g : c.genes)
    j["genes"].push_back({{"name", g.name}, {"min", g.min}, {"max", g.max}, {"bits", g.bits}});
  return j;
}

Expected<std::string> graph_dot(const std::filesystem::path& file) {
  auto g = sim::read_graph_file(file);
  if (!g) return g.error();
  std::string out = "digraph " + quoted(g->name.empty() ? "graph" : g->name) +
                    " {\n  rankdir=LR;\n  node [shape=box, fontname=\"Helvetica\"];\n";
  for (const sim::GraphNodeSpec& n : g->nodes) {
    std::string label = n.id + "\n" + n.type;
    for (const sim::GraphParam& p : n.params) label += "\n" + param_text(p);
    std::string escaped = "\"";
    for (char ch : label) {
      if (ch == '"' || ch == '\\') escaped += '\\';
      escaped += ch == '\n' ? std::string("\\n") : std::string(1, ch);
    }
    out += "  " + quoted(n.id) + " [label=" + escaped + "\"];\n";
  }
  for (const sim::GraphEdgeSpec& e : g->edges)
    out += "  " + quoted(e.from_node) + " -> " + quoted(e.to_node) +
           " [label=" + quoted(e.from_port + " -> " + e.to_port) + "];\n";
  return out + "}\n";
}

}  // namespace boodle::app
