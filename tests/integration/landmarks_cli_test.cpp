// Runs the real CLI on small phantoms: landmarks (import, edit, undo across invocations, copy,
// export), RAS vs LPS files on the same voxel, selections, population against the phantom's
// ground truth, and bad input.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "boodle/demo/demo.hpp"
#include "boodle/phantom/phantom.hpp"
#include "boodle/population/populate.hpp"
#include "boodle/scans/scans.hpp"
#include "boodle/store/project.hpp"
#include "cli_util.hpp"
#include "test_util.hpp"

namespace boodle {
namespace {

using boodle::testing::TempDir;
using nlohmann::json;
namespace fs = std::filesystem;

using Run = boodle::testing::CliRun;
using boodle::testing::boodle_cli;

json parse(const Run& r) {
  json j = json::parse(r.out, nullptr, false);
  EXPECT_FALSE(j.is_discarded()) << r.out << r.err;
  return j;
}

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary);
  f << text;
}

phantom::PhantomOptions small_options() {
  phantom::PhantomOptions o;
  o.size = 48;
  o.stages = 2;
  o.format = volume::Format::kNrrd;
  return o;
}

// A 48³ two-stage phantom imported into a project (series "ph"), shared by the tests.
struct Fixture {
  fs::path root, phantom, project;
  phantom::PhantomManifest manifest;
};

const Fixture& fixture() {
  static const Fixture f = [] {
    Fixture x;
    x.root = fs::temp_directory_path() / ("boodle-lmcli-" + std::to_string(getpid()));
    fs::remove_all(x.root);
    fs::create_directories(x.root);
    x.phantom = x.root / "phantom";
    x.project = x.root / "project";
    auto m = phantom::write_phantom(x.phantom, small_options());
    EXPECT_TRUE(m) << m.error().message();
    x.manifest = *m;
    for (const auto& s : m->stages) {
      auto r = boodle_cli("import " + (x.phantom / s.path).string() + " --project " +
                              x.project.string() + " --series ph --index " +
                              std::to_string(s.index) + " --classes 2 --downsample 1.2",
                          x.root);
      EXPECT_EQ(r.exit_code, 0) << r.err;
    }
    return x;
  }();
  return f;
}

std::string state(int index) {
  return " --project " + fixture().project.string() + " --series ph --index " +
         std::to_string(index);
}

class LandmarksCli : public ::testing::Test {
 protected:
  static void TearDownTestSuite() {
    std::error_code ec;
    fs::remove_all(fixture().root, ec);
  }
};

TEST_F(LandmarksCli, HelpHasExamples) {
  TempDir dir("lmcli");
  for (const char* c : {"landmarks", "select", "populate", "cells", "demo-project"}) {
    auto h = boodle_cli(std::string(c) + " --help", dir.path());
    EXPECT_EQ(h.exit_code, 0) << c;
    EXPECT_NE(h.out.find("Examples"), std::string::npos) << c;
  }
}

