#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <thread>
#include <utility>

#include "boodle/core/rng.hpp"
#include "boodle/optimize/fitness.hpp"

namespace boodle::optimize {
namespace {

Point3 sub(const Point3& a, const Point3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
Point3 cross(const Point3& a, const Point3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double dot(const Point3& a, const Point3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
double dist(const Point3& a, const Point3& b) { return std::sqrt(dot(sub(a, b), sub(a, b))); }

std::vector<Point3> box_corners(double sx, double sy, double sz) {
  std::vector<Point3> p;
  for (int i = 0; i < 8; ++i) p.push_back({(i & 1) * sx, ((i >> 1) & 1) * sy, ((i >> 2) & 1) * sz});
  return p;
}

/// Points on a sphere of radius r (a Fibonacci lattice: even, deterministic).
std::vector<Point3> sphere_points(std::size_t n, double r, const Point3& centre = {0, 0, 0}) {
  std::vector<Point3> p;
  const double golden = std::numbers::pi * (3.0 - std::sqrt(5.0));
  for (std::size_t i = 0; i < n; ++i) {
    const double z = 1.0 - 2.0 * (static_cast<double>(i) + 0.5) / static_cast<double>(n);
    const double rho = std::sqrt(1.0 - z * z);
    const double phi = golden * static_cast<double>(i);
    p.push_back({centre[0] + r * rho * std::cos(phi), centre[1] + r * rho * std::sin(phi),
                 centre[2] + r * z});
  }
  return p;
}

Hull hull_of(const std::vector<Point3>& points) {
  auto hull = convex_hull(points, "test");
  EXPECT_TRUE(hull.has_value()) << (hull ? "" : hull.error().message());
  return hull ? *hull : Hull{};
}

Point3 centre_of(const Hull& hull) {
  Point3 c{0, 0, 0};
  for (const auto& v : hull.vertices) {
    for (int k = 0; k < 3; ++k) c[k] += v[k] / static_cast<double>(hull.vertices.size());
  }
  return c;
}

Point3 triangle_normal(const Hull& hull, const std::array<std::uint32_t, 3>& t) {
  const auto& a = hull.vertices[t[0]];
  return cross(sub(hull.vertices[t[1]], a), sub(hull.vertices[t[2]], a));
}

/// Every triangle faces away from the hull's centre (counter-clockwise seen from outside).
void expect_outward(const Hull& hull) {
  const Point3 c = centre_of(hull);
  for (const auto& t : hull.triangles) {
    const Point3 mid = {
        (hull.vertices[t[0]][0] + hull.vertices[t[1]][0] + hull.vertices[t[2]][0]) / 3,
        (hull.vertices[t[0]][1] + hull.vertices[t[1]][1] + hull.vertices[t[2]][1]) / 3,
        (hull.vertices[t[0]][2] + hull.vertices[t[1]][2] + hull.vertices[t[2]][2]) / 3};
    EXPECT_GT(dot(triangle_normal(hull, t), sub(mid, c)), 0);
  }
}

double brute_nearest(const Point3& p, const std::vector<Point3>& to) {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& q : to) best = std::min(best, dist(p, q));
  return best;
}

TEST(FitnessHull, UnitCubeHasEightVerticesTwelveOutwardTrianglesAreaSixVolumeOne) {
  const Hull hull = hull_of(box_corners(1, 1, 1));
  EXPECT_EQ(hull.vertices.size(), 8U);
  EXPECT_EQ(hull.triangles.size(), 12U);
  EXPECT_NEAR(hull.area_um2, 6.0, 1e-12);
  EXPECT_NEAR(hull.volume_um3, 1.0, 1e-12);
  expect_outward(hull);
  EXPECT_NEAR(hull_size_um(hull), std::cbrt(3.0 / (4.0 * std::numbers::pi)), 1e-12);
}

TEST(FitnessHull, InteriorPointsAreIgnoredAndVerticesKeepInputOrder) {
  CounterRng rng(7);
  std::vector<Point3> points;
  for (int i = 0; i < 200; ++i) {
    points.push_back({rng.uniform(0.05, 0.95), rng.uniform(0.05, 0.95), rng.uniform(0.05, 0.95)});
  }
  const auto corners = box_corners(1, 1, 1);
  points.insert(points.begin() + 100, corners.begin(), corners.end());
  const Hull hull = hull_of(points);
  ASSERT_EQ(hull.vertices.size(), 8U);
  EXPECT_EQ(hull.vertices, corners);  // densely renumbered, in input order
  EXPECT_EQ(hull.triangles.size(), 12U);
  EXPECT_NEAR(hull.volume_um3, 1.0, 1e-12);
}

TEST(FitnessHull, SphereAreaAndVolumeApproachTheSphere) {
  const double r = 3.0;
  const Hull hull = hull_of(sphere_points(4000, r, {10, -5, 2}));
  EXPECT_EQ(hull.vertices.size(), 4000U);
  EXPECT_NEAR(hull.area_um2, 4 * std::numbers::pi * r * r, 0.005 * 4 * std::numbers::pi * r * r);
  const double v = 4.0 / 3.0 * std::numbers::pi * r * r * r;
  EXPECT_LT(hull.volume_um3, v);  // an inscribed polytope
  EXPECT_NEAR(hull.volume_um3, v, 0.005 * v);
  EXPECT_NEAR(hull_size_um(hull), r, 0.005 * r);
  expect_outward(hull);
  // A closed, consistently wound surface: each directed edge once, and its reverse once.
  std::map<std::pair<std::uint32_t, std::uint32_t>, int> edges;
  for (const auto& t : hull.triangles) {
    for (int k = 0; k < 3; ++k) ++edges[{t[k], t[(k + 1) % 3]}];
  }
  for (const auto& [edge, count] : edges) {
    EXPECT_EQ(count, 1);
    EXPECT_EQ(edges.count({edge.second, edge.first}), 1U);
  }
  EXPECT_EQ(hull.triangles.size(), 2 * hull.vertices.size() - 4);  // Euler, all triangles
}

TEST(FitnessHull, DegenerateInputsAreRefusedQuietlyNamingWhere) {
  std::vector<Point3> coplanar;
  std::vector<Point3> collinear;
  std::vector<Point3> axis_plane;
  for (int i = 0; i < 20; ++i) {
    const double x = i % 5;
    const double y = i / 5;
    coplanar.push_back({x, y, 0.5 * x - 2.0 * y + 1.0});  // slanted: qhull finds it flat
    axis_plane.push_back({x, y, 2.0});
    collinear.push_back({1.0 * i, 2.0 * i, -1.0 * i});
  }
  auto with_nan = box_corners(1, 1, 1);
  with_nan[3][1] = std::numeric_limits<double>::quiet_NaN();
  auto with_inf = box_corners(1, 1, 1);
  with_inf[5][2] = std::numeric_limits<double>::infinity();
  const std::vector<Point3> three = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  const std::vector<Point3> one_point(10, Point3{1, 2, 3});
  testing::internal::CaptureStdout();
  testing::internal::CaptureStderr();
  const std::vector<const std::vector<Point3>*> bad = {
      &three, &coplanar, &axis_plane, &collinear, &with_nan, &with_inf, &one_point};
  for (const auto* points : bad) {
    const auto hull = convex_hull(*points, "targets/1");
    ASSERT_FALSE(hull.has_value());
    EXPECT_EQ(hull.error().code, ErrorCode::kInvalidArgument);
    EXPECT_EQ(hull.error().where, "targets/1");
  }
  EXPECT_TRUE(convex_hull(sphere_points(100, 1.0), "fine").has_value());  // quiet when it works too
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
  EXPECT_EQ(testing::internal::GetCapturedStdout(), "");
  const auto flat = convex_hull(coplanar, "w");
  EXPECT_NE(flat.error().message().find("qhull exit code"), std::string::npos)
      << flat.error().message();
}

TEST(FitnessHull, ThreadsEachWithTheirOwnQhullAgreeWithOneThread) {
  const auto points = sphere_points(3000, 4.0);
  const Hull alone = hull_of(points);
  std::vector<Hull> hulls(4);
  std::vector<std::thread> threads;
  for (auto& h : hulls) {
    threads.emplace_back([&points, &h] { h = *convex_hull(points, "thread"); });
  }
  for (auto& t : threads) t.join();
  for (const auto& h : hulls) {
    EXPECT_EQ(h.vertices, alone.vertices);
    EXPECT_EQ(h.triangles, alone.triangles);
    EXPECT_EQ(h.volume_um3, alone.volume_um3);
  }
}

TEST(FitnessSample, PointsLieOnTheHull) {
  const Hull hull = hull_of(sphere_points(500, 2.0));
  const auto samples = sample_surface(hull, 3000, 11);
  ASSERT_EQ(samples.size(), 3000U);
  const double size = hull_size_um(hull);
  for (const auto& p : samples) {
    double closest_plane = std::numeric_limits<double>::infinity();
    double outside = -std::numeric_limits<double>::infinity();
    for (const auto& t : hull.triangles) {
      Point3 n = triangle_normal(hull, t);
      const double len = std::sqrt(dot(n, n));
      const double signed_distance = dot(sub(p, hull.vertices[t[0]]), n) / len;
      closest_plane = std::min(closest_plane, std::abs(signed_distance));
      outside = std::max(outside, signed_distance);
    }
    EXPECT_LT(closest_plane, 1e-9 * size);
    EXPECT_LT(outside, 1e-9 * size);  // on the surface, not outside any face
  }
}

TEST(FitnessSample, AreaUniformAcrossFacesOfALongBox) {
  const Hull hull = hull_of(box_corners(1, 1, 10));
  const auto samples = sample_surface(hull, 40000, 3);
  std::size_t on_ends = 0;
  for (const auto& p : samples) {
    if (p[2] < 1e-12 || p[2] > 10 - 1e-12) ++on_ends;
  }
  const double long_share =
      1.0 - static_cast<double>(on_ends) / static_cast<double>(samples.size());
  EXPECT_NEAR(long_share, 40.0 / 42.0, 0.01);
}

TEST(FitnessSample, UniformWithinATriangle) {
  // The face z = 0 of this tetrahedron is one triangle; each of its corner quarter-triangles
  // (barycentric weight of that corner > 1/2) holds a quarter of its area, so of its points.
  const Hull hull = hull_of({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}});
  const auto samples = sample_surface(hull, 60000, 5);
  std::array<std::size_t, 3> corner{};
  std::size_t on_face = 0;
  for (const auto& p : samples) {
    if (std::abs(p[2]) > 1e-12) continue;
    ++on_face;
    corner[0] += (1 - p[0] - p[1]) > 0.5;
    corner[1] += p[0] > 0.5;
    corner[2] += p[1] > 0.5;
  }
  EXPECT_NEAR(static_cast<double>(on_face) / samples.size(), 0.5 / (1.5 + std::sqrt(3.0) / 2),
              0.01);
  for (std::size_t c : corner) EXPECT_NEAR(static_cast<double>(c) / on_face, 0.25, 0.015);
}

TEST(FitnessSample, DeterministicInSeed) {
  const Hull hull = hull_of(sphere_points(300, 1.0));
  const auto a = sample_surface(hull, 500, 42);
  EXPECT_EQ(a, sample_surface(hull, 500, 42));
  EXPECT_NE(a, sample_surface(hull, 500, 43));
  // The first points do not depend on how many are drawn.
  const auto fewer = sample_surface(hull, 100, 42);
  EXPECT_TRUE(std::equal(fewer.begin(), fewer.end(), a.begin()));
  EXPECT_TRUE(sample_surface(hull, 0, 42).empty());
}

TEST(FitnessCompare, ASampleAgainstItselfIsAPerfectMatch) {
  const Hull hull = hull_of(sphere_points(400, 5.0));
  const auto s = sample_surface(hull, 2000, 1);
  const auto d = compare_samples(s, s, hull_size_um(hull));
  EXPECT_EQ(d.d_um, 0.0);
  EXPECT_EQ(d.f, 1.0);
  EXPECT_EQ(d.size_um, hull_size_um(hull));
  ASSERT_EQ(d.segments.size(), 64U);
  for (const auto& seg : d.segments) EXPECT_EQ(seg.length_um, 0.0);
}

TEST(FitnessCompare, TwoSamplesOfOneHullAreClose) {
  const Hull hull = hull_of(sphere_points(400, 5.0));
  const double size = hull_size_um(hull);
  const auto d =
      compare_samples(sample_surface(hull, 2000, 1), sample_surface(hull, 2000, 2), size);
  EXPECT_GT(d.d_um, 0.0);
  EXPECT_LT(d.d_um, 0.05 * size);  // about half the sample spacing, sqrt(area / M) / 2
  EXPECT_GT(d.f, 0.95);
}

TEST(FitnessCompare, AShiftedCubeDriftsAway) {
  const Hull target = hull_of(box_corners(1, 1, 1));
  const double size = hull_size_um(target);
  const auto target_sample = sample_surface(target, 2000, 9);
  double last_d = -1;
  double last_f = 2;
  for (double t : {0.0, 0.1, 0.3, 0.6, 1.2}) {
    auto shifted_corners = box_corners(1, 1, 1);
    for (auto& p : shifted_corners) p[0] += t;
    const auto sim = sample_surface(hull_of(shifted_corners), 2000, 9);
    const auto d = compare_samples(sim, target_sample, size);
    EXPECT_GT(d.d_um, last_d) << "t = " << t;
    EXPECT_LT(d.f, last_f) << "t = " << t;
    EXPECT_NEAR(d.f, 1.0 / (1.0 + d.d_um / size), 1e-15);
    if (t == 0.0) {
      EXPECT_EQ(d.d_um, 0.0);
    }
    last_d = d.d_um;
    last_f = d.f;
  }
}

TEST(FitnessCompare, MeansMatchBruteForceAndSwapWithTheArguments) {
  const auto a = sample_surface(hull_of(sphere_points(200, 2.0)), 300, 4);
  const auto b = sample_surface(hull_of(box_corners(3, 2, 1)), 200, 5);
  const auto ab = compare_samples(a, b, 2.0);
  const auto ba = compare_samples(b, a, 2.0);
  double sum_ab = 0;
  for (const auto& p : a) sum_ab += brute_nearest(p, b);
  double sum_ba = 0;
  for (const auto& p : b) sum_ba += brute_nearest(p, a);
  EXPECT_NEAR(ab.d_sim_to_target_um, sum_ab / a.size(), 1e-12);
  EXPECT_NEAR(ab.d_target_to_sim_um, sum_ba / b.size(), 1e-12);
  EXPECT_NE(ab.d_sim_to_target_um, ab.d_target_to_sim_um);
  EXPECT_EQ(ab.d_sim_to_target_um, ba.d_target_to_sim_um);
  EXPECT_EQ(ab.d_target_to_sim_um, ba.d_sim_to_target_um);
  EXPECT_DOUBLE_EQ(ab.d_um, ba.d_um);
  EXPECT_DOUBLE_EQ(ab.d_um, 0.5 * (ab.d_sim_to_target_um + ab.d_target_to_sim_um));
}

TEST(FitnessCompare, SegmentsRunFromEvenlyChosenSimulatedPointsToTheirNearestTarget) {
  const auto sim = sample_surface(hull_of(sphere_points(200, 2.0)), 2000, 4);
  const auto target = sample_surface(hull_of(box_corners(3, 2, 1)), 500, 5);
  const auto d = compare_samples(sim, target, 1.0, 64);
  ASSERT_EQ(d.segments.size(), 64U);
  const std::size_t stride = sim.size() / 64;
  for (std::size_t k = 0; k < d.segments.size(); ++k) {
    const auto& seg = d.segments[k];
    EXPECT_EQ(seg.from, sim[k * stride]);
    EXPECT_NE(std::find(target.begin(), target.end(), seg.to), target.end());
    EXPECT_DOUBLE_EQ(seg.length_um, dist(seg.from, seg.to));
    EXPECT_DOUBLE_EQ(seg.length_um, brute_nearest(seg.from, target));
  }
  EXPECT_TRUE(compare_samples(sim, target, 1.0, 0).segments.empty());
  EXPECT_EQ(compare_samples(target, sim, 1.0, 10000).segments.size(), target.size());
}

}  // namespace
}  // namespace boodle::optimize
