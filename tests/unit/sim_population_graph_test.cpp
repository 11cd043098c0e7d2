// Population-rule graphs (docs/graphs.md, "Population-rule graphs"): the compiler's checks for
// the second graph kind (errors naming the node and the port), and the per-candidate evaluator:
// grey thresholds in double, position, voxel count, skip, and random draws keyed by the
// candidate.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>

#include "boodle/sim/graph.hpp"
#include "boodle/sim/population_graph.hpp"
#include "boodle/sim/scene.hpp"
#include "boodle/sim/spec.hpp"

namespace boodle::sim {
namespace {

using json = nlohmann::json;

const std::vector<std::string> kTypes = {"epithelium", "mesenchyme"};

/// A population graph of `nodes` and `edges` (JSON text of the arrays' contents).
Expected<GraphSpec> graph(const std::string& nodes, const std::string& edges,
                          const std::string& kind = "\"population\"") {
  return read_graph(json::parse(R"({"boodle_graph": 1, "kind": )" + kind + R"(, "nodes": [)" +
                                nodes + R"(], "edges": [)" + edges + "]}"),
                    "g.json");
}

Expected<GraphProgram> compiled(const std::string& nodes, const std::string& edges) {
  auto g = graph(nodes, edges);
  EXPECT_TRUE(g) << g.error().message();
  return compile_population_graph(*g, kTypes);
}

/// Nodes and edges that place type `a` where the bool output `cond` (node.port) holds, else
/// type `b` (a name or "skip"); appended to a graph's own nodes and edges.
struct Pick {
  std::string nodes, edges;
};
Pick pick(const std::string& cond_node, const std::string& cond_port, const std::string& a,
          const std::string& b) {
  return {R"(, {"id": "ta", "type": "cell_type", "params": {"type": ")" + a + R"("}},
    {"id": "tb", "type": "cell_type", "params": {"type": ")" +
              b + R"("}},
    {"id": "pick", "type": "select_type"}, {"id": "place", "type": "place"})",
          R"(, {"from": [")" + cond_node + R"(", ")" + cond_port + R"("], "to": ["pick", "cond"]},
    {"from": ["ta", "out"], "to": ["pick", "a"]}, {"from": ["tb", "out"], "to": ["pick", "b"]},
    {"from": ["pick", "out"], "to": ["place", "type"]})"};
}

/// candidate.mean_grey < 1900.1 -> epithelium, else mesenchyme.
const Pick kSplitPick = pick("light", "out", "epithelium", "mesenchyme");
const std::string kSplitNodes = R"({"id": "c", "type": "candidate"},
  {"id": "light", "type": "compare", "params": {"op": "<", "b": 1900.1}})" +
                                kSplitPick.nodes;
const std::string kSplitEdges =
    R"({"from": ["c", "mean_grey"], "to": ["light", "a"]})" + kSplitPick.edges;

PopulationCandidate grey(double g) { return {g, {0, 0, 0}, 10, 0}; }

TEST(PopulationGraph, PicksTypesByGreyInDouble) {
  auto p = compiled(kSplitNodes, kSplitEdges);
  ASSERT_TRUE(p) << p.error().message();
  EXPECT_EQ(p->kind, GraphKind::kPopulation);
  PopulationGraphRunner run(*p, 1);
  EXPECT_EQ(run.classify(grey(100)), 0);
  // 1900.1 is no float: the threshold is kept in double, as the JSON rules' ranges are.
  EXPECT_EQ(run.classify(grey(1900.0999999)), 0);
  EXPECT_EQ(run.classify(grey(1900.1)), 1);
  EXPECT_EQ(run.classify(grey(std::nan(""))), 1);  // compare is false for NaN
}