TEST_F(LandmarksCli, ImportListEditUndoRedoCopyExport) {
  const auto& f = fixture();
  TempDir dir("lmcli");
  const std::string mrk = (f.phantom / f.manifest.stages[0].landmarks_path).string();
  auto imp = boodle_cli("landmarks import " + mrk + state(0) + " --set anatomy", dir.path());
  ASSERT_EQ(imp.exit_code, 0) << imp.err;
  EXPECT_EQ(imp.err.find("warning"), std::string::npos) << imp.err;
  auto again = boodle_cli("landmarks import " + mrk + state(0) + " --set anatomy", dir.path());
  EXPECT_EQ(again.exit_code, 1);
  EXPECT_NE(again.err.find("--replace"), std::string::npos) << again.err;

  auto list = parse(boodle_cli("landmarks list" + state(0) + " --set anatomy --json", dir.path()));
  const std::size_t n = f.manifest.stages[0].landmarks.size();
  ASSERT_EQ(list["landmarks"].size(), n);
  const auto& gt = f.manifest.stages[0].landmarks[0];
  const auto& p0 = list["landmarks"][0]["points_um"][0];
  EXPECT_NEAR(p0[0].get<double>(), gt.position_um.x(), 1e-6);
  EXPECT_NEAR(p0[2].get<double>(), gt.position_um.z(), 1e-6);

  // Each edit is its own invocation (session); undo/redo work across them.
  EXPECT_EQ(boodle_cli("landmarks add" + state(0) + " --label tip --at 0.05mm,60um,70", dir.path())
                .exit_code,
            0);
  EXPECT_EQ(boodle_cli("landmarks move" + state(0) + " --label tip --to 50,61,71", dir.path())
                .exit_code,
            0);
  EXPECT_EQ(boodle_cli("landmarks rename" + state(0) + " --label tip --new-label apex2", dir.path())
                .exit_code,
            0);
  EXPECT_EQ(boodle_cli("landmarks hide" + state(0) + " --all", dir.path()).exit_code, 0);
  auto outside = boodle_cli("landmarks add" + state(0) + " --label far --at 5mm,0,0", dir.path());
  EXPECT_EQ(outside.exit_code, 0) << outside.err;
  EXPECT_NE(outside.err.find("warning"), std::string::npos) << outside.err;
  EXPECT_NE(outside.err.find("far"), std::string::npos) << outside.err;

  auto project = store::Project::open(f.project, store::OpenMode::kOpenExisting);
  ASSERT_TRUE(project);
  auto st = project->find_state("ph", 0);
  ASSERT_TRUE(st && *st);
  auto set = project->load_landmark_set((*st)->id, "anatomy");
  ASSERT_TRUE(set);
  EXPECT_EQ(set->size(), n + 2);
  ASSERT_NE(set->find_label("far"), nullptr);  // kept although outside
  EXPECT_FALSE(set->find_label("apex2")->visible);

  ASSERT_EQ(boodle_cli("landmarks undo" + state(0), dir.path()).exit_code, 0);  // far
  ASSERT_EQ(boodle_cli("landmarks undo" + state(0), dir.path()).exit_code, 0);  // hide all
  auto u3 = boodle_cli("landmarks undo" + state(0) + " --json", dir.path());   // rename
  ASSERT_EQ(u3.exit_code, 0) << u3.err;
  const json after = parse(u3);
  EXPECT_EQ(after["redo_depth"], 3);
  set = project->load_landmark_set((*st)->id, "anatomy");
  ASSERT_TRUE(set);
  ASSERT_NE(set->find_label("tip"), nullptr);
  EXPECT_TRUE(set->find_label("tip")->visible);
  EXPECT_EQ(set->find_label("tip")->position_um(), Eigen::Vector3d(50, 61, 71));
  EXPECT_EQ(set->find_label("far"), nullptr);
  ASSERT_EQ(boodle_cli("landmarks redo" + state(0), dir.path()).exit_code, 0);
  set = project->load_landmark_set((*st)->id, "anatomy");
  EXPECT_NE(set->find_label("apex2"), nullptr);

  // Copy to the next state, then export and re-import (fcsv in RAS).
  auto copy = boodle_cli("landmarks copy" + state(0) + " --to-index 1", dir.path());
  ASSERT_EQ(copy.exit_code, 0) << copy.err;
  auto st1 = project->find_state("ph", 1);
  auto copied = project->load_landmark_set((*st1)->id, "anatomy");
  ASSERT_TRUE(copied);
  EXPECT_EQ(copied->landmarks, set->landmarks);
  const fs::path out = dir / "out.fcsv";
  ASSERT_EQ(boodle_cli("landmarks export " + out.string() + state(1) +
                           " --coordinate-system ras",
                       dir.path())
                .exit_code,
            0);
  ASSERT_EQ(boodle_cli("landmarks import " + out.string() + state(1) + " --set back", dir.path())
                .exit_code,
            0);
  auto back = project->load_landmark_set((*st1)->id, "back");
  ASSERT_TRUE(back);
  ASSERT_EQ(back->size(), copied->size());
  for (std::size_t i = 0; i < back->size(); ++i)
    EXPECT_LT((back->landmarks[i].position_um() - copied->landmarks[i].position_um()).norm(), 1e-3);
  auto sets = parse(boodle_cli("landmarks list" + state(1) + " --json", dir.path()));
  EXPECT_EQ(sets.size(), 2u);
}

