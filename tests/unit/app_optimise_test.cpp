// The optimiser's workflow on a small demo project: a run's history is the same with 1 and 2
// threads; a run stopped after a generation and resumed ends with the same history as one that
// never stopped; and bad input (an unknown state, a target without voxels, a missing run, an
// experiment changed since the run began) is refused with the store unchanged.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "boodle/app/demo_project.hpp"
#include "boodle/app/optimise.hpp"
#include "boodle/app/ratings.hpp"
#include "boodle/app/selections.hpp"
#include "boodle/optimize/ga.hpp"
#include "test_util.hpp"
#include "optimise_test_util.hpp"

namespace boodle {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using testing::TempDir;

/// One small demo project for every test of this file (built once).
class AppOptimise : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir("app-optimise");
    auto r = testing::build_small_demo(dir_->path());
    ASSERT_TRUE(r) << r.error().message();
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static fs::path project() { return dir_->path() / "project"; }

  /// A short mock experiment (targets at 0.5, 1 and 1.5 s) written into the project's folder.
  static fs::path write_experiment(const std::string& name, const json& changes = json::object()) {
    const json e = testing::small_experiment(changes);
    const fs::path path = dir_->path() / (name + ".json");
    std::ofstream(path) << e.dump(2);
    return path;
  }

  static app::OptimiseRequest request(const fs::path& experiment, const std::string& run,
                                      int threads = 1) {
    app::OptimiseRequest r;
    r.experiment = experiment;
    r.project = project();
    r.run = run;
    r.threads = threads;
    r.overrides.particles = 1;
    return r;
  }

  /// The run's generations without their timing fields.
  static json history(const std::string& run) {
    auto shown = app::show_run(project(), run);
    EXPECT_TRUE(shown) << shown.error().message();
    json g = (*shown)["generations"];
    for (json& gen : g) {
      gen.erase("wall_s");
      for (json& genome : gen["genomes"]) genome.erase("wall_s");
    }
    return g;
  }

  static TempDir* dir_;
};

TempDir* AppOptimise::dir_ = nullptr;

/// Stops the run after `generations` generations (the check before the next one).
class StopAfter final : public Progress {
 public:
  explicit StopAfter(int generations) : left_(generations) {}
  void begin(std::string_view stage) override {
    if (stage.starts_with("generation")) --left_;
  }
  void update(double) override {}
  void end(std::string_view) override {}
  void note(std::string_view) override {}
  bool stop_requested() const override { return left_ <= 0; }

 private:
  int left_;
};

TEST_F(AppOptimise, OneAndTwoThreadsGiveTheSameHistory) {
  const fs::path e = write_experiment("threads");
  auto one = app::optimise(request(e, "one", 1));
  ASSERT_TRUE(one) << one.error().message();
  auto two = app::optimise(request(e, "two", 2));
  ASSERT_TRUE(two) << two.error().message();
  EXPECT_EQ(one->generations, 3);
  const json h = history("one");
  ASSERT_EQ(h.size(), 3U);
  EXPECT_EQ(h[0]["genomes"].size(), 4U);
  EXPECT_EQ(h.dump(), history("two").dump());
  EXPECT_EQ(one->best_bits, two->best_bits);
  // The history holds every genome's fitness terms per target.
  const json& g = h[2]["genomes"][0];
  EXPECT_EQ(g["targets"].size(), 3U);
  EXPECT_TRUE(g["targets"][0].contains("f"));
  EXPECT_TRUE(g["targets"][0].contains("cells"));
  EXPECT_EQ(g["bits"].get<std::string>().size(), 50U);  // 2 x 40 bits, 15 frozen per type
  auto runs = app::list_runs(project());
  ASSERT_TRUE(runs);
  bool found = false;
  for (const auto& r : *runs) found = found || (r.name == "one" && r.status == "finished");
  EXPECT_TRUE(found);
}

