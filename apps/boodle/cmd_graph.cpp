// boodle graph check | dot: a behaviour graph's errors or compiled summary, and a Graphviz view.
#include <cstdio>

#include "boodle/app/graph.hpp"
#include "commands.hpp"
#include "state_args.hpp"

namespace boodle::cli {

namespace {

void print_check(const app::GraphCheck& c) {
  if (c.error) {
    std::fprintf(stderr, "boodle: error: %s\n", c.error->message().c_str());
    if (!c.error_node.empty()) std::fprintf(stderr, "  node: %s\n", c.error_node.c_str());
    return;
  }
  std::printf("%s: ok%s\n", c.file.c_str(), c.name.empty() ? "" : (" (" + c.name + ")").c_str());
  std::printf("  %s graph, %zu nodes, %zu edges\n", c.kind.c_str(), c.nodes, c.edges);
  if (c.kind == "population")
    std::printf("  %zu instructions per candidate, %zu registers\n", c.instructions, c.registers);
  else
    std::printf(
        "  %zu instructions (grow %zu, decide %zu, propagate %zu, act %zu), %zu registers\n",
        c.instructions, c.phase_instructions[0], c.phase_instructions[1], c.phase_instructions[2],
        c.phase_instructions[3], c.registers);
  std::printf("  %zu state registers, %zu genes\n", c.states, c.genes.size());
  for (const app::GraphCheck::Gene& g : c.genes)
    std::printf("    %-36s [%g, %g] %lld bits\n", g.name.c_str(), g.min, g.max,
                static_cast<long long>(g.bits));
}

}  // namespace

void register_graph(CLI::App& root, Registry& registry) {
  auto* graph = root.add_subcommand(
      "graph", "Check or draw a behaviour or population-rule graph (docs/graphs.md).");
  graph->require_subcommand(1);
  struct Args {
    std::string file;
    bool json = false;
  };
  auto check_args = std::make_shared<Args>();
  auto* check = graph->add_subcommand(
      "check", "Check a graph: its errors with node ids, or a summary of the compiled program.");
  check->add_option("FILE", check_args->file, "graph file (JSON, \"boodle_graph\": 1)")
      ->required();
  check->add_flag("--json", check_args->json, "print JSON for scripts and editors");
  check->footer(
      "Examples:\n"
      "  boodle graph check scenes/graphs/table1.json\n"
      "  boodle graph check my_graph.json --json | jq .error.node\n"
      "Exit code 1 when the graph has an error.");
  registry.add(check, [check_args]() -> int {
    auto c = app::check_graph(check_args->file);
    if (!c) return report(c.error());
    if (check_args->json)
      print_json(app::to_json(*c));
    else
      print_check(*c);
    return c->ok() ? 0 : 1;
  });
  auto dot_args = std::make_shared<Args>();
  auto* dot = graph->add_subcommand("dot", "Print a graph as Graphviz (dot) for people without "
                                           "the editor.");
  dot->add_option("FILE", dot_args->file, "graph file")->required();
  dot->footer(
      "Examples:\n"
      "  boodle graph dot scenes/graphs/table1.json | dot -Tsvg > table1.svg");
  registry.add(dot, [dot_args]() -> int {
    auto text = app::graph_dot(dot_args->file);
    if (!text) return report(text.error());
    std::fputs(text->c_str(), stdout);
    return 0;
  });
}

}  // namespace boodle::cli
