// Selections: sphere, k nearest and polygon against brute force on random clouds; curves lifted
// to 3D; set operations; stats; specs and JSON.

#include <gtest/gtest.h>

#include <Eigen/Dense>  // volume.hpp (via processed_scan.hpp) uses inverse()
#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <numeric>
#include <set>

#include "boodle/core/parallel.hpp"
#include "boodle/core/rng.hpp"
#include "boodle/landmarks/selection.hpp"
#include "boodle/preprocess/processed_scan.hpp"

using boodle::CounterRng;
using boodle::ErrorCode;
using boodle::ParallelFor;
using boodle::preprocess::VoxelCloud;
using namespace boodle::landmarks;

namespace {

// Only the public vectors of VoxelCloud are used (its member functions live in preprocess).
void add_voxel(VoxelCloud& c, double x, double y, double z, double g) {
  c.x_um.push_back(static_cast<float>(x));
  c.y_um.push_back(static_cast<float>(y));
  c.z_um.push_back(static_cast<float>(z));
  c.grey.push_back(static_cast<float>(g));
  c.label.push_back(1);
}

VoxelCloud random_cloud(std::size_t n, std::uint64_t seed, double extent = 100.0) {
  VoxelCloud c;
  CounterRng rng(seed);
  for (std::size_t i = 0; i < n; ++i)
    add_voxel(c, rng.uniform(0, extent), rng.uniform(0, extent), rng.uniform(0, extent),
              rng.uniform(0, 255));
  return c;
}

Eigen::Vector3d pos(const VoxelCloud& c, std::size_t i) {
  return {c.x_um[i], c.y_um[i], c.z_um[i]};
}

std::vector<Landmark> random_landmarks(std::size_t n, std::uint64_t seed, double extent = 100.0) {
  std::vector<Landmark> out;
  CounterRng rng(seed, 1);
  for (std::size_t i = 0; i < n; ++i)
    out.push_back(make_point(
        "L" + std::to_string(i),
        {rng.uniform(0, extent), rng.uniform(0, extent), rng.uniform(0, extent)}, i + 1));
  return out;
}

std::vector<std::uint32_t> brute_sphere(const VoxelCloud& c, const Eigen::Vector3d& p, double r) {
  std::vector<std::uint32_t> out;
  for (std::size_t i = 0; i < c.size(); ++i)
    if ((pos(c, i) - p).squaredNorm() <= r * r) out.push_back(static_cast<std::uint32_t>(i));
  return out;
}

std::vector<std::uint32_t> brute_knn(const VoxelCloud& c, const Eigen::Vector3d& p, std::size_t k) {
  std::vector<std::pair<double, std::uint32_t>> d;
  for (std::size_t i = 0; i < c.size(); ++i)
    d.emplace_back((pos(c, i) - p).squaredNorm(), static_cast<std::uint32_t>(i));
  std::sort(d.begin(), d.end());
  std::vector<std::uint32_t> out;
  for (std::size_t i = 0; i < std::min(k, d.size()); ++i) out.push_back(d[i].second);
  std::sort(out.begin(), out.end());
  return out;
}

/// Winding number of a 2D polygon around (x, y): an independent inside test.
int winding(const std::vector<Eigen::Vector2d>& poly, double x, double y) {
  int w = 0;
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const auto& a = poly[i];
    const auto& b = poly[(i + 1) % poly.size()];
    const double cross = (b.x() - a.x()) * (y - a.y()) - (x - a.x()) * (b.y() - a.y());
    if (a.y() <= y) {
      if (b.y() > y && cross > 0) ++w;
    } else if (b.y() <= y && cross < 0) {
      --w;
    }
  }
  return w;
}

std::vector<std::uint32_t> all_of_sources(const Selection& s) {
  std::set<std::uint32_t> u;
  for (const auto& src : s.sources) u.insert(src.voxels.begin(), src.voxels.end());
  return {u.begin(), u.end()};
}

void expect_sorted_unique(const std::vector<std::uint32_t>& v) {
  EXPECT_TRUE(std::adjacent_find(v.begin(), v.end(), std::greater_equal<>()) == v.end());
}

}  // namespace

