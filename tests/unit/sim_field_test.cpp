// Morphogen fields: reactions between fields (a + b -> product, mass action), production, their
// scene validation, determinism and the trilinear stencil.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "boodle/sim/fields.hpp"
#include "boodle/sim/scene.hpp"
#include "sim_test_util.hpp"
#include "boodle/sim/step.hpp"

namespace boodle::sim {
namespace {

using test_util::scene;

Error scene_error(const std::string& text) {
  auto m = parse_scene(text, "s.json");
  EXPECT_FALSE(m.has_value());
  return m ? Error{} : m.error();
}

/// Three fields on one 8^3 grid: a + b -> c.
std::vector<FieldSpec> abc_grid(float diffusion) {
  std::vector<FieldSpec> specs;
  for (const char* name : {"a", "b", "c"}) {
    FieldSpec f;
    f.name = name;
    f.dims = {8, 8, 8};
    f.spacing_um = 2;
    f.diffusion_um2_per_s = diffusion;
    specs.push_back(f);
  }
  return specs;
}

std::vector<FieldState> init(const std::vector<FieldSpec>& specs) {
  std::vector<FieldState> s(specs.size());
  for (std::size_t f = 0; f < specs.size(); ++f) init_field(specs[f], s[f]);
  return s;
}

/// Exact solution of da/dt = -k a b, b - a = b0 - a0 (the well-mixed voxel).
double analytic_a(double a0, double b0, double k, double t) {
  const double d = a0 - b0;
  if (d == 0) return a0 / (1 + k * a0 * t);
  return d * a0 / (a0 - b0 * std::exp(-k * d * t));
}

// A well-mixed grid (uniform values, no diffusion): [a](t) follows the analytic solution of
// d[a]/dt = -k [a][b] within 1 % for unequal and equal amounts; c = a0 - a.
TEST(SimFieldReactions, WellMixedMatchesAnalyticMassAction) {
  const std::vector<FieldSpec> specs = abc_grid(0);
  const std::vector<Reaction> reactions{{0, 1, 2, 0.2f}};
  ParallelFor pool(2);
  for (const auto& [a0, b0] : {std::pair{5.0, 3.0}, std::pair{2.0, 7.0}, std::pair{4.0, 4.0}}) {
    std::vector<FieldState> s = init(specs);
    std::fill(s[0].value.begin(), s[0].value.end(), a0);
    std::fill(s[1].value.begin(), s[1].value.end(), b0);
    const double dt = 0.05;
    double worst = 0;
    for (int n = 1; n <= 200; ++n) {
      react_fields(reactions, s, dt, pool);
      const double t = n * dt, want = analytic_a(a0, b0, 0.2, t);
      for (double v : s[0].value) worst = std::max(worst, std::abs(v - want) / want);
      EXPECT_NEAR(s[2].value[17], a0 - want, 0.01 * a0);
    }
    EXPECT_LT(worst, 0.01) << a0 << " + " << b0;
    EXPECT_LT(s[0].value[0], 0.5 * a0);  // it did react
  }
}

// The same through the scene and step(): fields declared in JSON, uniform values stay uniform
// under zero-flux diffusion, and the reaction runs once per step after diffusion.
TEST(SimFieldReactions, SceneReactionRunsInTheStep) {
  const Model model = scene(R"({
    "boodle_scene": 1, "dt_s": 0.05,
    "fields": [{"name": "act", "dims": [6, 6, 6], "diffusion_um2_per_s": 10},
               {"name": "inh", "dims": [6, 6, 6], "diffusion_um2_per_s": 40},
               {"name": "x", "dims": [6, 6, 6], "diffusion_um2_per_s": 0}],
    "reactions": [{"a": "act", "b": "inh", "rate": 0.5, "product": "x"}],
    "cell_types": [{"name": "c", "particles": 1}]
  })");
  ASSERT_EQ(model.reactions.size(), 1u);
  EXPECT_EQ(model.reactions[0].a, 0u);
  EXPECT_EQ(model.reactions[0].b, 1u);
  EXPECT_EQ(model.reactions[0].product, 2u);
  World world = make_world(model, 1);
  for (double& v : world.fields[0].value) v = 3;
  for (double& v : world.fields[1].value) v = 1;
  ParallelFor pool(1);
  StepContext ctx{&pool};
  for (int s = 0; s < 40; ++s) step(model, world, ctx);
  const double want = analytic_a(3, 1, 0.5, 40 * 0.05);
  for (double v : world.fields[0].value) EXPECT_NEAR(v, want, 0.01 * want);
  for (double v : world.fields[2].value) EXPECT_NEAR(v, 3 - want, 0.01 * want);
}

// With diffusion and a non-uniform start, a + c and b + c are conserved over the grid (each
// unit reacted leaves a and b and enters c), and without a product a - b is.
TEST(SimFieldReactions, MassBalanceWithDiffusion) {
  std::vector<FieldSpec> specs = abc_grid(3);
  specs[1].diffusion_um2_per_s = 12;  // the inhibitor spreads faster
  std::vector<FieldState> s = init(specs);
  std::uint64_t h = 42;
  for (std::size_t v = 0; v < s[0].value.size(); ++v) {
    h = h * 6364136223846793005ULL + 1442695040888963407ULL;
    s[0].value[v] = static_cast<double>(h >> 40) / double(1 << 24) * 10;
    s[1].value[v] = static_cast<double>((h >> 16) & 0xffffff) / double(1 << 24) * 10;
  }
  const double ac0 = field_total(s[0]) + field_total(s[2]);
  const double bc0 = field_total(s[1]) + field_total(s[2]);
  const std::vector<Reaction> reactions{{0, 1, 2, 0.3f}};
  ParallelFor pool(2);
  for (int n = 0; n < 50; ++n) {
    for (std::size_t f = 0; f < specs.size(); ++f) advance_field(specs[f], s[f], 0.1, pool);
    react_fields(reactions, s, 0.1, pool);
  }
  EXPECT_GT(field_total(s[2]), 0.3 * ac0);  // most of the smaller total has reacted
  EXPECT_NEAR(field_total(s[0]) + field_total(s[2]), ac0, 1e-9 * ac0);
  EXPECT_NEAR(field_total(s[1]) + field_total(s[2]), bc0, 1e-9 * bc0);

  // a + b -> nothing: the difference of the totals is what is conserved.
  const std::vector<Reaction> annihilate{{0, 1, kNoField, 1.0f}};
  const double diff0 = field_total(s[0]) - field_total(s[1]);
  for (int n = 0; n < 20; ++n) react_fields(annihilate, s, 0.1, pool);
  EXPECT_NEAR(field_total(s[0]) - field_total(s[1]), diff0, 1e-9 * ac0);
}

// However large the rate, no amount goes negative: the limiting reactant goes to 0 and the
// other keeps the difference. Also through the scene's largest allowed rate.
TEST(SimFieldReactions, HugeRateKeepsAmountsNonNegative) {
  const std::vector<FieldSpec> specs = abc_grid(0);
  ParallelFor pool(1);
  for (float rate : {1e12f, 3e38f}) {
    std::vector<FieldState> s = init(specs);
    for (std::size_t v = 0; v < s[0].value.size(); ++v) {
      s[0].value[v] = 1.0 + static_cast<double>(v % 7);
      s[1].value[v] = 4.0 + (v % 3 == 0 ? 1e-300 : 0.0);
    }
    const std::vector<FieldState> before = s;
    const std::vector<Reaction> reactions{{0, 1, 2, rate}};
    for (int n = 0; n < 3; ++n) react_fields(reactions, s, 1.0, pool);
    for (std::size_t v = 0; v < s[0].value.size(); ++v) {
      ASSERT_GE(s[0].value[v], 0.0) << v;
      ASSERT_GE(s[1].value[v], 0.0) << v;
      const double m = std::min(before[0].value[v], before[1].value[v]);
      EXPECT_NEAR(std::min(s[0].value[v], s[1].value[v]), 0.0, 1e-12) << v;
      EXPECT_NEAR(s[2].value[v], m, 1e-12 * m) << v;
      EXPECT_TRUE(std::isfinite(s[0].value[v]) && std::isfinite(s[1].value[v]));
    }
  }
  // Zero amounts, zero rates and negative values written from outside leave everything alone.
  std::vector<FieldState> s = init(specs);
  s[1].value[0] = -1;
  s[0].value[0] = 5;
  react_fields({{0, 1, 2, 1e6f}}, s, 1.0, pool);
  EXPECT_EQ(s[0].value[0], 5);
  EXPECT_EQ(s[2].value[0], 0);
}

// production_per_s with decay: du/dt = P - k u has u = P/k (1 - e^{-kt}) in a uniform field,
// exactly for any substep count; without decay u = P t.
TEST(SimFieldReactions, ProductionAndDecayMatchTheirSteadyState) {
  FieldSpec f;
  f.dims = {5, 5, 5};
  f.diffusion_um2_per_s = 100;  // several substeps
  f.decay_per_s = 0.5f;
  f.production_per_s = 2;
  FieldState s;
  init_field(f, s);
  ParallelFor pool(1);
  ASSERT_GT(field_substeps(f, 0.1), 1);
  for (int n = 0; n < 30; ++n) advance_field(f, s, 0.1, pool);
  const double want = 2 / 0.5 * (1 - std::exp(-0.5 * 3.0));
  for (double v : s.value) EXPECT_NEAR(v, want, 1e-9 * want);
  f.decay_per_s = 0;
  init_field(f, s);
  for (int n = 0; n < 30; ++n) advance_field(f, s, 0.1, pool);
  for (double v : s.value) EXPECT_NEAR(v, 2 * 3.0, 1e-9);
}

constexpr const char* kTwoFields = R"(
    "fields": [{"name": "u", "dims": [4, 4, 4]}, {"name": "v", "dims": [4, 4, 4]},
               {"name": "w", "dims": [4, 4, 5]}, {"name": "o", "dims": [4, 4, 4],
                "origin_um": [1, 0, 0]}],
    "cell_types": [{"name": "c", "particles": 1}],)";

