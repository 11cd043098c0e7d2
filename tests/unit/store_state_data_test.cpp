// Tests of the state data in the project store (schema v2): landmark sets with a persistent undo
// log, selections and cells.

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <limits>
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
namespace lm = boodle::landmarks;

namespace {

class StateDataTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("boodle-statedata-" + std::to_string(::getpid()) + "-" +
            std::to_string(std::random_device{}()));
    auto p = Project::open(dir_, OpenMode::kCreateIfMissing);
    ASSERT_TRUE(p) << p.error().message();
    project_.emplace(std::move(*p));
    for (int i = 0; i < 2; ++i) {
      ImportRecord r;
      r.series = "chick";
      r.index = i;
      ScanRecord scan;
      scan.cache_key = "key" + std::to_string(i);
      r.scan = scan;
      auto result = project_->commit_import(r);
      ASSERT_TRUE(result) << result.error().message();
      state_[i] = result->state_id;
    }
  }
  void TearDown() override {
    project_.reset();
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  static lm::LandmarkSet sample_set() {
    lm::LandmarkSet set;
    set.name = "anatomy";
    set.append(lm::make_point("apex", {10, 20, 30}));
    set.append(lm::make_point("base", {-5, 0, 12.5}));
    return set;
  }
  std::string dump() {
    auto d = detail::dump_tables(*project_);
    EXPECT_TRUE(d);
    return d ? *d : "";
  }

  fs::path dir_;
  std::optional<Project> project_;
  std::int64_t state_[2] = {0, 0};
};

TEST_F(StateDataTest, SchemaIsVersionTwoWithStateTables) {
  EXPECT_GE(project_->schema_version(), 2);  // later versions (v3: runs) keep the v2 tables
  for (const char* table : {"landmark_sets", "landmark_edits", "selections", "cell_types", "cells"}) {
    auto r = detail::query_text(
        *project_, std::string("SELECT name FROM sqlite_master WHERE name = '") + table + "'");
    ASSERT_TRUE(r);
    EXPECT_EQ(*r, table);
  }
}

TEST_F(StateDataTest, LandmarkSetsRoundTripPerStateAndConflictWithoutReplace) {
  const auto set = sample_set();
  ASSERT_TRUE(project_->save_landmark_set(state_[0], set));
  auto loaded = project_->load_landmark_set(state_[0], "anatomy");
  ASSERT_TRUE(loaded) << loaded.error().message();
  EXPECT_EQ(*loaded, set);
  // Same name, other state: independent.
  auto other = project_->find_landmark_set(state_[1], "anatomy");
  ASSERT_TRUE(other);
  EXPECT_FALSE(*other);
  const std::string before = dump();
  auto again = project_->save_landmark_set(state_[0], set);
  ASSERT_FALSE(again);
  EXPECT_EQ(again.error().code, ErrorCode::kConflict);
  EXPECT_NE(again.error().where.find("chick #0"), std::string::npos) << again.error().message();
  EXPECT_NE(again.error().where.find("anatomy"), std::string::npos);
  EXPECT_EQ(dump(), before);
  ASSERT_TRUE(project_->save_landmark_set(state_[0], set, /*replace=*/true));
  auto list = project_->list_landmark_sets(state_[0]);
  ASSERT_TRUE(list);
  ASSERT_EQ(list->size(), 1u);
  EXPECT_EQ(list->front().landmark_count, 2u);
  auto missing = project_->load_landmark_set(state_[0], "nope");
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.error().code, ErrorCode::kNotFound);
  EXPECT_NE(missing.error().expected.find("anatomy"), std::string::npos);
  ASSERT_TRUE(project_->delete_landmark_set(state_[0], "anatomy"));
  EXPECT_FALSE(project_->delete_landmark_set(state_[0], "anatomy"));
  auto bad_state = project_->list_landmark_sets(9999);
  ASSERT_FALSE(bad_state);
  EXPECT_EQ(bad_state.error().code, ErrorCode::kNotFound);
}

