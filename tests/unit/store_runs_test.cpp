// Tests of the optimisation runs in the project store (schema v3): runs and their generations,
// the checkpoint replaced with each generation, refused writes that change nothing, reopening,
// and the migration of a v2 project.

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "boodle/store/detail/migrations.hpp"
#include "boodle/store/project.hpp"

namespace fs = std::filesystem;
using namespace boodle;
using namespace boodle::store;

namespace {

class RunsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("boodle-runs-" + std::to_string(::getpid()) + "-" +
                                        std::to_string(std::random_device{}()));
    reopen(OpenMode::kCreateIfMissing);
  }
  void TearDown() override {
    project_.reset();
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  void reopen(OpenMode mode = OpenMode::kOpenExisting) {
    project_.reset();
    auto p = Project::open(dir_, mode);
    ASSERT_TRUE(p) << p.error().message();
    project_.emplace(std::move(*p));
  }
  static RunRecord sample_run(std::string name) {
    RunRecord r;
    r.name = std::move(name);
    r.experiment_json = R"({"initial": {"series": "phantom", "index": 0}})";
    r.experiment_hash = "0123456789abcdef0123456789abcdef";
    r.settings_json = R"({"population": 8, "seed": 3})";
    return r;
  }
  static GenerationRecord generation(std::int64_t g) {
    return {g, R"({"best": )" + std::to_string(g) + "}"};
  }
  void append(const std::string& run, std::int64_t g) {
    auto r = project_->append_generation(run, generation(g),
                                         R"({"next_generation": )" + std::to_string(g + 1) + "}");
    ASSERT_TRUE(r) << r.error().message();
  }
  // Every table's rows; a failed dump reads as its message, so a comparison shows it.
  std::string dump() const {
    auto d = detail::dump_tables(*project_);
    return d ? *d : "dump failed: " + d.error().message();
  }

  fs::path dir_;
  std::optional<Project> project_;
};

TEST_F(RunsTest, CreateFindLoadListAndDelete) {
  EXPECT_EQ(project_->schema_version(), 3);
  ASSERT_TRUE(project_->create_run(sample_run("first")));
  RunRecord second = sample_run("second");
  second.status = "finished";
  second.generations_done = 7;  // set by the store, not by the caller
  ASSERT_TRUE(project_->create_run(second));

  auto found = project_->find_run("first");
  ASSERT_TRUE(found && *found);
  EXPECT_EQ((*found)->experiment_json, sample_run("first").experiment_json);
  EXPECT_EQ((*found)->experiment_hash, sample_run("first").experiment_hash);
  EXPECT_EQ((*found)->settings_json, sample_run("first").settings_json);
  EXPECT_EQ((*found)->status, "running");
  EXPECT_EQ((*found)->generations_done, 0);
  EXPECT_EQ((*found)->created_utc.size(), 20U);  // 2026-01-02T03:04:05Z
  EXPECT_EQ((*found)->updated_utc, (*found)->created_utc);
  auto none = project_->find_run("third");
  ASSERT_TRUE(none);
  EXPECT_FALSE(*none);

  auto loaded = project_->load_run("second");
  ASSERT_TRUE(loaded);
  EXPECT_EQ(loaded->status, "finished");
  EXPECT_EQ(loaded->generations_done, 0);
  auto list = project_->list_runs();
  ASSERT_TRUE(list);
  ASSERT_EQ(list->size(), 2U);
  EXPECT_EQ((*list)[0].name, "first");  // creation order
  EXPECT_EQ((*list)[1].name, "second");

  ASSERT_TRUE(project_->set_run_status("first", "cancelled"));
  EXPECT_EQ(project_->load_run("first")->status, "cancelled");
  auto bad_status = project_->set_run_status("first", "paused");
  ASSERT_FALSE(bad_status);
  EXPECT_EQ(bad_status.error().code, ErrorCode::kInvalidArgument);

  append("first", 0);
  ASSERT_TRUE(project_->delete_run("first"));
  EXPECT_FALSE(*project_->find_run("first"));
  EXPECT_EQ(*detail::query_text(*project_, "SELECT COUNT(*) FROM run_generations"), "0");
  auto again = project_->delete_run("first");
  ASSERT_FALSE(again);
  EXPECT_EQ(again.error().code, ErrorCode::kNotFound);
  EXPECT_EQ(project_->list_runs()->size(), 1U);
}