TEST(VoxelIndexTest, RadiusAndKnnMatchBruteForce) {
  const VoxelCloud cloud = random_cloud(5000, 11);
  const VoxelIndex index(cloud);
  CounterRng rng(5);
  std::vector<std::uint32_t> got;
  for (int q = 0; q < 50; ++q) {
    const Eigen::Vector3d p(rng.uniform(-10, 110), rng.uniform(-10, 110), rng.uniform(-10, 110));
    const double r = rng.uniform(0.5, 25.0);
    index.within_radius(p, r, got);
    EXPECT_EQ(got, brute_sphere(cloud, p, r));
    const std::size_t k = 1 + rng.below(200);
    index.nearest(p, k, got);
    ASSERT_EQ(got.size(), k);
    std::sort(got.begin(), got.end());
    EXPECT_EQ(got, brute_knn(cloud, p, k));
  }
  index.nearest({0, 0, 0}, 10000, got);
  EXPECT_EQ(got.size(), cloud.size());  // k > n: all
}

TEST(VoxelIndexTest, Subset) {
  const VoxelCloud cloud = random_cloud(2000, 3);
  std::vector<std::uint32_t> subset;
  for (std::uint32_t i = 0; i < cloud.size(); i += 3) subset.push_back(i);
  const VoxelIndex index(cloud, subset);
  EXPECT_EQ(index.size(), subset.size());
  std::vector<std::uint32_t> got;
  index.within_radius({50, 50, 50}, 20, got);
  std::vector<std::uint32_t> mapped;
  for (auto g : got) mapped.push_back(index.cloud_index(g));
  std::vector<std::uint32_t> expect;
  for (auto i : brute_sphere(cloud, {50, 50, 50}, 20))
    if (i % 3 == 0) expect.push_back(i);
  EXPECT_EQ(mapped, expect);
}

TEST(SelectionTest, SphereMatchesBruteForce) {
  const VoxelCloud cloud = random_cloud(20000, 21);
  const VoxelIndex index(cloud);
  const auto landmarks = random_landmarks(12, 21);
  const ParallelFor pool(2);
  for (double r : {3.0, 9.5, 20.0}) {
    auto sel = select_sphere(index, landmarks, {r, std::nullopt});
    ASSERT_TRUE(sel) << sel.error().message();
    std::set<std::uint32_t> expect;
    ASSERT_EQ(sel->sources.size(), landmarks.size());
    for (std::size_t i = 0; i < landmarks.size(); ++i) {
      const auto b = brute_sphere(cloud, landmarks[i].position_um(), r);
      EXPECT_EQ(sel->sources[i].voxels, b);
      EXPECT_EQ(sel->sources[i].landmark_id, landmarks[i].id);
      expect.insert(b.begin(), b.end());
    }
    EXPECT_EQ(sel->voxels, std::vector<std::uint32_t>(expect.begin(), expect.end()));
    auto par = select_sphere(index, landmarks, {r, std::nullopt}, &pool);
    ASSERT_TRUE(par);
    EXPECT_EQ(*par, *sel);  // threads do not change the result
  }
  EXPECT_FALSE(select_sphere(index, landmarks, {0.0, std::nullopt}));
  EXPECT_FALSE(select_sphere(index, {}, {1.0, std::nullopt}));
}

TEST(SelectionTest, KnnExactlyKPerLandmark) {
  const VoxelCloud cloud = random_cloud(20000, 31);
  const VoxelIndex index(cloud);
  const auto landmarks = random_landmarks(10, 31);
  for (std::size_t k : {1u, 17u, 500u}) {
    auto sel = select_knn(index, landmarks, k);
    ASSERT_TRUE(sel);
    std::set<std::uint32_t> expect;
    for (std::size_t i = 0; i < landmarks.size(); ++i) {
      const auto b = brute_knn(cloud, landmarks[i].position_um(), k);
      EXPECT_EQ(sel->sources[i].voxels.size(), k);
      EXPECT_EQ(sel->sources[i].voxels, b);
      expect.insert(b.begin(), b.end());
    }
    EXPECT_EQ(sel->voxels, std::vector<std::uint32_t>(expect.begin(), expect.end()));
    const auto stats = selection_stats(*sel, cloud);
    ASSERT_EQ(stats.per_source.size(), landmarks.size());
    for (const auto& s : stats.per_source) EXPECT_EQ(s.voxel_count, k);
  }
  auto zero = select_knn(index, landmarks, 0);
  ASSERT_FALSE(zero);
  EXPECT_EQ(zero.error().code, ErrorCode::kInvalidArgument);
}

