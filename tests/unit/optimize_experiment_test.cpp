// Experiment files (their errors name the file and the JSON pointer), the experiment's genotype
// over its scene (frozen genes, extra genes, range and bit checks), and the time-dependent
// evaluation of a genome: F near 1 against the cells' own hull, lower against a shifted target,
// and the early stops (too many cells, extinct) with their penalty.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <string>

#include "boodle/optimize/evaluate.hpp"
#include "boodle/optimize/experiment.hpp"
#include "boodle/optimize/run.hpp"

namespace boodle::optimize {
namespace {

using json = nlohmann::json;

json valid_experiment() {
  return json::parse(R"({
    "boodle_experiment": 1, "name": "t", "scene": "scene.json",
    "initial": {"series": "s", "index": 0},
    "targets": [{"series": "s", "index": 1, "time_s": 1, "cells": 10},
                {"series": "s", "index": 2, "time_s": 2, "selection": "near", "weight": 2}],
    "genome": {"frozen": {"emission_rate": 0, "cell_types/b/stiffness": 0.5},
               "genes": [{"path": "cell_types/a/behaviours/migration/speed_um_per_s", "bits": 4}]},
    "ga": {"population": 6, "generations": 2, "selection": "rank", "crossover": "two_point",
           "elitism": 2, "seed": 9},
    "fitness": {"samples": 500, "aggregation": "min", "objectives": ["shape", "cell_count"]}})");
}

Error parse_error(const json& j) {
  auto e = parse_experiment(j, "exp.json", "/base");
  EXPECT_FALSE(e.has_value());
  return e ? Error{} : e.error();
}

TEST(OptimizeExperiment, ReadsEverySection) {
  auto e = parse_experiment(valid_experiment(), "exp.json", "/base");
  ASSERT_TRUE(e) << e.error().message();
  EXPECT_EQ(e->scene, std::filesystem::path("/base/scene.json"));
  EXPECT_EQ(e->initial.series, "s");
  ASSERT_EQ(e->targets.size(), 2U);
  EXPECT_EQ(e->targets[0].cells, 10);
  EXPECT_EQ(e->targets[1].selection, "near");
  EXPECT_DOUBLE_EQ(e->targets[1].weight, 2);
  EXPECT_EQ(e->ga.population, 6);
  EXPECT_EQ(e->ga.selection, Selection::kRank);
  EXPECT_EQ(e->ga.crossover, Crossover::kTwoPoint);
  EXPECT_EQ(e->ga.seed, 9U);
  EXPECT_EQ(e->fitness.samples, 500);
  EXPECT_EQ(e->fitness.aggregation, Aggregation::kMin);
  ASSERT_EQ(e->fitness.objectives.size(), 2U);
  ASSERT_EQ(e->genome.frozen.size(), 2U);
  ASSERT_EQ(e->genome.extra.size(), 1U);
  EXPECT_EQ(e->genome.extra[0].bits, 4);
}

TEST(OptimizeExperiment, ErrorsNameTheFileAndThePointer) {
  struct Case {
    const char* pointer;  // JSON pointer to change
    json value;
    const char* where;
  };
  const Case cases[] = {
      {"/boodle_experiment", 2, "exp.json#/boodle_experiment"},
      {"/targets/1/time_s", 0.5, "exp.json#/targets/1/time_s"},  // before target 0
      {"/targets/0/cells", 0, "exp.json#/targets/0/cells"},
      {"/targets/0/index", -1, "exp.json#/targets/0/index"},
      {"/ga/population", 1, "exp.json#/ga/population"},
      {"/ga/selection", "roulette", "exp.json#/ga/selection"},
      {"/fitness/samples", 3, "exp.json#/fitness/samples"},
      {"/fitness/objectives", json::array({"cell_count"}), "exp.json#/fitness/objectives"},
      {"/fitness/divergence_factor", 1, "exp.json#/fitness/divergence_factor"},
      {"/surprise", 1, "exp.json#/surprise"},
      {"/initial/extra", 1, "exp.json#/initial/extra"},
      {"/targets", json::array(), "exp.json#/targets"},
  };
  for (const Case& c : cases) {
    json j = valid_experiment();
    j[json::json_pointer(c.pointer)] = c.value;
    const Error e = parse_error(j);
    EXPECT_EQ(e.where, c.where) << c.pointer << ": " << e.message();
  }
  json j = valid_experiment();
  j.erase("initial");
  EXPECT_EQ(parse_error(j).where, "exp.json#/initial");
  j = valid_experiment();
  j.erase("scene");
  EXPECT_EQ(parse_error(j).where, "exp.json#/scene");
}

sim::SceneSpec two_types() {
  sim::SceneSpec s;
  s.origin = "scene.json";
  sim::CellTypeSpec a;
  a.name = "a";
  a.particles = 1;
  a.behaviours.push_back({"migration", {}});
  sim::CellTypeSpec b = a;
  b.name = "b";
  b.behaviours.clear();
  s.cell_types = {a, b};
  return s;
}

TEST(OptimizeExperiment, GenotypeFreezesGenesAndAddsExtraOnes) {
  auto e = parse_experiment(valid_experiment(), "exp.json", "/base");
  ASSERT_TRUE(e);
  auto g = make_experiment_genotype(*e, two_types());
  ASSERT_TRUE(g) << g.error().message();
  // 2 x 40 Table 1 bits, emission frozen in both types (7 bits), b's stiffness (6), + 4 extra.
  EXPECT_EQ(g->bit_count(), 80 - 14 - 6 + 4);
  ASSERT_EQ(g->genes().size(), 25U);
  EXPECT_EQ(g->genes().back().path, "cell_types/a/behaviours/migration/speed_um_per_s");
  for (const Gene& gene : g->genes()) {
    if (gene.path.ends_with("/emission_rate") || gene.path == "cell_types/b/stiffness") {
      EXPECT_TRUE(gene.frozen) << gene.path;
    }
  }
}

TEST(OptimizeExperiment, GenotypeErrorsNameTheGenomeField) {
  auto e = parse_experiment(valid_experiment(), "exp.json", "/base");
  ASSERT_TRUE(e);
  Experiment x = *e;
  x.genome.frozen.push_back({"stress_level", 2.0});  // outside [1.2, 1.5]
  auto g = make_experiment_genotype(x, two_types());
  ASSERT_FALSE(g);
  EXPECT_EQ(g.error().where, "exp.json#/genome/frozen/stress_level") << g.error().message();
  x = *e;
  x.genome.frozen.push_back({"no_such_gene", 1});
  g = make_experiment_genotype(x, two_types());
  ASSERT_FALSE(g);
  EXPECT_EQ(g.error().where, "exp.json#/genome/frozen/no_such_gene");
  x = *e;
  x.genome.table1_types = {"a", "zz"};
  g = make_experiment_genotype(x, two_types());
  ASSERT_FALSE(g);
  EXPECT_EQ(g.error().where, "exp.json#/genome/table1_types/1");
  x = *e;
  x.genome.extra[0].path = "cell_types/a/nothing";
  g = make_experiment_genotype(x, two_types());
  ASSERT_FALSE(g);
  EXPECT_EQ(g.error().where, "exp.json#/genome/genes/0/path");
  // An integer gene whose range does not fit its bits: max_clusters [1, 16] in 3 bits.
  x = *e;
  x.genome.frozen.clear();
  x.genome.extra = {};
  x.genome.table1_types = {"a"};
  auto base = make_experiment_genotype(x, two_types());
  ASSERT_TRUE(base);
  std::vector<Gene> genes(base->genes().begin(), base->genes().end());
  for (Gene& gene : genes)
    if (gene.path.ends_with("/max_clusters")) gene.bits = 3;
  auto bad = make_genotype(genes, "exp.json#/genome");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message().find("does not fit its bits"), std::string::npos)
      << bad.error().message();
}

