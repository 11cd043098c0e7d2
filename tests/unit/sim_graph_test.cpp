// Behaviour graphs (docs/graphs.md): the reader's and the compiler's errors (a JSON pointer, the
// node id and the port), the executor's nodes, genes through optimisable_parameters, and the
// proof that the Table 1 graph is the same engine: the Fig. 3 and tissue scenes give the
// built-in behaviours' state hash bit for bit after 600 steps.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <string>

#include "boodle/core/parallel.hpp"
#include "boodle/sim/graph.hpp"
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

SceneSpec scene_spec(const std::string& file) {
  auto s = read_scene_spec_file(kScenes + file);
  EXPECT_TRUE(s.has_value()) << (s ? "" : s.error().message());
  return *s;
}

/// Every type of `spec` gets the Table 1 graph in place of its Table 1 keys, its parameters set
/// from those keys through the genes (set_parameter).
void use_table1_graph(SceneSpec& spec) {
  const GraphSpec g = table1_graph();
  for (CellTypeSpec& t : spec.cell_types) {
    t.graph = g;
    t.graph_mode = GraphMode::kReplace;
    const std::string base = "cell_types/" + t.name + "/graph/";
    const std::pair<const char*, double> values[] = {
        {"growth_rate/value", t.growth_rate_per_s},
        {"apoptosis_rate/value", t.apoptosis_rate_per_s},
        {"stress_division/value", t.stress_division ? 1 : 0},
        {"stress_over/level", t.stress_level},
        {"chemical_division/value", t.chemical_division ? 1 : 0},
        {"signal_over/level", t.division_signal_strength},
        {"bidirectional_division/value", t.bidirectional_division ? 1 : 0},
        {"morphogen_reactivity/value", t.morphogen_reactivity ? 1 : 0},
        {"chemotaxis/attraction", t.morphogen_reaction == MorphogenReaction::kAttraction},
        {"chemotaxis/accel_um_per_s2", t.chemotaxis_accel_um_per_s2},
        {"emission_rate/value", t.emission_rate},
    };
    for (const auto& [path, value] : values) {
      auto r = set_parameter(spec, base + path, value);
      ASSERT_TRUE(r.has_value()) << r.error().message();
    }
  }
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
  ASSERT_TRUE(set_parameter(spec, "cell_types/epithelial/graph/stress_division/value", 0).has_value());
  (void)run(spec, 240, 1, &off);
  EXPECT_GT(on.divisions, 0u);
  EXPECT_EQ(off.divisions, 0u);
}

}  // namespace
}  // namespace boodle::sim
