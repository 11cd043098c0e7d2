// Run reports (app/report.hpp): the best genome of a history, its re-evaluation, the HTML report
// and the best phenotype's ParaView series, on a tiny run of the mock experiment.

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "boodle/app/demo_project.hpp"
#include "boodle/app/optimise.hpp"
#include "boodle/app/report.hpp"
#include "boodle/store/project.hpp"
#include "test_util.hpp"
#include "optimise_test_util.hpp"

namespace boodle {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using testing::TempDir;

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

/// Whether `text` is well-formed XML as far as tags go: every tag closed in order, attribute
/// values quoted, and no bare '&' or '<' in text (a page that an XML parser reads).
::testing::AssertionResult well_formed(const std::string& text) {
  std::vector<std::string> open;
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] == '&') {
      const std::size_t semi = text.find(';', i);
      const std::string entity = text.substr(i, semi == std::string::npos ? 8 : semi - i + 1);
      if (entity != "&amp;" && entity != "&lt;" && entity != "&gt;" && entity != "&quot;")
        return ::testing::AssertionFailure() << "entity " << entity << " at " << i;
      continue;
    }
    if (text[i] != '<') continue;
    const std::size_t end = text.find('>', i);
    if (end == std::string::npos) return ::testing::AssertionFailure() << "open tag at " << i;
    const std::string tag = text.substr(i + 1, end - i - 1);
    i = end;
    if (tag.starts_with("!DOCTYPE")) continue;
    if (count(tag, "\"") % 2 != 0 || tag.find('<') != std::string::npos)
      return ::testing::AssertionFailure() << "bad tag <" << tag << ">";
    const std::string name =
        tag.substr(tag[0] == '/' ? 1 : 0, tag.find_first_of(" /", 1) - (tag[0] == '/' ? 1 : 0));
    if (tag[0] == '/') {
      if (open.empty() || open.back() != name)
        return ::testing::AssertionFailure()
               << "</" << name << "> closes <" << (open.empty() ? "" : open.back()) << ">";
      open.pop_back();
    } else if (tag.back() != '/') {
      open.push_back(name);
    }
  }
  if (!open.empty()) return ::testing::AssertionFailure() << "<" << open.back() << "> not closed";
  return ::testing::AssertionSuccess();
}

/// A demo project (48 voxels) with a run "tiny-run" of the mock experiment, targets at 1, 2 and
/// 3 s, 2 generations of 4 genomes at one particle per cell: built once for the suite.
class AppReport : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = std::make_unique<TempDir>("app-report");
    demo::DemoOptions options;
    options.out = dir_->path();
    options.size = 48;
    options.threads = 1;
    auto demo = app::build_demo_project(options);
    ASSERT_TRUE(demo) << demo.error().message();
    const json experiment = {
        {"boodle_experiment", 1},
        {"name", "tiny"},
        {"scene", testing::mock_scene_path()},
        {"initial", {{"series", "phantom"}, {"index", 0}}},
        {"targets",
         json::array({{{"series", "phantom"}, {"index", 1}, {"time_s", 1}, {"cells", 554}},
                      {{"series", "phantom"}, {"index", 2}, {"time_s", 2}, {"cells", 889}},
                      {{"series", "phantom"}, {"index", 3}, {"time_s", 3}, {"cells", 1296}}})},
        {"genome", testing::frozen_morphogen_genome()},
        {"ga", {{"population", 4}, {"generations", 2}, {"seed", 1}}},
        {"fitness", {{"samples", 500}}}};
    std::ofstream(*dir_ / "experiment.json") << experiment.dump(2);
    app::OptimiseRequest request;
    request.experiment = *dir_ / "experiment.json";
    request.project = project();
    request.run = "tiny-run";
    request.overrides.particles = 1;
    request.threads = 1;
    auto r = app::optimise(request);
    ASSERT_TRUE(r) << r.error().message();
  }
  static void TearDownTestSuite() { dir_.reset(); }

  static fs::path project() { return dir_->path() / "project"; }
  /// The run's stored "generations".
  static json history() {
    auto shown = app::show_run(project(), "tiny-run");
    EXPECT_TRUE(shown);
    return shown ? (*shown)["generations"] : json::array();
  }

  static std::unique_ptr<TempDir> dir_;
};
std::unique_ptr<TempDir> AppReport::dir_;

