// The behaviour registry: built-ins with declared parameters, user behaviours, attributes and
// their division rules, genes, scene errors; migration.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <string>

#include "boodle/sim/scene.hpp"
#include "sim_test_util.hpp"
#include "boodle/sim/state_cells.hpp"
#include "boodle/sim/step.hpp"

namespace boodle::sim {
namespace {

using test_util::scene;

std::string error_of(const std::string& text) {
  auto m = parse_scene(text, "test");
  return m ? std::string("no error") : m.error().message();
}

TEST(SimRegistry, BuiltinsDeclareTable1RangesAndAccess) {
  const BehaviourRegistry& r = BehaviourRegistry::builtin();
  for (const char* name : {"growth", "apoptosis", "stress_division", "chemical_division",
                           "bidirectional_division", "chemotaxis", "migration", "emission"}) {
    const Behaviour* b = r.find(name);
    ASSERT_NE(b, nullptr) << name;
    EXPECT_NE(b->run, nullptr);
    EXPECT_NE(b->writes, 0u) << name;
    EXPECT_FALSE(b->doc.empty());
  }
  const ParamSpec& level = r.find("stress_division")->params[0];
  EXPECT_EQ(level.min, 1.2);  // Table 1
  EXPECT_EQ(level.max, 1.5);
  const ParamSpec& signal = r.find("chemical_division")->params[0];
  EXPECT_EQ(signal.min, 5);
  EXPECT_EQ(signal.max, 36);
  EXPECT_EQ(r.find("emission")->params[0].max, 127);
  EXPECT_EQ(r.find("migration")->attributes.size(), 3u);
  EXPECT_EQ(r.find("nope"), nullptr);

  BehaviourRegistry copy = r;
  EXPECT_FALSE(copy.add(*r.find("growth")).has_value());  // duplicate name
  Behaviour bad{"bad", "", Phase::kAct, 0, 0, {{"p", ParamKind::kReal, 0, 1, 2, "", "", true}},
                {}, +[](const BehaviourContext&, std::uint32_t) {}};
  EXPECT_FALSE(copy.add(bad).has_value());  // default outside its range
  bad.params[0].default_value = 0.5;
  bad.run = nullptr;
  EXPECT_FALSE(copy.add(bad).has_value());  // no function
}

TEST(SimRegistry, Table1KeysCompileToBehavioursAndGenes) {
  const Model m = scene(R"({
    "boodle_scene": 1,
    "fields": [{"name": "m", "dims": [4, 4, 4]}],
    "cell_types": [{"name": "a", "stress_division": true, "stress_level": 1.4,
                    "bidirectional_division": true, "emission_rate": 20,
                    "morphogen_reactivity": true, "morphogen_reaction": "repulsion",
                    "behaviours": [{"name": "migration", "speed_um_per_s": 3, "bias": 0.5}]}]
  })");
  ASSERT_EQ(m.types[0].behaviours.size(), 5u);
  EXPECT_FLOAT_EQ(m.instance(0, "stress_division")->params[0], 1.4f);
  EXPECT_FLOAT_EQ(m.instance(0, "emission")->params[0], 20);
  EXPECT_FLOAT_EQ(m.instance(0, "chemotaxis")->params[0], 0);  // repulsion
  EXPECT_FLOAT_EQ(m.instance(0, "migration")->params[0], 3);
  EXPECT_FLOAT_EQ(m.instance(0, "migration")->params[1], 10);  // default persistence
  EXPECT_EQ(m.instance(0, "growth"), nullptr);
  EXPECT_EQ(m.attribute_stride, 3u);
  const std::vector<Gene> genes = behaviour_genes(m);
  bool found = false;
  for (const Gene& g : genes) {
    EXPECT_NE(g.kind, ParamKind::kField);
    if (g.name == "a/stress_division/stress_level") {
      found = true;
      EXPECT_EQ(g.min, 1.2);
      EXPECT_EQ(g.max, 1.5);
      EXPECT_FLOAT_EQ(g.value, 1.4f);
    }
    EXPECT_NE(g.name, "a/migration/bias_x");  // not a gene
  }
  EXPECT_TRUE(found);
}

TEST(SimRegistry, SceneErrorsNameTheBehaviourPointer) {
  const std::string head = R"({"boodle_scene": 1, "cell_types": [{"name": "a", )";
  EXPECT_NE(error_of(head + R"("behaviours": [{"name": "flying"}]}]})")
                .find("#/cell_types/0/behaviours/0/name"),
            std::string::npos);
  EXPECT_NE(error_of(head + R"("behaviours": [{"name": "migration", "sped": 1}]}]})")
                .find("#/cell_types/0/behaviours/0/sped"),
            std::string::npos);
  const std::string range =
      error_of(head + R"("behaviours": [{"name": "migration", "bias": 2}]}]})");
  EXPECT_NE(range.find("#/cell_types/0/behaviours/0/bias"), std::string::npos) << range;
  EXPECT_NE(range.find("[0, 1]"), std::string::npos) << range;
  EXPECT_NE(error_of(head + R"("stress_division": true,
                     "behaviours": [{"name": "stress_division"}]}]})")
                .find("enabled twice"),
            std::string::npos);
  EXPECT_NE(error_of(head + R"("emission_rate": 3}]})").find("needs a morphogen field"),
            std::string::npos);
  EXPECT_NE(error_of(head + R"("stress_level": 1.6}]})").find("#/cell_types/0/stress_level"),
            std::string::npos);
}

