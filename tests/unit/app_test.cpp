// The workflow layer without the CLI: import, landmarks edit + undo, a sphere selection,
// populate into cells, place/remove a cell, simulate (from a scene and from a stored state), and
// cancellation (which leaves the project as it was).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "app_test_util.hpp"
#include "boodle/app/cells.hpp"
#include "boodle/app/demo_project.hpp"
#include "boodle/app/json.hpp"
#include "boodle/app/landmarks.hpp"
#include "boodle/app/phantom.hpp"
#include "boodle/app/scans.hpp"
#include "boodle/app/selections.hpp"
#include "boodle/app/simulate.hpp"
#include "boodle/app/state.hpp"
#include "boodle/core/parallel.hpp"
#include "boodle/sim/scene.hpp"
#include "test_util.hpp"

namespace boodle {
namespace {

namespace fs = std::filesystem;
using boodle::testing::TempDir;
using boodle::testing::Tiny;

// Asks to stop from its `stop_at`-th stop_requested() call on (0: never), and records stages.
class StopAt final : public Progress {
 public:
  explicit StopAt(int stop_at) : stop_at_(stop_at) {}
  void begin(std::string_view stage) override { stages.emplace_back(stage); }
  void update(double) override {}
  void end(std::string_view) override {}
  void note(std::string_view) override {}
  [[nodiscard]] bool stop_requested() const override {
    ++calls_;
    return stop_at_ > 0 && calls_ >= stop_at_;
  }
  [[nodiscard]] int calls() const { return calls_; }
  std::vector<std::string> stages;

 private:
  int stop_at_;
  mutable int calls_ = 0;
};

std::size_t state_count(const fs::path& project) {
  auto info = app::project_info(project);
  EXPECT_TRUE(info) << info.error().message();
  std::size_t n = 0;
  for (const auto& s : info->series) n += s.states.size();
  return n;
}

TEST(AppImport, ImportsOnceThenHitsTheCacheAndEncodesJson) {
  const Tiny t;
  StopAt progress(0);
  auto first = app::import_scan(t.import_request(), &progress);
  ASSERT_TRUE(first) << first.error().message();
  EXPECT_FALSE(first->outcome.cached);
  EXPECT_GT(first->outcome.stats.kept_voxels, 0);
  EXPECT_NE(std::find(progress.stages.begin(), progress.stages.end(), "store"),
            progress.stages.end());
  auto again = app::import_scan(t.import_request());
  ASSERT_TRUE(again) << again.error().message();
  EXPECT_TRUE(again->outcome.cached);
  EXPECT_TRUE(again->outcome.already_present);
  const auto j = app::to_json(*again);
  EXPECT_EQ(j["series"], "ph");
  EXPECT_EQ(j["state_id"], first->outcome.state_id);
  EXPECT_EQ(j["kept_voxels"], first->outcome.stats.kept_voxels);
  EXPECT_EQ(state_count(t.project), 1u);
}

TEST(AppImport, MissingTargetIsRefusedBeforeAnyWork) {
  auto r = app::import_scan(scans::ImportRequest{});
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(r.error().message().find("no PATH given"), std::string::npos);
}

// Stop checks of import: 1 before inspecting, 2 before read, 3 before preprocess, then one
// before each pipeline stage (filter, segment, components, downsample, outliers, mesh), and the
// last before store.
int import_stop_checks(const scans::ImportRequest& request) {
  StopAt counting(0);
  EXPECT_TRUE(app::import_scan(request, &counting));
  return counting.calls();
}

TEST(AppCancel, ImportStoppedAfterPreprocessingCreatesNoProject) {
  const Tiny t;
  auto probe = t.import_request();
  probe.project = t.dir / "probe";
  const int checks = import_stop_checks(probe);
  EXPECT_EQ(checks, 10);
  StopAt progress(checks);
  auto r = app::import_scan(t.import_request(), &progress);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::kCancelled) << r.error().message();
  EXPECT_NE(r.error().message().find("cancelled before store"), std::string::npos);
  EXPECT_EQ(progress.calls(), checks);
  EXPECT_FALSE(fs::exists(t.project));
}

TEST(AppCancel, ImportStopsBetweenPipelineStages) {
  const Tiny t;
  StopAt progress(5);  // the 2nd pipeline stage
  auto r = app::import_scan(t.import_request(), &progress);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::kCancelled) << r.error().message();
  EXPECT_NE(r.error().message().find("cancelled before the segment stage"), std::string::npos)
      << r.error().message();
  EXPECT_NE(std::find(progress.stages.begin(), progress.stages.end(), "filter"),
            progress.stages.end());
  EXPECT_EQ(std::find(progress.stages.begin(), progress.stages.end(), "segment"),
            progress.stages.end());
  EXPECT_FALSE(fs::exists(t.project));
}