std::string with_reactions(const std::string& reactions) {
  return std::string(R"({"boodle_scene": 1,)") + kTwoFields + R"("reactions": )" + reactions +
         "}";
}

// Scene errors name the pointer and the expected value.
TEST(SimFieldReactions, SceneErrorsNameThePointer) {
  Error e = scene_error(with_reactions(R"([{"a": "u", "b": "nope", "rate": 1}])"));
  EXPECT_EQ(e.where, "s.json#/reactions/0/b");
  EXPECT_EQ(e.expected, "the name of an entry of /fields");
  EXPECT_NE(e.what.find("nope"), std::string::npos);

  e = scene_error(with_reactions(R"([{"a": "u", "b": "v", "rate": 1},
                                     {"a": "u", "b": "v", "rate": 1, "product": "zz"}])"));
  EXPECT_EQ(e.where, "s.json#/reactions/1/product");

  e = scene_error(with_reactions(R"([{"a": "u", "b": "w", "rate": 1}])"));  // other dims
  EXPECT_EQ(e.where, "s.json#/reactions/0/b");
  EXPECT_EQ(e.expected, "a field with the dims, spacing_um and origin_um of /fields/0");

  e = scene_error(with_reactions(R"([{"a": "u", "b": "v", "product": "o", "rate": 1}])"));
  EXPECT_EQ(e.where, "s.json#/reactions/0/product");  // other origin

  e = scene_error(with_reactions(R"([{"a": "u", "b": "u", "rate": 1}])"));
  EXPECT_EQ(e.where, "s.json#/reactions/0/b");

  e = scene_error(with_reactions(R"([{"a": "u", "b": "v", "product": "u", "rate": 1}])"));
  EXPECT_EQ(e.where, "s.json#/reactions/0/product");

  e = scene_error(with_reactions(R"([{"a": "u", "b": "v"}])"));
  EXPECT_EQ(e.where, "s.json#/reactions/0/rate");

  e = scene_error(with_reactions(R"([{"a": "u", "b": "v", "rate": -1}])"));
  EXPECT_EQ(e.where, "s.json#/reactions/0/rate");

  e = scene_error(with_reactions(R"([{"a": "u", "b": "v", "rate": 1, "k": 2}])"));
  EXPECT_EQ(e.where, "s.json#/reactions/0/k");
  EXPECT_EQ(e.expected, "one of: a, b, rate, product");

  e = scene_error(with_reactions(R"([{"b": "v", "rate": 1}])"));
  EXPECT_EQ(e.where, "s.json#/reactions/0/a");

  e = scene_error(with_reactions(R"({"a": "u"})"));
  EXPECT_EQ(e.where, "s.json#/reactions");

  e = scene_error(with_reactions(R"([{"a": 3, "b": "v", "rate": 1}])"));
  EXPECT_EQ(e.where, "s.json#/reactions/0/a");
  EXPECT_EQ(e.expected, "a string");

  e = scene_error(R"({"boodle_scene": 1, "cell_types": [{"name": "c"}],
                      "fields": [{"name": "u"}, {"name": "u"}]})");
  EXPECT_EQ(e.where, "s.json#/fields/1/name");

  e = scene_error(R"({"boodle_scene": 1, "cell_types": [{"name": "c"}],
                      "fields": [{"name": "u", "production_per_s": -1}]})");
  EXPECT_EQ(e.where, "s.json#/fields/0/production_per_s");

  const Model ok = scene(with_reactions(R"([{"a": "v", "b": "u", "rate": 2.5}])"));
  ASSERT_EQ(ok.reactions.size(), 1u);
  EXPECT_EQ(ok.reactions[0].a, 1u);
  EXPECT_EQ(ok.reactions[0].product, kNoField);
  EXPECT_FLOAT_EQ(ok.reactions[0].rate_per_amount_s, 2.5f);
}

