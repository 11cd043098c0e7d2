// The workflow layer's previews (a selection and a population evaluated but not stored), a
// landmark set made by its first add, and the names the CLI and the server decode.
#include <gtest/gtest.h>

#include "app_test_util.hpp"
#include "boodle/app/cells.hpp"
#include "boodle/app/json.hpp"
#include "boodle/app/landmarks.hpp"
#include "boodle/app/selections.hpp"

namespace boodle {
namespace {

using boodle::testing::Tiny;

app::SelectRequest sphere(const Tiny& t, std::string name, double radius_um) {
  app::SelectRequest r;
  r.state = t.state();
  r.name = std::move(name);
  r.mode = app::SelectionMode::kSphere;
  r.set = "anatomy";
  r.radius_um = radius_um;
  return r;
}

TEST(AppPreview, SelectionPreviewIsWhatMakeSelectionStoresAndStoresNothing) {
  const Tiny t;
  t.import_with_landmarks();
  auto preview = app::preview_selection(sphere(t, "", 60.0));
  ASSERT_TRUE(preview) << preview.error().message();
  const auto& p = preview->selection;
  ASSERT_GT(p.result.voxels.size(), 0u);
  EXPECT_EQ(p.stats.voxel_count, p.result.voxels.size());
  EXPECT_GT(p.stats.mean_grey, 0.0);
  EXPECT_EQ(app::to_json(*preview)["voxels"].size(), p.result.voxels.size());
  auto listed = app::list_selections(t.state());
  ASSERT_TRUE(listed);
  EXPECT_TRUE(listed->selections.empty());

  ASSERT_TRUE(app::make_selection(sphere(t, "ball", 60.0)));
  auto stored = app::load_selection(t.state(), "ball");
  ASSERT_TRUE(stored) << stored.error().message();
  EXPECT_EQ(stored->selection.result.voxels, p.result.voxels);
  EXPECT_EQ(stored->selection.stats.mean_grey, p.stats.mean_grey);

  // A preview may be empty (a radius slider at its low end); storing it is refused.
  app::EditLandmarksRequest far;
  far.state = t.state();
  far.set = "anatomy";
  far.label = "far";
  far.position_um = Eigen::Vector3d(5000.0, 5000.0, 5000.0);
  ASSERT_TRUE(app::edit_landmarks(far));
  auto outside = sphere(t, "", 10.0);
  outside.landmarks = {"far"};
  auto empty = app::preview_selection(outside);
  ASSERT_TRUE(empty) << empty.error().message();
  EXPECT_EQ(empty->selection.stats.voxel_count, 0u);
  outside.name = "empty";
  EXPECT_FALSE(app::make_selection(outside));
}

TEST(AppPreview, PopulationPreviewIsWhatPopulateStoresAndStoresNothing) {
  const Tiny t;
  t.import_with_landmarks();
  ASSERT_TRUE(app::make_selection(t.tissue_sphere()));
  auto pop = t.tissue_population();
  pop.seed = 3;
  auto preview = app::preview_population(pop);
  ASSERT_TRUE(preview) << preview.error().message();
  const auto& cells = preview->population.cells;
  ASSERT_GT(cells.size(), 0u);
  EXPECT_TRUE(preview->summary.ids.empty());
  EXPECT_EQ(preview->summary.per_type.at("cell"), cells.size());
  ASSERT_EQ(preview->cell_types.size(), 1u);
  EXPECT_EQ(preview->cell_types[0].radius_um, 20.0);
  const auto j = app::to_json(*preview);
  EXPECT_EQ(j["cells"], cells.size());
  ASSERT_EQ(j["preview_cells"].size(), cells.size());
  EXPECT_EQ(j["preview_cells"][0]["type"], "cell");
  auto none = app::list_cells({t.state(), ""});
  ASSERT_TRUE(none);
  EXPECT_TRUE(none->cells.empty());

  auto populated = app::populate_selection(pop);
  ASSERT_TRUE(populated) << populated.error().message();
  EXPECT_EQ(populated->per_type, preview->summary.per_type);
  EXPECT_EQ(populated->assigned_voxels, preview->summary.assigned_voxels);
  auto stored = app::list_cells({t.state(), ""});
  ASSERT_TRUE(stored);
  ASSERT_EQ(stored->cells.size(), cells.size());
  for (std::size_t i = 0; i < cells.size(); ++i) EXPECT_EQ(stored->cells[i].cell, cells[i]) << i;
}

TEST(AppLandmarks, AnAddMakesANewSetAndAFailedAddLeavesNone) {
  const Tiny t;
  t.import_with_landmarks();
  app::EditLandmarksRequest add;
  add.state = t.state();
  add.set = "fresh";
  add.label = "tip";
  add.position_um = Eigen::Vector3d(100.0, 100.0, 100.0);
  auto added = app::edit_landmarks(add);
  ASSERT_TRUE(added) << added.error().message();
  EXPECT_EQ(added->outcome.set.name, "fresh");
  EXPECT_EQ(added->outcome.set.size(), 1u);
  auto undone = app::undo_landmark_edit(t.state(), "fresh");
  ASSERT_TRUE(undone) << undone.error().message();
  EXPECT_TRUE(undone->outcome.set.empty());

  add.set = "other";
  add.position_um.reset();  // the add fails: no position
  EXPECT_FALSE(app::edit_landmarks(add));
  auto sets = app::list_landmark_sets(t.state());
  ASSERT_TRUE(sets);
  ASSERT_EQ(sets->sets.size(), 2u);  // anatomy and fresh
  for (const auto& s : sets->sets) EXPECT_NE(s.name, "other");

  app::EditLandmarksRequest move = add;  // a move needs an existing set
  move.kind = app::LandmarkEditKind::kMove;
  move.position_um = Eigen::Vector3d(0.0, 0.0, 0.0);
  auto moved = app::edit_landmarks(move);
  ASSERT_FALSE(moved);
  EXPECT_EQ(moved.error().code, ErrorCode::kNotFound);
}

TEST(AppNames, EditKindsAndSelectionModes) {
  EXPECT_EQ(app::landmark_edit_kind("rename"), app::LandmarkEditKind::kRename);
  EXPECT_EQ(app::landmark_edit_kind("hide"), app::LandmarkEditKind::kHide);
  EXPECT_FALSE(app::landmark_edit_kind("delete"));
  EXPECT_EQ(app::selection_mode("knn"), app::SelectionMode::kKnn);
  EXPECT_EQ(app::selection_mode("difference"), app::SelectionMode::kDifference);
  EXPECT_FALSE(app::selection_mode("combine"));
  EXPECT_TRUE(app::is_combination(app::SelectionMode::kUnion));
  EXPECT_FALSE(app::is_combination(app::SelectionMode::kPolygon));
}

}  // namespace
}  // namespace boodle