TEST_F(RunsTest, ANameIsTakenOnceAndMustNotBeEmpty) {
  ASSERT_TRUE(project_->create_run(sample_run("r")));
  const std::string before = dump();
  auto taken = project_->create_run(sample_run("r"));
  ASSERT_FALSE(taken);
  EXPECT_EQ(taken.error().code, ErrorCode::kConflict);
  auto empty = project_->create_run(sample_run(""));
  ASSERT_FALSE(empty);
  EXPECT_EQ(empty.error().code, ErrorCode::kInvalidArgument);
  RunRecord odd = sample_run("odd");
  odd.status = "paused";
  EXPECT_EQ(project_->create_run(odd).error().code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(dump(), before);
}

TEST_F(RunsTest, GenerationsAppendInOrderAndReplaceTheCheckpoint) {
  ASSERT_TRUE(project_->create_run(sample_run("r")));
  EXPECT_EQ(*project_->run_checkpoint("r"), "");
  EXPECT_TRUE(project_->run_generations("r")->empty());
  for (int g = 0; g < 3; ++g) {
    append("r", g);
    EXPECT_EQ(*project_->run_checkpoint("r"), R"({"next_generation": )" + std::to_string(g + 1) +
                                                 "}");
  }
  EXPECT_EQ(project_->load_run("r")->generations_done, 3);
  auto gens = project_->run_generations("r");
  ASSERT_TRUE(gens);
  ASSERT_EQ(gens->size(), 3U);
  for (int g = 0; g < 3; ++g) {
    EXPECT_EQ((*gens)[g].generation, g);
    EXPECT_EQ((*gens)[g].history_json, generation(g).history_json);
  }
}

TEST_F(RunsTest, AnOutOfOrderGenerationIsAConflictAndChangesNothing) {
  ASSERT_TRUE(project_->create_run(sample_run("r")));
  append("r", 0);
  append("r", 1);
  const std::string before = dump();
  for (std::int64_t g : {0, 1, 3, -1}) {
    auto r = project_->append_generation("r", generation(g), "{}");
    ASSERT_FALSE(r) << g;
    EXPECT_EQ(r.error().code, ErrorCode::kConflict);
    EXPECT_NE(r.error().message().find("the run has 2 generations stored (expected generation 2 "
                                       "next)"),
              std::string::npos)
        << r.error().message();
  }
  EXPECT_EQ(dump(), before);
  EXPECT_EQ(*project_->run_checkpoint("r"), R"({"next_generation": 2})");
  auto missing = project_->append_generation("nope", generation(0), "{}");
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.error().code, ErrorCode::kNotFound);
  EXPECT_EQ(dump(), before);
}

