// Cell engine throughput (Google Benchmark). Run in a Release build, in the foreground:
//   build/release/bench/bench_sim --benchmark_counters_tabular=true
// Counters: particle-substeps/s, steps/s, cell-steps/s, contacts and candidates per cell at the
// end, and bytes per particle / per cell of the world (state + solver scratch, by vector size).
#include <benchmark/benchmark.h>
#include <fmt/format.h>

#include <cmath>
#include <string>

#include "boodle/sim/step.hpp"
#include "sim_scenes.hpp"

namespace {

using namespace boodle::sim;
using boodle::bench::block_scene;

template <class V>
double bytes(const V& v) {
  return static_cast<double>(v.size() * sizeof(v[0]));
}

double world_bytes_per_particle(const World& w) {
  const Particles& p = w.particles;
  const StepScratch& s = w.scratch;
  double b = bytes(p.x) * 11 + bytes(p.cell) + bytes(s.nbr_start) + bytes(s.nbr) * 2 +
             bytes(s.dx) * 3 + bytes(s.active_prev) * 2;
  return b / static_cast<double>(p.size());
}

double world_bytes_per_cell(const World& w) {
  const Cells& c = w.cells;
  const StepScratch& s = w.scratch;
  const double b = bytes(c.begin) * 4 + bytes(c.scale_um) * 13 + bytes(c.bond_count) +
                   bytes(w.bonds.cell_a) * 2 + bytes(w.bonds.local_a) * 2 + bytes(w.bonds.tension) +
                   bytes(s.cell_radius) + bytes(s.cell_sorted_sphere) + bytes(s.cell_key) +
                   bytes(s.cell_sorted) + bytes(s.cell_bucket_start) + bytes(s.partner) +
                   bytes(w.slot_generation) * 2;
  return b / static_cast<double>(c.size());
}

void run(benchmark::State& state, const Model& model, int threads, int warm_up = 5) {
  World world = make_world(model, 1);
  boodle::ParallelFor pool(threads);
  StepContext ctx{&pool};
  for (int s = 0; s < warm_up; ++s) step(model, world, ctx);  // buffers reach their size
  for (auto _ : state) step(model, world, ctx);
  const double steps = static_cast<double>(state.iterations());
  const double particles = static_cast<double>(world.particles.size());
  state.counters["particles"] = particles;
  state.counters["cells"] = static_cast<double>(world.cells.size());
  state.counters["steps/s"] = benchmark::Counter(steps, benchmark::Counter::kIsRate);
  state.counters["particle-substeps/s"] =
      benchmark::Counter(steps * particles * model.substeps, benchmark::Counter::kIsRate);
  state.counters["cell-steps/s"] = benchmark::Counter(
      steps * static_cast<double>(world.cells.size()), benchmark::Counter::kIsRate);
  // Contact work at the end: particle contacts active in the last substep, and candidates.
  double active = 0;
  for (const auto a : world.scratch.active_prev) active += a;
  const double cells = static_cast<double>(world.cells.size());
  state.counters["contacts/cell"] = active / cells;
  state.counters["candidates/cell"] = static_cast<double>(ctx.contact_candidates) / cells;
  state.counters["B/particle"] = world_bytes_per_particle(world);
  state.counters["B/cell"] = world_bytes_per_cell(world);
}

/// 64-particle cells at ~1k, 10k, 100k, 1M particles; args: (particles, threads).
void BM_ShellCells(benchmark::State& state) {
  const long long particles = state.range(0);
  const Model model = block_scene(64, std::max<long long>(1, particles / 64), 8);
  run(state, model, static_cast<int>(state.range(1)));
}
BENCHMARK(BM_ShellCells)
    ->ArgsProduct({{1000, 10000, 100000}, {1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_ShellCells)
    ->ArgsProduct({{1000000}, {1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(5);

/// The paper's mock experiment: 1296 cells x 64 particles (~83k), 8 substeps.
void BM_MockExperiment1296x64(benchmark::State& state) {
  static const Model model = block_scene(64, 1296, 8, 12, 12, 9);
  run(state, model, static_cast<int>(state.range(0)));
}
BENCHMARK(BM_MockExperiment1296x64)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

/// The mock experiment with shape matching instead of the volume constraint, and with every
/// cell migrating (a behaviour with attributes): the cost of the options.
void BM_MockExperimentShapeMatchingMigration(benchmark::State& state) {
  static const Model model = [] {
    Model m = block_scene(64, 1296, 8, 12, 12, 9);
    m.types[0].shape_model = ShapeModel::kShapeMatching;
    enable_behaviour(m, 0, "migration")->params[0] = 0.5f;
    if (!compile_model(m)) throw std::runtime_error("compile_model");
    return m;
  }();
  run(state, model, static_cast<int>(state.range(0)));
}
BENCHMARK(BM_MockExperimentShapeMatchingMigration)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

/// Centre-based cells (N = 1) touching at rest, 2 substeps, 50 warm-up steps; args: (cells,
/// threads). The cost per cell against size, at equal state age: bench_sim_scaling.
void BM_CentreBased(benchmark::State& state) {
  const Model model = block_scene(1, state.range(0), 2);
  run(state, model, static_cast<int>(state.range(1)), 50);
}
BENCHMARK(BM_CentreBased)
    ->ArgsProduct({{10000, 100000}, {1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

/// Centre-based cells (N = 1) at 0.95 diameters (9.5 um, radius 5) held by an inside box: a
/// uniformly compressed tissue with about 6 contacts per inner cell, the contact work per cell
/// of PhysiCell's measured lattices (22 x 22 x 21 and 47 x 47 x 46 cells, docs/benchmarks.md).
/// 2 substeps, 50 warm-up steps; args: (cells, threads).
void BM_CentreBasedConfined(benchmark::State& state) {
  const Model model = block_scene(1, state.range(0), 2, 0, 0, 0, 9.5, true);
  run(state, model, static_cast<int>(state.range(1)), 50);
}
BENCHMARK(BM_CentreBasedConfined)
    ->ArgsProduct({{10000, 100000}, {1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