TEST(PopulationGraph, PositionVoxelCountAndSkip) {
  // Below the plane z = 0 and with at least 5 voxels: mesenchyme; else skip.
  const Pick both = pick("both", "out", "mesenchyme", "skip");
  auto p = compiled(R"(
    {"id": "c", "type": "candidate"},
    {"id": "xyz", "type": "vec3_split"},
    {"id": "low", "type": "compare", "params": {"op": "<", "b": 0}},
    {"id": "many", "type": "threshold", "params": {"level": 5}},
    {"id": "both", "type": "and"})" +
                        both.nodes,
                    R"(
    {"from": ["c", "position"], "to": ["xyz", "v"]},
    {"from": ["xyz", "z"], "to": ["low", "a"]},
    {"from": ["c", "voxel_count"], "to": ["many", "x"]},
    {"from": ["low", "out"], "to": ["both", "a"]},
    {"from": ["many", "out"], "to": ["both", "b"]})" +
                        both.edges);
  ASSERT_TRUE(p) << p.error().message();
  PopulationGraphRunner run(*p, 1);
  EXPECT_EQ(run.classify({0, {0, 0, -3}, 5, 0}), 1);
  EXPECT_EQ(run.classify({0, {0, 0, 3}, 5, 0}), kSkipCandidate);
  EXPECT_EQ(run.classify({0, {0, 0, -3}, 4, 0}), kSkipCandidate);
}

TEST(PopulationGraph, RandomIsKeyedByTheCandidateAndTheSeed) {
  const Pick half = pick("half", "out", "epithelium", "mesenchyme");
  auto p = compiled(R"({"id": "draw", "type": "random"},
    {"id": "half", "type": "compare", "params": {"op": "<", "b": 0.5}})" +
                        half.nodes,
                    R"({"from": ["draw", "out"], "to": ["half", "a"]})" + half.edges);
  ASSERT_TRUE(p) << p.error().message();
  PopulationGraphRunner a(*p, 7), b(*p, 7), other_seed(*p, 8);
  std::vector<std::int32_t> forward, seeds;
  int epithelium = 0;
  for (std::uint64_t k = 0; k < 400; ++k) {
    forward.push_back(a.classify({0, {}, 1, k}));
    seeds.push_back(other_seed.classify({0, {}, 1, k}));
    epithelium += forward.back() == 0 ? 1 : 0;
  }
  // The same candidates in reverse order get the same types: draws depend on the key only.
  for (std::uint64_t k = 400; k-- > 0;) EXPECT_EQ(b.classify({0, {}, 1, k}), forward[k]);
  EXPECT_NE(forward, seeds);
  EXPECT_GT(epithelium, 150);
  EXPECT_LT(epithelium, 250);
}

/// The compile error of a population graph (which must fail).
Error error_of(const std::string& nodes, const std::string& edges) {
  auto p = compiled(nodes, edges);
  EXPECT_FALSE(p);
  return p ? Error{} : p.error();
}

