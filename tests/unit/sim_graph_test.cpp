// Behaviour graphs (docs/graphs.md): the reader's and the compiler's errors (a JSON pointer, the
// node id and the port), the executor's nodes, genes through optimisable_parameters, and the
// proof that the Table 1 graph is the same engine: the Fig. 3 and tissue scenes give the
// built-in behaviours' state hash bit for bit after 600 steps.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "boodle/core/parallel.hpp"
#include "boodle/sim/graph.hpp"
#include "boodle/sim/graph_swap.hpp"
#include "boodle/sim/scene.hpp"
#include "boodle/sim/spec.hpp"
#include "boodle/sim/step.hpp"
#include "boodle/sim/world.hpp"

namespace boodle::sim {
namespace {

using json = nlohmann::json;

const std::string kScenes = std::string(BOODLE_SOURCE_DIR) + "/scenes/";

GraphSpec table1_graph() {
  auto g = read_graph_file(kScenes + "graphs/table1.json");
  EXPECT_TRUE(g.has_value()) << (g ? "" : g.error().message());
  return *g;
}

json read_json(const std::string& path) {
  std::ifstream in(path);
  return json::parse(in);
}

SceneSpec scene_spec(const std::string& file) {
  auto s = read_scene_spec_file(kScenes + file);
  EXPECT_TRUE(s.has_value()) << (s ? "" : s.error().message());
  return *s;
}

/// Every type of `spec` gets the Table 1 graph in place of its Table 1 keys (use_table1_graph).
void use_table1_graph(SceneSpec& spec) {
  auto r = sim::use_table1_graph(spec, table1_graph());
  ASSERT_TRUE(r.has_value()) << r.error().message();
}

Hash128 run(const SceneSpec& spec, int steps, int threads = 1, World* out = nullptr) {
  auto model = compile(spec);
  EXPECT_TRUE(model.has_value()) << (model ? "" : model.error().message());
  World world = make_world(*model, model->seed);
  ParallelFor pool(threads);
  StepContext ctx{&pool};
  for (int s = 0; s < steps; ++s) step(*model, world, ctx);
  if (out) *out = world;
  return state_hash(world);
}

/// The tissue scene's two types with cells (the scene file takes them from a stored state).
SceneSpec tissue_with_cells() {
  SceneSpec s = scene_spec("tissue.json");
  PopulateSpec a;
  a.type = "epithelium";
  a.shape = PopulateShape::kGrid;
  a.origin_um = {-39, -39, -13};
  a.spacing_um = 26;
  a.counts = {4, 4, 2};
  a.jitter_um = 1;
  PopulateSpec b = a;
  b.type = "mesenchyme";
  b.origin_um = {-26, -26, 39};
  b.counts = {3, 3, 2};
  s.populate = {a, b};
  return s;
}

// ---- the proof: the same engine

TEST(SimGraph, Table1GraphGivesFig3BitIdentical) {
  const SceneSpec builtin = scene_spec("fig3-growing-sphere.json");
  SceneSpec graph = builtin;
  use_table1_graph(graph);
  World a, b;
  const Hash128 ha = run(builtin, 600, 1, &a);
  const Hash128 hb = run(graph, 600, 1, &b);
  EXPECT_GT(a.divisions, 0u) << "the scene should divide cells";
  EXPECT_EQ(a.divisions, b.divisions);
  EXPECT_EQ(ha.hex(), hb.hex());
}

TEST(SimGraph, Table1GraphGivesTissueBitIdentical) {
  const SceneSpec builtin = tissue_with_cells();
  SceneSpec graph = builtin;
  use_table1_graph(graph);
  World a, b;
  const Hash128 ha = run(builtin, 600, 1, &a);
  const Hash128 hb = run(graph, 600, 1, &b);
  EXPECT_EQ(ha.hex(), hb.hex());
  EXPECT_EQ(a.divisions, b.divisions);
}

// The determinism scene of sim_scene_test (apoptosis draws, emission into a field, chemotaxis):
// the graph's random node shares the built-in apoptosis stream, and 2 threads change nothing.
TEST(SimGraph, Table1GraphGivesRandomFieldSceneBitIdentical) {
  SceneSpec builtin = scene_spec("fig3-growing-sphere.json");
  builtin.colliders[0].volume_rate_um3_per_s = 30000;
  CellTypeSpec& t = builtin.cell_types[0];
  t.apoptosis_rate_per_s = 0.02;
  t.emission_rate = 20;
  t.morphogen_reactivity = true;
  FieldSpec f;
  f.name = "m";
  f.origin_um = {-40, -40, -40};
  f.spacing_um = 5;
  f.dims = {17, 17, 17};
  f.diffusion_um2_per_s = 20;
  f.decay_per_s = 0.1f;
  builtin.fields = {f};
  SceneSpec graph = builtin;
  use_table1_graph(graph);
  World a, b;
  const Hash128 ha = run(builtin, 240, 1, &a);
  const Hash128 hb = run(graph, 240, 1, &b);
  EXPECT_GT(a.deaths, 0u);
  EXPECT_GT(a.divisions, 0u);
  EXPECT_EQ(a.deaths, b.deaths);
  EXPECT_EQ(ha.hex(), hb.hex());
  EXPECT_EQ(run(graph, 240, 2).hex(), hb.hex());
}

// ---- genes

TEST(SimGraph, AnnotatedParametersAreGenes) {
  SceneSpec spec = scene_spec("fig3-growing-sphere.json");
  spec.cell_types[0].graph = table1_graph();
  const auto params = optimisable_parameters(spec);
  const SpecParameter* level = nullptr;
  std::size_t graph_genes = 0;
  for (const SpecParameter& p : params) {
    if (p.path.find("/graph/") != std::string::npos) ++graph_genes;
    if (p.path == "cell_types/epithelial/graph/stress_over/level") level = &p;
  }
  EXPECT_EQ(graph_genes, 11u);
  ASSERT_NE(level, nullptr);
  EXPECT_EQ(level->min, 1.2);
  EXPECT_EQ(level->max, 1.5);
  EXPECT_NEAR(level->value, 1.3, 1e-12);
  // A genome's value reaches the compiled program; one outside the gene's range is refused.
  ASSERT_TRUE(set_parameter(spec, level->path, 1.45).has_value());
  EXPECT_EQ(*get_parameter(spec, level->path), 1.45);
  EXPECT_TRUE(compile(spec).has_value());
  ASSERT_TRUE(set_parameter(spec, level->path, 1.6).has_value());
  auto bad = compile(spec);
  ASSERT_FALSE(bad.has_value());
  EXPECT_NE(bad.error().where.find("/cell_types/0/graph/nodes/"), std::string::npos)
      << bad.error().message();
  EXPECT_NE(bad.error().what.find("node 'stress_over', port 'level'"), std::string::npos);
  EXPECT_FALSE(set_parameter(spec, "cell_types/epithelial/graph/cell/value", 1).has_value());
  EXPECT_FALSE(set_parameter(spec, "cell_types/epithelial/graph/apoptosis_hit/op", 1).has_value());
}

// A graph gene changes the run: stress division on vs off through the switch gene alone.
TEST(SimGraph, SwitchGeneChangesTheRun) {
  SceneSpec spec = scene_spec("fig3-growing-sphere.json");
  spec.colliders[0].volume_rate_um3_per_s = 30000;  // divisions within the run
  use_table1_graph(spec);
  World on, off;
  (void)run(spec, 240, 1, &on);
  ASSERT_TRUE(
      set_parameter(spec, "cell_types/epithelial/graph/stress_division/value", 0).has_value());
  (void)run(spec, 240, 1, &off);
  EXPECT_GT(on.divisions, 0u);
  EXPECT_EQ(off.divisions, 0u);
}

// A scene names its graph by path: compile reads it from the scene's folder (base_dir), and
// read_scene_spec_file reads it at once, so its genes are listed before compiling.
TEST(SimGraph, SceneNamesGraphFile) {
  json j = read_json(kScenes + "fig3-growing-sphere.json");
  j["cell_types"][0]["graph"] = "graphs/table1.json";
  j["cell_types"][0]["graph_mode"] = "replace";
  SceneOptions options;
  options.base_dir = kScenes;
  auto model = compile_scene(j, "fig3", options);
  ASSERT_TRUE(model.has_value()) << model.error().message();
  EXPECT_GT(model->types[0].graph.instructions(), 0u);
  EXPECT_TRUE(model->types[0].behaviours.empty()) << "replace: no Table 1 built-ins";
  const std::string file = ::testing::TempDir() + "graph_scene.json";
  j["cell_types"][0]["graph"] = kScenes + "graphs/table1.json";  // absolute: any folder
  { std::ofstream(file) << j.dump(); }
  auto spec = read_scene_spec_file(file);
  ASSERT_TRUE(spec.has_value()) << spec.error().message();
  ASSERT_TRUE(spec->cell_types[0].graph.has_value());
  EXPECT_TRUE(spec->cell_types[0].graph->loaded);
  EXPECT_TRUE(get_parameter(*spec, "cell_types/epithelial/graph/stress_over/level").has_value());
}

// ---- errors: a JSON pointer, the node id and the port

/// A one-type scene of two centre-based cells (x = 0 and x = 20) with a field and `graph` inline.
json scene_with(const json& graph, const std::string& mode = "add") {
  json j = json::parse(R"({"boodle_scene": 1, "damping_per_s": 5,
    "fields": [{"name": "m", "origin_um": [-20, -20, -20], "spacing_um": 5, "dims": [12, 12, 12],
                "diffusion_um2_per_s": 0}],
    "cell_types": [{"name": "a", "particles": 1, "max_clusters": 0}],
    "cells": [{"type": "a", "position_um": [0, 0, 0]}, {"type": "a", "position_um": [20, 0, 0]}]})");
  j["cell_types"][0]["graph"] = graph;
  j["cell_types"][0]["graph_mode"] = mode;
  return j;
}
/// A graph of `nodes` and `edges` (arrays; a single node or edge may be given bare, as brace
/// initialisation of one object makes the object, not an array of it).
json graph_of(const json& nodes, const json& edges = json::array()) {
  auto list = [](const json& x) { return x.is_object() ? json::array({x}) : x; };
  return {{"boodle_graph", 1}, {"nodes", list(nodes)}, {"edges", list(edges)}};
}
json edge(const char* a, const char* pa, const char* b, const char* pb) {
  return {{"from", {a, pa}}, {"to", {b, pb}}};
}
Error compile_error(const json& scene) {
  auto m = compile_scene(scene, "scene.json");
  EXPECT_FALSE(m.has_value());
  return m ? Error{} : m.error();
}
/// The error names `where` exactly and `what` contains `part`.
void expect_error(const json& scene, const std::string& where, const std::string& part) {
  const Error e = compile_error(scene);
  EXPECT_EQ(e.where, where) << e.message();
  EXPECT_NE(e.what.find(part), std::string::npos) << e.message();
}

TEST(SimGraph, ReaderErrorsArePointers) {
  json g = graph_of({{{"id", "t"}, {"type", "threshold"}, {"params", {{"level", json::array()}}}}});
  expect_error(scene_with(g), "scene.json#/cell_types/0/graph/nodes/0/params/level", "is array");
  g = graph_of(json::array());
  g["boodle_graph"] = 2;
  expect_error(scene_with(g), "scene.json#/cell_types/0/graph/boodle_graph", "version 2");
  g = graph_of({{{"id", "t"}, {"type", "die"}, {"colour", "red"}}});
  expect_error(scene_with(g), "scene.json#/cell_types/0/graph/nodes/0/colour", "unknown key");
  g = graph_of({{{"id", "t"}, {"type", "die"}}}, {{{"from", {"t"}}, {"to", {"t", "when"}}}});
  expect_error(scene_with(g), "scene.json#/cell_types/0/graph/edges/0/from", "node id, port");
  // A graph file's errors name the file.
  const std::string file = ::testing::TempDir() + "bad_graph.json";
  {
    std::ofstream(file) << R"({"boodle_graph": 1, "nodes": [{"id": "g", "type": "grow",
        "params": {"rate": {"value": 1, "gene": {"range": [0]}}}}]})";
  }
  auto read = read_graph_file(file);
  ASSERT_FALSE(read.has_value());
  EXPECT_EQ(read.error().where, file + "#/nodes/0/params/rate/gene/range");
  json j = scene_with("no/such/graph.json");
  expect_error(j, "scene.json#/cell_types/0/graph", "cannot read the graph");
}

