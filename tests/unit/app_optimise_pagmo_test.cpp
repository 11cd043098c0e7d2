// The multi-objective mode (pagmo2's NSGA-II) and CMA-ES on the small mock experiment at N = 1:
// the history records a non-dominated front that improves, CMA-ES improves, 1 and 2 threads give
// the same history, a stopped run resumes to the same history, and bad settings are refused
// with the JSON pointer of the field.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <string>

#include "boodle/app/optimise.hpp"
#include "boodle/app/report.hpp"
#include "boodle/optimize/experiment.hpp"
#include "boodle/optimize/pagmo_adapter.hpp"
#include "optimise_test_util.hpp"
#include "test_util.hpp"

namespace boodle {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

/// NSGA-II over (shape, count error): 8 genomes (its least), `generations` generations.
json nsga2(int generations) {
  return {{"ga",
           {{"algorithm", "nsga2"},
            {"population", 8},
            {"generations", generations},
            {"tournament_size", nullptr},  // a binary GA key: removed by the merge patch
            {"seed", 5}}},
          {"fitness", {{"objectives", {"shape", "cell_count"}}}}};
}

json cmaes(int generations) {
  return {{"ga",
           {{"algorithm", "cmaes"},
            {"population", 6},
            {"generations", generations},
            {"tournament_size", nullptr},
            {"seed", 5}}},
          {"fitness", {{"objectives", {"shape", "cell_count"}}}}};
}

/// Stops a run before generation `at` (0-based) is evaluated.
class StopBefore final : public Progress {
 public:
  explicit StopBefore(int at) : at_(at) {}
  void begin(std::string_view stage) override { seen_ += stage.starts_with("generation") ? 1 : 0; }
  void update(double) override {}
  void end(std::string_view) override {}
  void note(std::string_view) override {}
  bool stop_requested() const override { return seen_ >= at_; }

 private:
  int at_, seen_ = 0;
};

class AppOptimisePagmo : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (!optimize::have_pagmo()) return;
    dir_ = new testing::TempDir("app-optimise-pagmo");
    auto r = testing::build_small_demo(dir_->path());
    ASSERT_TRUE(r) << r.error().message();
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  void SetUp() override {
    if (!optimize::have_pagmo()) GTEST_SKIP() << "built without pagmo2";
  }

  /// Runs the small experiment with `changes` as run `run` (a new one) at N = 1.
  static Expected<app::OptimiseResult> run(const json& changes, const std::string& run,
                                           int threads, Progress* progress = nullptr) {
    const fs::path file = dir_->path() / (run + ".json");
    std::ofstream(file) << testing::small_experiment(changes).dump(2);
    app::OptimiseRequest r;
    r.experiment = file;
    r.project = dir_->path() / "project";
    r.run = run;
    r.threads = threads;
    r.overrides.particles = 1;
    return app::optimise(r, progress);
  }
  /// Resumes run `run` with its stored settings; the generations it evaluated (-1: it failed).
  static std::int64_t resume(const std::string& run) {
    app::OptimiseRequest r;
    r.project = dir_->path() / "project";
    r.run = run;
    r.resume = true;
    r.threads = 1;
    auto rest = app::optimise(r);
    EXPECT_TRUE(rest) << rest.error().message();
    return rest ? rest->evaluated : -1;
  }
  static json generations(const std::string& run) {
    auto shown = app::show_run(dir_->path() / "project", run);
    EXPECT_TRUE(shown) << shown.error().message();
    return shown ? testing::without_timing((*shown)["generations"]) : json();
  }

  static testing::TempDir* dir_;
};

testing::TempDir* AppOptimisePagmo::dir_ = nullptr;

/// a is at least as good as b in both objectives (shape up, count error down).
bool weakly_dominates(const json& a, const json& b) {
  return a["shape"].get<double>() >= b["shape"].get<double>() &&
         a["count_error"].get<double>() <= b["count_error"].get<double>();
}
bool dominates(const json& a, const json& b) {
  return weakly_dominates(a, b) && (a["shape"] != b["shape"] || a["count_error"] != b["count_error"]);
}