TEST_F(StateDataTest, EditsUndoAndRedoAcrossReopen) {
  ASSERT_TRUE(project_->save_landmark_set(state_[0], sample_set()));
  auto added = project_->edit_landmark_set(
      state_[0], "anatomy", {lm::AddLandmark{lm::make_point("bud", {1, 2, 3}), std::nullopt}});
  ASSERT_TRUE(added) << added.error().message();
  EXPECT_EQ(added->set.size(), 3u);
  const std::uint64_t bud = added->set.find_label("bud")->id;
  auto moved = project_->edit_landmark_set(state_[0], "anatomy",
                                           {lm::MoveLandmark{bud, {4, 5, 6}, 0},
                                            lm::RenameLandmark{bud, "left_bud"}});
  ASSERT_TRUE(moved);
  EXPECT_EQ(moved->undo_depth, 2u);

  // A failing edit changes nothing (all or nothing).
  const std::string before = dump();
  auto bad = project_->edit_landmark_set(state_[0], "anatomy",
                                         {lm::SetVisibility{bud, false}, lm::RemoveLandmark{999}});
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().where.find("anatomy"), std::string::npos) << bad.error().message();
  EXPECT_EQ(dump(), before);

  // A new session (reopened project) undoes the last step, then the first, then redoes.
  project_.reset();
  auto reopened = Project::open(dir_, OpenMode::kOpenExisting);
  ASSERT_TRUE(reopened);
  project_.emplace(std::move(*reopened));
  auto u1 = project_->undo_landmark_edit(state_[0], "anatomy");
  ASSERT_TRUE(u1) << u1.error().message();
  const auto* restored = u1->set.find(bud);
  ASSERT_NE(restored, nullptr);
  EXPECT_EQ(restored->label, "bud");
  EXPECT_EQ(restored->position_um(), Eigen::Vector3d(1, 2, 3));
  auto u2 = project_->undo_landmark_edit(state_[0], "anatomy");
  ASSERT_TRUE(u2);
  EXPECT_EQ(u2->set.landmarks, sample_set().landmarks);
  EXPECT_EQ(u2->set.size(), 2u);
  EXPECT_EQ(u2->redo_depth, 2u);
  auto none = project_->undo_landmark_edit(state_[0], "anatomy");
  ASSERT_FALSE(none);
  EXPECT_NE(none.error().what.find("nothing to undo"), std::string::npos);
  auto r1 = project_->redo_landmark_edit(state_[0], "anatomy");
  ASSERT_TRUE(r1);
  EXPECT_EQ(r1->set.size(), 3u);
  EXPECT_EQ(r1->set.find(bud)->label, "bud");
  // A new edit drops the remaining redo step.
  auto hid = project_->edit_landmark_set(state_[0], "anatomy", {lm::SetVisibility{bud, false}});
  ASSERT_TRUE(hid);
  EXPECT_EQ(hid->redo_depth, 0u);
  EXPECT_FALSE(project_->redo_landmark_edit(state_[0], "anatomy"));
  auto stored = project_->load_landmark_set(state_[0], "anatomy");
  ASSERT_TRUE(stored);
  EXPECT_FALSE(stored->find(bud)->visible);
}

TEST_F(StateDataTest, SelectionsRoundTripWithSourcesAndStats) {
  StoredSelection s;
  s.name = "bud";
  s.landmark_set = "anatomy";
  s.spec.mode = lm::SelectionSpec::Mode::kSphere;
  s.spec.radius_um = 200.0;
  s.result.voxels = {1, 5, 7, 70000, 4000000000u};
  s.result.sources = {{1, "apex", {1, 5}}, {2, "base", {5, 7, 70000, 4000000000u}}};
  s.stats.voxel_count = 5;
  s.stats.mean_grey = 1234.5;
  s.stats.per_source = {{1, "apex", 2}, {2, "base", 4}};
  ASSERT_TRUE(project_->save_selection(state_[0], s));
  auto loaded = project_->load_selection(state_[0], "bud");
  ASSERT_TRUE(loaded) << loaded.error().message();
  EXPECT_EQ(loaded->result, s.result);
  EXPECT_EQ(loaded->stats.voxel_count, 5u);
  EXPECT_DOUBLE_EQ(loaded->stats.mean_grey, 1234.5);
  ASSERT_EQ(loaded->stats.per_source.size(), 2u);
  EXPECT_EQ(loaded->stats.per_source[1].voxel_count, 4u);
  EXPECT_EQ(loaded->spec.radius_um, 200.0);
  EXPECT_EQ(project_->save_selection(state_[0], s).error().code, ErrorCode::kConflict);
  ASSERT_TRUE(project_->save_selection(state_[0], s, true));
  auto list = project_->list_selections(state_[0]);
  ASSERT_TRUE(list);
  ASSERT_EQ(list->size(), 1u);
  EXPECT_EQ(to_json(list->front())["stats"]["voxel_count"], 5);
  s.result.voxels = {3, 2};
  EXPECT_EQ(project_->save_selection(state_[0], s, true).error().code,
            ErrorCode::kInvalidArgument);
  auto missing = project_->load_selection(state_[1], "bud");
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().where.find("chick #1"), std::string::npos);
  ASSERT_TRUE(project_->delete_selection(state_[0], "bud"));
}

