// The biology stage (growth, the division and death decisions, their execution, emission and
// chemotaxis: detail::run_biology) with the paper's Table 1 behaviour as a graph
// (scenes/graphs/table1.json, through sim::use_table1_graph) against the built-in behaviours, at
// 1 k and 10 k cells. Issue 12's goal: the graph at most 1.3x the built-ins. Every iteration runs
// the stage once on a copy of the same world (a few full steps old: stresses, bonds and the field
// set), so both see the same cells and make the same decisions; the copy is not timed.
//   build/release/bench/bench_graph --benchmark_repetitions=5
//       --benchmark_enable_random_interleaving=true --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <string>

#include "boodle/core/parallel.hpp"
#include "boodle/sim/graph.hpp"
#include "boodle/sim/scene.hpp"
#include "boodle/sim/spec.hpp"
#include "boodle/sim/step.hpp"
#include "boodle/sim/world.hpp"
#include "sim/internal.hpp"

namespace {

using namespace boodle;
using namespace boodle::sim;

[[noreturn]] void fail(const std::string& what) {
  std::fprintf(stderr, "bench_graph: %s\n", what.c_str());
  std::exit(1);
}

/// side² x layers cells of one type with every Table 1 behaviour on (growth, stress and
/// chemical division, apoptosis, emission into a field, chemotaxis), 64 particles each, on a
/// grid of touching cells.
SceneSpec scene(int side, int layers) {
  auto s = read_scene_spec_file(std::string(BOODLE_SOURCE_DIR) + "/scenes/fig3-growing-sphere.json");
  if (!s) fail(s.error().message());
  SceneSpec spec = *s;
  spec.colliders.clear();
  spec.max_cells = 2 * side * side * layers;
  CellTypeSpec& t = spec.cell_types[0];
  t.growth_rate_per_s = 0.01;
  t.apoptosis_rate_per_s = 0.02;
  t.chemical_division = true;
  t.division_signal_strength = 5;
  t.emission_rate = 20;
  t.morphogen_reactivity = true;
  t.chemotaxis_accel_um_per_s2 = 2;
  t.min_division_interval_s = 0.06;  // one division in the 3 warm-up steps, none in the timed
  const double spacing = 10;  // µm between cell centres: the cells (radius 5) touch
  FieldSpec f;
  f.name = "m";
  f.origin_um = {-10, -10, -10};
  f.spacing_um = 10;
  f.dims = {side + 3, side + 3, layers + 3};
  f.diffusion_um2_per_s = 20;
  f.decay_per_s = 0.1f;
  spec.fields = {f};
  PopulateSpec p;
  p.type = t.name;
  p.shape = PopulateShape::kGrid;
  p.origin_um = {0, 0, 0};
  p.spacing_um = spacing;
  p.counts = {side, side, layers};
  p.jitter_um = 0.5;
  spec.populate = {p};
  return spec;
}

struct Setup {
  Model model;
  World world;
};

/// The compiled scene and its world after `warm` full steps.
Setup setup(bool graph, int side, int layers) {
  SceneSpec spec = scene(side, layers);
  if (graph) {
    auto g = read_graph_file(std::string(BOODLE_SOURCE_DIR) + "/scenes/graphs/table1.json");
    if (!g) fail(g.error().message());
    if (auto r = use_table1_graph(spec, *g); !r) fail(r.error().message());
  }
  auto model = compile(spec);
  if (!model) fail(model.error().message());
  Setup out{std::move(*model), {}};
  out.world = make_world(out.model, out.model.seed);
  ParallelFor pool(1);
  StepContext ctx{&pool};
  for (int i = 0; i < 3; ++i) step(out.model, out.world, ctx);
  return out;
}

void BM_Biology(benchmark::State& state, bool graph) {
  const int side = static_cast<int>(state.range(0)), layers = static_cast<int>(state.range(1));
  const Setup base = setup(graph, side, layers);
  ParallelFor pool(1);
  std::uint64_t divisions = 0, deaths = 0;
  for (auto _ : state) {
    state.PauseTiming();
    World world = base.world;
    StepContext ctx{&pool};
    state.ResumeTiming();
    detail::run_biology(base.model, world, ctx);
    benchmark::DoNotOptimize(world.cells.size());
    divisions += ctx.divisions;
    deaths += ctx.deaths;
  }
  state.counters["cells"] = static_cast<double>(base.world.cells.size());
  state.counters["divisions"] =
      benchmark::Counter(static_cast<double>(divisions), benchmark::Counter::kAvgIterations);
  state.counters["deaths"] =
      benchmark::Counter(static_cast<double>(deaths), benchmark::Counter::kAvgIterations);
}

void BM_BiologyBuiltin(benchmark::State& state) { BM_Biology(state, false); }
void BM_BiologyGraph(benchmark::State& state) { BM_Biology(state, true); }

// 10 x 10 x 5 and 25 x 25 x 8 cells, about 1 k and 10 k once nearly all have divided in the
// first warm-up step (their first division is never held back by the interval).
BENCHMARK(BM_BiologyBuiltin)->Args({10, 5})->Args({25, 8})->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_BiologyGraph)->Args({10, 5})->Args({25, 8})->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
