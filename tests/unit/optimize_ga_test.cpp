// The binary GA: the settings' checks, determinism in all arguments, elitism, the copy case (no
// crossover, no mutation), selection pressure, OneMax for every selection and crossover, and
// the genome text form.
#include "boodle/optimize/ga.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>
#include <vector>

namespace boodle::optimize {
namespace {

double ones(const Bits& b) { return static_cast<double>(std::count(b.begin(), b.end(), 1)); }

std::vector<double> onemax(const std::vector<Bits>& population) {
  std::vector<double> f;
  for (const Bits& b : population) f.push_back(ones(b));
  return f;
}

double mean(const std::vector<double>& v) {
  return std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
}

/// The best OneMax fitness after `generations` generations.
double run_onemax(const GaSettings& s, int bits) {
  std::vector<Bits> population = initial_population(s, bits);
  for (int g = 0; g < s.generations; ++g)
    population = next_generation(s, g, population, onemax(population));
  const std::vector<double> f = onemax(population);
  return *std::max_element(f.begin(), f.end());
}

TEST(OptimizeGa, CheckNamesTheSettingAndItsRange) {
  const GaSettings good;
  EXPECT_TRUE(check(good, "exp.json#/ga"));
  auto error_at = [](GaSettings s) {
    auto r = check(s, "exp.json#/ga");
    EXPECT_FALSE(r);
    return r ? std::string() : r.error().where;
  };
  struct Case {
    void (*edit)(GaSettings&);
    const char* key;
  };
  const Case cases[] = {
      {[](GaSettings& s) { s.population = 1; }, "population"},
      {[](GaSettings& s) { s.generations = 0; }, "generations"},
      {[](GaSettings& s) { s.tournament_size = 17; }, "tournament_size"},
      {[](GaSettings& s) { s.tournament_size = 1; }, "tournament_size"},
      {[](GaSettings& s) { s.crossover_rate = 1.5; }, "crossover_rate"},
      {[](GaSettings& s) { s.mutation_rate = 2; }, "mutation_rate"},
      {[](GaSettings& s) { s.mutation_rate = std::nan(""); }, "mutation_rate"},
      {[](GaSettings& s) { s.elitism = 16; }, "elitism"},
      {[](GaSettings& s) { s.elitism = -1; }, "elitism"},
  };
  for (const Case& c : cases) {
    GaSettings s;
    c.edit(s);
    EXPECT_EQ(error_at(s), std::string("exp.json#/ga/") + c.key);
  }
  GaSettings s;
  s.tournament_size = 1;
  s.selection = Selection::kRank;  // the tournament size is not used
  EXPECT_TRUE(check(s, "x"));
  s = {};
  s.elitism = 16;
  auto r = check(s, "exp.json#/ga");
  EXPECT_EQ(r.error().message(), "exp.json#/ga/elitism: is 16 (expected 0..population - 1 (15))");
}

TEST(OptimizeGa, TheNextGenerationIsAPureFunctionOfItsArguments) {
  GaSettings s;
  s.population = 12;
  const std::vector<Bits> p0 = initial_population(s, 70);
  ASSERT_EQ(p0.size(), 12U);
  EXPECT_EQ(p0, initial_population(s, 70));
  EXPECT_NE(p0[0], p0[1]);
  const std::vector<double> f = onemax(p0);
  for (Crossover c : {Crossover::kOnePoint, Crossover::kTwoPoint, Crossover::kUniform}) {
    for (Selection sel : {Selection::kTournament, Selection::kRank}) {
      s.crossover = c;
      s.selection = sel;
      const std::vector<Bits> a = next_generation(s, 3, p0, f);
      EXPECT_EQ(a, next_generation(s, 3, p0, f));
      EXPECT_NE(a, next_generation(s, 4, p0, f));  // the generation is part of the key
      GaSettings other = s;
      other.seed = 2;
      EXPECT_NE(a, next_generation(other, 3, p0, f));
    }
  }
  GaSettings other = s;
  other.seed = 2;
  EXPECT_NE(p0, initial_population(other, 70));
}

TEST(OptimizeGa, TheEliteComeFirstBestFirstWithTiesByIndex) {
  GaSettings s;
  s.population = 10;
  s.elitism = 3;
  const std::vector<Bits> p = initial_population(s, 20);
  const std::vector<double> f = {1, 5, 2, 5, 0, 9, 3, 1, 5, 2};
  const std::vector<Bits> next = next_generation(s, 0, p, f);
  ASSERT_EQ(next.size(), 10U);
  EXPECT_EQ(next[0], p[5]);
  EXPECT_EQ(next[1], p[1]);  // 5 at indices 1, 3 and 8: the lower index first
  EXPECT_EQ(next[2], p[3]);
  for (const Bits& b : next) EXPECT_EQ(b.size(), 20U);
}

TEST(OptimizeGa, ThePopulationSizeIsKeptOddOrEven) {
  for (int n : {2, 3, 7, 8}) {
    for (int elite : {0, 1}) {
      GaSettings s;
      s.population = n;
      s.tournament_size = 2;
      s.elitism = elite;
      const std::vector<Bits> p = initial_population(s, 9);
      EXPECT_EQ(next_generation(s, 0, p, onemax(p)).size(), static_cast<std::size_t>(n));
    }
  }
}

TEST(OptimizeGa, WithoutCrossoverAndMutationChildrenAreCopiesOfFitterParents) {
  GaSettings s;
  s.population = 40;
  s.crossover_rate = 0;
  s.mutation_rate = 0;
  s.elitism = 0;
  for (Selection sel : {Selection::kTournament, Selection::kRank}) {
    s.selection = sel;
    const std::vector<Bits> p = initial_population(s, 50);
    const std::vector<double> f = onemax(p);
    const std::vector<Bits> next = next_generation(s, 0, p, f);
    for (const Bits& child : next) EXPECT_NE(std::find(p.begin(), p.end(), child), p.end());
    // Selection pressure: the copies are fitter on average than the parents they came from.
    EXPECT_GT(mean(onemax(next)), mean(f) + 1.0) << static_cast<int>(sel);
  }
}

TEST(OptimizeGa, MutationFlipsAboutTheRateOfBits) {
  GaSettings s;
  s.population = 50;
  s.crossover_rate = 0;
  s.elitism = 0;
  s.selection = Selection::kRank;
  const std::vector<Bits> zeros(50, Bits(200, 0));
  const std::vector<double> f(50, 1.0);
  auto flipped = [&](double rate) {
    s.mutation_rate = rate;
    double n = 0;
    for (const Bits& b : next_generation(s, 0, zeros, f)) n += ones(b);
    return n / (50.0 * 200.0);
  };
  EXPECT_EQ(flipped(0), 0);
  EXPECT_EQ(flipped(1), 1);
  EXPECT_NEAR(flipped(0.1), 0.1, 0.015);
  EXPECT_NEAR(flipped(-1), 1.0 / 200, 0.002);  // < 0: one flip per genome on average
}

TEST(OptimizeGa, OneMaxIsSolvedByEverySelectionAndCrossover) {
  for (Selection sel : {Selection::kTournament, Selection::kRank}) {
    for (Crossover c : {Crossover::kOnePoint, Crossover::kTwoPoint, Crossover::kUniform}) {
      GaSettings s;
      s.population = 30;
      s.generations = 40;
      s.selection = sel;
      s.crossover = c;
      s.seed = 7;
      EXPECT_GE(run_onemax(s, 60), 57) << static_cast<int>(sel) << " " << static_cast<int>(c);
    }
  }
}

TEST(OptimizeGa, GenomeTextRoundTripsAndRefusesOtherCharactersAndLengths) {
  const Bits b = {1, 0, 0, 1, 1};
  EXPECT_EQ(to_text(b), "10011");
  EXPECT_EQ(*from_text("10011", 5), b);
  EXPECT_EQ(to_text({}), "");
  EXPECT_TRUE(from_text("", 0));
  auto r = from_text("1001", 5);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::kFormat);
  EXPECT_EQ(r.error().message(), "genome text: has 4 characters (expected 5 bits of '0' or '1')");
  r = from_text("10 11", 5);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::kFormat);
  EXPECT_EQ(r.error().what, "character 2 is ' '");
}

}  // namespace
}  // namespace boodle::optimize