TEST_F(StateDataTest, CellsAddListRemoveAndReplaceBySelection) {
  const population::CellType epi{"epithelium", 18.0, 64, nlohmann::json::object()};
  const population::CellType mes{"mesenchyme", 20.0, 32, nlohmann::json{{"stiffness", 2}}};
  auto cell = [](std::string type, double x, bool manual) {
    population::PlacedCell c;
    c.type = std::move(type);
    c.position_um = {x, 1, 2};
    c.mean_grey = 1400;
    c.voxel_count = manual ? 0 : 10;
    c.manual = manual;
    if (!manual) c.seed_voxel = 7;
    return c;
  };
  auto ids = project_->add_cells(state_[0], {epi, mes},
                                 {{0, cell("epithelium", 1, false), 18, 64, "tissue"},
                                  {0, cell("mesenchyme", 2, false), 20, 32, "tissue"},
                                  {0, cell("epithelium", 3, true), 18, 64, ""}});
  ASSERT_TRUE(ids) << ids.error().message();
  ASSERT_EQ(ids->size(), 3u);
  auto cells = project_->load_cells(state_[0]);
  ASSERT_TRUE(cells);
  ASSERT_EQ(cells->size(), 3u);
  EXPECT_EQ((*cells)[0].cell.seed_voxel, std::optional<std::uint32_t>(7));
  EXPECT_FALSE((*cells)[2].cell.seed_voxel);
  EXPECT_TRUE((*cells)[2].cell.manual);
  EXPECT_EQ((*cells)[1].particles, 32u);
  auto types = project_->cell_types(state_[0]);
  ASSERT_TRUE(types);
  ASSERT_EQ(types->size(), 2u);
  EXPECT_EQ((*types)[1].parameters["stiffness"], 2);

  // Unknown type: nothing is written.
  const std::string before = dump();
  auto bad = project_->add_cells(state_[0], {}, {{0, cell("neuron", 1, true), 5, 8, ""}});
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().code, ErrorCode::kNotFound);
  EXPECT_EQ(dump(), before);

  // Repopulating "tissue" replaces its automatic cells and keeps the manual one.
  auto again = project_->add_cells(state_[0], {}, {{0, cell("mesenchyme", 9, false), 20, 32, "tissue"}},
                                   std::string("tissue"));
  ASSERT_TRUE(again);
  cells = project_->load_cells(state_[0]);
  ASSERT_EQ(cells->size(), 2u);
  auto removed = project_->remove_cells(state_[0], {(*cells)[0].id, 424242});
  ASSERT_FALSE(removed);
  EXPECT_EQ(project_->load_cells(state_[0])->size(), 2u);
  removed = project_->remove_cells(state_[0], {(*cells)[0].id});
  ASSERT_TRUE(removed);
  EXPECT_EQ(*removed, 1u);
  auto cleared = project_->clear_cells(state_[0]);
  ASSERT_TRUE(cleared);
  EXPECT_EQ(*cleared, 1u);
  EXPECT_TRUE(project_->check_integrity());
}