TEST_F(AppOptimise, AStoppedRunResumesToTheSameHistory) {
  const fs::path e = write_experiment("resume");
  auto whole = app::optimise(request(e, "whole"));
  ASSERT_TRUE(whole) << whole.error().message();
  StopAfter stop(1);
  auto part = app::optimise(request(e, "part"), &stop);
  ASSERT_FALSE(part);
  EXPECT_EQ(part.error().code, ErrorCode::kCancelled);
  EXPECT_EQ(history("part").size(), 1U);
  auto listed = app::list_runs(project());
  ASSERT_TRUE(listed);
  for (const auto& run : *listed)
    if (run.name == "part") {
      EXPECT_EQ(run.status, "cancelled");
    }
  app::OptimiseRequest resume = request("", "part");
  resume.resume = true;
  resume.overrides = {};  // the stored run's settings apply
  auto rest = app::optimise(resume);
  ASSERT_TRUE(rest) << rest.error().message();
  EXPECT_EQ(rest->evaluated, 2);
  EXPECT_EQ(history("part").dump(), history("whole").dump());
  EXPECT_EQ(rest->best_bits, whole->best_bits);  // the best over every stored generation
  EXPECT_EQ(rest->best_fitness, whole->best_fitness);
  // A run name is used once.
  auto again = app::optimise(request(e, "whole"));
  ASSERT_FALSE(again);
  EXPECT_EQ(again.error().code, ErrorCode::kConflict);
}

TEST_F(AppOptimise, ARatingChangesTheNextGeneration) {
  const fs::path e = write_experiment("rated", {{"ga", {{"generations", 2}}}});
  ASSERT_TRUE(app::optimise(request(e, "unrated")));
  app::OptimiseRequest rated = request(e, "rated");
  int asked = 0;
  // The person likes generation 0's worst phenotype best.
  rated.ratings = [&](const optimize::GenerationReport& report) {
    ++asked;
    optimize::Ratings r;
    if (report.generation != 0) return r;
    std::size_t worst = 0;
    for (std::size_t i = 0; i < report.fitness.size(); ++i) {
      r[i] = 0.0;
      if (report.fitness[i] < report.fitness[worst]) worst = i;
    }
    r[worst] = 1.0;
    return r;
  };
  ASSERT_TRUE(app::optimise(rated));
  EXPECT_EQ(asked, 2);
  const json plain = history("unrated"), with = history("rated");
  ASSERT_EQ(with.size(), 2U);
  EXPECT_EQ(with[0]["genomes"][0]["bits"], plain[0]["genomes"][0]["bits"]);  // same start
  EXPECT_TRUE(with[0]["genomes"][0].contains("rating"));
  EXPECT_FALSE(plain[0]["genomes"][0].contains("rating"));
  EXPECT_NE(with[1]["genomes"].dump(), plain[1]["genomes"].dump());
}

TEST_F(AppOptimise, RatingsOfAStoredGenerationCarryOnByGenome) {
  const fs::path e = write_experiment("book", {{"ga", {{"generations", 1}}}});
  ASSERT_TRUE(app::optimise(request(e, "book")));
  app::RatingBook book;
  auto rated = app::rate_genomes(project(), "book", 0, {{2, 0.75, {}}}, book, "request body#");
  ASSERT_TRUE(rated) << rated.error().message();
  EXPECT_TRUE(rated->stored);
  auto being_evaluated = app::rate_genomes(project(), "book", 1, {{0, 0.25, {}}}, book);
  ASSERT_TRUE(being_evaluated);
  EXPECT_FALSE(being_evaluated->stored);
  // Generation 1 holds generation 0's genome 2 at index 3, and its own rating of genome 0.
  const json h = history("book");
  optimize::GenerationReport next;
  next.generation = 1;
  for (int i = 0; i < 4; ++i)
    next.genomes.push_back(
        *optimize::from_text(h[0]["genomes"][i == 3 ? 2 : 0]["bits"].get<std::string>(), 50));
  const optimize::Ratings r = book.for_report(next);
  EXPECT_EQ(r, (optimize::Ratings{{0, 0.25}, {3, 0.75}}));
  auto where = [&](std::int64_t g, app::GenomeRating rating) {
    auto bad = app::rate_genomes(project(), "book", g, {rating}, book, "request body#");
    EXPECT_FALSE(bad);
    return bad ? std::string() : bad.error().where;
  };
  EXPECT_EQ(where(2, {0, 0.5, {}}), "request body#/generation");
  EXPECT_EQ(where(0, {99, 0.5, {}}), "request body#/ratings/0/genome");
  EXPECT_EQ(where(0, {0, 1.5, {}}), "request body#/ratings/0/rating");
  EXPECT_EQ(book.size(), 2U);
  EXPECT_FALSE(app::rate_genomes(project(), "no-such-run", 0, {}, book));
}