// Emitting cells, diffusion, production and two chained reactions on a grid of several
// parallel chunks: the state hash is the same with 1 and 2 threads.
TEST(SimFieldReactions, DeterministicAcrossThreadCounts) {
  const Model model = scene(R"({
    "boodle_scene": 1, "seed": 3,
    "fields": [{"name": "act", "origin_um": [-30, -30, -30], "spacing_um": 3, "dims": [21, 21, 21],
                "diffusion_um2_per_s": 20, "decay_per_s": 0.1},
               {"name": "inh", "origin_um": [-30, -30, -30], "spacing_um": 3, "dims": [21, 21, 21],
                "diffusion_um2_per_s": 200, "production_per_s": 0.5},
               {"name": "x", "origin_um": [-30, -30, -30], "spacing_um": 3, "dims": [21, 21, 21],
                "diffusion_um2_per_s": 5}],
    "reactions": [{"a": "act", "b": "inh", "rate": 0.05, "product": "x"},
                  {"a": "x", "b": "inh", "rate": 0.01}],
    "cell_types": [{"name": "src", "particles": 1, "emission_rate": 50, "field": "act",
                    "max_clusters": 0}],
    "cells": [{"type": "src", "position_um": [0, 0, 0]}, {"type": "src", "position_um": [12, 3, -7]}]
  })");
  ASSERT_GT(21u * 21u * 21u, 2 * kReactionGrain);
  Hash128 hashes[2];
  for (int threads : {1, 2}) {
    World world = make_world(model, 1);
    ParallelFor pool(threads);
    StepContext ctx{&pool};
    for (int s = 0; s < 25; ++s) step(model, world, ctx);
    EXPECT_GT(field_total(world.fields[2]), 0);
    hashes[threads - 1] = state_hash(world);
  }
  EXPECT_EQ(hashes[0], hashes[1]);
}