TEST(AppReportBest, HighestFitnessEarliestGenerationLowestIndex) {
  const json generations = json::parse(R"([
    {"generation": 0, "genomes": [{"bits": "00", "fitness": 0.5}, {"bits": "01", "fitness": 0.7},
                                  {"bits": "10", "fitness": 0.7}]},
    {"generation": 1, "genomes": [{"bits": "11", "fitness": 0.7}, {"bits": "00", "fitness": null}]}
  ])");
  auto best = app::best_genome(generations, "run");
  ASSERT_TRUE(best) << best.error().message();
  EXPECT_EQ(best->generation, 0);
  EXPECT_EQ(best->index, 1u);
  EXPECT_EQ(best->bits, "01");
  EXPECT_EQ(best->fitness, 0.7);
  auto none = app::best_genome(json::array(), "run 'x'");
  ASSERT_FALSE(none);
  EXPECT_EQ(none.error().code, ErrorCode::kNotFound);
  EXPECT_NE(none.error().message().find("no generations yet"), std::string::npos);
}

TEST(AppReportBest, ChosenFrontMemberIsTheBestShapeWithinTwentyPercentAtTheLastTarget) {
  // The last front, cells per target: 1 000 at t3 is 22.8 % short of 1 296, 1 100 and 1 500
  // are within 20 %; of those two, the better shape is 0.80.
  const json generations = json::parse(R"([
    {"generation": 0, "front": [{"shape": 0.99, "cells": [300, 600, 1296]}]},
    {"generation": 1, "front": [{"shape": 0.95, "cells": [500, 800, 1000]},
                                {"shape": 0.70, "cells": [500, 800, 1100]},
                                {"shape": 0.80, "cells": [500, 800, 1500]},
                                {"shape": 0.90, "cells": [500, 800, 8392]}]}
  ])");
  EXPECT_EQ(app::chosen_front_member(generations, 1296), std::optional<std::size_t>(2));
  EXPECT_EQ(app::chosen_front_member(generations, 8392), std::optional<std::size_t>(3));
  EXPECT_EQ(app::chosen_front_member(generations, 100), std::nullopt);  // none in the band
  EXPECT_EQ(app::chosen_front_member(generations, 0), std::nullopt);    // no expected count
  EXPECT_EQ(app::chosen_front_member(json::array(), 1296), std::nullopt);
  const json binary = json::parse(R"([{"generation": 0, "genomes": []}])");  // no front
  EXPECT_EQ(app::chosen_front_member(binary, 1296), std::nullopt);
}

TEST_F(AppReport, BestPhenotypeReproducesTheStoredBest) {
  const json generations = history();
  double stored_best = -1;
  for (const json& g : generations)
    stored_best = std::max(stored_best, g["best_fitness"].get<double>());
  auto best = app::best_phenotype(project(), "tiny-run");
  ASSERT_TRUE(best) << best.error().message();
  EXPECT_TRUE(best->reproduced);
  EXPECT_EQ(best->best.fitness, stored_best);
  EXPECT_EQ(best->evaluation.fitness, stored_best);  // deterministic: bit for bit
  const json& stored = generations[best->best.generation]["genomes"][best->best.index];
  EXPECT_EQ(stored["bits"], best->best.bits);
  ASSERT_EQ(best->evaluation.targets.size(), 3u);
  for (const auto& t : best->evaluation.targets) {
    EXPECT_FALSE(t.segments.empty());
    EXPECT_FALSE(t.hull_triangles.empty());
  }
}