TEST(AppCancel, ImportStoppedMidPipelineLeavesAnExistingProjectUnchanged) {
  const Tiny t;
  ASSERT_TRUE(app::import_scan(t.import_request(0)));
  auto other = t.import_request(1);
  other.params.downsample = 1.3;  // not in the cache: the pipeline runs
  for (int stop_at = 1; stop_at <= 10; ++stop_at) {
    StopAt progress(stop_at);
    auto r = app::import_scan(other, &progress);
    ASSERT_FALSE(r) << stop_at;
    EXPECT_EQ(r.error().code, ErrorCode::kCancelled) << stop_at;
    EXPECT_EQ(state_count(t.project), 1u) << stop_at;
  }
}

TEST(AppCancel, StopTokenStopsThroughTheConsoleProgress) {
  StopToken token;
  std::FILE* sink = std::tmpfile();
  ASSERT_NE(sink, nullptr);
  auto progress = make_console_progress(sink, &token);
  EXPECT_TRUE(check_stop(progress.get(), "op", "x"));
  token.request_stop();
  auto r = check_stop(progress.get(), "op", "step 2");
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::kCancelled);
  EXPECT_EQ(r.error().message(), "op: cancelled before step 2");
  EXPECT_TRUE(check_stop(nullptr, "op", "x"));
  std::fclose(sink);
}

TEST(AppLandmarks, EditUndoRedoAcrossCalls) {
  const Tiny t;
  t.import_with_landmarks();
  auto list = app::list_landmark_sets(t.state());
  ASSERT_TRUE(list) << list.error().message();
  ASSERT_EQ(list->sets.size(), 1u);
  const std::size_t n = list->sets[0].landmark_count;
  EXPECT_EQ(n, t.manifest.stages[0].landmarks.size());

  app::EditLandmarksRequest add;
  add.state = t.state();  // the only set: no name needed
  add.kind = app::LandmarkEditKind::kAdd;
  add.label = "far";
  add.position_um = Eigen::Vector3d(5000.0, 0.0, 0.0);  // outside the volume: kept, with a warning
  auto added = app::edit_landmarks(add);
  ASSERT_TRUE(added) << added.error().message();
  EXPECT_EQ(added->outcome.set.size(), n + 1);
  ASSERT_EQ(added->warnings.size(), 1u);
  EXPECT_NE(added->warnings[0].find("far"), std::string::npos);

  app::EditLandmarksRequest rename;
  rename.state = t.state();
  rename.kind = app::LandmarkEditKind::kRename;
  rename.label = "far";
  rename.new_label = "distant";
  ASSERT_TRUE(app::edit_landmarks(rename));
  auto undone = app::undo_landmark_edit(t.state(), "");
  ASSERT_TRUE(undone) << undone.error().message();
  EXPECT_NE(undone->outcome.set.find_label("far"), nullptr);
  ASSERT_TRUE(app::undo_landmark_edit(t.state(), "anatomy"));
  auto loaded = app::load_landmark_set(t.state(), "anatomy");
  ASSERT_TRUE(loaded);
  EXPECT_EQ(loaded->size(), n);
  auto redone = app::redo_landmark_edit(t.state(), "anatomy");
  ASSERT_TRUE(redone);
  EXPECT_EQ(redone->outcome.set.size(), n + 1);
  EXPECT_EQ(app::to_json(*redone)["redo_depth"], 1);

  rename.label = "nope";
  auto missing = app::edit_landmarks(rename);
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.error().code, ErrorCode::kNotFound);
}