TEST(SimGraph, CompilerErrorsNameNodeAndPort) {
  const std::string at = "scene.json#/cell_types/0/graph";
  json die = {{"id", "d"}, {"type", "die"}};
  expect_error(scene_with(graph_of({{{"id", "n"}, {"type", "teleport"}}})), at + "/nodes/0/type",
               "node 'n': unknown node type 'teleport'");
  expect_error(scene_with(graph_of({{{"id", "n"}, {"type", "die"}, {"version", 2}}})),
               at + "/nodes/0/version", "node 'n': type 'die' has no version 2");
  expect_error(scene_with(graph_of({die, die})), at + "/nodes/1/id", "node 'd': duplicate id");
  // Port types: a cell type is not a number.
  json cell = {{"id", "c"}, {"type", "cell"}};
  json sum = {{"id", "sum"}, {"type", "add"}, {"params", {{"b", 1}}}};
  expect_error(scene_with(graph_of({cell, sum}, {edge("c", "type", "sum", "a")})), at + "/nodes/1",
               "node 'sum', port 'a': a cell type output");
  // An event is not a bool, nor a bool an event.
  json tick = {{"id", "tick"}, {"type", "on_tick"}};
  expect_error(scene_with(graph_of({tick, die}, {edge("tick", "out", "d", "when")})),
               at + "/nodes/1", "node 'd', port 'when': an event output");
  expect_error(
      scene_with(graph_of({{{"id", "t"}, {"type", "threshold"}, {"params", {{"level", 1}}}}, die},
                          {edge("t", "out", "d", "when")})),
      at + "/nodes/0", "node 't', port 'x': unconnected required input");
  expect_error(scene_with(graph_of({sum, die}, {edge("sum", "out", "d", "nope")})),
               at + "/edges/0/to", "node 'd' has no input 'nope'");
  expect_error(scene_with(graph_of({sum, die}, {edge("ghost", "out", "d", "when")})),
               at + "/edges/0/from", "no node 'ghost'");
  expect_error(scene_with(graph_of({{{"id", "g"}, {"type", "grow"}, {"params", {{"rate", 20}}}}})),
               at + "/nodes/0/params/rate", "node 'g', port 'rate': value 20 is out of range");
  expect_error(scene_with(graph_of({{{"id", "g"}, {"type", "grow"}, {"params", {{"speed", 1}}}}})),
               at + "/nodes/0/params/speed", "unknown parameter");
  expect_error(
      scene_with(graph_of({{{"id", "x"}, {"type", "divide"}, {"params", {{"axis", "sideways"}}}}})),
      at + "/nodes/0/params/axis", "no choice 'sideways'");
  expect_error(scene_with(graph_of(
                   {{{"id", "e"}, {"type", "emit"}, {"params", {{"rate", 1}, {"field", "q"}}}}})),
               at + "/nodes/0/params/field", "no field 'q'");
  // Division events exist in the act phase only.
  json born = {{"id", "born"}, {"type", "on_division"}, {"params", {{"role", "daughter"}}}};
  expect_error(scene_with(graph_of({born, die}, {edge("born", "out", "d", "trigger")})),
               at + "/nodes/0", "node 'born', port 'out': division events exist only in the act");
}