TEST_F(LandmarksCli, RasAndLpsFilesLandOnTheSameVoxel) {
  const auto& f = fixture();
  TempDir dir("lmcli");
  const auto& gt = f.manifest.stages[1].landmarks;
  const phantom::Landmark& core = gt[4];  // apex, base, left_bud, right_bud, core, dorsal_ridge
  // RAS fcsv (mm, x and y negated) and LPS mrk.json of the same ground-truth point.
  std::ostringstream fcsv;
  fcsv << "# Markups fiducial file version = 4.10\n# CoordinateSystem = 0\n"
          "# columns = id,x,y,z,ow,ox,oy,oz,vis,sel,lock,label,desc,associatedNodeID\r\n";
  fcsv.precision(17);
  fcsv << "vtkMRMLMarkupsFiducialNode_0," << -core.position_um.x() / 1000.0 << ","
       << -core.position_um.y() / 1000.0 << "," << core.position_um.z() / 1000.0
       << ",0,0,0,1,1,1,0," << core.name << ",,\r\n";
  write_text(dir / "core_ras.fcsv", fcsv.str());
  write_text(dir / "core_lps.mrk.json", phantom::landmarks_to_markups_json({core}));
  for (const char* name : {"ras", "lps"}) {
    const std::string file =
        (dir / (std::string("core_") + name + (name[0] == 'r' ? ".fcsv" : ".mrk.json"))).string();
    auto r = boodle_cli("landmarks import " + file + state(1) + " --set " + name, dir.path());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    auto s = boodle_cli("select knn" + state(1) + " --set " + name + " --k 1 --name nn_" + name,
                        dir.path());
    ASSERT_EQ(s.exit_code, 0) << s.err;
  }
  auto ras = parse(boodle_cli("select show" + state(1) + " --name nn_ras --json", dir.path()));
  auto lps = parse(boodle_cli("select show" + state(1) + " --name nn_lps --json", dir.path()));
  ASSERT_EQ(ras["voxels"].size(), 1u);
  EXPECT_EQ(ras["voxels"], lps["voxels"]);
  // The voxel is the ground-truth point's own (within one processed voxel, 4.8 µm).
  auto project = store::Project::open(f.project, store::OpenMode::kOpenExisting);
  auto st = project->find_state("ph", 1);
  auto set = project->load_landmark_set((*st)->id, "ras");
  ASSERT_TRUE(set);
  EXPECT_LT((set->landmarks[0].position_um() - core.position_um).norm(), 1e-6);
}

TEST_F(LandmarksCli, SelectionsReportAndCombine) {
  TempDir dir("lmcli");
  const auto& f = fixture();
  const std::string mrk = (f.phantom / f.manifest.stages[1].landmarks_path).string();
  ASSERT_EQ(boodle_cli("landmarks import " + mrk + state(1) + " --set sel", dir.path()).exit_code, 0);
  auto a = boodle_cli("select sphere" + state(1) + " --set sel --radius 0.03mm --name big --json",
                      dir.path());
  ASSERT_EQ(a.exit_code, 0) << a.err;
  const json big = parse(a);
  EXPECT_GT(big["stats"]["voxel_count"].get<int>(), 0);
  EXPECT_GT(big["stats"]["mean_grey"].get<double>(), 1000.0);
  EXPECT_EQ(big["stats"]["per_source"].size(), f.manifest.stages[1].landmarks.size());
  ASSERT_EQ(boodle_cli("select sphere" + state(1) + " --set sel --radius 15 --landmarks core "
                                                    "--name small",
                       dir.path())
                .exit_code,
            0);
  auto diff = boodle_cli("select combine" + state(1) + " --op difference --a big --b small --name "
                                                       "shell --json",
                         dir.path());
  ASSERT_EQ(diff.exit_code, 0) << diff.err;
  const json small = parse(boodle_cli("select show" + state(1) + " --name small --json", dir.path()));
  EXPECT_EQ(parse(diff)["stats"]["voxel_count"].get<int>(),
            big["stats"]["voxel_count"].get<int>() - small["stats"]["voxel_count"].get<int>());
  auto poly = boodle_cli("select polygon" + state(1) +
                             " --set sel --landmarks apex,left_bud,right_bud --slice-thickness 20um "
                             "--name slab",
                         dir.path());
  EXPECT_EQ(poly.exit_code, 0) << poly.err;
  auto list = parse(boodle_cli("select list" + state(1) + " --json", dir.path()));
  EXPECT_GE(list.size(), 4u);
}