TEST(AppCells, SphereSelectionPopulatePlaceAndRemove) {
  const Tiny t;
  t.import_with_landmarks();
  auto sel = app::make_selection(t.tissue_sphere());
  ASSERT_TRUE(sel) << sel.error().message();
  EXPECT_GT(sel->info.stats.voxel_count, 0u);
  auto listed = app::list_selections(t.state());
  ASSERT_TRUE(listed);
  ASSERT_EQ(listed->selections.size(), 1u);

  auto pop = t.tissue_population();
  pop.seed = 3;
  auto populated = app::populate_selection(pop);
  ASSERT_TRUE(populated) << populated.error().message();
  ASSERT_GT(populated->ids.size(), 0u);
  EXPECT_EQ(populated->per_type.at("cell"), populated->ids.size());
  // Repopulating replaces the selection's cells: the same seed gives the same count.
  auto again = app::populate_selection(pop);
  ASSERT_TRUE(again);
  auto cells = app::list_cells({t.state(), ""});
  ASSERT_TRUE(cells);
  EXPECT_EQ(cells->cells.size(), populated->ids.size());
  EXPECT_EQ(app::to_json(*cells).size(), cells->cells.size());

  app::PlaceCellRequest place;
  place.state = t.state();
  place.type = "marker";
  place.radius_um = 5.0;
  place.voxel = 0;
  auto placed = app::place_cell(place);
  ASSERT_TRUE(placed) << placed.error().message();
  EXPECT_TRUE(placed->cell.cell.manual);
  auto types = app::list_cell_types(t.state());
  ASSERT_TRUE(types) << types.error().message();
  EXPECT_EQ(types->types.size(), 2u);
  auto markers = app::list_cells({t.state(), "marker"});
  ASSERT_TRUE(markers);
  ASSERT_EQ(markers->cells.size(), 1u);

  auto removed = app::remove_cells({t.state(), false, "", {placed->cell.id}});
  ASSERT_TRUE(removed) << removed.error().message();
  EXPECT_EQ(removed->removed, 1u);
  auto by_selection = app::remove_cells({t.state(), false, "tissue", {}});
  ASSERT_TRUE(by_selection);
  EXPECT_EQ(by_selection->removed, again->ids.size());
  auto none = app::remove_cells({t.state(), false, "", {}});
  ASSERT_FALSE(none);
  EXPECT_EQ(none.error().code, ErrorCode::kInvalidArgument);
}

// Stop checks of populate: 1 before populating, 2 before storing.
TEST(AppCancel, PopulateStoppedBeforeStoringLeavesTheCellsUnchanged) {
  const Tiny t;
  t.import_with_landmarks();
  ASSERT_TRUE(app::make_selection(t.tissue_sphere()));
  auto pop = t.tissue_population();
  auto first = app::populate_selection(pop);
  ASSERT_TRUE(first) << first.error().message();
  const auto before = app::list_cells({t.state(), ""});
  ASSERT_TRUE(before);
  pop.radius_um = 15.0;  // would place other cells
  for (int stop_at : {1, 2}) {
    StopAt progress(stop_at);
    auto r = app::populate_selection(pop, &progress);
    ASSERT_FALSE(r) << stop_at;
    EXPECT_EQ(r.error().code, ErrorCode::kCancelled) << stop_at;
    auto after = app::list_cells({t.state(), ""});
    ASSERT_TRUE(after);
    EXPECT_EQ(app::to_json(*after), app::to_json(*before)) << stop_at;
  }
}

TEST(AppCancel, DemoProjectStopsBetweenSteps) {
  const TempDir dir("app-demo");
  demo::DemoOptions options;
  options.out = dir.path();
  options.size = 48;
  options.stages = 1;
  options.threads = 1;
  StopAt first(1);  // before the phantom: nothing written
  auto r = app::build_demo_project(options, &first);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::kCancelled);
  EXPECT_FALSE(fs::exists(dir / "phantom"));
  // Check 2 is before importing stage 0, 3 inside its import (before inspecting the source).
  StopAt mid(3);
  r = app::build_demo_project(options, &mid);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::kCancelled) << r.error().message();
  EXPECT_TRUE(fs::exists(dir / "phantom" / "phantom.json"));
  EXPECT_FALSE(fs::exists(dir / "project"));
}

// Nine one-particle cells on a dish with six fields: more than the old four-field stats cap.
constexpr const char* kFieldScene = R"({"boodle_scene": 1, "dt_s": 0.02, "substeps": 4, "seed": 5,
  "damping_per_s": 3, "gravity_um_per_s2": [0, 0, -50],
  "fields": [{"name": "f0"}, {"name": "f1"}, {"name": "f2"}, {"name": "f3"}, {"name": "f4"},
             {"name": "f5"}],
  "cell_types": [{"name": "c", "particles": 1, "radius_um": 5, "emission_rate": 2}],
  "populate": [{"type": "c", "shape": "grid", "origin_um": [-10, -10, 5], "spacing_um": 10,
                "counts": [3, 3, 1]}],
  "colliders": [{"type": "plane", "normal": [0, 0, 1], "offset_um": 0}]})";