TEST(SimGraph, CyclesPassOnlyThroughStateNodes) {
  json a = {{"id", "a"}, {"type", "add"}, {"params", {{"b", 1}}}};
  json b = {{"id", "b"}, {"type", "add"}, {"params", {{"b", 1}}}};
  json st = {{"id", "s"}, {"type", "state"}};
  const Error e = compile_error(
      scene_with(graph_of({a, b, st}, {edge("a", "out", "b", "a"), edge("b", "out", "a", "a"),
                                       edge("b", "out", "s", "value")})));
  EXPECT_NE(e.what.find("is on a cycle"), std::string::npos) << e.message();
  EXPECT_NE(e.where.find("/graph/nodes/"), std::string::npos) << e.message();
  // a <- s, s <- a: through the state node, so allowed.
  auto m = compile_scene(
      scene_with(graph_of({a, st}, {edge("s", "out", "a", "a"), edge("a", "out", "s", "value")})),
      "scene.json");
  EXPECT_TRUE(m.has_value()) << m.error().message();
}

// Non-finite values and hostile sizes, from code (JSON has no NaN).
TEST(SimGraph, NonFiniteAndHugeGraphsAreErrors) {
  SceneSpec spec =
      *read_scene_spec(scene_with(graph_of({{{"id", "k"}, {"type", "constant"}}})), "scene.json");
  GraphSpec& g = *spec.cell_types[0].graph;
  g.nodes[0].params.push_back({"value", std::nan(""), std::nullopt, false, std::nullopt});
  auto m = compile(spec);
  ASSERT_FALSE(m.has_value());
  EXPECT_EQ(m.error().where, "scene.json#/cell_types/0/graph/nodes/0/params/value");
  EXPECT_NE(m.error().what.find("node 'k', port 'value'"), std::string::npos);
  // A deep chain compiles (nothing recursive), a graph past the node limit is refused.
  spec.max_cells = 1000;  // registers are reserved for max_cells cells
  g.nodes.clear();
  g.nodes.push_back({"n0", "constant", 1, {}, {0, 0}});
  for (int k = 1; k < 4000; ++k) {
    g.nodes.push_back(
        {"n" + std::to_string(k), "add", 1, {{"b", 1, std::nullopt, false, std::nullopt}}, {0, 0}});
    g.edges.push_back({"n" + std::to_string(k - 1), "out", "n" + std::to_string(k), "a"});
  }
  g.nodes.push_back({"s", "state", 1, {}, {0, 0}});
  g.edges.push_back({"n3999", "out", "s", "value"});
  m = compile(spec);
  ASSERT_TRUE(m.has_value()) << m.error().message();
  EXPECT_GE(m->types[0].graph.instructions(), 4000u);
  for (int k = 0; k < 200; ++k)
    g.nodes.push_back({"x" + std::to_string(k), "on_tick", 1, {}, {0, 0}});
  m = compile(spec);
  ASSERT_FALSE(m.has_value());
  EXPECT_NE(m.error().what.find("nodes"), std::string::npos) << m.error().message();
}