TEST_F(AppOptimise, BadInputIsRefusedAndTheStoreStaysAsItWas) {
  const auto before = app::list_runs(project());
  ASSERT_TRUE(before);
  auto fails = [&](const fs::path& e, const std::string& run, const std::string& where_starts) {
    auto r = app::optimise(request(e, run));
    ASSERT_FALSE(r) << run;
    EXPECT_EQ(r.error().where.rfind(where_starts, 0), 0U) << r.error().message();
  };
  const std::string file = (dir_->path() / "bad.json").string();
  fails(write_experiment("bad", {{"initial", {{"index", 7}}}}), "x1", file + "#/initial");
  fails(write_experiment("bad", {{"initial", {{"series", "nope"}}}}), "x2", file + "#/initial");
  fails(write_experiment("bad", {{"targets", {{{"series", "phantom"}, {"index", 9},
                                               {"time_s", 1}}}}}),
        "x3", file + "#/targets/0");
  fails(write_experiment("bad", {{"targets", {{{"series", "phantom"}, {"index", 1},
                                               {"time_s", 1}, {"selection", "none"}}}}}),
        "x4", file + "#/targets/0/selection");
  {
    // A target with fewer than four voxels spans no hull: the 2 voxels nearest a landmark.
    app::SelectRequest few;
    few.state = {project(), "phantom", 1};
    few.name = "two_voxels";
    few.mode = app::SelectionMode::kKnn;
    few.landmarks = {"1"};
    few.k = 2;
    few.replace = true;
    auto sel = app::make_selection(few);
    ASSERT_TRUE(sel) << sel.error().message();
    auto r = app::optimise(request(
        write_experiment("bad", {{"targets", {{{"series", "phantom"}, {"index", 1},
                                               {"time_s", 1}, {"selection", "two_voxels"}}}}}),
        "x7"));
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().where, file + "#/targets/0") << r.error().message();
    EXPECT_NE(r.error().message().find("2 segmented voxels"), std::string::npos)
        << r.error().message();
  }
  fails(write_experiment("bad", {{"genome", {{"frozen", {{"stress_level", 9}}}}}}), "x5",
        file + "#/genome/frozen/stress_level");
  // A gene the scene cannot take (morphogen reactivity without a field) is named before the run.
  {
    // merge_patch: null removes the key, so the gene is free.
    json e = {{"genome", {{"frozen", {{"morphogen_reactivity", nullptr}}}}}};
    auto r = app::optimise(request(write_experiment("bad", e), "x6"));
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().where, file + "#/genome") << r.error().message();
    EXPECT_NE(r.error().message().find("morphogen_reactivity"), std::string::npos)
        << r.error().message();
  }
  // Resuming a run that does not exist.
  app::OptimiseRequest missing = request("", "no-such-run");
  missing.resume = true;
  EXPECT_FALSE(app::optimise(missing));
  // Resuming a run whose experiment file changed since.
  const fs::path e = write_experiment("changing");
  StopAfter stop(1);
  ASSERT_FALSE(app::optimise(request(e, "changing"), &stop));
  const json kept = history("changing");
  write_experiment("changing", {{"fitness", {{"samples", 301}}}});
  app::OptimiseRequest resume = request("", "changing");
  resume.resume = true;
  auto r = app::optimise(resume);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::kConflict);
  EXPECT_NE(r.error().message().find("changed since"), std::string::npos) << r.error().message();
  EXPECT_EQ(history("changing").dump(), kept.dump());
  auto after = app::list_runs(project());
  ASSERT_TRUE(after);
  EXPECT_EQ(after->size(), before->size() + 1);  // only "changing" was added
}

}  // namespace
}  // namespace boodle
