// Landmark sets: edits, undo/redo, copies, bounds warnings and JSON.

#include <gtest/gtest.h>

#include <Eigen/Dense>  // volume.hpp uses inverse()
#include <nlohmann/json.hpp>

#include "boodle/landmarks/edit.hpp"
#include "boodle/landmarks/landmark.hpp"
#include "boodle/volume/volume.hpp"

using boodle::ErrorCode;
using namespace boodle::landmarks;

namespace {
LandmarkSet three_points() {
  LandmarkSet set;
  set.name = "stage0";
  set.append(make_point("a", {0, 0, 0}));
  set.append(make_point("b", {10, 0, 0}));
  set.append(make_point("c", {0, 10, 0}));
  return set;
}
}  // namespace

TEST(LandmarkSet, AppendAssignsIdsAndValidates) {
  LandmarkSet set = three_points();
  EXPECT_EQ(set.landmarks[2].id, 3u);
  EXPECT_EQ(set.next_id, 4u);
  EXPECT_TRUE(validate(set));
  EXPECT_EQ(set.find_label("b")->id, 2u);
  set.landmarks[1].id = 1;
  EXPECT_FALSE(validate(set));  // duplicate id
}

TEST(LandmarkSession, EveryEditUndoesAndRedoes) {
  LandmarkSession s(three_points());
  const LandmarkSet original = s.set();

  auto added = s.apply(AddLandmark{make_point("d", {1, 2, 3}), std::nullopt});
  ASSERT_TRUE(added) << added.error().message();
  ASSERT_EQ(s.set().size(), 4u);
  EXPECT_EQ(s.set().landmarks[3].id, 4u);
  ASSERT_TRUE(s.apply(MoveLandmark{2, {5, 5, 5}, 0}));
  ASSERT_TRUE(s.apply(RenameLandmark{1, "nasion"}));
  ASSERT_TRUE(s.apply(SetVisibility{3, false}));
  ASSERT_TRUE(s.apply(SetDescription{3, "hidden one"}));
  ASSERT_TRUE(s.apply(RemoveLandmark{1}));
  const LandmarkSet edited = s.set();
  EXPECT_EQ(edited.size(), 3u);
  EXPECT_EQ(edited.find(2)->position_um(), Eigen::Vector3d(5, 5, 5));
  EXPECT_FALSE(edited.find(3)->visible);
  EXPECT_EQ(s.undo_depth(), 6u);

  while (s.can_undo()) ASSERT_TRUE(s.undo());
  EXPECT_EQ(s.set().landmarks, original.landmarks);  // order and content restored
  EXPECT_EQ(s.set().find(1)->label, "a");
  while (s.can_redo()) ASSERT_TRUE(s.redo());
  EXPECT_EQ(s.set(), edited);
  EXPECT_FALSE(s.redo());
}

TEST(LandmarkSession, RemoveUndoRestoresPositionAndIdsAreNotReused) {
  LandmarkSession s(three_points());
  ASSERT_TRUE(s.apply(RemoveLandmark{2}));
  ASSERT_TRUE(s.undo());
  EXPECT_EQ(s.set().landmarks[1].label, "b");
  EXPECT_EQ(s.set().landmarks[1].id, 2u);
  ASSERT_TRUE(s.apply(RemoveLandmark{3}));
  auto added = s.apply(AddLandmark{make_point("e", {0, 0, 1}), std::nullopt});
  ASSERT_TRUE(added);
  EXPECT_EQ(s.set().landmarks.back().id, 4u);  // 3 stays retired
}

TEST(LandmarkSession, FailedEditsChangeNothing) {
  LandmarkSession s(three_points());
  auto missing = s.apply(RenameLandmark{42, "x"});
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.error().code, ErrorCode::kNotFound);
  auto dup = s.apply(AddLandmark{make_point("x", {0, 0, 0}, 2), std::nullopt});
  ASSERT_FALSE(dup);
  EXPECT_EQ(dup.error().code, ErrorCode::kConflict);
  auto bad_point = s.apply(MoveLandmark{1, {0, 0, 0}, 3});
  ASSERT_FALSE(bad_point);
  EXPECT_EQ(bad_point.error().code, ErrorCode::kInvalidArgument);
  auto nan = s.apply(MoveLandmark{1, {std::nan(""), 0, 0}, 0});
  ASSERT_FALSE(nan);
  // A batch is all or nothing, and one undo step.
  auto batch = s.apply(std::vector<LandmarkEdit>{SetVisibility{1, false}, RemoveLandmark{99}});
  ASSERT_FALSE(batch);
  EXPECT_TRUE(s.set().find(1)->visible);
  EXPECT_FALSE(s.can_undo());
  ASSERT_TRUE(s.apply(std::vector<LandmarkEdit>{SetVisibility{1, false}, SetVisibility{2, false},
                                                SetVisibility{3, false}}));
  EXPECT_EQ(s.undo_depth(), 1u);
  ASSERT_TRUE(s.undo());
  for (const auto& l : s.set().landmarks) EXPECT_TRUE(l.visible);
  EXPECT_FALSE(s.undo());
}