// Every state-data call goes through one helper that opens the transaction and finds the state:
// an unknown state id is the same kNotFound from each of them, and none of them writes anything.
TEST_F(StateDataTest, UnknownStateIsTheSameNotFoundFromEveryCall) {
  constexpr std::int64_t kMissing = 424242;
  const std::string before = dump();
  const lm::LandmarkSet set = sample_set();
  StoredSelection selection;
  selection.name = "bud";
  const population::CellType epi{"epithelium", 18.0, 64, nlohmann::json::object()};
  population::PlacedCell placed;
  placed.type = "epithelium";
  placed.manual = true;
  const std::vector<StoredCell> cells = {{0, placed, 18, 64, ""}};
  auto error_of = [](const auto& result) -> std::optional<Error> {
    if (result) return std::nullopt;
    return result.error();
  };
  const std::vector<std::pair<std::string, std::optional<Error>>> calls = {
      {"describe_state", error_of(project_->describe_state(kMissing))},
      {"save_landmark_set", error_of(project_->save_landmark_set(kMissing, set))},
      {"find_landmark_set", error_of(project_->find_landmark_set(kMissing, "anatomy"))},
      {"load_landmark_set", error_of(project_->load_landmark_set(kMissing, "anatomy"))},
      {"list_landmark_sets", error_of(project_->list_landmark_sets(kMissing))},
      {"delete_landmark_set", error_of(project_->delete_landmark_set(kMissing, "anatomy"))},
      {"edit_landmark_set",
       error_of(project_->edit_landmark_set(kMissing, "anatomy", {lm::RemoveLandmark{1}}))},
      {"undo_landmark_edit", error_of(project_->undo_landmark_edit(kMissing, "anatomy"))},
      {"redo_landmark_edit", error_of(project_->redo_landmark_edit(kMissing, "anatomy"))},
      {"save_selection", error_of(project_->save_selection(kMissing, selection))},
      {"load_selection", error_of(project_->load_selection(kMissing, "bud"))},
      {"list_selections", error_of(project_->list_selections(kMissing))},
      {"delete_selection", error_of(project_->delete_selection(kMissing, "bud"))},
      {"add_cells", error_of(project_->add_cells(kMissing, {epi}, cells))},
      {"load_cells", error_of(project_->load_cells(kMissing))},
      {"cell_types", error_of(project_->cell_types(kMissing))},
      {"remove_cells", error_of(project_->remove_cells(kMissing, {1}))},
      {"clear_cells", error_of(project_->clear_cells(kMissing))},
  };
  for (const auto& [name, error] : calls) {
    ASSERT_TRUE(error) << name << " succeeded on an unknown state";
    EXPECT_EQ(error->code, ErrorCode::kNotFound) << name;
    EXPECT_EQ(error->where, project_->catalogue_path().string()) << name;
    EXPECT_EQ(error->what, "no simulation state with id 424242") << name;
    EXPECT_EQ(error->expected, "a state made by 'boodle import'") << name;
  }
  EXPECT_EQ(dump(), before);
}

// A call that fails part-way rolls back what it wrote before the failure: add_cells upserts the
// types, removes the selection's old cells and inserts cells one by one, and a bad last cell
// undoes all of it.
TEST_F(StateDataTest, FailureInsideACallRollsBackItsEarlierWrites) {
  const population::CellType epi{"epithelium", 18.0, 64, nlohmann::json::object()};
  population::PlacedCell placed;
  placed.type = "epithelium";
  placed.position_um = {1, 2, 3};
  ASSERT_TRUE(project_->add_cells(state_[0], {epi}, {{0, placed, 18, 64, "tissue"}}));
  const std::string before = dump();

  const population::CellType wider{"epithelium", 25.0, 64, nlohmann::json::object()};
  const population::CellType neuron{"neuron", 9.0, 32, nlohmann::json::object()};
  population::PlacedCell bad = placed;
  bad.position_um.x() = std::numeric_limits<double>::quiet_NaN();
  auto added = project_->add_cells(state_[0], {wider, neuron},
                                   {{0, placed, 25, 64, "tissue"}, {0, bad, 25, 64, "tissue"}},
                                   std::string("tissue"));
  ASSERT_FALSE(added);
  EXPECT_EQ(added.error().code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(added.error().where, "chick #0, cells");
  EXPECT_EQ(dump(), before);
  auto types = project_->cell_types(state_[0]);
  ASSERT_TRUE(types);
  ASSERT_EQ(types->size(), 1u);
  EXPECT_EQ(types->front().radius_um, 18.0);
}

}  // namespace