// ---- the executor

/// Steps a compiled scene; returns the world.
World stepped(const json& scene, int steps, int threads = 1) {
  auto model = compile_scene(scene, "scene.json");
  EXPECT_TRUE(model.has_value()) << (model ? "" : model.error().message());
  World world = make_world(*model, 1);
  ParallelFor pool(threads);
  StepContext ctx{&pool};
  for (int s = 0; s < steps; ++s) step(*model, world, ctx);
  return world;
}

json node(const std::string& id, const std::string& type, const json& params = json::object()) {
  return {{"id", id}, {"type", type}, {"params", params}};
}

// A state register keeps a value across steps (the only cycle): a counter.
TEST(SimGraph, StateRegisterCountsSteps) {
  const json g = graph_of({node("s", "state", {{"initial", 2}}), node("inc", "add", {{"b", 1}})},
                          {edge("s", "out", "inc", "a"), edge("inc", "out", "s", "value")});
  const World w = stepped(scene_with(g), 10);
  ASSERT_EQ(w.cells.size(), 2u);
  EXPECT_EQ(w.cells.attributes[0], 12.0f);
  EXPECT_EQ(w.cells.attributes[1], 12.0f);
}

// Each math node once, its result kept in a state register.
TEST(SimGraph, MathAndLogicNodes) {
  json nodes = json::array(), edges = json::array();
  int k = 0;
  auto keep = [&](const std::string& id, const std::string& port = "out") {
    const std::string s = "keep" + std::to_string(k++);
    nodes.push_back(node(s, "state"));
    edges.push_back(edge(id.c_str(), port.c_str(), s.c_str(), "value"));
  };
  auto as_number = [&](const std::string& id) {  // bool -> 1 / 0
    nodes.push_back(node(id + "_n", "select", {{"a", 1}, {"b", 0}}));
    edges.push_back(edge(id.c_str(), "out", (id + "_n").c_str(), "cond"));
    keep(id + "_n");
  };
  nodes.push_back(node("sub", "sub", {{"a", 7}, {"b", 2}}));
  keep("sub");  // 5
  nodes.push_back(node("div", "div", {{"a", 7}, {"b", 2}}));
  keep("div");  // 3.5
  nodes.push_back(node("min", "min", {{"a", 7}, {"b", 2}}));
  keep("min");  // 2
  nodes.push_back(node("max", "max", {{"a", 7}, {"b", 2}}));
  keep("max");  // 7
  nodes.push_back(node("clamp", "clamp", {{"lo", 0}, {"hi", 2}}));
  nodes.push_back(node("five", "constant", {{"value", 5}}));
  edges.push_back(edge("five", "out", "clamp", "x"));
  keep("clamp");  // 2
  nodes.push_back(node("smooth", "smoothstep", {{"edge0", 0}, {"edge1", 10}}));
  edges.push_back(edge("five", "out", "smooth", "x"));
  keep("smooth");  // 0.5
  nodes.push_back(node("lt", "compare", {{"op", "<"}, {"b", 6}}));
  edges.push_back(edge("five", "out", "lt", "a"));
  as_number("lt");  // 1
  nodes.push_back(node("not", "not"));
  edges.push_back(edge("lt", "out", "not", "a"));
  nodes.push_back(node("or", "or"));
  edges.push_back(edge("lt", "out", "or", "a"));
  edges.push_back(edge("not", "out", "or", "b"));
  as_number("or");  // 1
  nodes.push_back(node("and", "and"));
  edges.push_back(edge("lt", "out", "and", "a"));
  edges.push_back(edge("not", "out", "and", "b"));
  as_number("and");  // 0
  nodes.push_back(node("cell", "cell"));
  nodes.push_back(node("split", "vec3_split"));
  edges.push_back(edge("cell", "position", "split", "v"));
  keep("split", "x");  // 0 and 20
  nodes.push_back(node("len", "length"));
  edges.push_back(edge("cell", "position", "len", "v"));
  keep("len");  // 0 and 20
  nodes.push_back(node("is_a", "is_type", {{"type", "a"}}));
  edges.push_back(edge("cell", "type", "is_a", "type"));
  as_number("is_a");  // 1
  nodes.push_back(node("rnd", "random"));
  keep("rnd");
  const World w = stepped(scene_with(graph_of(nodes, edges)), 1);
  const std::size_t stride = w.cells.attributes.size() / w.cells.size();
  const float expected[] = {5, 3.5f, 2, 7, 2, 0.5f, 1, 1, 0, 0, 0, 1};
  for (std::size_t i = 0; i < std::size(expected); ++i)
    EXPECT_EQ(w.cells.attributes[i], expected[i]) << i;
  EXPECT_NEAR(w.cells.attributes[stride + 9], 20.0f, 0.5f);   // the second cell's x
  EXPECT_NEAR(w.cells.attributes[stride + 10], 20.0f, 0.5f);  // and distance from 0
  const float r0 = w.cells.attributes[12], r1 = w.cells.attributes[stride + 12];
  EXPECT_GE(r0, 0.0f);
  EXPECT_LT(r0, 1.0f);
  EXPECT_NE(r0, r1) << "cells draw from their own streams";
}