TEST(PopulationGraph, ErrorsNameTheNodeAndPort) {
  const std::string place = R"({"id": "place", "type": "place"})";
  const std::string skip = R"({"id": "s", "type": "cell_type", "params": {"type": "skip"}})";
  const std::string to_place = R"({"from": ["s", "out"], "to": ["place", "type"]})";
  // No place node, and two.
  EXPECT_EQ(error_of(skip, "").where, "/nodes");
  Error e = error_of(skip + "," + place + R"(, {"id": "again", "type": "place"})", to_place);
  EXPECT_NE(e.what.find("node 'again'"), std::string::npos) << e.what;
  // A behaviour node in a population graph, and an unknown type.
  e = error_of(skip + "," + place + R"(, {"id": "d", "type": "die"})", to_place);
  EXPECT_EQ(e.where, "/nodes/2/type");
  EXPECT_NE(e.what.find("no place in a population graph"), std::string::npos) << e.what;
  EXPECT_NE(e.expected.find("candidate"), std::string::npos);
  EXPECT_EQ(e.expected.find("die"), std::string::npos) << e.expected;
  // An unknown type name, a missing one, a number for it.
  e = error_of(R"({"id": "s", "type": "cell_type", "params": {"type": "neuron"}},)" + place,
               to_place);
  EXPECT_EQ(e.where, "/nodes/0/params/type");
  EXPECT_NE(e.what.find("node 's', port 'type'"), std::string::npos) << e.what;
  EXPECT_EQ(error_of(R"({"id": "s", "type": "cell_type"},)" + place, to_place).where,
            "/nodes/0/params");
  EXPECT_EQ(
      error_of(R"({"id": "s", "type": "cell_type", "params": {"type": 1}},)" + place, to_place)
          .where,
      "/nodes/0/params/type");
  // A number into the place's cell type input; the place unconnected.
  e = error_of(R"({"id": "c", "type": "candidate"},)" + place,
               R"({"from": ["c", "mean_grey"], "to": ["place", "type"]})");
  EXPECT_NE(e.what.find("node 'place', port 'type': a number output"), std::string::npos) << e.what;
  e = error_of(place, "");
  EXPECT_NE(e.what.find("port 'type': unconnected required input"), std::string::npos) << e.what;
  // A random node may not share a behaviour's stream: a population graph has none.
  e = error_of(skip + "," + place + R"(, {"id": "r", "type": "random", "params": {"stream_of":
               "apoptosis"}})",
               to_place);
  EXPECT_EQ(e.where, "/nodes/2/params/stream_of");
}

TEST(PopulationGraph, NonFiniteParametersAreRefused) {
  // JSON has no NaN; a spec built in code (or an optimiser's gene) can hold one.
  auto g = graph(kSplitNodes, kSplitEdges);
  ASSERT_TRUE(g);
  for (double bad : {std::nan(""), std::numeric_limits<double>::infinity(), 1e31}) {
    g->node("light")->param("b")->value = bad;
    auto p = compile_population_graph(*g, kTypes);
    ASSERT_FALSE(p);
    EXPECT_EQ(p.error().where, "/nodes/1/params/b");
    EXPECT_NE(p.error().what.find("node 'light', port 'b'"), std::string::npos);
  }
}

TEST(PopulationGraph, KindsDoNotMix) {
  // An unknown kind is the reader's error.
  auto bad = graph(kSplitNodes, kSplitEdges, "\"lineage\"");
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().where, "g.json#/kind");
  auto wrong_type = graph(kSplitNodes, kSplitEdges, "3");
  ASSERT_FALSE(wrong_type);
  EXPECT_EQ(wrong_type.error().where, "g.json#/kind");
  // A behaviour graph is no population graph, and the other way round.
  auto behaviour = graph(R"({"id": "d", "type": "die"})", "", "\"behaviour\"");
  ASSERT_TRUE(behaviour);
  auto p = compile_population_graph(*behaviour, kTypes);
  ASSERT_FALSE(p);
  EXPECT_EQ(p.error().where, "/kind");
  auto spec = read_scene_spec(
      json::parse(R"({"boodle_scene": 1, "cell_types": [{"name": "c", "radius_um": 10,
      "graph": {"boodle_graph": 1, "kind": "population", "nodes": [{"id": "p", "type": "place"}]}}],
      "cells": []})"),
      "s.json");
  ASSERT_TRUE(spec) << spec.error().message();
  auto model = compile(*spec);
  ASSERT_FALSE(model);
  EXPECT_NE(model.error().where.find("/kind"), std::string::npos) << model.error().where;
  // A population node in a behaviour graph.
  auto mixed = graph(R"({"id": "c", "type": "candidate"})", "", "\"behaviour\"");
  ASSERT_TRUE(mixed);
  spec->cell_types[0].graph = *mixed;
  model = compile(*spec);
  ASSERT_FALSE(model);
  EXPECT_NE(model.error().what.find("no place in a behaviour graph"), std::string::npos)
      << model.error().what;
}

}  // namespace
}  // namespace boodle::sim