// The one trilinear stencil: deposit spreads an amount over 8 voxels with weights summing to 1,
// sample reads it back with the same weights, and both clamp outside the grid.
TEST(SimFieldStencil, DepositAndSampleShareTheStencil) {
  FieldSpec f;
  f.dims = {4, 5, 6};
  f.spacing_um = 2;
  f.origin_um = {1, 1, 1};
  FieldState s;
  init_field(f, s);
  deposit(f, s, {2.5f, 4.0f, 6.2f}, 8.0);
  EXPECT_NEAR(field_total(s), 8.0, 1e-12);
  int touched = 0;
  for (double v : s.value) touched += v > 0;
  EXPECT_EQ(touched, 8);
  // gx = 0.75, gy = 1.5, gz = 2.6: voxel (0, 1, 2) gets 0.25 * 0.5 * 0.4 of it.
  EXPECT_NEAR(s.value[(2 * 5 + 1) * 4 + 0], 8.0 * 0.25 * 0.5 * 0.4, 1e-6);
  for (double& v : s.value) v = 3;
  EXPECT_FLOAT_EQ(sample(f, s, {2.5f, 4.0f, 6.2f}), 3.0f);
  EXPECT_FLOAT_EQ(sample(f, s, {-100, 100, 1e6f}), 3.0f);  // clamped
  const Vec3f g = gradient(f, s, {3, 3, 3});
  EXPECT_FLOAT_EQ(g[0], 0.0f);
  deposit(f, s, {-50, -50, -50}, 1.0);  // clamped into voxel (0, 0, 0)
  EXPECT_DOUBLE_EQ(s.value[0], 4.0);
}

}  // namespace
}  // namespace boodle::sim
