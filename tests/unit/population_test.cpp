// Population: the paper's algorithm (determinism, type agreement, coverage, no overlap, cell
// count), rules JSON, manual placement.

#include <gtest/gtest.h>

#include <Eigen/Dense>  // volume.hpp (via processed_scan.hpp) uses inverse()
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <tuple>

#include "boodle/core/rng.hpp"
#include "boodle/population/populate.hpp"
#include "boodle/preprocess/processed_scan.hpp"

using boodle::CounterRng;
using boodle::ErrorCode;
using boodle::landmarks::Selection;
using boodle::preprocess::VoxelCloud;
using namespace boodle::population;

namespace {

constexpr double kSpacing = 10.0;  // µm

/// An n³ grid at 10 µm. Tissue "A" (grey ≈ 80) for x < half, "B" (grey ≈ 180) beyond, with
/// noise of ±40, so single voxels are ambiguous but neighbourhood means are not.
struct TwoDensity {
  VoxelCloud cloud;
  std::vector<std::string> truth;  // per voxel
};

TwoDensity two_density(int n, std::uint64_t seed = 3) {
  TwoDensity t;
  CounterRng rng(seed);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const bool b = i >= n / 2;
        t.cloud.x_um.push_back(static_cast<float>(kSpacing * i));
        t.cloud.y_um.push_back(static_cast<float>(kSpacing * j));
        t.cloud.z_um.push_back(static_cast<float>(kSpacing * k));
        t.cloud.grey.push_back(static_cast<float>((b ? 180.0 : 80.0) + rng.uniform(-40, 40)));
        t.cloud.label.push_back(b ? 2 : 1);
        t.truth.push_back(b ? "B" : "A");
      }
  return t;
}

Selection everything(const VoxelCloud& c) {
  Selection s;
  for (std::uint32_t i = 0; i < c.size(); ++i) s.voxels.push_back(i);
  return s;
}

PopulationRules two_type_rules(double radius_um) {
  auto r = rules_from_json(nlohmann::json::parse(R"({
      "cell_types": [{"name": "A", "radius_um": )" +
                                                 std::to_string(radius_um) + R"(},
                     {"name": "B", "radius_um": )" +
                                                 std::to_string(radius_um) + R"(,
                      "particle_count": 32, "parameters": {"stiffness": 0.5}}],
      "ranges": [{"max_grey": 130, "type": "A"}, {"min_grey": 130, "type": "B"}],
      "default": "skip"})"),
                           "rules");
  EXPECT_TRUE(r) << r.error().message();
  return *r;
}

Eigen::Vector3d pos(const VoxelCloud& c, std::uint32_t i) {
  return {c.x_um[i], c.y_um[i], c.z_um[i]};
}

}  // namespace

TEST(Populate, EmptySelectionIsAClearErrorAndPlacesNothing) {
  const auto t = two_density(4);
  auto r = populate(t.cloud, Selection{}, single_type_rules(20));
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(r.error().message().find("empty"), std::string::npos);
  EXPECT_NE(r.error().message().find("no cells"), std::string::npos);
}

TEST(Populate, DeterministicForASeed) {
  const auto t = two_density(20);
  const Selection s = everything(t.cloud);
  const auto rules = two_type_rules(25);
  auto a = populate(t.cloud, s, rules, {.seed = 7});
  auto b = populate(t.cloud, s, rules, {.seed = 7});
  auto c = populate(t.cloud, s, rules, {.seed = 8});
  ASSERT_TRUE(a && b && c);
  EXPECT_EQ(a->population, b->population);
  EXPECT_EQ(a->owner, b->owner);
  EXPECT_NE(a->population, c->population);
}