// Die and divide go through the engine's requests; division events reach the act phase.
TEST(SimGraph, ActionsAndDivisionEvents) {
  json nodes = {node("cell", "cell"),
                node("split", "vec3_split"),
                node("far", "threshold", {{"level", 10}}),
                node("die", "die"),
                node("divide", "divide", {{"axis", "random"}}),
                node("mother", "on_division", {{"role", "mother"}}),
                node("daughter", "on_division", {{"role", "daughter"}}),
                node("m", "state", {{"on_division", "reset"}}),
                node("d", "state"),
                node("one", "constant", {{"value", 1}})};
  json edges = {edge("cell", "position", "split", "v"), edge("split", "x", "far", "x"),
                edge("far", "out", "die", "when"),      edge("one", "out", "m", "value"),
                edge("mother", "out", "m", "trigger"),  edge("one", "out", "d", "value"),
                edge("daughter", "out", "d", "trigger")};
  const World w = stepped(scene_with(graph_of(nodes, edges)), 1);
  // The cell at x = 20 died; the other divided into a mother (m = 1) and a daughter (d = 1).
  ASSERT_EQ(w.cells.size(), 2u);
  EXPECT_EQ(w.deaths, 1u);
  EXPECT_EQ(w.divisions, 1u);
  EXPECT_EQ(w.cells.attributes[0] + w.cells.attributes[2], 1.0f);  // m
  EXPECT_EQ(w.cells.attributes[1] + w.cells.attributes[3], 1.0f);  // d
  EXPECT_EQ(w.cells.attributes[0], 1.0f) << "dense 0 is the mother";
}

// A state register that resets on division starts daughter B at its initial value; one that
// copies keeps the mother's. Both count steps; the cells divide in step 3.
TEST(SimGraph, StateRegistersOnDivision) {
  json nodes = {node("reset", "state", {{"on_division", "reset"}}),
                node("copy", "state", {{"on_division", "copy"}}),
                node("inc_r", "add", {{"b", 1}}),
                node("inc_c", "add", {{"b", 1}}),
                node("third", "compare", {{"op", "=="}, {"b", 2}}),
                node("divide", "divide")};
  json edges = {edge("reset", "out", "inc_r", "a"), edge("inc_r", "out", "reset", "value"),
                edge("copy", "out", "inc_c", "a"),  edge("inc_c", "out", "copy", "value"),
                edge("copy", "out", "third", "a"),  edge("third", "out", "divide", "when")};
  json scene = scene_with(graph_of(nodes, edges));
  scene["cells"].erase(1);
  const World w = stepped(scene, 5);
  ASSERT_EQ(w.cells.size(), 2u);
  EXPECT_EQ(w.divisions, 1u);
  EXPECT_EQ(w.cells.attributes[0], 5.0f);  // mother: reset, copy
  EXPECT_EQ(w.cells.attributes[1], 5.0f);
  EXPECT_EQ(w.cells.attributes[2], 3.0f);  // daughter: reset in step 3, then counted 3 times
  EXPECT_EQ(w.cells.attributes[3], 5.0f);
}