/// Imports the stage's landmarks as set `set` and selects a sphere about them that holds the
/// whole tissue, named `name`.
void select_all(const TempDir& dir, int stage, const std::string& set = "pop",
                const std::string& name = "all") {
  const auto& f = fixture();
  const std::string mrk = (f.phantom / f.manifest.stages[stage].landmarks_path).string();
  ASSERT_EQ(
      boodle_cli("landmarks import " + mrk + state(stage) + " --set " + set, dir.path()).exit_code,
      0);
  ASSERT_EQ(
      boodle_cli("select sphere" + state(stage) + " --set " + set + " --radius 1mm --name " + name,
                 dir.path())
          .exit_code,
      0);
}

TEST_F(LandmarksCli, PopulationMatchesGroundTruthTypesAndCount) {
  const auto& f = fixture();
  TempDir dir("lmcli");
  const int stage = 1;
  select_all(dir, stage);
  const double radius_um = 12.0;
  write_text(dir / "rules.json",
             population::to_json(demo::demo_rules(f.manifest.grey, radius_um)).dump());
  auto pop = boodle_cli("populate" + state(stage) + " --selection all --rules " +
                            (dir / "rules.json").string() + " --seed 3 --json",
                        dir.path());
  ASSERT_EQ(pop.exit_code, 0) << pop.err;
  const json result = parse(pop);
  const double cells = result["cells"].get<double>();
  // Each cell's type against the ground-truth label at its position.
  const auto truth = phantom::make_phantom_stage(small_options(), stage);
  const auto list = parse(boodle_cli("cells list" + state(stage) + " --json", dir.path()));
  ASSERT_EQ(list.size(), static_cast<std::size_t>(cells));
  std::size_t agree = 0;
  std::map<std::string, std::size_t> per_type;
  const auto& g = truth.labels.geometry;
  for (const auto& c : list) {
    const Eigen::Vector3d p(c["position_um"][0], c["position_um"][1], c["position_um"][2]);
    const Eigen::Vector3d idx = g.world_to_index(p);
    const auto i = static_cast<std::int64_t>(std::lround(idx.x()));
    const auto j = static_cast<std::int64_t>(std::lround(idx.y()));
    const auto k = static_cast<std::int64_t>(std::lround(idx.z()));
    const auto label = truth.labels.labels[static_cast<std::size_t>(g.linear(i, j, k))];
    const std::string type = c["type"];
    ++per_type[type];
    const bool match = (type == "epithelium" && label == 1) || (type == "mesenchyme" && label == 2);
    agree += match ? 1 : 0;
  }
  EXPECT_GT(per_type["epithelium"], 0u);
  EXPECT_GT(per_type["mesenchyme"], 0u);
  EXPECT_GE(static_cast<double>(agree) / static_cast<double>(list.size()), 0.95)
      << agree << " of " << list.size();

  // Overlapping rule ranges are an error, and no cells change.
  write_text(dir / "overlap.json",
             R"({"cell_types": [{"name": "a", "radius_um": 10}, {"name": "b", "radius_um": 10}],
                 "ranges": [{"max_grey": 2000, "type": "a"}, {"min_grey": 1500, "type": "b"}]})");
  auto bad = boodle_cli("populate" + state(stage) + " --selection all --rules " +
                            (dir / "overlap.json").string(),
                        dir.path());
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.err.find("overlap"), std::string::npos) << bad.err;
  EXPECT_EQ(parse(boodle_cli("cells list" + state(stage) + " --json", dir.path())).size(), list.size());

  // Manual placement and removal.
  auto placed = boodle_cli("cells place" + state(stage) + " --type epithelium --voxel 0", dir.path());
  ASSERT_EQ(placed.exit_code, 0) << placed.err;
  auto removed = boodle_cli("cells remove" + state(stage) + " --selection all", dir.path());
  ASSERT_EQ(removed.exit_code, 0) << removed.err;
  EXPECT_EQ(parse(boodle_cli("cells list" + state(stage) + " --json", dir.path())).size(), 1u);
}