TEST(Populate, CoversTheSelectionWithoutOverlap) {
  const auto t = two_density(24);
  // Half the cloud: a slab, so gathering must stay inside the selection.
  Selection s;
  for (std::uint32_t i = 0; i < t.cloud.size(); ++i)
    if (t.cloud.z_um[i] < 120.0f) s.voxels.push_back(i);
  const double r = 30.0;
  auto res = populate(t.cloud, s, two_type_rules(r), {.seed = 1});
  ASSERT_TRUE(res) << res.error().message();
  EXPECT_TRUE(res->covered);
  EXPECT_EQ(res->assigned_voxels + res->skipped_voxels, s.size());
  const auto& cells = res->population.cells;
  ASSERT_GT(cells.size(), 50u);
  // Each voxel has exactly one owner (the owner array), the counts add up, and every voxel is
  // within r of its cell's seed voxel.
  std::vector<std::size_t> count(cells.size(), 0);
  for (std::size_t i = 0; i < s.size(); ++i) {
    const auto o = res->owner[i];
    ASSERT_NE(o, kUnassigned);
    if (o == kSkipped) continue;
    ++count[static_cast<std::size_t>(o)];
    EXPECT_LE(
        (pos(t.cloud, s.voxels[i]) - pos(t.cloud, *cells[static_cast<std::size_t>(o)].seed_voxel))
            .norm(),
        r + 1e-9);
  }
  for (std::size_t c = 0; c < cells.size(); ++c) {
    EXPECT_EQ(count[c], cells[c].voxel_count);
    EXPECT_LT(cells[c].position_um.z(), 120.0);  // centroids of selection voxels only
  }
  // Seeds were unassigned when drawn, so no two are within r: the cells do not overlap.
  for (std::size_t a = 0; a < cells.size(); ++a)
    for (std::size_t b = a + 1; b < cells.size(); ++b)
      EXPECT_GT((pos(t.cloud, *cells[a].seed_voxel) - pos(t.cloud, *cells[b].seed_voxel)).norm(),
                r);
}

TEST(Populate, TypesAgreeWithTheTwoDensityGroundTruth) {
  const auto t = two_density(40);  // 64 000 voxels
  const Selection s = everything(t.cloud);
  auto res = populate(t.cloud, s, two_type_rules(25), {.seed = 2});
  ASSERT_TRUE(res);
  ASSERT_TRUE(res->covered);
  const auto& cells = res->population.cells;
  std::size_t voxel_agree = 0, assigned = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const auto o = res->owner[i];
    if (o < 0) continue;
    ++assigned;
    voxel_agree += cells[static_cast<std::size_t>(o)].type == t.truth[s.voxels[i]];
  }
  std::size_t cell_agree = 0;
  std::map<std::string, std::size_t> by_type;
  for (const auto& c : cells) {
    ++by_type[c.type];
    // Ground truth at the cell's centroid.
    cell_agree += c.type == (c.position_um.x() >= kSpacing * 20 - kSpacing / 2 ? "B" : "A");
  }
  const double voxel_rate = static_cast<double>(voxel_agree) / static_cast<double>(assigned);
  const double cell_rate = static_cast<double>(cell_agree) / static_cast<double>(cells.size());
  EXPECT_GE(voxel_rate, 0.95) << voxel_rate;
  EXPECT_GE(cell_rate, 0.95) << cell_rate;
  EXPECT_GT(by_type["A"], 0u);
  EXPECT_GT(by_type["B"], 0u);
  RecordProperty("voxel_agreement", std::to_string(voxel_rate));
}

TEST(Populate, CountMatchesRegionVolumeOverCellVolume) {
  // Cell volume = (π/6) r³ / 0.3841 (saturated random sequential packing of seeds > r apart;
  // see populate.hpp). It holds when r spans >= 4 voxels and the region is many cells wide.
  for (const auto& [n, r, seed] :
       {std::tuple{60, 40.0, 1u}, std::tuple{60, 40.0, 2u}, std::tuple{80, 60.0, 3u}}) {
    {
      SCOPED_TRACE(testing::Message() << "n=" << n << " r=" << r << " seed=" << seed);
      const auto t = two_density(n);
      auto res = populate(t.cloud, everything(t.cloud), single_type_rules(r), {.seed = seed});
      ASSERT_TRUE(res);
      const double region_um3 =
          static_cast<double>(t.cloud.size()) * kSpacing * kSpacing * kSpacing;
      const double expected = expected_cell_count(region_um3, r);
      const double got = static_cast<double>(res->population.cells.size());
      EXPECT_NEAR(got / expected, 1.0, 0.10) << got << " cells, expected " << expected;
      // The achieved mean volume per cell is the stated cell volume.
      const double per_cell = region_um3 / got;
      EXPECT_NEAR(per_cell / cell_volume_um3(r), 1.0, 0.10);
    }
  }
}

TEST(Populate, TargetCountStopsEarly) {
  const auto t = two_density(16);
  auto res = populate(t.cloud, everything(t.cloud), single_type_rules(20),
                      {.seed = 4, .target_count = 10});
  ASSERT_TRUE(res);
  EXPECT_EQ(res->population.cells.size(), 10u);
  EXPECT_FALSE(res->covered);
  EXPECT_GT(std::count(res->owner.begin(), res->owner.end(), kUnassigned), 0);
  EXPECT_FALSE(populate(t.cloud, everything(t.cloud), single_type_rules(20), {.target_count = 0}));
}

