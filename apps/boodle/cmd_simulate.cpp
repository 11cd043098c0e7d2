/// `boodle simulate`: runs a scene and writes stats.csv plus a ParaView .pvd/.vtp series.

#include <cstdio>
#include <memory>
#include <string>

#include "boodle/app/simulate.hpp"
#include "boodle/core/progress.hpp"
#include "commands.hpp"
#include "state_args.hpp"

namespace boodle::cli {

namespace {

struct SimulateArgs {
  std::string scene;
  std::string out;
  long long steps = -1;
  double until_s = -1;
  int threads = 0;
  long long seed = -1;
  long long every = 10;
  bool no_frames = false;
  StateArgs state;  ///< --project/--series/--index: start from a stored state's cells
  bool tissue_collider = false;  ///< keep the cells inside the state's tissue surface
};

/// The model, reporting where its cells came from as before.
Expected<sim::Model> load_model(const SimulateArgs& args) {
  app::ModelRequest request;
  request.scene = args.scene;
  if (!args.state.project.empty()) request.state = state_ref(args.state);
  request.tissue_collider = args.tissue_collider;
  auto built = app::build_model(request);
  if (!built) return built.error();
  if (request.state)
    std::fprintf(stderr, "simulate: %zu cells of %zu types from %s, state %s\n",
                 built->state_cells, built->state_types, args.state.project.c_str(),
                 built->state_name.c_str());
  if (args.tissue_collider)
    std::fprintf(stderr, "simulate: tissue surface collider, %zu triangles, %.3g um^3 enclosed\n",
                 built->tissue_triangles, built->tissue_volume_um3);
  return std::move(built->model);
}

/// The run's summary on stdout (scripts and tests read it).
void print_simulated(const app::SimulateResult& r) {
  std::printf("%lld steps in %.2f s (%.1f steps/s of physics, %.3g particle-substeps/s)\n",
              static_cast<long long>(r.steps), r.wall_s, r.steps_per_s, r.particle_substeps_per_s);
  std::printf("final: %zu cells, %zu particles, %zu bonds; state hash %s\n", r.cells, r.particles,
              r.bonds, r.state_hash.c_str());
  std::printf("wrote %s and %s\n", r.stats_csv.string().c_str(),
              r.pvd ? r.pvd->string().c_str() : "no frames");
}

int run_simulate(const SimulateArgs& args) {
  auto model = load_model(args);
  if (!model) return report(model.error());
  app::SimulateRequest request;
  request.out = args.out;
  if (args.steps >= 0) request.steps = args.steps;
  if (args.until_s >= 0) request.until_s = args.until_s;
  request.threads = args.threads;
  if (args.seed >= 0) request.seed = static_cast<std::uint64_t>(args.seed);
  request.every = args.every;
  request.frames = !args.no_frames;
  auto progress = make_console_progress(stderr);
  auto r = app::simulate(*model, request, progress.get());
  if (!r) return report(r.error());
  print_simulated(*r);
  return 0;
}

}  // namespace

constexpr const char* kExamples =
    "Examples:\n"
    "  boodle simulate scenes/fig3-growing-sphere.json --steps 600 --out out/fig3\n"
    "  boodle simulate scenes/nine-cells.json --until-s 5 --threads 2 --seed 7 --out out/nine\n"
    "  boodle simulate scenes/tissue.json --project demo-out/project --series phantom --index 0 \\\n"
    "      --tissue-collider --out out/t0\n"
    "Open out/fig3/sim.pvd in ParaView; colour the cells by tensile_stress.";

void register_simulate(CLI::App& root, Registry& registry) {
  auto args = std::make_shared<SimulateArgs>();
  auto* sub = add_command(
      root, registry, args, run_simulate, kExamples, "simulate",
      "Run a cell scene (JSON, see docs/model.md): XPBD multi-particle cells, cohesion, division, "
      "fields. Writes stats.csv (one row per step) and a ParaView series (sim.pvd: particles and "
      "cells with centre, volume, stress, type, and the bonds).");
  sub->add_option("scene", args->scene, "Scene file, e.g. scenes/fig3-growing-sphere.json")
      ->required();
  sub->add_option("--out", args->out, "Output folder (created if missing)")->required();
  auto* steps = sub->add_option("--steps", args->steps, "Steps to run (default 600)")
                    ->check(CLI::Range(0LL, 100000000LL));
  sub->add_option("--until-s", args->until_s, "Run until this simulated time in seconds")
      ->check(CLI::Range(0.0, 1e9))
      ->excludes(steps);
  sub->add_option("--threads", args->threads, "Threads (0 = all cores)")
      ->capture_default_str()
      ->check(CLI::Range(0, 1024));
  sub->add_option("--seed", args->seed, "Seed of every random draw (default: the scene's)")
      ->check(CLI::Range(0LL, 1LL << 62));
  sub->add_option("--every", args->every, "Write a frame every N steps")
      ->capture_default_str()
      ->check(CLI::Range(1LL, 1000000LL));
  sub->add_flag("--no-frames", args->no_frames, "Write stats.csv only");
  sub->add_option("--project", args->state.project,
                  "Start from the cells of a stored state (with --series, --index)");
  sub->add_option("--series", args->state.series, "The state's series")->capture_default_str();
  sub->add_option("--index", args->state.index, "The state's index in its series");
  sub->add_flag("--tissue-collider", args->tissue_collider,
                "Keep the cells inside the state's tissue surface (its imported mesh)");
}

}  // namespace boodle::cli