TEST_F(RunsTest, JsonTextsThatAreNotObjectsAreRefused) {
  for (const char* text : {"[1, 2]", "3", "\"x\"", "not json", ""}) {
    RunRecord a = sample_run("a");
    a.experiment_json = text;
    auto r = project_->create_run(a);
    ASSERT_FALSE(r) << text;
    EXPECT_EQ(r.error().code, ErrorCode::kInvalidArgument);
    EXPECT_NE(r.error().what.find("the experiment"), std::string::npos) << r.error().message();
    RunRecord b = sample_run("b");
    b.settings_json = text;
    EXPECT_FALSE(project_->create_run(b)) << text;
  }
  EXPECT_TRUE(project_->list_runs()->empty());
  ASSERT_TRUE(project_->create_run(sample_run("r")));
  const std::string before = dump();
  auto history = project_->append_generation("r", {0, "[]"}, "{}");
  ASSERT_FALSE(history);
  EXPECT_EQ(history.error().what, "the history is a JSON array");
  auto checkpoint = project_->append_generation("r", generation(0), "null");
  ASSERT_FALSE(checkpoint);
  EXPECT_EQ(checkpoint.error().code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(checkpoint.error().what, "the checkpoint is a JSON null");
  EXPECT_EQ(dump(), before);
}

TEST_F(RunsTest, RunsSurviveClosingAndReopeningTheProject) {
  ASSERT_TRUE(project_->create_run(sample_run("r")));
  append("r", 0);
  append("r", 1);
  ASSERT_TRUE(project_->set_run_status("r", "failed"));
  const RunRecord stored = *project_->load_run("r");
  reopen();
  const RunRecord run = *project_->load_run("r");
  EXPECT_EQ(run.experiment_json, stored.experiment_json);
  EXPECT_EQ(run.settings_json, stored.settings_json);
  EXPECT_EQ(run.status, "failed");
  EXPECT_EQ(run.generations_done, 2);
  EXPECT_EQ(run.created_utc, stored.created_utc);
  EXPECT_EQ(project_->run_generations("r")->size(), 2U);
  EXPECT_EQ(*project_->run_checkpoint("r"), R"({"next_generation": 2})");
  append("r", 2);  // a resumed run goes on where it stopped
  EXPECT_TRUE(project_->check_integrity());
}

TEST_F(RunsTest, AMissingRunIsNotFoundNamingTheProjectsRuns) {
  auto none = project_->load_run("x");
  ASSERT_FALSE(none);
  EXPECT_EQ(none.error().code, ErrorCode::kNotFound);
  EXPECT_NE(none.error().message().find("the project has none yet"), std::string::npos);
  ASSERT_TRUE(project_->create_run(sample_run("a")));
  ASSERT_TRUE(project_->create_run(sample_run("b")));
  for (auto error : {project_->load_run("x").error(), project_->run_generations("x").error(),
                     project_->run_checkpoint("x").error(),
                     project_->set_run_status("x", "failed").error()}) {
    EXPECT_EQ(error.code, ErrorCode::kNotFound);
    EXPECT_EQ(error.what, "no run 'x' in project '" + project_->name() + "'");
    EXPECT_EQ(error.expected, "one of its runs: a, b");
    EXPECT_EQ(error.where, project_->dir().string());
  }
}

TEST_F(RunsTest, ToJsonListsTheRunWithoutItsExperiment) {
  ASSERT_TRUE(project_->create_run(sample_run("r")));
  append("r", 0);
  const nlohmann::json j = to_json(*project_->load_run("r"));
  EXPECT_EQ(j["name"], "r");
  EXPECT_EQ(j["status"], "running");
  EXPECT_EQ(j["generations_done"], 1);
  EXPECT_EQ(j["experiment_hash"], sample_run("r").experiment_hash);
  EXPECT_EQ(j["settings"], nlohmann::json::parse(sample_run("r").settings_json));
  EXPECT_TRUE(j["created_utc"].is_string());
  EXPECT_TRUE(j["updated_utc"].is_string());
  EXPECT_FALSE(j.contains("experiment"));
  EXPECT_EQ(j.size(), 7U);
}

TEST_F(RunsTest, OpeningAVersionTwoProjectMigratesItAndKeepsItsData) {
  project_.reset();
  fs::remove_all(dir_);
  const auto builtin = detail::builtin_migrations();
  ASSERT_GE(builtin.size(), 3U);
  {
    auto v2 = detail::open_with_migrations(dir_, OpenMode::kCreateIfMissing, builtin.first(2));
    ASSERT_TRUE(v2) << v2.error().message();
    EXPECT_EQ(v2->schema_version(), 2);
    ImportRecord r;
    r.series = "chick";
    ScanRecord scan;
    scan.cache_key = "k0";
    r.scan = scan;
    ASSERT_TRUE(v2->commit_import(r));
    EXPECT_EQ(*detail::query_text(*v2, "SELECT COUNT(*) FROM sqlite_master WHERE name = 'runs'"),
              "0");
  }
  reopen();
  EXPECT_EQ(project_->schema_version(), 3);
  EXPECT_EQ(*detail::query_text(*project_, "SELECT MAX(version) FROM schema_version"), "3");
  auto state = project_->find_state("chick", 0);
  ASSERT_TRUE(state && *state);  // v2 data survives
  ASSERT_TRUE(project_->create_run(sample_run("r")));
  append("r", 0);
  EXPECT_TRUE(project_->check_integrity());
}

}  // namespace