// The demo rules and scenes/graphs/population_demo.json (the same rules as a population graph)
// populate the same cells on the tiny phantom; a behaviour graph is refused and changes nothing.
TEST_F(LandmarksCli, RulesGraphPopulatesTheRulesCells) {
  const auto& f = fixture();
  TempDir dir("lmcli");
  const int stage = 1;
  select_all(dir, stage, "popg", "allg");
  write_text(dir / "rules.json", population::to_json(demo::demo_rules(f.manifest.grey, 12)).dump());
  const std::string populate = "populate" + state(stage) + " --selection allg --seed 5 --rules " +
                               (dir / "rules.json").string();
  auto cells = [&](const std::string& extra) {
    auto r = boodle_cli(populate + extra, dir.path());
    EXPECT_EQ(r.exit_code, 0) << r.err;
    json list = parse(boodle_cli("cells list" + state(stage) + " --json", dir.path()));
    for (auto& c : list) c.erase("id");  // ids are new on each population
    return list;
  };
  const json by_rules = cells("");
  const std::string graph = std::string(BOODLE_SOURCE_DIR) + "/scenes/graphs/population_demo.json";
  const json by_graph = cells(" --rules-graph " + graph);
  ASSERT_GT(by_rules.size(), 10u);
  EXPECT_EQ(by_graph, by_rules);
  const std::string table1 = std::string(BOODLE_SOURCE_DIR) + "/scenes/graphs/table1.json";
  auto bad = boodle_cli(populate + " --rules-graph " + table1, dir.path());
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.err.find("table1.json#/kind"), std::string::npos) << bad.err;
  EXPECT_EQ(parse(boodle_cli("cells list" + state(stage) + " --json", dir.path())).size(),
            by_rules.size());
}

TEST_F(LandmarksCli, BadInputGivesClearErrors) {
  TempDir dir("lmcli");
  // Malformed landmark file: the error names the line and the expected syntax.
  write_text(dir / "bad.fcsv",
             "# Markups fiducial file version = 4.11\n# CoordinateSystem = LPS\n"
             "# columns = id,x,y,z,ow,ox,oy,oz,vis,sel,lock,label,desc,associatedNodeID\n"
             "1,1.0,2.0\n");
  auto bad = boodle_cli("landmarks import " + (dir / "bad.fcsv").string() + state(0), dir.path());
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.err.find("bad.fcsv:4"), std::string::npos) << bad.err;
  EXPECT_NE(bad.err.find("expected"), std::string::npos) << bad.err;

  // Empty selection: a clear message and nothing stored, so nothing to populate.
  write_text(dir / "far.mrk.json", phantom::landmarks_to_markups_json({{"far", {-9000, 0, 0}}}));
  ASSERT_EQ(boodle_cli("landmarks import " + (dir / "far.mrk.json").string() + state(0) +
                           " --set far",
                       dir.path())
                .exit_code,
            0);
  auto empty = boodle_cli("select sphere" + state(0) + " --set far --radius 10um --name none",
                          dir.path());
  EXPECT_EQ(empty.exit_code, 1);
  EXPECT_NE(empty.err.find("empty"), std::string::npos) << empty.err;
  auto pop = boodle_cli("populate" + state(0) + " --selection none", dir.path());
  EXPECT_EQ(pop.exit_code, 1);
  EXPECT_NE(pop.err.find("no selection 'none'"), std::string::npos) << pop.err;
  // Unknown state.
  auto nostate = boodle_cli("landmarks list --project " + fixture().project.string() +
                                " --series ph --index 9",
                            dir.path());
  EXPECT_EQ(nostate.exit_code, 1);
  EXPECT_NE(nostate.err.find("ph #9"), std::string::npos) << nostate.err;
}