// ---- evaluation --------------------------------------------------------------------------------

/// A 4 x 4 x 4 block of touching centre-based cells (no division) with one free gene.
EvalSetup block_setup() {
  EvalSetup s;
  sim::SceneSpec& scene = s.scene;
  scene.dt_s = 0.05;
  scene.substeps = 2;
  scene.damping_per_s = 5;
  sim::CellTypeSpec t;
  t.name = "c";
  t.particles = 1;
  t.radius_um = 5;
  t.max_clusters = 0;
  scene.cell_types = {t};
  sim::PopulateSpec p;
  p.type = "c";
  p.shape = sim::PopulateShape::kGrid;
  p.spacing_um = 10;
  p.counts = {4, 4, 4};
  scene.populate = {p};
  std::vector<Gene> genes{{"cell_types/c/stiffness", sim::SpecParameterKind::kReal, 0.01, 1, 4}};
  s.genotype = *make_genotype(genes, "test");
  s.fitness.samples = 400;
  s.initial_cells = 64;
  return s;
}

/// A target whose hull is the box [lo, hi]^3 (its eight corners), at time t.
PreparedTarget box_target(double lo, double hi, double t, std::int64_t cells = 0) {
  PreparedTarget target;
  target.name = "box";
  target.time_s = t;
  target.expected_cells = cells;
  std::vector<Point3> corners;
  for (int i = 0; i < 8; ++i)
    corners.push_back({i & 1 ? hi : lo, i & 2 ? hi : lo, i & 4 ? hi : lo});
  target.hull = *convex_hull(corners, "box");
  target.sample = sample_surface(target.hull, 400, 7);
  target.size_um = hull_size_um(target.hull);
  return target;
}