TEST_F(AppReport, ReportHasEveryPlotTheSegmentsAndTheBestF) {
  const fs::path out = dir_->path() / "report.html";
  auto r = app::write_report(project(), "tiny-run", out);
  ASSERT_TRUE(r) << r.error().message();
  EXPECT_TRUE(r->reproduced);
  const std::string html = read_text(out);
  EXPECT_TRUE(well_formed(html));
  // Fitness, cell count, and two views per target.
  EXPECT_EQ(count(html, "<svg "), 2u + 2u * 3u);
  EXPECT_EQ(count(html, "</svg>"), 2u + 2u * 3u);
  for (const char* id :
       {"id=\"fitness\"", "id=\"cells\"", "id=\"target-0-x-y\"", "id=\"target-2-x-z\""})
    EXPECT_NE(html.find(id), std::string::npos) << id;
  EXPECT_NE(html.find("Run tiny-run"), std::string::npos);
  EXPECT_NE(html.find(fmt::format("F {:.4f}", r->best.fitness)), std::string::npos);
  // Green shortest-distance segments in every view, and both hulls.
  EXPECT_EQ(count(html, "class=\"segments\" d=\"M"), 6u);
  EXPECT_EQ(count(html, "class=\"segments\""),
            count(html, "stroke=\"#2ca02c\" stroke-width=\"1.2\""));
  EXPECT_EQ(count(html, "class=\"target-hull\""), 6u);
  EXPECT_EQ(count(html, "class=\"simulated-hull\""), 6u);
  // Table 1 of both cell types, frozen genes marked; nothing loaded from elsewhere.
  EXPECT_NE(html.find("<h3>epithelium</h3>"), std::string::npos);
  EXPECT_NE(html.find("<td>stiffness</td>"), std::string::npos);
  EXPECT_NE(html.find("<td>frozen</td>"), std::string::npos);
  EXPECT_EQ(html.find("<script"), std::string::npos);
  EXPECT_EQ(html.find("href="), std::string::npos);
  // The page depends on the run only.
  auto again = app::write_report(project(), "tiny-run", dir_->path() / "again.html");
  ASSERT_TRUE(again);
  EXPECT_EQ(read_text(dir_->path() / "again.html"), html);
}

TEST_F(AppReport, ExportBestWritesTheSeriesToTheLastTarget) {
  app::ExportBestRequest request;
  request.project = project();
  request.run = "tiny-run";
  request.out = dir_->path() / "best";
  request.every = 50;
  request.threads = 2;
  auto r = app::export_best(request);
  ASSERT_TRUE(r) << r.error().message();
  const std::int64_t steps = r->simulation.steps;
  EXPECT_EQ(steps, 180);  // 3 s at dt 1/60 s
  ASSERT_TRUE(r->simulation.pvd);
  const std::string pvd = read_text(*r->simulation.pvd);
  const std::int64_t frames = 1 + steps / 50 + (steps % 50 != 0 ? 1 : 0);
  EXPECT_EQ(static_cast<std::int64_t>(count(pvd, "part=\"0\"")), frames);
  // The same world as the evaluation: the best genome's cells at the last target.
  const json generations = history();
  const json& stored = generations[r->best.generation]["genomes"][r->best.index];
  EXPECT_EQ(static_cast<std::int64_t>(r->simulation.cells),
            stored["targets"][2]["cells"].get<std::int64_t>());
}

TEST_F(AppReport, ClearErrors) {
  auto unknown = app::best_phenotype(project(), "nope");
  ASSERT_FALSE(unknown);
  EXPECT_EQ(unknown.error().code, ErrorCode::kNotFound);
  EXPECT_NE(unknown.error().message().find("tiny-run"), std::string::npos);  // lists the runs
  {
    auto p = store::Project::open(project(), store::OpenMode::kOpenExisting);
    ASSERT_TRUE(p);
    store::RunRecord empty;
    empty.name = "empty";
    empty.experiment_json = "{}";
    empty.settings_json = "{}";
    ASSERT_TRUE(p->create_run(empty));
  }
  auto no_generations = app::write_report(project(), "empty", dir_->path() / "e.html");
  ASSERT_FALSE(no_generations);
  EXPECT_EQ(no_generations.error().code, ErrorCode::kNotFound);
  EXPECT_NE(no_generations.error().message().find("no generations yet"), std::string::npos);
  auto unwritable = app::write_report(project(), "tiny-run", dir_->path() / "missing" / "r.html");
  ASSERT_FALSE(unwritable);
  EXPECT_EQ(unwritable.error().code, ErrorCode::kIo);
  EXPECT_FALSE(fs::exists(dir_->path() / "missing"));
  app::ExportBestRequest request{project(), "tiny-run", dir_->path() / "x", 0, 1};
  auto every = app::export_best(request);
  ASSERT_FALSE(every);
  EXPECT_EQ(every.error().code, ErrorCode::kInvalidArgument);
  std::ofstream(dir_->path() / "a-file") << "x";
  request.every = 10;
  request.out = dir_->path() / "a-file" / "best";  // a folder inside a file
  auto unmakeable = app::export_best(request);
  ASSERT_FALSE(unmakeable);
  EXPECT_EQ(unmakeable.error().code, ErrorCode::kIo);
}

}  // namespace
}  // namespace boodle