TEST_F(AppOptimisePagmo, Nsga2RecordsANonDominatedFrontThatImproves) {
  auto one = run(nsga2(4), "nsga2-one", 1);
  ASSERT_TRUE(one) << one.error().message();
  const json h = generations("nsga2-one");
  ASSERT_EQ(h.size(), 4U);
  json seen = json::array();  // every genome evaluated so far
  for (const json& g : h) {
    EXPECT_EQ(g["algorithm"], "nsga2");
    ASSERT_EQ(g["genomes"].size(), 8U);
    for (const json& genome : g["genomes"]) {
      seen.push_back(genome);
      ASSERT_EQ(genome["objectives"].size(), 2U);
      EXPECT_EQ(genome["objectives"][0].get<double>(), -genome["shape"].get<double>());
      EXPECT_EQ(genome["x"].size(), 14U);  // one real per free gene: 2 types x (12 - 5 frozen)
    }
    const json& front = g["front"];
    ASSERT_FALSE(front.empty());
    // NSGA-II is elitist: no genome evaluated so far dominates a member of the front.
    for (const json& member : front) {
      EXPECT_EQ(member["cells"].size(), 3U);
      for (const json& other : seen) EXPECT_FALSE(dominates(other, member)) << other.dump();
    }
  }
  // The last front covers the first (every first-front genome is weakly dominated by one of
  // it) and improves on it: some first-front genome is strictly dominated.
  bool improved = false;
  for (const json& first : h.front()["front"]) {
    bool covered = false;
    for (const json& last : h.back()["front"]) {
      covered = covered || weakly_dominates(last, first);
      improved = improved || dominates(last, first);
    }
    EXPECT_TRUE(covered) << first.dump();
  }
  EXPECT_TRUE(improved);
  // Two threads: the same history.
  auto two = run(nsga2(4), "nsga2-two", 2);
  ASSERT_TRUE(two) << two.error().message();
  EXPECT_EQ(generations("nsga2-two").dump(), h.dump());
  // Stopped after two generations and resumed: the same history again.
  StopBefore stop(2);
  auto part = run(nsga2(4), "nsga2-part", 1, &stop);
  ASSERT_FALSE(part);
  EXPECT_EQ(part.error().code, ErrorCode::kCancelled);
  EXPECT_EQ(resume("nsga2-part"), 2);
  EXPECT_EQ(generations("nsga2-part").dump(), h.dump());
  // The report draws the front: F over the count error, and a table of the last front.
  const fs::path html = dir_->path() / "nsga2.html";
  auto report = app::write_report(dir_->path() / "project", "nsga2-one", html);
  ASSERT_TRUE(report) << report.error().message();
  std::ifstream in(html);
  const std::string page((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(page.find("<svg xmlns=\"http://www.w3.org/2000/svg\" id=\"front\""), std::string::npos);
  EXPECT_NE(page.find("Non-dominated front"), std::string::npos);
  // It says which front member meets the +-20 % bar at the last target, or that none does.
  EXPECT_TRUE(page.find("<p id=\"chosen\">Chosen genome") != std::string::npos ||
              page.find("No member of the last front is within") != std::string::npos);
}

TEST_F(AppOptimisePagmo, CmaesImprovesTheScalarFitness) {
  auto one = run(cmaes(4), "cmaes-one", 1);
  ASSERT_TRUE(one) << one.error().message();
  const json h = generations("cmaes-one");
  ASSERT_EQ(h.size(), 4U);
  EXPECT_EQ(h[0]["algorithm"], "cmaes");
  EXPECT_FALSE(h[0].contains("front"));
  // The scalar fitness, shape / (1 + count error): CMA-ES's last generation beats the best of
  // the random start (its samples spread wide at first, sigma0 = half of each range, so the
  // mean need not rise in 4 generations).
  EXPECT_GT(h.back()["best_fitness"].get<double>(), h.front()["best_fitness"].get<double>());
  EXPECT_GT(one->best_fitness, h.front()["best_fitness"].get<double>());
  auto two = run(cmaes(4), "cmaes-two", 2);
  ASSERT_TRUE(two) << two.error().message();
  EXPECT_EQ(generations("cmaes-two").dump(), h.dump());
  // Resumed after 3 generations: the replay rebuilds CMA-ES's covariance and step from the
  // stored objectives, so the last generation is the same.
  StopBefore stop(3);
  ASSERT_FALSE(run(cmaes(4), "cmaes-part", 1, &stop));
  EXPECT_EQ(resume("cmaes-part"), 1);
  EXPECT_EQ(generations("cmaes-part").dump(), h.dump());
}

/// The error of the small experiment with `changes`, parsed as "exp.json".
std::string parse_error(const json& changes) {
  auto e = optimize::parse_experiment(testing::small_experiment(changes), "exp.json", ".");
  return e ? std::string("accepted") : e.error().where + ": " + e.error().message();
}

TEST(OptimizeAlgorithmSettings, BadSettingsAreRefusedWithTheirPointer) {
  json changes = nsga2(2);
  changes["ga"]["algorithm"] = "pso";
  EXPECT_NE(parse_error(changes).find("exp.json#/ga/algorithm"), std::string::npos);
  if (!optimize::have_pagmo()) {  // a build without pagmo2 names the algorithm
    EXPECT_NE(parse_error(nsga2(2)).find("#/ga/algorithm"), std::string::npos);
    return;
  }
  EXPECT_EQ(parse_error(nsga2(2)), "accepted");
  EXPECT_EQ(parse_error(cmaes(2)), "accepted");
  changes = nsga2(2);
  changes["ga"]["population"] = 6;  // NSGA-II takes multiples of 4
  EXPECT_NE(parse_error(changes).find("#/ga/population"), std::string::npos);
  changes = nsga2(2);
  changes["fitness"]["objectives"] = {"shape"};
  EXPECT_NE(parse_error(changes).find("#/fitness/objectives"), std::string::npos);
  changes = nsga2(2);
  changes["ga"]["sigma0"] = 0.3;  // a CMA-ES key
  EXPECT_NE(parse_error(changes).find("#/ga/sigma0"), std::string::npos);
  changes = nsga2(2);
  changes["ga"]["eta_c"] = 500;
  EXPECT_NE(parse_error(changes).find("#/ga/eta_c"), std::string::npos);
  changes = nsga2(2);
  changes["ga"]["crossover_rate"] = 1.0;
  EXPECT_NE(parse_error(changes).find("#/ga/crossover_rate"), std::string::npos);
  changes = cmaes(2);
  changes["ga"]["population"] = 4;
  EXPECT_NE(parse_error(changes).find("#/ga/population"), std::string::npos);
  changes = cmaes(2);
  changes["ga"]["elitism"] = 1;  // a binary GA key
  EXPECT_NE(parse_error(changes).find("#/ga/elitism"), std::string::npos);
  changes = cmaes(2);
  changes["ga"]["sigma0"] = 0;
  EXPECT_NE(parse_error(changes).find("#/ga/sigma0"), std::string::npos);
  // NSGA-II's count objective needs an expected count somewhere.
  json no_counts = testing::small_experiment(nsga2(2));
  for (json& t : no_counts["targets"]) t.erase("cells");
  auto e = optimize::parse_experiment(no_counts, "exp.json", ".");
  ASSERT_FALSE(e);
  EXPECT_EQ(e.error().where, "exp.json#/targets");
}

}  // namespace
}  // namespace boodle