TEST(OptimizeEvaluate, ScoresTheCellsHullAgainstEachTarget) {
  EvalSetup s = block_setup();
  // The block spans centres 0..30 with radius 5: a hull of [-5, 35]^3.
  s.targets = {box_target(-5, 35, 0.5), box_target(95, 135, 1.0)};
  const Bits bits(static_cast<std::size_t>(s.genotype.bit_count()), 1);
  const Evaluation e = evaluate(s, bits);
  ASSERT_TRUE(e.diverged.empty()) << e.diverged;
  ASSERT_EQ(e.targets.size(), 2U);
  EXPECT_TRUE(e.targets[0].reached);
  EXPECT_EQ(e.targets[0].cells, 64);
  EXPECT_GT(e.targets[0].f, 0.85);
  EXPECT_LT(e.targets[1].f, 0.3);  // 100 um away from a target of size ~25 um
  EXPECT_NEAR(e.shape, (e.targets[0].f + e.targets[1].f) / 2, 1e-12);
  EXPECT_FALSE(e.targets[0].segments.empty());
  EXPECT_EQ(e.steps, 20);  // 1 s at 0.05 s
  EXPECT_EQ(e.cells_per_s.front(), 64);
  // Deterministic: the same genome gives the same numbers.
  const Evaluation again = evaluate(s, bits);
  EXPECT_EQ(again.targets[0].f, e.targets[0].f);
  EXPECT_EQ(again.targets[1].d_um, e.targets[1].d_um);
}

TEST(OptimizeEvaluate, ACountPastTheDivergenceFactorStopsWithAPenalty) {
  EvalSetup s = block_setup();
  s.targets = {box_target(-5, 35, 0.5, 10), box_target(-5, 35, 1.0, 10)};
  s.fitness.divergence_factor = 2;  // 64 cells >= 2 x 10 at the first step
  s.fitness.objectives = {Objective::kShape, Objective::kCellCount};
  const Evaluation e = evaluate(s, Bits(4, 0));
  EXPECT_EQ(e.diverged, "cells");
  EXPECT_EQ(e.steps, 1);
  ASSERT_EQ(e.targets.size(), 2U);
  for (const TargetScore& t : e.targets) {
    EXPECT_FALSE(t.reached);
    EXPECT_EQ(t.f, 0);
    EXPECT_EQ(t.count_error, 2);  // the divergence factor
  }
  EXPECT_EQ(e.fitness, 0);
}

