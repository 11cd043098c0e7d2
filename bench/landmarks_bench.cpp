// Selections and population on a 1 M-voxel cloud (a 100³ grid at 10 µm with noisy grey values).
//   cmake -S . -B build/h-lm-rel -G Ninja -DCMAKE_BUILD_TYPE=Release
//   ninja -C build/h-lm-rel bench_landmarks && build/h-lm-rel/bench/bench_landmarks
// Selections run on a ParallelFor of 2 threads (per landmark); population is sequential by
// nature (each draw depends on the previous assignments).

#include <benchmark/benchmark.h>
#include <fmt/format.h>

#include <Eigen/Dense>  // volume.hpp (via processed_scan.hpp) uses inverse()

#include "boodle/core/parallel.hpp"
#include "boodle/core/rng.hpp"
#include "boodle/landmarks/selection.hpp"
#include "boodle/population/populate.hpp"
#include "boodle/preprocess/processed_scan.hpp"

using namespace boodle;

namespace {

constexpr int kSide = 100;  // 100³ = 1 000 000 voxels
constexpr double kSpacing = 10.0;

const preprocess::VoxelCloud& cloud() {
  static const preprocess::VoxelCloud c = [] {
    preprocess::VoxelCloud v;
    CounterRng rng(1);
    for (int k = 0; k < kSide; ++k)
      for (int j = 0; j < kSide; ++j)
        for (int i = 0; i < kSide; ++i) {
          v.x_um.push_back(static_cast<float>(kSpacing * i));
          v.y_um.push_back(static_cast<float>(kSpacing * j));
          v.z_um.push_back(static_cast<float>(kSpacing * k));
          v.grey.push_back(
              static_cast<float>((i < kSide / 2 ? 80.0 : 180.0) + rng.uniform(-40, 40)));
          v.label.push_back(1);
        }
    return v;
  }();
  return c;
}

const landmarks::VoxelIndex& index() {
  static const landmarks::VoxelIndex i(cloud());
  return i;
}

/// 41 landmarks (as many as the Gorilla template) spread through the volume.
std::vector<landmarks::Landmark> landmarks41() {
  std::vector<landmarks::Landmark> out;
  CounterRng rng(2);
  const double extent = kSpacing * (kSide - 1);
  for (std::uint64_t i = 0; i < 41; ++i)
    out.push_back(landmarks::make_point(
        fmt::format("L{}", i),
        {rng.uniform(0, extent), rng.uniform(0, extent), rng.uniform(0, extent)}, i + 1));
  return out;
}

void BM_BuildIndex1M(benchmark::State& state) {
  for (auto _ : state) {
    landmarks::VoxelIndex i(cloud());
    benchmark::DoNotOptimize(i.size());
  }
}
BENCHMARK(BM_BuildIndex1M)->Unit(benchmark::kMillisecond);

/// k nearest voxels to each of 41 landmarks; arg = k.
void BM_KnnSelection1M(benchmark::State& state) {
  const auto lm = landmarks41();
  const ParallelFor pool(2);
  (void)index();
  std::size_t selected = 0;
  for (auto _ : state) {
    auto sel = landmarks::select_knn(index(), lm, static_cast<std::size_t>(state.range(0)), &pool);
    selected = sel->size();
    benchmark::DoNotOptimize(sel->voxels.data());
  }
  state.counters["selected"] = static_cast<double>(selected);
}
BENCHMARK(BM_KnnSelection1M)->Arg(1000)->Arg(25000)->Unit(benchmark::kMillisecond);

/// All voxels within r of each of 41 landmarks; arg = r in µm.
void BM_SphereSelection1M(benchmark::State& state) {
  const auto lm = landmarks41();
  const ParallelFor pool(2);
  (void)index();
  std::size_t selected = 0;
  for (auto _ : state) {
    auto sel = landmarks::select_sphere(index(), lm,
                                        {static_cast<double>(state.range(0)), std::nullopt}, &pool);
    selected = sel->size();
    benchmark::DoNotOptimize(sel->voxels.data());
  }
  state.counters["selected"] = static_cast<double>(selected);
}
BENCHMARK(BM_SphereSelection1M)->Arg(100)->Arg(250)->Unit(benchmark::kMillisecond);

/// A 12-pin polygon seen along an oblique direction, through the whole cloud.
void BM_PolygonSelection1M(benchmark::State& state) {
  const ParallelFor pool(2);
  std::vector<Eigen::Vector3d> pins;
  const Eigen::Vector3d d = Eigen::Vector3d(1, 2, 3).normalized();
  const Eigen::Vector3d u = d.unitOrthogonal(), v = d.cross(u), c(495, 495, 495);
  for (int i = 0; i < 12; ++i) {
    const double a = 2 * M_PI * i / 12.0;
    pins.push_back(c + (i % 2 ? 200.0 : 400.0) * (std::cos(a) * u + std::sin(a) * v));
  }
  landmarks::PolygonOptions o;
  o.view_dir = d;
  std::size_t selected = 0;
  for (auto _ : state) {
    auto sel = landmarks::select_polygon(cloud(), pins, o, &pool);
    selected = sel->size();
    benchmark::DoNotOptimize(sel->voxels.data());
  }
  state.counters["selected"] = static_cast<double>(selected);
}
BENCHMARK(BM_PolygonSelection1M)->Unit(benchmark::kMillisecond);

/// The paper's population of the whole 1 M-voxel region with two cell types; arg = radius µm.
/// Includes building the k-d tree over the selection.
void BM_Populate1M(benchmark::State& state) {
  landmarks::Selection all;
  all.voxels.resize(cloud().size());
  for (std::uint32_t i = 0; i < all.voxels.size(); ++i) all.voxels[i] = i;
  const double r = static_cast<double>(state.range(0));
  population::PopulationRules rules;
  rules.cell_types = {{"A", r, 64, nlohmann::json::object()},
                      {"B", r, 64, nlohmann::json::object()}};
  rules.ranges = {{-1e9, 130, "A"}, {130, 1e9, "B"}};
  std::size_t cells = 0;
  for (auto _ : state) {
    auto res = population::populate(cloud(), all, rules, {.seed = 1});
    cells = res->population.cells.size();
    benchmark::DoNotOptimize(res->owner.data());
  }
  state.counters["cells"] = static_cast<double>(cells);
}
BENCHMARK(BM_Populate1M)->Arg(30)->Arg(50)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
