// pagmo2 behind our ask/tell adapter, on toy problems that need no world: asking twice gives the
// same vectors, a tell answers exactly what was asked, NSGA-II's front is non-dominated, CMA-ES
// improves on a sphere, and a build without pagmo2 says so.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>

#include "boodle/optimize/experiment.hpp"
#include "boodle/optimize/pagmo_adapter.hpp"

namespace boodle::optimize {
namespace {

PagmoSettings settings(PagmoSettings::Kind kind, int population) {
  PagmoSettings s;
  s.kind = kind;
  s.population = population;
  s.seed = 7;
  s.lower = {-1, -1, -1};
  s.upper = {3, 3, 3};
  return s;
}

/// Schaffer-like: f1 = |x|^2, f2 = |x - 2|^2 (minimised; the front is the segment 0..2).
Objectives two_objectives(const DecisionVector& x) {
  double a = 0, b = 0;
  for (double v : x) {
    a += v * v;
    b += (v - 2) * (v - 2);
  }
  return {a, b};
}
Objectives sphere(const DecisionVector& x) {
  double a = 0;
  for (double v : x) a += (v - 1) * (v - 1);
  return {a};
}

std::vector<DecisionVector> corners(int n) {
  std::vector<DecisionVector> x;
  for (int i = 0; i < n; ++i) x.push_back({3.0 - 0.1 * i, -1.0 + 0.05 * i, 2.5});
  return x;
}

template <typename F>
std::vector<Objectives> score(const std::vector<DecisionVector>& x, F f) {
  std::vector<Objectives> out;
  for (const auto& v : x) out.push_back(f(v));
  return out;
}

bool dominates(const Objectives& a, const Objectives& b) {
  bool better = false;
  for (std::size_t k = 0; k < a.size(); ++k) {
    if (a[k] > b[k]) return false;
    better = better || a[k] < b[k];
  }
  return better;
}

TEST(OptimizePagmo, Nsga2AsksTheSameTwiceAndItsFrontIsNonDominated) {
  if (!have_pagmo()) GTEST_SKIP() << "built without pagmo2";
  auto a = make_pagmo_algorithm(settings(PagmoSettings::Kind::kNsga2, 8));
  ASSERT_TRUE(a) << a.error().message();
  EXPECT_EQ(a->objective_count(), 2U);
  const auto x0 = corners(8);
  ASSERT_TRUE(a->start(x0, score(x0, two_objectives)));
  for (int g = 0; g < 40; ++g) {
    auto x = a->ask();
    ASSERT_TRUE(x) << x.error().message();
    auto again = a->ask();
    ASSERT_TRUE(again);
    EXPECT_EQ(*x, *again);
    ASSERT_EQ(x->size(), 8U);
    ASSERT_TRUE(a->tell(score(*x, two_objectives)));
  }
  const auto f = a->population_f();
  const auto front = a->first_front();
  ASSERT_FALSE(front.empty());
  for (std::size_t i : front)
    for (const Objectives& other : f) EXPECT_FALSE(dominates(other, f[i]));
  // From corners far off the front, the front moves towards it: every start point is weakly
  // dominated by a member of the front, and its best f1 (the front's end at x = 0) falls.
  const auto f0 = score(x0, two_objectives);
  double start_f1 = 1e9, best_f1 = 1e9;
  for (const Objectives& o : f0) start_f1 = std::min(start_f1, o[0]);
  for (std::size_t i : front) best_f1 = std::min(best_f1, f[i][0]);
  for (const Objectives& start : f0) {
    bool covered = false;
    for (std::size_t i : front) covered = covered || (f[i][0] <= start[0] && f[i][1] <= start[1]);
    EXPECT_TRUE(covered);
  }
  EXPECT_LT(best_f1, 0.8 * start_f1);
}

TEST(OptimizePagmo, CmaesImprovesOnASphere) {
  if (!have_pagmo()) GTEST_SKIP() << "built without pagmo2";
  auto a = make_pagmo_algorithm(settings(PagmoSettings::Kind::kCmaes, 6));
  ASSERT_TRUE(a) << a.error().message();
  const auto x0 = corners(6);
  const auto f0 = score(x0, sphere);
  ASSERT_TRUE(a->start(x0, f0));
  double best = 1e9;
  for (int g = 0; g < 40; ++g) {
    auto x = a->ask();
    ASSERT_TRUE(x) << x.error().message();
    for (const auto& v : *x)
      for (std::size_t k = 0; k < v.size(); ++k) {
        EXPECT_GE(v[k], -1.0);  // force_bounds: every sample inside the box
        EXPECT_LE(v[k], 3.0);
      }
    const auto f = score(*x, sphere);
    for (const auto& o : f) best = std::min(best, o[0]);
    ASSERT_TRUE(a->tell(f));
  }
  double start_best = 1e9;
  for (const auto& o : f0) start_best = std::min(start_best, o[0]);
  EXPECT_LT(best, 0.01 * start_best);
}

TEST(OptimizePagmo, ATellMustAnswerItsAsk) {
  if (!have_pagmo()) GTEST_SKIP() << "built without pagmo2";
  auto a = make_pagmo_algorithm(settings(PagmoSettings::Kind::kNsga2, 8));
  ASSERT_TRUE(a);
  const auto x0 = corners(8);
  ASSERT_TRUE(a->start(x0, score(x0, two_objectives)));
  EXPECT_FALSE(a->tell(score(x0, two_objectives)));  // nothing asked yet
  auto x = a->ask();
  ASSERT_TRUE(x);
  EXPECT_FALSE(a->tell({{1.0, 2.0}}));  // one answer for eight vectors
}

TEST(OptimizePagmo, SettingsPagmoRefusesAreErrors) {
  if (!have_pagmo()) GTEST_SKIP() << "built without pagmo2";
  PagmoSettings s = settings(PagmoSettings::Kind::kNsga2, 8);
  s.crossover_rate = 1.0;  // pagmo's NSGA-II takes [0, 1)
  auto a = make_pagmo_algorithm(s);
  ASSERT_FALSE(a);
  EXPECT_EQ(a.error().code, ErrorCode::kInvalidArgument);
  s = settings(PagmoSettings::Kind::kNsga2, 8);
  s.lower.clear();
  s.upper.clear();
  EXPECT_FALSE(make_pagmo_algorithm(s));
}

TEST(OptimizePagmo, ABuildWithoutPagmoSaysSo) {
  if (have_pagmo()) GTEST_SKIP() << "built with pagmo2";
  auto a = make_pagmo_algorithm(settings(PagmoSettings::Kind::kNsga2, 8));
  ASSERT_FALSE(a);
  EXPECT_EQ(a.error().code, ErrorCode::kUnsupported);
}

TEST(OptimizePagmo, TheExperimentChecksNameABuildWithoutPagmo) {
  // What `--algorithm nsga2|cmaes` over an experiment file meets (app::prepare_experiment calls
  // check_algorithm after the overrides): accepted with pagmo2, else an error at the algorithm.
  Experiment e;
  e.ga.population = 8;
  e.fitness.objectives = {Objective::kShape, Objective::kCellCount};
  TargetSpec t3;
  t3.time_s = 60;
  t3.cells = 1296;
  e.targets.push_back(t3);
  for (Algorithm a : {Algorithm::kNsga2, Algorithm::kCmaes}) {
    e.ga.algorithm = a;
    auto ok = check_algorithm(e, "--algorithm over exp.json");
    if (have_pagmo()) {
      EXPECT_TRUE(ok) << ok.error().message();
      continue;
    }
    ASSERT_FALSE(ok);
    EXPECT_EQ(ok.error().where, "--algorithm over exp.json#/ga/algorithm");
    EXPECT_NE(ok.error().message().find("in a build without pagmo2"), std::string::npos)
        << ok.error().message();
  }
  e.ga.algorithm = Algorithm::kBinary;  // the paper's GA needs no pagmo2
  EXPECT_TRUE(check_algorithm(e, "exp.json"));
}

}  // namespace
}  // namespace boodle::optimize
