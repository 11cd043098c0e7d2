// Convex-hull fitness costs (docs/optimise.md, "Fitness"): the hull of all cell particles of a
// genome's phenotype, and the sample-and-compare step, once per target.
//   cmake --build build/release --target bench_optimize && build/release/bench/bench_optimize
// BM_ConvexHull/8000/1: 8 000 cells at N = 1 (about the paper's 8 392-cell phenotype);
// BM_ConvexHull/1296/64: the last target's 1 296 cells x 64 particles = 82 944 points. The blob is
// cells (small jittered spheres of particles) packed at random in a ball, so most particles are
// interior, as in a real embryo.
// BM_MasterGeneration/P: what the GA master does per generation of P genomes besides waiting for
// evaluations (breed, history JSON, the store's append with its fsync); BM_MasterDecode/P: what
// the MPI master adds, decoding P results (evaluation_codec.hpp). Both model the efficiency of
// mpirun -np N: docs/optimise.md, "Scale-out (threads and MPI)".

#include <benchmark/benchmark.h>

#include <cmath>
#include <numbers>
#include <vector>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <unistd.h>

#include "boodle/core/rng.hpp"
#include "boodle/optimize/evaluation_codec.hpp"
#include "boodle/optimize/fitness.hpp"
#include "boodle/optimize/run.hpp"
#include "boodle/store/project.hpp"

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

/// A zero-cost stand-in for a genome's evaluation with the mock experiment's shape: 3 targets,
/// each with 64 segments and a hull of 300 vertices and 596 triangles, 61 cell counts.
optimize::Evaluation fake_evaluation(CounterRng& rng) {
  optimize::Evaluation e;
  for (int k = 0; k < 3; ++k) {
    optimize::TargetScore t;
    t.time_s = 20.0 * (k + 1), t.reached = true, t.cells = 554 + 300 * k;
    t.d_um = rng.uniform(1, 50), t.size_um = 80, t.f = 1 / (1 + t.d_um / t.size_um);
    for (int i = 0; i < 64; ++i)
      t.segments.push_back({{rng.uniform(0, 99), rng.uniform(0, 99), rng.uniform(0, 99)},
                            {rng.uniform(0, 99), rng.uniform(0, 99), rng.uniform(0, 99)},
                            rng.uniform(0, 9)});
    for (int i = 0; i < 300; ++i)
      t.hull_vertices.push_back({rng.uniform(0, 99), rng.uniform(0, 99), rng.uniform(0, 99)});
    for (std::uint32_t i = 0; i < 596; ++i) t.hull_triangles.push_back({i % 300, (i + 1) % 300, (i + 2) % 300});
    e.targets.push_back(std::move(t));
  }
  e.shape = e.fitness = rng.uniform(0, 1);
  for (int s = 0; s <= 60; ++s) e.cells_per_s.push_back(202 + 18 * s);
  e.steps = 3600;
  return e;
}

optimize::Genotype two_type_genotype() {
  std::vector<optimize::Gene> genes = optimize::table1_genes("epithelium");
  for (auto& g : optimize::table1_genes("mesenchyme")) genes.push_back(std::move(g));
  auto genotype = optimize::make_genotype(std::move(genes), "bench");
  return genotype ? std::move(*genotype) : optimize::Genotype{};
}

void BM_MasterGeneration(benchmark::State& state) {
  const auto population = static_cast<int>(state.range(0));
  const auto dir = std::filesystem::temp_directory_path() /
                   ("boodle-bench-master-" + std::to_string(getpid()));
  std::filesystem::remove_all(dir);
  auto project = store::Project::open(dir, store::OpenMode::kCreateIfMissing);
  store::RunRecord record;
  record.name = "bench", record.experiment_json = "{}", record.experiment_hash = "0";
  record.settings_json = "{}";
  if (!project || !project->create_run(record)) {
    state.SkipWithError("cannot create the bench project");
    return;
  }
  const optimize::Genotype genotype = two_type_genotype();
  optimize::GaSettings ga;
  ga.population = population;
  CounterRng rng(7);
  std::vector<optimize::Evaluation> evaluations;
  for (int i = 0; i < population; ++i) evaluations.push_back(fake_evaluation(rng));
  optimize::GaCheckpoint checkpoint{0, optimize::initial_population(ga, genotype.bit_count())};
  for (auto _ : state) {
    optimize::GenerationReport report;
    report.generation = checkpoint.generation;
    report.genomes = checkpoint.population;
    report.evaluations = evaluations;  // the evaluator's result, at no cost
    for (const auto& e : report.evaluations) report.fitness.push_back(e.fitness);
    auto next = optimize::breed(ga, 0.5, report);
    const std::string history = optimize::history_json(report, genotype).dump();
    if (!next || !project->append_generation("bench", {report.generation, history},
                                             optimize::to_json(*next).dump())) {
      state.SkipWithError("breed or append failed");
      break;
    }
    checkpoint = std::move(*next);
  }
  state.counters["genomes"] = population;
  std::filesystem::remove_all(dir);
}
BENCHMARK(BM_MasterGeneration)->Arg(16)->Arg(64)->Arg(256)->Arg(1024)->Unit(benchmark::kMillisecond);

void BM_MasterDecode(benchmark::State& state) {
  const auto population = static_cast<std::size_t>(state.range(0));
  CounterRng rng(7);
  std::vector<std::string> messages(population);
  for (auto& m : messages) optimize::encode_evaluation(fake_evaluation(rng), m);
  for (auto _ : state)
    for (const auto& m : messages) {
      auto e = optimize::decode_evaluation(m, "bench");
      benchmark::DoNotOptimize(e);
    }
  state.counters["bytes_per_result"] = static_cast<double>(messages.front().size());
}
BENCHMARK(BM_MasterDecode)->Arg(16)->Arg(64)->Arg(256)->Arg(1024)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