std::vector<std::string> lines_of(const fs::path& path) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

std::size_t columns(const std::string& line) {
  return static_cast<std::size_t>(std::count(line.begin(), line.end(), ',')) + 1;
}

app::ModelRequest field_scene(const TempDir& dir) {
  const fs::path scene = dir / "fields.json";
  std::ofstream(scene) << kFieldScene;
  app::ModelRequest r;
  r.scene = scene;
  return r;
}

TEST(AppSimulate, RunsLikeSteppingByHandAndWritesEveryField) {
  const TempDir dir("app-sim");
  auto built = app::build_model(field_scene(dir));
  ASSERT_TRUE(built) << built.error().message();
  const sim::Model& model = built->model;
  ASSERT_EQ(model.fields.size(), 6u);
  app::SimulateRequest request;
  request.out = dir / "out";
  request.steps = 5;
  request.threads = 1;
  request.every = 2;
  std::size_t calls = 0;
  request.on_step = [&calls](const sim::Model&, const sim::World&) { ++calls; };
  auto r = app::simulate(model, request);
  ASSERT_TRUE(r) << r.error().message();
  EXPECT_EQ(r->steps, 5);
  EXPECT_EQ(calls, 6u);  // step 0 and each step

  sim::World world = sim::make_world(model, model.seed);
  const ParallelFor pool(1);
  sim::StepContext ctx{&pool};
  for (int s = 0; s < 5; ++s) sim::step(model, world, ctx);
  EXPECT_EQ(r->state_hash, sim::state_hash(world).hex());
  EXPECT_EQ(r->cells, 9u);

  const auto lines = lines_of(r->stats_csv);
  ASSERT_EQ(lines.size(), 1u + 6u);  // the header, then steps 0..5
  EXPECT_EQ(columns(lines[0]), 12u + 6u);
  EXPECT_NE(lines[0].find("field_f5_total"), std::string::npos) << lines[0];
  for (const auto& line : lines) EXPECT_EQ(columns(line), 18u) << line;
  ASSERT_TRUE(r->pvd);
  EXPECT_TRUE(fs::exists(*r->pvd));
  EXPECT_EQ(app::to_json(*r)["state_hash"], r->state_hash);

  // An edited spec in memory, with another seed: a different run, the same shape.
  auto spec = sim::read_scene_spec(nlohmann::json::parse(kFieldScene), "edited");
  ASSERT_TRUE(spec) << spec.error().message();
  app::ModelRequest edited;
  edited.spec = *spec;
  auto from_spec = app::build_model(edited);
  ASSERT_TRUE(from_spec) << from_spec.error().message();
  request.frames = false;
  request.on_step = nullptr;
  auto same = app::simulate(from_spec->model, request);
  ASSERT_TRUE(same) << same.error().message();
  EXPECT_EQ(same->state_hash, r->state_hash);
  EXPECT_FALSE(same->pvd);
  EXPECT_TRUE(app::to_json(*same)["pvd"].is_null());
}

// Check k is before step k: stopping at the third leaves steps 0..2 in stats.csv.
TEST(AppCancel, SimulateStopsBetweenStepsAndKeepsTheStepsRun) {
  const TempDir dir("app-sim-stop");
  auto built = app::build_model(field_scene(dir));
  ASSERT_TRUE(built) << built.error().message();
  app::SimulateRequest request;
  request.out = dir / "out";
  request.steps = 10;
  request.threads = 1;
  request.frames = false;
  StopAt third(3);
  auto r = app::simulate(built->model, request, &third);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::kCancelled);
  EXPECT_NE(r.error().message().find("step 3"), std::string::npos) << r.error().message();
  EXPECT_EQ(lines_of(dir / "out" / "stats.csv").size(), 1u + 3u);
}