double field_total(const World& w) {
  double t = 0;
  for (double v : w.fields[0].value) t += v;
  return t;
}

// "add" runs the graph beside the Table 1 keys' behaviours, "replace" instead of them.
TEST(SimGraph, AddAndReplaceModes) {
  const json g = graph_of({node("emit", "emit", {{"rate", 3}})});
  json builtin = scene_with(g);
  builtin["cell_types"][0].erase("graph");
  builtin["cell_types"][0].erase("graph_mode");
  builtin["cell_types"][0]["emission_rate"] = 5;
  json add = scene_with(g, "add"), replace = scene_with(g, "replace");
  add["cell_types"][0]["emission_rate"] = 5;
  replace["cell_types"][0]["emission_rate"] = 5;
  EXPECT_NEAR(field_total(stepped(builtin, 1)), 2 * 5.0, 1e-9);
  EXPECT_NEAR(field_total(stepped(add, 1)), 2 * 8.0, 1e-9);
  EXPECT_NEAR(field_total(stepped(replace, 1)), 2 * 3.0, 1e-9);
}

// ---- the second set of nodes: neighbours, bonds and their events, grey values, migration,
// change of type, division along the gradient

namespace second_set {

/// The scene of scene_with, its cells at (-4, 0, 0) and (4, 0, 0) (touching, within the cohesion
/// distance of 12 um: a bond forms in the first step) and a third far away.
json touching_scene(const json& graph) {
  json s = scene_with(graph);
  s["cell_types"][0]["max_clusters"] = 1;
  s["cohesion_compliance"] = 1;  // a soft bond, which a migration can break
  s["cells"] = json::parse(R"([{"type": "a", "position_um": [-4, 0, 0]},
    {"type": "a", "position_um": [4, 0, 0]}, {"type": "a", "position_um": [0, 60, 0]}])");
  return s;
}

/// The value `port` of node `from` kept in state `id` each step.
void keep(json& nodes, json& edges, const std::string& id, const char* from, const char* port) {
  nodes.push_back(node(id, "state"));
  edges.push_back(edge(from, port, id.c_str(), "value"));
}

/// Counts in state `id` the steps in which event node `event` fired.
void count(json& nodes, json& edges, const std::string& id, const std::string& event) {
  nodes.push_back(node(id, "state"));
  nodes.push_back(node(id + "_inc", "add", {{"b", 1}}));
  edges.push_back(edge(id.c_str(), "out", (id + "_inc").c_str(), "a"));
  edges.push_back(edge((id + "_inc").c_str(), "out", id.c_str(), "value"));
  edges.push_back(edge(event.c_str(), "out", id.c_str(), "trigger"));
}

// Contact begin fires in the step a cell first has a neighbour, not in every step it has one:
// the touching pair fires once in 5 steps, the far cell never; after migrating apart and
// (pulled back by nothing) staying apart, no second event.
TEST(SimGraph, ContactBeginFiresOncePerContact) {
  json nodes = {node("began", "on_contact_begin")}, edges = json::array();
  count(nodes, edges, "n_began", "began");
  const World still = stepped(touching_scene(graph_of(nodes, edges)), 5);
  ASSERT_EQ(still.cells.size(), 3u);
  std::size_t stride = still.cells.attributes.size() / 3;
  EXPECT_EQ(still.cells.attributes[0], 1.0f);
  EXPECT_EQ(still.cells.attributes[stride], 1.0f);
  EXPECT_EQ(still.cells.attributes[2 * stride], 0.0f);
  nodes.push_back(node("cell", "cell"));
  nodes.push_back(node("go", "migrate", {{"speed_um_per_s", 1000}}));
  edges.push_back(edge("cell", "position", "go", "direction"));
  const World apart = stepped(touching_scene(graph_of(nodes, edges)), 12);
  stride = apart.cells.attributes.size() / 3;
  EXPECT_GT(apart.cells.cx[1] - apart.cells.cx[0], 80.0f);
  EXPECT_EQ(apart.cells.attributes[0], 1.0f);
  EXPECT_EQ(apart.cells.attributes[stride], 1.0f);
}

TEST(SimGraph, NeighbourAndBondCounts) {
  json nodes = {node("cell", "cell")}, edges = json::array();
  keep(nodes, edges, "nb", "cell", "neighbour_count");
  keep(nodes, edges, "bonds", "cell", "bond_count");
  const World w = stepped(touching_scene(graph_of(nodes, edges)), 1);
  ASSERT_EQ(w.cells.size(), 3u);
  const std::size_t stride = w.cells.attributes.size() / 3;
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(w.cells.attributes[i * stride], 1.0f) << "cell " << i << " touches the other";
    EXPECT_EQ(w.cells.attributes[i * stride + 1], 1.0f) << "and is bonded to it";
  }
  EXPECT_EQ(w.cells.attributes[2 * stride], 0.0f);
  EXPECT_EQ(w.cells.attributes[2 * stride + 1], 0.0f);
}