TEST(SelectionTest, PolygonMatchesBruteForceAlongAnyViewDirection) {
  const VoxelCloud cloud = random_cloud(30000, 41);
  const ParallelFor pool(2);
  CounterRng rng(41, 7);
  for (int trial = 0; trial < 8; ++trial) {
    SCOPED_TRACE(trial);
    Eigen::Vector3d d(rng.normal(), rng.normal(), rng.normal());
    d.normalize();
    const Eigen::Vector3d u = d.unitOrthogonal(), v = d.cross(u);
    // A star-shaped (non-convex) polygon of 7 pins around the centre, on a tilted plane.
    const Eigen::Vector3d centre(50, 50, 50);
    std::vector<Eigen::Vector3d> pins;
    for (int i = 0; i < 7; ++i) {
      const double a = 2 * M_PI * i / 7.0;
      const double rad = (i % 2 ? 15.0 : 35.0);
      pins.push_back(centre + rad * (std::cos(a) * u + std::sin(a) * v) + rng.uniform(-5, 5) * d);
    }
    PolygonOptions o;
    o.view_dir = d * 3.0;  // any length
    if (trial % 2) {
      o.depth_min_um = -10.0;
      o.depth_max_um = 25.0;
    }
    auto sel = select_polygon(cloud, pins, o, trial % 3 ? &pool : nullptr);
    ASSERT_TRUE(sel) << sel.error().message();
    // Brute force: winding number in the (u, v) plane, depth from the pin centroid.
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (const auto& p : pins) c += p;
    c /= static_cast<double>(pins.size());
    std::vector<Eigen::Vector2d> poly;
    for (const auto& p : pins) poly.emplace_back((p - c).dot(u), (p - c).dot(v));
    std::vector<std::uint32_t> expect;
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      const Eigen::Vector3d r = pos(cloud, i) - c;
      const double depth = r.dot(d);
      if (o.depth_min_um && (depth < *o.depth_min_um || depth > *o.depth_max_um)) continue;
      if (winding(poly, r.dot(u), r.dot(v)) != 0) expect.push_back(static_cast<std::uint32_t>(i));
    }
    EXPECT_EQ(sel->voxels, expect);
    EXPECT_GT(expect.size(), 100u);
    ASSERT_EQ(sel->sources.size(), 1u);
    EXPECT_EQ(sel->sources[0].voxels.size(), expect.size());
    // Closing by repeating the first pin changes nothing.
    auto closed = pins;
    closed.push_back(pins.front());
    auto again = select_polygon(cloud, closed, o);
    ASSERT_TRUE(again);
    EXPECT_EQ(again->voxels, sel->voxels);
  }
}

TEST(SelectionTest, PolygonOnASliceSelectsWithinTheSliceThickness) {
  // A 20×20×10 grid at 5 µm; slices are 5 µm apart along z.
  VoxelCloud grid;
  for (int k = 0; k < 10; ++k)
    for (int j = 0; j < 20; ++j)
      for (int i = 0; i < 20; ++i) add_voxel(grid, 5.0 * i, 5.0 * j, 5.0 * k, k);
  // A square from (12, 12) to (52, 52) µm on the slice z = 25 (k = 5), pins picked in order and
  // closed by picking the first again.
  PinSequence seq(1.0);
  for (auto p : {Eigen::Vector3d(12, 12, 25), Eigen::Vector3d(52, 12, 25),
                 Eigen::Vector3d(52, 52, 25), Eigen::Vector3d(12, 52, 25)})
    EXPECT_FALSE(seq.pick(p));
  EXPECT_TRUE(seq.pick({12.4, 12.2, 25}));
  EXPECT_TRUE(seq.closed());
  ASSERT_EQ(seq.pins().size(), 4u);
  PolygonOptions o;
  o.slice_thickness_um = 5.0;  // no view direction: the slice normal
  auto sel = select_polygon(grid, seq.pins(), o);
  ASSERT_TRUE(sel) << sel.error().message();
  // i, j in 3..10 (15..50 µm): 8 × 8 voxels, all on slice k = 5.
  EXPECT_EQ(sel->size(), 64u);
  for (auto v : sel->voxels) EXPECT_FLOAT_EQ(grid.z_um[v], 25.0f);
  EXPECT_DOUBLE_EQ(selection_stats(*sel, grid).mean_grey, 5.0);
  // Without a depth range the same polygon selects the whole column.
  PolygonOptions column;
  column.view_dir = Eigen::Vector3d(0, 0, 1);
  auto all = select_polygon(grid, seq.pins(), column);
  ASSERT_TRUE(all);
  EXPECT_EQ(all->size(), 640u);
  // Bad polygons are clear errors.
  const std::vector<Eigen::Vector3d> line = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  EXPECT_FALSE(select_polygon(grid, line, o));
  EXPECT_FALSE(select_polygon(grid, std::vector<Eigen::Vector3d>{{0, 0, 0}, {1, 0, 0}}, o));
  PolygonOptions both = o;
  both.depth_min_um = 0;
  EXPECT_FALSE(select_polygon(grid, seq.pins(), both));
  PolygonOptions edge_on;
  edge_on.view_dir = Eigen::Vector3d(1, 0, 0);  // the square seen edge-on has no area
  EXPECT_FALSE(select_polygon(grid, seq.pins(), edge_on));
}