TEST(Populate, SkipLeavesVoxelsWithoutCells) {
  const auto t = two_density(16);
  auto rules = two_type_rules(20);
  rules.ranges.pop_back();  // B has no range any more and the default is skip
  auto res = populate(t.cloud, everything(t.cloud), rules, {.seed = 5});
  ASSERT_TRUE(res);
  EXPECT_TRUE(res->covered);
  EXPECT_GT(res->skipped_voxels, t.cloud.size() / 3);
  for (const auto& c : res->population.cells) EXPECT_EQ(c.type, "A");
}

TEST(Populate, PerTypeRadius) {
  const auto t = two_density(24);
  auto rules = two_type_rules(20);
  rules.cell_types[1].radius_um = 40;  // B cells are bigger
  rules.gather_radius_um = 20;
  auto res = populate(t.cloud, everything(t.cloud), rules, {.seed = 6});
  ASSERT_TRUE(res);
  EXPECT_TRUE(res->covered);
  double mean_a = 0, mean_b = 0;
  std::size_t na = 0, nb = 0;
  for (const auto& c : res->population.cells) {
    (c.type == "A" ? mean_a : mean_b) += c.voxel_count;
    ++(c.type == "A" ? na : nb);
  }
  ASSERT_GT(na, 0u);
  ASSERT_GT(nb, 0u);
  EXPECT_GT(mean_b / nb, 3.0 * mean_a / na);
}

// "particles" is the key (the scene's name); "particle_count", which older rules files and
// projects wrote, is still read; both at once is an error naming the old key.
TEST(Rules, ParticlesKeyAndItsOldName) {
  auto read = [](const char* type) {
    return rules_from_json(nlohmann::json::parse(std::string(R"({"cell_types": [)") + type +
                                                 R"(], "default": "A"})"),
                           "rules");
  };
  auto now = read(R"({"name": "A", "radius_um": 5, "particles": 12})");
  ASSERT_TRUE(now) << now.error().message();
  EXPECT_EQ(now->cell_types[0].particles, 12u);
  EXPECT_EQ(to_json(now->cell_types[0])["particles"], 12);
  auto old = read(R"({"name": "A", "radius_um": 5, "particle_count": 12})");
  ASSERT_TRUE(old) << old.error().message();
  EXPECT_EQ(old->cell_types[0].particles, 12u);
  auto both = read(R"({"name": "A", "radius_um": 5, "particles": 12, "particle_count": 12})");
  ASSERT_FALSE(both);
  EXPECT_NE(both.error().where.find("/cell_types/0/particle_count"), std::string::npos)
      << both.error().where;
}

TEST(Rules, JsonValidation) {
  const auto ok = two_type_rules(10);
  EXPECT_EQ(ok.classify(0)->name, "A");
  EXPECT_EQ(ok.classify(129.9)->name, "A");
  EXPECT_EQ(ok.classify(130)->name, "B");
  EXPECT_EQ(ok.cell_types[1].particles, 32u);
  EXPECT_EQ(ok.cell_types[1].parameters["stiffness"], 0.5);
  auto back = rules_from_json(to_json(ok), "rt");
  ASSERT_TRUE(back) << back.error().message();
  EXPECT_EQ(to_json(*back), to_json(ok));

  struct Bad {
    const char* json;
    const char* where;
  };
  const Bad bad[] = {
      {R"({"cell_types": [{"name": "A", "radius_um": 5}, {"name": "B", "radius_um": 5}],
           "ranges": [{"min_grey": 0, "max_grey": 100, "type": "A"},
                      {"min_grey": 90, "max_grey": 200, "type": "B"}]})",
       "r#/ranges/1"},  // overlap
      {R"({"cell_types": [{"name": "A", "radius_um": 5}],
           "ranges": [{"min_grey": 0, "max_grey": 100, "type": "Z"}]})",
       "r#/ranges/0/type"},
      {R"({"cell_types": [{"name": "A", "radius_um": -5}]})", "r#/cell_types/0/radius_um"},
      {R"({"cell_types": [{"name": "A", "radius_um": 5, "colour": 1}]})", "r#/cell_types/0/colour"},
      {R"({"cell_types": [{"name": "A", "radius_um": 5}, {"name": "A", "radius_um": 6}]})",
       "r#/cell_types/1/name"},
      {R"({"cell_types": [{"name": "skip", "radius_um": 5}]})", "r#/cell_types/0/name"},
      {R"({"cell_types": [{"name": "A", "radius_um": 5}], "default": "Q"})", "r#/default"},
      {R"({"cell_types": []})", "r#/cell_types"},
      {R"({"cell_types": [{"name": "A", "radius_um": 5}],
           "ranges": [{"min_grey": 10, "max_grey": 10, "type": "A"}]})",
       "r#/ranges/0"},
      {R"({"types": []})", "r#/types"},
  };
  for (const auto& b : bad) {
    SCOPED_TRACE(b.json);
    auto r = rules_from_json(nlohmann::json::parse(b.json), "r");
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ErrorCode::kFormat);
    EXPECT_EQ(r.error().where, b.where) << r.error().message();
  }
  // Touching half-open ranges are fine; one type without ranges takes every voxel.
  auto single = rules_from_json(
      nlohmann::json::parse(R"({"cell_types": [{"name": "A", "radius_um": 5}]})"), "r");
  ASSERT_TRUE(single);
  EXPECT_EQ(single->classify(1e9)->name, "A");
}