// Regression (issue 11): a label in Latin-1, as old Windows exporters write, aborted the CLI
// with nlohmann's type_error 316 when the set was stored. It imports now, as UTF-8, with one
// warning naming the file's line, and lists as JSON.
TEST_F(LandmarksCli, Latin1LabelImportsWithAWarningAndListsAsJson) {
  TempDir dir("lmcli");
  write_text(dir / "latin1.fcsv",
             "# Markups fiducial file version = 4.11\n# CoordinateSystem = LPS\n"
             "# columns = id,x,y,z,ow,ox,oy,oz,vis,sel,lock,label,desc,associatedNodeID\n"
             "1,1.0,2.0,3.0,0,0,0,1,1,1,0,caf\xE9,,\n");
  auto imported = boodle_cli("landmarks import " + (dir / "latin1.fcsv").string() + state(0) +
                                 " --set latin1 --replace",
                             dir.path());
  ASSERT_EQ(imported.exit_code, 0) << imported.err;
  EXPECT_NE(imported.err.find("boodle: warning: " + (dir / "latin1.fcsv").string() + ":4:"),
            std::string::npos)
      << imported.err;
  auto listed = boodle_cli("landmarks list" + state(0) + " --set latin1 --json", dir.path());
  ASSERT_EQ(listed.exit_code, 0) << listed.err;
  EXPECT_NE(listed.out.find("caf\xC3\xA9"), std::string::npos) << listed.out;
  auto all = boodle_cli("landmarks list" + state(0) + " --json", dir.path());
  EXPECT_EQ(all.exit_code, 0) << all.err;
  // The last resort: a set name typed on the command line is not decoded, and the store's JSON
  // throws on it. main's catch turns that into exit code 1 and one line (it aborted with a
  // signal before), and nothing is stored.
  auto bad_name = boodle_cli("landmarks import " + (dir / "latin1.fcsv").string() + state(0) +
                                 " --set caf\xE9",
                             dir.path());
  EXPECT_EQ(bad_name.exit_code, 1) << bad_name.err;
  EXPECT_NE(bad_name.err.find("boodle: error: "), std::string::npos) << bad_name.err;
  EXPECT_EQ(bad_name.err.find("boodle: error: "), bad_name.err.rfind("boodle: error: "))
      << bad_name.err;
  auto after = boodle_cli("landmarks list" + state(0) + " --json", dir.path());
  EXPECT_EQ(after.out, all.out);
}

// The demo project at its real size (128³, as scripts/demo builds it): stage 0's cell count is
// within 10 % of region volume / cell volume (populate.hpp's formula, which needs regions many
// cells wide: the 48³ phantoms above are too thin for it), and each cell's type matches the
// phantom's tissue at its centre for at least 95 % of the cells.
TEST_F(LandmarksCli, DemoProjectCountAndTypesMatchTheGroundTruth) {
  TempDir dir("lmcli");
  auto built = boodle_cli("demo-project --out " + (dir / "d").string(), dir.path());
  ASSERT_EQ(built.exit_code, 0) << built.err;
  const std::string project = (dir / "d" / "project").string();
  auto cells_run = boodle_cli("cells list --project " + project + " --series phantom --index 0 --json",
                              dir.path());
  ASSERT_EQ(cells_run.exit_code, 0) << cells_run.err;
  const json cells = parse(cells_run);
  ASSERT_GT(cells.size(), 150u);
  auto sel_run = boodle_cli("select show --project " + project +
                                " --series phantom --index 0 --name tissue --json",
                            dir.path());
  ASSERT_EQ(sel_run.exit_code, 0) << sel_run.err;
  const json sel = parse(sel_run);
  auto p = store::Project::open(dir / "d" / "project", store::OpenMode::kOpenExisting);
  ASSERT_TRUE(p);
  auto scan = scans::load_scan(*p, "phantom", 0);
  ASSERT_TRUE(scan) << scan.error().message();
  const double region_um3 = static_cast<double>(scan->cloud.size()) *
                            scan->labels.geometry.voxel_volume_um3();
  const double radius = cells[0]["radius_um"].get<double>();
  const double expected = population::expected_cell_count(region_um3, radius);
  EXPECT_NEAR(static_cast<double>(cells.size()) / expected, 1.0, 0.10)
      << cells.size() << " cells vs " << expected << " expected (r = " << radius << " µm)";
  EXPECT_NE(sel.dump().find("tissue"), std::string::npos);

  phantom::PhantomOptions o;  // the demo's defaults
  const auto truth = phantom::make_phantom_stage(o, 0);
  std::size_t agree = 0, epithelium = 0, mesenchyme = 0;
  for (const auto& c : cells) {
    const auto& pos = c["position_um"];
    const Eigen::Vector3d idx = truth.labels.geometry.world_to_index(
        {pos[0].get<double>(), pos[1].get<double>(), pos[2].get<double>()});
    const auto at = truth.labels.geometry.linear(std::lround(idx[0]), std::lround(idx[1]),
                                                 std::lround(idx[2]));
    const int label = truth.labels.labels[static_cast<std::size_t>(at)];
    const std::string type = c["type"];
    (type == "epithelium" ? epithelium : mesenchyme)++;
    agree += (label == 1 && type == "epithelium") || (label == 2 && type == "mesenchyme") ? 1 : 0;
  }
  EXPECT_GT(epithelium, 0u);
  EXPECT_GT(mesenchyme, 0u);
  EXPECT_GE(static_cast<double>(agree) / static_cast<double>(cells.size()), 0.95)
      << agree << " of " << cells.size();
}