// A user behaviour with an attribute of each division rule: it counts steps (kCopy), holds an
// amount (kSplit) and a flag (kReset); it also requests division at step 3.
void run_counter(const BehaviourContext& ctx, std::uint32_t cell) {
  ctx.attributes[0] += 1;
  ctx.attributes[1] = ctx.params[0];
  ctx.attributes[2] = 7;
  if (ctx.world.step_index == 3) request_division(ctx, cell, kDivisionByOther);
}

TEST(SimRegistry, UserBehaviourRunsAndItsAttributesFollowTheDivisionRules) {
  BehaviourRegistry registry = BehaviourRegistry::builtin();
  ASSERT_TRUE(registry
                  .add({"counter", "test", Phase::kDecide, kAccessAttributes,
                        kAccessAttributes | kAccessDivision,
                        {{"amount", ParamKind::kReal, 0, 100, 1, "", "", true}},
                        {{"steps", 0, OnDivision::kCopy, ""},
                         {"amount", 0, OnDivision::kSplit, ""},
                         {"flag", -1, OnDivision::kReset, ""}},
                        run_counter})
                  .has_value());
  SceneOptions options;
  options.behaviours = &registry;
  const Model m = scene(R"({
    "boodle_scene": 1, "cell_types": [{"name": "a", "particles": 1, "max_clusters": 0,
      "behaviours": [{"name": "counter", "amount": 10}]}],
    "cells": [{"type": "a", "position_um": [0, 0, 0]}]
  })",
                        options);
  // The built-in registry does not know it.
  EXPECT_FALSE(parse_scene(R"({"boodle_scene": 1, "cell_types": [{"name": "a",
      "behaviours": [{"name": "counter"}]}]})",
                           "test")
                   .has_value());
  World w = make_world(m, 1);
  ASSERT_EQ(w.cells.attributes.size(), 3u);
  EXPECT_EQ(w.cells.attributes[2], -1);  // initial value
  ParallelFor pool(1);
  StepContext ctx{&pool};
  for (int s = 0; s < 4; ++s) step(m, w, ctx);  // divides in the 4th step (step_index 3)
  ASSERT_EQ(w.cells.size(), 2u);
  const float* a = &w.cells.attributes[0];
  const float* b = &w.cells.attributes[3];
  EXPECT_EQ(a[0], 4);
  EXPECT_EQ(b[0], 4);  // copied
  EXPECT_EQ(a[1], 5);
  EXPECT_EQ(b[1], 5);  // split
  EXPECT_EQ(a[2], 7);
  EXPECT_EQ(b[2], -1);  // reset
}

// A free cell migrating with bias 1 moves straight along the bias at the set speed (after the
// 1/damping transient); the momentum is not conserved (it is an active force).
TEST(SimMigration, BiasedCellMovesAtItsSpeed) {
  const Model m = scene(R"({
    "boodle_scene": 1, "damping_per_s": 5,
    "cell_types": [{"name": "a", "particles": 64, "max_clusters": 0,
      "behaviours": [{"name": "migration", "speed_um_per_s": 2, "bias": 1,
                      "bias_x": 0, "bias_y": 1, "bias_z": 0}]}],
    "cells": [{"type": "a", "position_um": [0, 0, 0]}]
  })");
  World w = make_world(m, 1);
  ParallelFor pool(1);
  StepContext ctx{&pool};
  for (int s = 0; s < 60; ++s) step(m, w, ctx);  // 1 s: past the 0.2 s transient
  const float y1 = w.cells.cy[0];
  for (int s = 0; s < 300; ++s) step(m, w, ctx);  // 5 s
  EXPECT_NEAR((w.cells.cy[0] - y1) / 5.0, 2.0, 0.01);
  EXPECT_NEAR(w.cells.cx[0], 0, 0.02);  // 0.2 % of the path: shell round-off
  EXPECT_NEAR(w.cells.cz[0], 0, 0.02);
}

