// Convex-hull fitness costs (docs/optimise.md, "Fitness"): the hull of all cell particles of a
// genome's phenotype, and the sample-and-compare step, once per target.
//   cmake --build build/release --target bench_optimize && build/release/bench/bench_optimize
// BM_ConvexHull/8000/1: 8 000 cells at N = 1 (about the paper's 8 392-cell phenotype);
// BM_ConvexHull/1296/64: the last target's 1 296 cells x 64 particles = 82 944 points. The blob is
// cells (small jittered spheres of particles) packed at random in a ball, so most particles are
// interior, as in a real embryo.

#include <benchmark/benchmark.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "boodle/core/rng.hpp"
#include "boodle/optimize/fitness.hpp"

using namespace boodle;
using optimize::Point3;

namespace {

constexpr double kCellRadiusUm = 5.0;

/// `cells` cells of `per_cell` particles in a ball sized for them to pack (~0.64 fill).
std::vector<Point3> cell_blob(std::size_t cells, std::size_t per_cell) {
  CounterRng rng(2026);
  const double ball_um = kCellRadiusUm * std::cbrt(static_cast<double>(cells) / 0.64);
  std::vector<Point3> points;
  points.reserve(cells * per_cell);
  for (std::size_t c = 0; c < cells; ++c) {
    Point3 centre{};
    do {
      for (auto& x : centre) x = rng.uniform(-ball_um, ball_um);
    } while (centre[0] * centre[0] + centre[1] * centre[1] + centre[2] * centre[2] >
             ball_um * ball_um);
    for (std::size_t p = 0; p < per_cell; ++p) {
      const double z = rng.uniform(-1, 1);
      const double phi = rng.uniform(0, 2 * std::numbers::pi);
      const double r = kCellRadiusUm * (1 + 0.05 * rng.normal());
      const double rho = std::sqrt(1 - z * z);
      points.push_back({centre[0] + r * rho * std::cos(phi), centre[1] + r * rho * std::sin(phi),
                        centre[2] + r * z});
    }
  }
  return points;
}

void BM_ConvexHull(benchmark::State& state) {
  const auto cells = static_cast<std::size_t>(state.range(0));
  const auto per_cell = static_cast<std::size_t>(state.range(1));
  const auto points = cell_blob(cells, per_cell);
  std::size_t vertices = 0;
  for (auto _ : state) {
    auto hull = optimize::convex_hull(points, "bench");
    if (!hull) state.SkipWithError(hull.error().message().c_str());
    vertices = hull ? hull->vertices.size() : 0;
    benchmark::DoNotOptimize(hull);
  }
  state.counters["hull_vertices"] = static_cast<double>(vertices);
  state.counters["points"] = static_cast<double>(points.size());
}
BENCHMARK(BM_ConvexHull)->Args({8000, 1})->Args({1296, 64})->Unit(benchmark::kMillisecond);

/// One target's fitness from two hulls: M points on each, then d (two KD-trees, 2 M queries).
void BM_SampleCompare(benchmark::State& state) {
  const auto m = static_cast<std::size_t>(state.range(0));
  const auto sim = optimize::convex_hull(cell_blob(1296, 64), "sim");
  const auto target = optimize::convex_hull(cell_blob(1200, 1), "target");
  if (!sim || !target) {
    state.SkipWithError("hull failed");
    return;
  }
  const auto target_sample = optimize::sample_surface(*target, m, 1);
  const double size = optimize::hull_size_um(*target);
  std::uint64_t seed = 0;
  for (auto _ : state) {
    const auto sim_sample = optimize::sample_surface(*sim, m, ++seed);
    auto d = optimize::compare_samples(sim_sample, target_sample, size);
    benchmark::DoNotOptimize(d);
  }
}
BENCHMARK(BM_SampleCompare)->Arg(2000)->Unit(benchmark::kMillisecond);

/// compare_samples alone (both KD-tree builds and 2 M nearest-neighbour queries).
void BM_Compare(benchmark::State& state) {
  const auto m = static_cast<std::size_t>(state.range(0));
  const auto hull = optimize::convex_hull(cell_blob(1296, 1), "hull");
  if (!hull) {
    state.SkipWithError("hull failed");
    return;
  }
  const auto a = optimize::sample_surface(*hull, m, 1);
  const auto b = optimize::sample_surface(*hull, m, 2);
  for (auto _ : state) {
    auto d = optimize::compare_samples(a, b, 1.0);
    benchmark::DoNotOptimize(d);
  }
}
BENCHMARK(BM_Compare)->Arg(2000)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