TEST(LandmarkSession, NewEditClearsRedo) {
  LandmarkSession s(three_points());
  ASSERT_TRUE(s.apply(RenameLandmark{1, "x"}));
  ASSERT_TRUE(s.undo());
  EXPECT_TRUE(s.can_redo());
  ASSERT_TRUE(s.apply(RenameLandmark{1, "y"}));
  EXPECT_FALSE(s.can_redo());
}

TEST(LandmarkSession, CurveControlPointMove) {
  LandmarkSet set;
  Landmark curve;
  curve.kind = LandmarkKind::kCurve;
  curve.label = "ridge";
  curve.points_um = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  set.append(curve);
  LandmarkSession s(set);
  ASSERT_TRUE(s.apply(MoveLandmark{1, {1, 5, 0}, 1}));
  EXPECT_EQ(s.set().landmarks[0].points_um[1], Eigen::Vector3d(1, 5, 0));
  EXPECT_EQ(s.set().landmarks[0].points_um[2], Eigen::Vector3d(2, 0, 0));
  ASSERT_TRUE(s.undo());
  EXPECT_EQ(s.set().landmarks[0].points_um[1], Eigen::Vector3d(1, 0, 0));
}

TEST(LandmarkSet, CopyForNextStateKeepsIdentity) {
  const LandmarkSet a = three_points();
  LandmarkSet b = copy_landmark_set(a, "stage1");
  EXPECT_EQ(b.name, "stage1");
  EXPECT_EQ(b.landmarks, a.landmarks);
  EXPECT_EQ(b.next_id, a.next_id);
  // Editing the copy leaves the source alone.
  LandmarkSession s(b);
  ASSERT_TRUE(s.apply(MoveLandmark{1, {3, 3, 3}, 0}));
  EXPECT_EQ(a.find(1)->position_um(), Eigen::Vector3d(0, 0, 0));
}

TEST(LandmarkSet, OutsideVolumeWarnsAndKeeps) {
  boodle::volume::Geometry g;
  g.size = {10, 20, 5};
  g.spacing_um = {2.0, 1.0, 4.0};
  g.origin_um = {100.0, 0.0, 0.0};
  const Bounds b = bounds_of(g);
  EXPECT_DOUBLE_EQ(b.min_um.x(), 99.0);
  EXPECT_DOUBLE_EQ(b.max_um.x(), 119.0);
  EXPECT_DOUBLE_EQ(b.max_um.z(), 18.0);
  LandmarkSet set;
  set.append(make_point("in", {110, 10, 10}));
  set.append(make_point("out", {0, 10, 10}));
  Landmark curve;
  curve.kind = LandmarkKind::kCurve;
  curve.label = "half-out";
  curve.points_um = {{110, 10, 10}, {110, 10, 100}};
  set.append(curve);
  const auto warnings = check_inside(set, b);
  ASSERT_EQ(warnings.size(), 2u);
  EXPECT_EQ(warnings[0].landmark_id, 2u);
  EXPECT_NE(warnings[0].message.find("outside"), std::string::npos);
  EXPECT_EQ(warnings[1].label, "half-out");
  EXPECT_EQ(set.size(), 3u);  // kept
}

TEST(LandmarkSet, JsonRoundTripAndStrictness) {
  LandmarkSet set = three_points();
  set.landmarks[0].description = "first";
  set.landmarks[1].visible = false;
  Landmark closed;
  closed.kind = LandmarkKind::kClosedCurve;
  closed.label = "outline";
  closed.points_um = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  set.append(closed);
  set.next_id = 10;
  const nlohmann::json j = to_json(set);
  auto back = landmark_set_from_json(nlohmann::json::parse(j.dump()), "store");
  ASSERT_TRUE(back) << back.error().message();
  EXPECT_EQ(*back, set);

  nlohmann::json bad = j;
  bad["landmarks"][1]["colour"] = "red";
  auto r = landmark_set_from_json(bad, "store");
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().where, "store#/landmarks/1/colour");
  bad = j;
  bad["landmarks"][0]["points_um"] = {{1, 2}};
  r = landmark_set_from_json(bad, "store");
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().where, "store#/landmarks/0/points_um/0");
  bad = j;
  bad["landmarks"][2]["id"] = 1;
  EXPECT_FALSE(landmark_set_from_json(bad, "store"));
  bad = j;
  bad["next_id"] = 2;
  EXPECT_FALSE(landmark_set_from_json(bad, "store"));
}

TEST(LandmarkEdit, JsonRoundTrip) {
  const std::vector<LandmarkEdit> edits = {AddLandmark{make_point("d", {1, 2, 3}, 7), 1},
                                           RemoveLandmark{3},
                                           MoveLandmark{2, {4, 5, 6}, 0},
                                           RenameLandmark{1, "n"},
                                           SetVisibility{1, false},
                                           SetDescription{1, std::nullopt},
                                           SetDescription{2, "text"}};
  for (const auto& e : edits) {
    const auto j = to_json(e);
    auto back = landmark_edit_from_json(j, "log");
    ASSERT_TRUE(back) << back.error().message() << " " << j.dump();
    EXPECT_EQ(to_json(*back), j);
  }
  auto bad = landmark_edit_from_json(nlohmann::json{{"op", "teleport"}}, "log");
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().where, "log#/op");
}