// Unbiased migration is a persistent random walk: MSD(t) = 2 v^2 P (t - P (1 - exp(-t/P))).
TEST(SimMigration, RandomWalkMatchesThePersistentWalkMsd) {
  const double v = 1, persistence = 2, t = 40;
  const Model m = scene(R"({
    "boodle_scene": 1, "damping_per_s": 20, "dt_s": 0.05, "substeps": 1, "max_cells": 400,
    "cell_types": [{"name": "a", "particles": 1, "radius_um": 2, "max_clusters": 0,
      "behaviours": [{"name": "migration", "speed_um_per_s": 1, "persistence_s": 2}]}],
    "populate": [{"type": "a", "shape": "grid", "origin_um": [0, 0, 0], "spacing_um": 200,
                  "counts": [20, 20, 1]}]
  })");
  World w = make_world(m, 5);
  std::vector<float> x0(w.cells.cx), y0(w.cells.cy), z0(w.cells.cz);
  ParallelFor pool(2);
  StepContext ctx{&pool};
  for (int s = 0; s < static_cast<int>(t / m.dt_s); ++s) step(m, w, ctx);
  double msd = 0;
  for (std::size_t i = 0; i < w.cells.size(); ++i) {
    const double dx = w.cells.cx[i] - x0[i], dy = w.cells.cy[i] - y0[i],
                 dz = w.cells.cz[i] - z0[i];
    msd += dx * dx + dy * dy + dz * dz;
  }
  msd /= static_cast<double>(w.cells.size());
  const double expected = 2 * v * v * persistence * (t - persistence * (1 - std::exp(-t / persistence)));
  // 400 walkers: the MSD's relative standard error is about 1/sqrt(400 * t / (2 P)) ~ 1.6 %
  // per axis-independent segment; 15 % also covers the velocity's 1/damping lag.
  EXPECT_NEAR(msd / expected, 1.0, 0.15) << msd << " vs " << expected;
}

TEST(SimMigration, NeedsDamping) {
  auto m = parse_scene(R"({"boodle_scene": 1, "damping_per_s": 0,
    "cell_types": [{"name": "a", "behaviours": [{"name": "migration"}]}]})",
                       "test");
  ASSERT_FALSE(m.has_value());
  EXPECT_NE(m.error().message().find("damping_per_s"), std::string::npos) << m.error().message();
}

// Stored cells join a scene: known types keep the scene's definition, unknown ones come from the
// store with their parameters (read as cell_types entries; app::stored_type_spec builds them and
// app_test checks its errors); errors name the state.
TEST(SimStateCells, StoredCellsJoinTheScene) {
  const nlohmann::json base = nlohmann::json::parse(R"({"boodle_scene": 1, "fields": [{"name": "m"}],
    "cell_types": [{"name": "epi", "particles": 1, "radius_um": 4}]})");
  auto spec = read_scene_spec(base, "merged");
  ASSERT_TRUE(spec.has_value()) << spec.error().message();
  std::vector<CellTypeSpec> types;
  for (const char* entry : {R"({"name": "epi", "radius_um": 9, "particles": 64})",
                            R"({"name": "mes", "radius_um": 6, "particles": 32,
                                "emission_rate": 5, "stiffness": 0.2})"}) {
    auto t = read_cell_type_spec(nlohmann::json::parse(entry), "p, state s #0");
    ASSERT_TRUE(t.has_value()) << t.error().message();
    types.push_back(std::move(*t));
  }
  std::vector<CellSpec> cells(2);
  cells[0].type = "epi";
  cells[0].radius_um = 9;
  cells[1].type = "mes";
  cells[1].position_um = {30, 0, 0};
  cells[1].radius_um = 7;
  auto merged = spec_with_state(*spec, types, cells, "p, state s #0");
  ASSERT_TRUE(merged.has_value()) << merged.error().message();
  auto m = compile(*merged);
  ASSERT_TRUE(m.has_value()) << m.error().message();
  ASSERT_EQ(m->types.size(), 2u);
  EXPECT_EQ(m->types[0].particles, 1);  // the scene's definition wins
  EXPECT_EQ(m->types[1].particles, 32);
  EXPECT_FLOAT_EQ(m->types[1].stiffness, 0.2f);
  ASSERT_NE(m->instance(1, "emission"), nullptr);
  ASSERT_EQ(m->cells.size(), 2u);
  EXPECT_FLOAT_EQ(m->cells[1].position_um[0], 30);
  EXPECT_FLOAT_EQ(m->cells[0].radius_um, 0);  // the scene's type radius (4 um)
  EXPECT_FLOAT_EQ(m->cells[1].radius_um, 7);  // a stored type: the stored radius

  std::vector<CellSpec> stray(1);
  stray[0].type = "nope";
  auto bad = spec_with_state(*spec, types, stray, "p, state s #0");
  ASSERT_FALSE(bad.has_value());
  EXPECT_NE(bad.error().message().find("p, state s #0, cell 0"), std::string::npos);
}

}  // namespace
}  // namespace boodle::sim