TEST_F(LandmarksCli, DemoProjectHasLandmarksSelectionsAndTwoCellTypes) {
  TempDir dir("lmcli");
  const std::string cmd = "demo-project --out " + (dir / "d").string() + " --size 48";
  auto first = boodle_cli(cmd, dir.path());
  ASSERT_EQ(first.exit_code, 0) << first.err;
  EXPECT_NE(first.out.find("epithelium"), std::string::npos) << first.out;
  // At 48³ the downsampled core is too thin for a mean grey above the split; the 128³ demo has
  // both types (scripts/demo prints them).
  EXPECT_NE(first.out.find("total"), std::string::npos) << first.out;
  auto project = store::Project::open(dir / "d" / "project", store::OpenMode::kOpenExisting);
  ASSERT_TRUE(project);
  std::size_t cells0 = 0;
  for (int i = 0; i < 4; ++i) {
    auto st = project->find_state("phantom", i);
    ASSERT_TRUE(st && *st) << i;
    auto set = project->load_landmark_set((*st)->id, "anatomy");
    ASSERT_TRUE(set) << i;
    EXPECT_EQ(set->size(), 6u);
    auto sel = project->list_selections((*st)->id);
    ASSERT_TRUE(sel);
    EXPECT_GE(sel->size(), 1u);
    auto cells = project->load_cells((*st)->id);
    ASSERT_TRUE(cells);
    if (i == 0) cells0 = cells->size();
    else EXPECT_TRUE(cells->empty());
  }
  EXPECT_GT(cells0, 0u);
  // The stored cells start a simulation (scenes/tissue.json defines the demo's types).
  const std::string sim = "simulate " + std::string(BOODLE_SOURCE_DIR) +
                          "/scenes/tissue.json --project " + (dir / "d" / "project").string() +
                          " --series phantom --steps 3 --no-frames --out " + (dir / "sim").string();
  auto ran = boodle_cli(sim + " --index 0", dir.path());
  ASSERT_EQ(ran.exit_code, 0) << ran.err;
  EXPECT_NE(ran.err.find(std::to_string(cells0) + " cells"), std::string::npos) << ran.err;
  std::ifstream stats(dir / "sim" / "stats.csv");
  std::string header, row0;
  std::getline(stats, header);
  std::getline(stats, row0);
  std::vector<std::string> fields;
  for (std::stringstream ss(row0); std::getline(ss, header, ',');) fields.push_back(header);
  ASSERT_GE(fields.size(), 3u) << row0;
  EXPECT_EQ(fields[2], std::to_string(cells0)) << row0;  // step 0: every stored cell
  // The state's tissue surface keeps them in: an inside mesh collider.
  auto walled = boodle_cli(sim + " --index 0 --tissue-collider", dir.path());
  ASSERT_EQ(walled.exit_code, 0) << walled.err;
  EXPECT_NE(walled.err.find("tissue surface collider"), std::string::npos) << walled.err;
  auto empty = boodle_cli(sim + " --index 1", dir.path());
  EXPECT_EQ(empty.exit_code, 1);
  EXPECT_NE(empty.err.find("has no cells"), std::string::npos) << empty.err;
  // A rerun gives the same project (cached imports, replaced sets, same cells).
  auto second = boodle_cli(cmd, dir.path());
  ASSERT_EQ(second.exit_code, 0) << second.err;
  auto st0 = project->find_state("phantom", 0);
  EXPECT_EQ(project->load_cells((*st0)->id)->size(), cells0);
}

}  // namespace
}  // namespace boodle