TEST(SelectionTest, CurvesLiftToAUnionOfSpheres) {
  const VoxelCloud cloud = random_cloud(30000, 51);
  const VoxelIndex index(cloud);
  Landmark curve;
  curve.id = 9;
  curve.label = "ridge";
  curve.kind = LandmarkKind::kCurve;
  curve.points_um = {{10, 10, 10}, {90, 20, 30}, {60, 80, 70}};
  const double r = 6.0;
  auto sel = select_sphere(index, std::vector<Landmark>{curve}, {r, std::nullopt});
  ASSERT_TRUE(sel);
  // Brute force over the same samples.
  const auto samples = sample_curve(curve, r / 2);
  std::set<std::uint32_t> expect;
  for (const auto& s : samples)
    for (auto i : brute_sphere(cloud, s, r)) expect.insert(i);
  EXPECT_EQ(sel->voxels, std::vector<std::uint32_t>(expect.begin(), expect.end()));
  // Geometry: all voxels within 0.968 r of the polyline are in, none beyond r.
  auto dist_to_curve = [&](const Eigen::Vector3d& p) {
    double best = 1e300;
    for (std::size_t s = 0; s + 1 < curve.points_um.size(); ++s) {
      const Eigen::Vector3d a = curve.points_um[s], b = curve.points_um[s + 1];
      const double t = std::clamp((p - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
      best = std::min(best, (a + t * (b - a) - p).norm());
    }
    return best;
  };
  const std::set<std::uint32_t> in(sel->voxels.begin(), sel->voxels.end());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const double dist = dist_to_curve(pos(cloud, i));
    if (dist <= 0.968 * r) {
      EXPECT_TRUE(in.count(static_cast<std::uint32_t>(i)));
    }
    if (dist > r + 1e-9) {
      EXPECT_FALSE(in.count(static_cast<std::uint32_t>(i)));
    }
  }
  // Closed curves include the closing segment.
  Landmark loop = curve;
  loop.kind = LandmarkKind::kClosedCurve;
  const auto loop_samples = sample_curve(loop, 1.0);
  EXPECT_GT(loop_samples.size(), samples.size());
  EXPECT_NEAR((loop_samples.back() - loop.points_um.front()).norm(), 1.0, 0.05);
}

TEST(SelectionTest, SetOperationsMatchStdSet) {
  const VoxelCloud cloud = random_cloud(10000, 61);
  const VoxelIndex index(cloud);
  const auto lm = random_landmarks(6, 61);
  auto a = select_sphere(index, std::span(lm).subspan(0, 4), {15.0, std::nullopt});
  auto b = select_knn(index, std::span(lm).subspan(2, 4), 300);
  ASSERT_TRUE(a && b);
  const std::set<std::uint32_t> sa(a->voxels.begin(), a->voxels.end());
  const std::set<std::uint32_t> sb(b->voxels.begin(), b->voxels.end());
  std::vector<std::uint32_t> u, x, d;
  std::set_union(sa.begin(), sa.end(), sb.begin(), sb.end(), std::back_inserter(u));
  std::set_intersection(sa.begin(), sa.end(), sb.begin(), sb.end(), std::back_inserter(x));
  std::set_difference(sa.begin(), sa.end(), sb.begin(), sb.end(), std::back_inserter(d));
  const Selection su = selection_union(*a, *b);
  const Selection sx = selection_intersection(*a, *b);
  const Selection sd = selection_difference(*a, *b);
  EXPECT_EQ(su.voxels, u);
  EXPECT_EQ(sx.voxels, x);
  EXPECT_EQ(sd.voxels, d);
  EXPECT_GT(x.size(), 0u);
  for (const Selection* s : {&su, &sx, &sd}) {
    expect_sorted_unique(s->voxels);
    // Every source voxel is in the selection, and the sources cover it.
    EXPECT_EQ(all_of_sources(*s), s->voxels);
  }
  // Landmarks 3 and 4 are sources of both operands; they merge into one source each.
  EXPECT_EQ(su.sources.size(), 6u);
  EXPECT_EQ(sd.sources.size(), 4u);
}

TEST(SelectionTest, StatsReportCountMeanAndPerSource) {
  VoxelCloud c;
  add_voxel(c, 0, 0, 0, 10);
  add_voxel(c, 1, 0, 0, 20);
  add_voxel(c, 10, 0, 0, 30);
  add_voxel(c, 11, 0, 0, 40);
  const VoxelIndex index(c);
  const std::vector<Landmark> lm = {make_point("left", {0.5, 0, 0}, 1),
                                    make_point("right", {10.5, 0, 0}, 2),
                                    make_point("nowhere", {100, 0, 0}, 3)};
  auto sel = select_sphere(index, lm, {1.0, std::nullopt});
  ASSERT_TRUE(sel);
  const auto stats = selection_stats(*sel, c);
  EXPECT_EQ(stats.voxel_count, 4u);
  EXPECT_DOUBLE_EQ(stats.mean_grey, 25.0);
  ASSERT_EQ(stats.per_source.size(), 3u);
  EXPECT_EQ(stats.per_source[0].label, "left");
  EXPECT_EQ(stats.per_source[0].voxel_count, 2u);
  EXPECT_EQ(stats.per_source[2].voxel_count, 0u);
  const auto empty = selection_stats(Selection{}, c);
  EXPECT_EQ(empty.voxel_count, 0u);
  EXPECT_EQ(empty.mean_grey, 0.0);
}

TEST(SelectionSpecTest, JsonRoundTripAndEvaluate) {
  const VoxelCloud cloud = random_cloud(8000, 71);
  const VoxelIndex index(cloud);
  LandmarkSet set;
  for (const auto& l : random_landmarks(5, 71)) set.append(l);
  Landmark outline;
  outline.kind = LandmarkKind::kClosedCurve;
  outline.label = "outline";
  outline.points_um = {{20, 20, 50}, {80, 20, 50}, {80, 80, 50}, {20, 80, 50}};
  const auto outline_id = set.append(outline);
  const auto spec_json = nlohmann::json::parse(R"({
    "mode": "difference",
    "of": [
      {"mode": "union", "of": [{"mode": "sphere", "radius_um": 12, "landmarks": [1, 2]},
                               {"mode": "knn", "k": 50}]},
      {"mode": "polygon", "landmark": 6, "slice_thickness_um": 40}
    ]})");
  auto spec = selection_spec_from_json(spec_json, "spec");
  ASSERT_TRUE(spec) << spec.error().message();
  EXPECT_EQ(to_json(*spec), spec_json);
  auto sel = evaluate(*spec, index, set);
  ASSERT_TRUE(sel) << sel.error().message();
  // The same, by hand.
  const std::vector<Landmark> two = {set.landmarks[0], set.landmarks[1]};
  auto s = select_sphere(index, two, {12, std::nullopt});
  std::vector<Landmark> all = set.landmarks;
  auto k = select_knn(index, all, 50);
  PolygonOptions po;
  po.slice_thickness_um = 40;
  po.source_id = outline_id;
  auto p = select_polygon(cloud, outline.points_um, po);
  ASSERT_TRUE(s && k && p);
  EXPECT_EQ(sel->voxels, selection_difference(selection_union(*s, *k), *p).voxels);
  // Result JSON round trip, checked against the cloud size.
  auto back = selection_from_json(to_json(*sel), "result", cloud.size());
  ASSERT_TRUE(back) << back.error().message();
  EXPECT_EQ(*back, *sel);
  EXPECT_FALSE(selection_from_json(to_json(*sel), "result", 10));
  // Errors.
  auto unknown = selection_spec_from_json(nlohmann::json{{"mode", "lasso"}}, "spec");
  ASSERT_FALSE(unknown);
  EXPECT_EQ(unknown.error().where, "spec#/mode");
  auto extra = selection_spec_from_json(
      nlohmann::json{{"mode", "sphere"}, {"radius_um", 3}, {"colour", 1}}, "spec");
  ASSERT_FALSE(extra);
  EXPECT_EQ(extra.error().where, "spec#/colour");
  SelectionSpec missing;
  missing.mode = SelectionSpec::Mode::kSphere;
  missing.radius_um = 5;
  missing.landmark_ids = {42};
  auto nf = evaluate(missing, index, set);
  ASSERT_FALSE(nf);
  EXPECT_EQ(nf.error().code, ErrorCode::kNotFound);
}