TEST(Rules, FileErrorsGiveTheLine) {
  const auto path = std::filesystem::temp_directory_path() / "boodle_rules_test.json";
  {
    std::ofstream f(path);
    f << "{\n  \"cell_types\": [\n    {\"name\": \"A\" \"radius_um\": 5}\n  ]\n}\n";
  }
  auto r = read_rules(path);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().where, path.string() + ":3");
  std::filesystem::remove(path);
}

TEST(Placement, ManualCells) {
  const auto t = two_density(4);
  const auto rules = two_type_rules(10);
  auto c = place_cell(rules, "B", {1, 2, 3});
  ASSERT_TRUE(c);
  EXPECT_TRUE(c->manual);
  EXPECT_EQ(c->position_um, Eigen::Vector3d(1, 2, 3));
  auto v = place_cell_at_voxel(t.cloud, 5, rules, "A");
  ASSERT_TRUE(v);
  EXPECT_EQ(v->position_um, pos(t.cloud, 5));
  EXPECT_EQ(v->seed_voxel, 5u);
  EXPECT_FLOAT_EQ(static_cast<float>(v->mean_grey), t.cloud.grey[5]);
  auto unknown = place_cell(rules, "C", {0, 0, 0});
  ASSERT_FALSE(unknown);
  EXPECT_EQ(unknown.error().code, ErrorCode::kNotFound);
  EXPECT_FALSE(place_cell_at_voxel(t.cloud, 1000, rules, "A"));
}

TEST(Placement, PopulationJsonRoundTrip) {
  const auto t = two_density(10);
  auto res = populate(t.cloud, everything(t.cloud), two_type_rules(20), {.seed = 9});
  ASSERT_TRUE(res);
  Population pop = res->population;
  pop.cells.push_back(*place_cell(two_type_rules(20), "A", {0.5, 0.25, 0.125}));
  auto back = population_from_json(nlohmann::json::parse(to_json(pop).dump()), "store");
  ASSERT_TRUE(back) << back.error().message();
  EXPECT_EQ(*back, pop);
}

// The JSON rules are a shorthand for a population-rule graph: populate runs the compiled graph,
// and the rules, their graph (rules_graph) and the same graph written by hand place the same
// cells, each of the type the ranges give its mean grey.
TEST(PopulationGraph, RulesAndTheirGraphPopulateTheSameCells) {
  const auto t = two_density(20);
  const Selection s = everything(t.cloud);
  auto rules = two_type_rules(25);
  // Three ranges with a gap in the middle (the default, skip, takes it).
  rules.ranges = {{-std::numeric_limits<double>::infinity(), 120.5, "A"},
                  {150, 170.25, "B"},
                  {170.25, std::numeric_limits<double>::infinity(), "A"}};
  ASSERT_TRUE(validate(rules, "rules"));
  auto shorthand = populate(t.cloud, s, rules, {.seed = 4});
  ASSERT_TRUE(shorthand) << shorthand.error().message();
  std::size_t skipped = shorthand->skipped_voxels;
  EXPECT_GT(skipped, 0u);
  for (const auto& c : shorthand->population.cells) {
    const CellType* want = rules.classify(c.mean_grey);
    ASSERT_NE(want, nullptr) << c.mean_grey;
    EXPECT_EQ(c.type, want->name) << c.mean_grey;
  }
  PopulationRules with_graph = rules;
  with_graph.graph = rules_graph(rules);
  with_graph.ranges.clear();  // the graph replaces them
  auto graphed = populate(t.cloud, s, with_graph, {.seed = 4});
  ASSERT_TRUE(graphed) << graphed.error().message();
  EXPECT_EQ(graphed->population, shorthand->population);
  EXPECT_EQ(graphed->owner, shorthand->owner);
}