// The touching cells bond in step 1, then migrate apart (away from the origin, at the largest
// speed) until the bond breaks: each fires on_bond_formed once and on_bond_broken once.
TEST(SimGraph, BondEventsAndMigration) {
  json nodes = {node("formed", "on_bond_formed"), node("broken", "on_bond_broken"),
                node("cell", "cell"), node("go", "migrate", {{"speed_um_per_s", 1000}})};
  json edges = {edge("cell", "position", "go", "direction")};
  count(nodes, edges, "n_formed", "formed");
  count(nodes, edges, "n_broken", "broken");
  const World w = stepped(touching_scene(graph_of(nodes, edges)), 8);
  ASSERT_EQ(w.cells.size(), 3u);
  EXPECT_EQ(w.bonds_formed, 1u);
  EXPECT_EQ(w.bonds_broken, 1u);
  const std::size_t stride = w.cells.attributes.size() / 3;
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(w.cells.attributes[i * stride], 1.0f) << "formed, cell " << i;
    EXPECT_EQ(w.cells.attributes[i * stride + 1], 1.0f) << "broken, cell " << i;
  }
  EXPECT_EQ(w.cells.attributes[2 * stride], 0.0f);
  EXPECT_LT(w.cells.cx[0], -40.0f);
  EXPECT_GT(w.cells.cx[1], 40.0f);
  EXPECT_NEAR(w.cells.cy[0], 0.0f, 1e-3f);
  EXPECT_GT(w.cells.cy[2], 60.0f) << "the far cell migrates along +y";
}

// A free cell pulled along +y at 5 um/s reaches that speed against the drag (as the built-in
// migration's pull); a zero direction does nothing.
TEST(SimGraph, MigrateAtSpeed) {
  // The direction is the cell's position, (0, 1, 0) at the start, and stays along +y.
  json nodes = {node("cell", "cell"), node("go", "migrate", {{"speed_um_per_s", 5}})};
  json s = scene_with(graph_of(nodes, edge("cell", "position", "go", "direction")));
  s["cells"] = json::parse(R"([{"type": "a", "position_um": [0, 1, 0]}])");
  const World w = stepped(s, 240);  // 4 s: the speed settles within 1 / damping (0.2 s)
  const float moved = w.cells.cy[0] - 1.0f;
  EXPECT_GT(moved, 5.0f * 3.5f);
  EXPECT_LT(moved, 5.0f * 4.0f + 0.5f);
  EXPECT_NEAR(w.cells.cx[0], 0.0f, 1e-3f);
}

TEST(SimGraph, GreyValueAtTheCentre) {
  GreyVolume g;
  g.origin_um = {-20, -20, -20};
  g.spacing_um = {10, 10, 10};
  g.dims = {5, 5, 5};
  g.value.resize(125);
  for (int k = 0; k < 5; ++k)
    for (int j = 0; j < 5; ++j)
      for (int i = 0; i < 5; ++i) g.value[static_cast<std::size_t>(i + 5 * (j + 5 * k))] = float(i * 100);
  EXPECT_FLOAT_EQ(g.sample({0, 0, 0}), 200.0f);
  EXPECT_FLOAT_EQ(g.sample({5, 3, -7}), 250.0f) << "trilinear between voxel centres";
  EXPECT_FLOAT_EQ(g.sample({22, 0, 0}), 400.0f) << "the edge voxel out to the face";
  EXPECT_EQ(g.sample({26, 0, 0}), 0.0f) << "nothing was scanned beyond the face";

  json nodes = {node("grey", "grey")}, edges = json::array();
  keep(nodes, edges, "g", "grey", "value");
  auto model = compile_scene(scene_with(graph_of(nodes, edges)), "scene.json");
  ASSERT_TRUE(model.has_value()) << model.error().message();
  EXPECT_TRUE(model->types[0].graph.samples_grey);
  World w = make_world(*model, 1);
  ParallelFor pool(1);
  StepContext ctx{&pool};
  step(*model, w, ctx);
  EXPECT_EQ(w.cells.attributes[0], 0.0f) << "no volume: 0";
  model->grey = std::make_shared<GreyVolume>(g);
  step(*model, w, ctx);
  const std::size_t stride = w.cells.attributes.size() / 2;
  EXPECT_NEAR(w.cells.attributes[0], 200.0f, 1.0f);          // cell at x = 0
  EXPECT_NEAR(w.cells.attributes[stride], 400.0f, 1.0f);     // cell at x = 20
}

// The cell right of x = 10 becomes type b (its behaviours and graph from then on); a type of
// another particle count is a compile error at the node.
TEST(SimGraph, ChangeType) {
  json nodes = {node("cell", "cell"), node("split", "vec3_split"),
                node("right", "threshold", {{"level", 10}}),
                node("become", "change_type", {{"type", "b"}})};
  json edges = {edge("cell", "position", "split", "v"), edge("split", "x", "right", "x"),
                edge("right", "out", "become", "when")};
  json s = scene_with(graph_of(nodes, edges));
  s["cell_types"].push_back({{"name", "b"}, {"particles", 1}, {"max_clusters", 0},
                             {"emission_rate", 2}});
  const World w = stepped(s, 2);
  ASSERT_EQ(w.cells.size(), 2u);
  EXPECT_EQ(w.cells.type[0], 0u);
  EXPECT_EQ(w.cells.type[1], 1u);
  EXPECT_NEAR(field_total(w), 2.0, 1e-9) << "the new type emits from the next step";
  s["cell_types"][1]["particles"] = 12;
  expect_error(s, "scene.json#/cell_types/0/graph/nodes/3/params/type", "12 particles");
}