TEST(AppSimulate, StoredTypesAreReadAsSceneCellTypes) {
  population::CellType t;
  t.name = "stored";
  t.radius_um = 3;
  t.parameters = {{"stiffness", 0.2}};
  auto ok = app::stored_type_spec(t, "p, state s");
  ASSERT_TRUE(ok) << ok.error().message();
  EXPECT_DOUBLE_EQ(ok->radius_um, 3);
  EXPECT_DOUBLE_EQ(ok->stiffness, 0.2);
  t.parameters = {{"stifness", 0.2}};
  auto typo = app::stored_type_spec(t, "p, state s");
  ASSERT_FALSE(typo);
  EXPECT_EQ(typo.error().where, "p, state s, cell type 'stored'#/stifness");
  t.parameters = {{"radius_um", 4}};
  auto clash = app::stored_type_spec(t, "p, state s");
  ASSERT_FALSE(clash);
  EXPECT_NE(clash.error().what.find("redefines"), std::string::npos) << clash.error().message();
  t.parameters = nlohmann::json::array();
  EXPECT_FALSE(app::stored_type_spec(t, "p, state s"));
}

TEST(AppSimulate, AStoredStateJoinsTheSceneWithItsTissueCollider) {
  const Tiny t;
  t.import_with_landmarks();
  const TempDir dir("app-sim-state");
  app::ModelRequest request = field_scene(dir);
  request.tissue_collider = true;
  auto lonely = app::build_model(request);
  ASSERT_FALSE(lonely);
  EXPECT_EQ(lonely.error().code, ErrorCode::kInvalidArgument);
  request.state = t.state();
  auto empty = app::build_model(request);
  ASSERT_FALSE(empty);
  EXPECT_EQ(empty.error().code, ErrorCode::kNotFound);
  EXPECT_NE(empty.error().what.find("has no cells"), std::string::npos);

  ASSERT_TRUE(app::make_selection(t.tissue_sphere()));
  auto pop = t.tissue_population();
  pop.particles = 1;
  pop.seed = 3;
  auto populated = app::populate_selection(pop);
  ASSERT_TRUE(populated) << populated.error().message();
  auto walled = app::build_model(request);
  ASSERT_TRUE(walled) << walled.error().message();
  request.tissue_collider = false;
  auto open = app::build_model(request);
  ASSERT_TRUE(open) << open.error().message();
  EXPECT_EQ(walled->model.colliders.size(), open->model.colliders.size() + 1);
  EXPECT_TRUE(walled->model.colliders.back().inside);
  EXPECT_GT(walled->tissue_triangles, 0u);
  EXPECT_EQ(walled->state_cells, populated->ids.size());
  EXPECT_EQ(walled->state_name, "ph #0");
  EXPECT_EQ(walled->model.cells.size(), 9u + populated->ids.size());
}

// A scene whose graph reads grey values gets the stored state's processed scan (Model::grey);
// one without a grey node does not load it.
TEST(AppSimulate, GreyNodesReadTheStatesScan) {
  const Tiny t;
  t.import_with_landmarks();
  ASSERT_TRUE(app::make_selection(t.tissue_sphere()));
  auto pop = t.tissue_population();
  pop.particles = 1;
  ASSERT_TRUE(app::populate_selection(pop));
  const TempDir dir("app-sim-grey");
  app::ModelRequest request = field_scene(dir);
  request.state = t.state();
  auto plain = app::build_model(request);
  ASSERT_TRUE(plain) << plain.error().message();
  EXPECT_EQ(plain->model.grey, nullptr);
  nlohmann::json scene = nlohmann::json::parse(kFieldScene);
  scene["cell_types"][0]["graph"] = nlohmann::json::parse(R"({"boodle_graph": 1, "nodes": [
    {"id": "g", "type": "grey"}, {"id": "keep", "type": "state"}],
    "edges": [{"from": ["g", "value"], "to": ["keep", "value"]}]})");
  std::ofstream(request.scene) << scene.dump();
  auto grey = app::build_model(request);
  ASSERT_TRUE(grey) << grey.error().message();
  ASSERT_NE(grey->model.grey, nullptr);
  const sim::GreyVolume& g = *grey->model.grey;
  EXPECT_GT(g.dims[0] * g.dims[1] * g.dims[2], 0);
  EXPECT_EQ(g.value.size(), std::size_t(g.dims[0]) * std::size_t(g.dims[1]) * std::size_t(g.dims[2]));
  float peak = 0;
  for (float v : g.value) peak = std::max(peak, v);
  EXPECT_GT(peak, 0.0f) << "the phantom's tissue is brighter than 0";
}

}  // namespace
}  // namespace boodle