TEST(OptimizeEvaluate, AnExtinctPopulationStopsEarly) {
  EvalSetup s = block_setup();
  s.scene.cell_types[0].apoptosis_rate_per_s = 100;  // 100 x dt = 5 per step: every cell dies at once
  s.targets = {box_target(-5, 35, 0.5)};
  const Evaluation e = evaluate(s, Bits(4, 0));
  EXPECT_EQ(e.diverged, "extinct");
  EXPECT_EQ(e.targets[0].f, 0);
}

TEST(OptimizeEvaluate, AGenomeThatDoesNotCompileIsInvalidNotACrash) {
  EvalSetup s = block_setup();
  s.scene.dt_s = -1;  // compile refuses it
  s.targets = {box_target(-5, 35, 0.5)};
  const Evaluation e = evaluate(s, Bits(4, 0));
  EXPECT_EQ(e.diverged.rfind("invalid: ", 0), 0U) << e.diverged;
  EXPECT_EQ(e.fitness, 0);
}

TEST(OptimizeRun, ThreadsGiveTheSameGenerationAsOneThread) {
  EvalSetup s = block_setup();
  s.targets = {box_target(-5, 35, 0.5), box_target(0, 40, 1.0)};
  GaSettings ga;
  ga.population = 6;
  ga.tournament_size = 2;
  GaCheckpoint c{0, initial_population(ga, s.genotype.bit_count())};
  ThreadEvaluator one(1), two(2);
  GenerationReport a = evaluate_generation(s, c, one);
  GenerationReport b = evaluate_generation(s, c, two);
  auto next_a = breed(ga, 0.5, a);
  auto next_b = breed(ga, 0.5, b);
  ASSERT_TRUE(next_a && next_b);
  EXPECT_EQ(next_a->population, next_b->population);
  json ha = history_json(a, s.genotype), hb = history_json(b, s.genotype);
  ha.erase("wall_s"), hb.erase("wall_s");
  for (json* h : {&ha, &hb})
    for (auto& g : (*h)["genomes"]) g.erase("wall_s");
  EXPECT_EQ(ha.dump(), hb.dump());
}

TEST(OptimizeRun, RatingsAreWeighedIntoTheFitness) {
  EvalSetup s = block_setup();
  s.targets = {box_target(-5, 35, 0.5)};
  GaSettings ga;
  ga.population = 4;
  ga.tournament_size = 2;
  GaCheckpoint c{0, initial_population(ga, s.genotype.bit_count())};
  ThreadEvaluator one(1);
  GenerationReport r = evaluate_generation(s, c, one);
  const double f2 = r.evaluations[2].fitness;
  ASSERT_TRUE(breed(ga, 0.25, r, {{2, 1.0}}));
  EXPECT_DOUBLE_EQ(r.fitness[2], 0.75 * f2 + 0.25);
  EXPECT_EQ(r.best, 2U);  // a perfect rating beats F < 1
  EXPECT_EQ(history_json(r, s.genotype)["genomes"][2]["rating"], 1.0);
  EXPECT_FALSE(breed(ga, 0.25, r, {{9, 0.5}}));  // no genome 9
  EXPECT_FALSE(breed(ga, 0.25, r, {{1, 1.5}}));  // outside [0, 1]
}

TEST(OptimizeRun, CheckpointsRoundTripAndRefuseOtherGenomes) {
  GaCheckpoint c{3, {Bits{0, 1, 1}, Bits{1, 0, 0}}};
  auto back = checkpoint_from_json(to_json(c), 3, "cp");
  ASSERT_TRUE(back);
  EXPECT_EQ(back->generation, 3);
  EXPECT_EQ(back->population, c.population);
  EXPECT_FALSE(checkpoint_from_json(to_json(c), 4, "cp"));
  EXPECT_FALSE(checkpoint_from_json(json::parse(R"({"generation": 1})"), 3, "cp"));
}

}  // namespace
}  // namespace boodle::optimize