// A cell divides along the gradient of its field (here along y), not a random axis.
TEST(SimGraph, DivideAlongTheGradient) {
  auto daughters = [](const char* axis) {
    json g = graph_of({node("split", "divide", {{"axis", axis}})});
    json s = scene_with(g);
    s["cells"].erase(1);
    auto model = compile_scene(s, "scene.json");
    EXPECT_TRUE(model.has_value()) << (model ? "" : model.error().message());
    World w = make_world(*model, 1);
    const FieldSpec& f = model->fields[0];
    for (int k = 0; k < f.dims[2]; ++k)  // amount rising along y
      for (int j = 0; j < f.dims[1]; ++j)
        for (int i = 0; i < f.dims[0]; ++i)
          w.fields[0].value[static_cast<std::size_t>(i + f.dims[0] * (j + f.dims[1] * k))] = j;
    ParallelFor pool(1);
    StepContext ctx{&pool};
    step(*model, w, ctx);
    EXPECT_EQ(w.cells.size(), 2u);
    return std::array<float, 3>{w.cells.cx[1] - w.cells.cx[0], w.cells.cy[1] - w.cells.cy[0],
                                w.cells.cz[1] - w.cells.cz[0]};
  };
  const auto d = daughters("gradient");
  EXPECT_GT(std::abs(d[1]), 1.0f);
  EXPECT_NEAR(d[0], 0.0f, 1e-4f);
  EXPECT_NEAR(d[2], 0.0f, 1e-4f);
  const auto r = daughters("random");
  EXPECT_GT(std::abs(r[0]) + std::abs(r[2]), 1e-2f) << "a random axis is not along y";
}

}  // namespace second_set

// ---- hot swap

/// A counter in state `id` (from `initial`, +1 each step).
json counter(json& nodes, json& edges, const std::string& id, double initial = 0) {
  nodes.push_back(node(id, "state", {{"initial", initial}}));
  nodes.push_back(node(id + "_inc", "add", {{"b", 1}}));
  edges.push_back(edge(id.c_str(), "out", (id + "_inc").c_str(), "a"));
  edges.push_back(edge((id + "_inc").c_str(), "out", id.c_str(), "value"));
  return nodes;
}

GraphProgram compiled_for(const Model& m, const json& graph) {
  auto g = read_graph(graph, "swap.json");
  EXPECT_TRUE(g.has_value()) << (g ? "" : g.error().message());
  auto p = compile_graph_for(m, 0, *g);
  EXPECT_TRUE(p.has_value()) << (p ? "" : p.error().message());
  return *p;
}

// Swapped between steps 5 and 6, the cells keep "steps" (same id) and start "extra" at its
// initial value; "gone" is dropped. Swapping in the same graph changes nothing: the state hash
// is that of the run without a swap, which also holds with the migration behaviour's attributes
// before the graph's states in the row.
TEST(SimGraph, HotSwapKeepsRegistersByNodeId) {
  json n1 = json::array(), e1 = json::array();
  counter(n1, e1, "gone", 100);
  counter(n1, e1, "steps");
  json scene = scene_with(graph_of(n1, e1));
  scene["cell_types"][0]["behaviours"] = {{{"name", "migration"}}};
  auto model = compile_scene(scene, "scene.json");
  ASSERT_TRUE(model.has_value()) << model.error().message();
  const std::uint32_t base = model->types[0].graph.state_offset;
  EXPECT_EQ(base, 3u) << "migration's direction comes first";
  World w = make_world(*model, 1), same = w, plain = w;
  Model same_model = *model, plain_model = *model;
  ParallelFor pool(1);
  StepContext ctx{&pool};
  for (int s = 0; s < 5; ++s) {
    step(*model, w, ctx);
    step(same_model, same, ctx);
    step(plain_model, plain, ctx);
  }
  json n2 = json::array(), e2 = json::array();
  counter(n2, e2, "extra", 7);
  counter(n2, e2, "steps");
  ASSERT_TRUE(swap_graph(*model, w, 0, compiled_for(*model, graph_of(n2, e2))));
  ASSERT_TRUE(swap_graph(same_model, same, 0, compiled_for(same_model, graph_of(n1, e1))));
  for (int s = 0; s < 3; ++s) {
    step(*model, w, ctx);
    step(same_model, same, ctx);
    step(plain_model, plain, ctx);
  }
  EXPECT_EQ(state_hash(same), state_hash(plain));
  const std::size_t stride = model->attribute_stride;
  for (std::size_t i = 0; i < w.cells.size(); ++i) {
    const float* row = &w.cells.attributes[i * stride];
    const float* before = &plain.cells.attributes[i * stride];
    EXPECT_EQ(row[base], 10.0f) << "extra: 7, then 3 steps";
    EXPECT_EQ(row[base + 1], 8.0f) << "steps: kept across the swap";
    for (std::uint32_t k = 0; k < base; ++k) EXPECT_EQ(row[k], before[k]) << "migration";
  }
  // A graph with more states grows the row; cells of the type keep their counts.
  json n3 = json::array(), e3 = json::array();
  for (const char* id : {"a", "b", "c", "steps"}) counter(n3, e3, id);
  ASSERT_TRUE(swap_graph(*model, w, 0, compiled_for(*model, graph_of(n3, e3))));
  EXPECT_EQ(model->attribute_stride, base + 4);
  step(*model, w, ctx);
  EXPECT_EQ(w.cells.attributes[base + 3], 9.0f);
  EXPECT_EQ(w.cells.attributes[base], 1.0f);
  EXPECT_FALSE(swap_graph(*model, w, 5, GraphProgram{}));
}

}  // namespace
}  // namespace boodle::sim