TEST(PopulationGraph, TheDemoGraphFileEqualsTheDemoRules) {
  auto g = boodle::sim::read_graph_file(std::string(BOODLE_SOURCE_DIR) +
                                        "/scenes/graphs/population_demo.json");
  ASSERT_TRUE(g) << g.error().message();
  // Two types split at grey 1900, as demo::demo_rules; a cloud of greys about the split.
  VoxelCloud cloud = two_density(16).cloud;
  for (float& v : cloud.grey) v = 1400.0F + 10.0F * (v - 30.0F);
  auto rules = rules_from_json(nlohmann::json::parse(R"({"cell_types": [
      {"name": "epithelium", "radius_um": 20}, {"name": "mesenchyme", "radius_um": 20}],
      "ranges": [{"max_grey": 1900, "type": "epithelium"}, {"min_grey": 1900, "type": "mesenchyme"}]})"),
                               "rules");
  ASSERT_TRUE(rules) << rules.error().message();
  auto a = populate(cloud, everything(cloud), *rules, {.seed = 2});
  rules->graph = *g;
  auto b = populate(cloud, everything(cloud), *rules, {.seed = 2});
  ASSERT_TRUE(a && b);
  EXPECT_EQ(a->population, b->population);
  std::map<std::string, int> per_type;
  for (const auto& c : b->population.cells) ++per_type[c.type];
  EXPECT_GT(per_type["epithelium"], 0);
  EXPECT_GT(per_type["mesenchyme"], 0);
}

TEST(PopulationGraph, PositionPicksTheType) {
  const auto t = two_density(16);
  auto rules = two_type_rules(20);
  auto g = boodle::sim::read_graph(nlohmann::json::parse(R"({"boodle_graph": 1,
      "kind": "population", "nodes": [
        {"id": "c", "type": "candidate"}, {"id": "xyz", "type": "vec3_split"},
        {"id": "front", "type": "compare", "params": {"op": "<", "b": 60}},
        {"id": "a", "type": "cell_type", "params": {"type": "A"}},
        {"id": "b", "type": "cell_type", "params": {"type": "B"}},
        {"id": "pick", "type": "select_type"}, {"id": "place", "type": "place"}],
      "edges": [{"from": ["c", "position"], "to": ["xyz", "v"]},
        {"from": ["xyz", "y"], "to": ["front", "a"]}, {"from": ["front", "out"], "to": ["pick", "cond"]},
        {"from": ["a", "out"], "to": ["pick", "a"]}, {"from": ["b", "out"], "to": ["pick", "b"]},
        {"from": ["pick", "out"], "to": ["place", "type"]}]})"),
                                   "pos.json");
  ASSERT_TRUE(g) << g.error().message();
  rules.graph = *g;
  auto res = populate(t.cloud, everything(t.cloud), rules, {.seed = 3});
  ASSERT_TRUE(res) << res.error().message();
  // Radii are equal, so a cell sits at its candidate's centroid.
  for (const auto& c : res->population.cells)
    EXPECT_EQ(c.type, c.position_um.y() < 60 ? "A" : "B") << c.position_um.transpose();
}

TEST(PopulationGraph, BadGraphsAndBoundsAreClearErrors) {
  const auto t = two_density(8);
  auto rules = two_type_rules(20);
  auto g = boodle::sim::read_graph(nlohmann::json::parse(R"({"boodle_graph": 1,
      "kind": "population", "nodes": [
        {"id": "n", "type": "cell_type", "params": {"type": "neuron"}}, {"id": "place", "type": "place"}],
      "edges": [{"from": ["n", "out"], "to": ["place", "type"]}]})"),
                                   "bad.json");
  ASSERT_TRUE(g);
  g->path = "bad.json";
  rules.graph = *g;
  auto res = populate(t.cloud, everything(t.cloud), rules, {.seed = 3});
  ASSERT_FALSE(res);
  EXPECT_EQ(res.error().where, "bad.json#/nodes/0/params/type");
  EXPECT_NE(res.error().what.find("node 'n', port 'type'"), std::string::npos);
  // A behaviour graph is refused too.
  rules.graph->kind = boodle::sim::GraphKind::kBehaviour;
  EXPECT_EQ(compile_rules(rules).error().where, "bad.json#/kind");
  // Grey bounds become graph parameters (within ±1e30).
  auto far =
      rules_from_json(nlohmann::json::parse(R"({"cell_types": [{"name": "A", "radius_um": 5}],
      "ranges": [{"min_grey": 1e31, "type": "A"}]})"),
                      "far");
  ASSERT_FALSE(far);
  EXPECT_EQ(far.error().where, "far#/ranges/0");
}
