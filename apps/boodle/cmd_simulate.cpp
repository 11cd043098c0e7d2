/// `boodle simulate`: runs a scene and writes stats.csv plus a ParaView .pvd/.vtp series.

#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "boodle/core/fs.hpp"
#include "boodle/core/progress.hpp"
#include "boodle/scans/scans.hpp"
#include "boodle/sim/scene.hpp"
#include "boodle/sim/state_cells.hpp"
#include "boodle/sim/step.hpp"
#include "boodle/sim/vtk_writer.hpp"
#include "commands.hpp"
#include "mesh_loader.hpp"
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

/// The state's tissue surface (its display mesh), to keep the cells inside it.
Expected<sim::MeshFile> tissue_surface(const SimulateArgs& args) {
  auto project = store::Project::open(args.state.project, store::OpenMode::kOpenExisting);
  if (!project) return project.error();
  auto scan = scans::load_scan(*project, args.state.series, args.state.index);
  if (!scan) return scan.error();
  return sim::MeshFile{{scan->mesh.vertices_um.begin(), scan->mesh.vertices_um.end()},
                       scan->mesh.triangles};
}

/// The scene, with the stored state's cells when --project is given.
Expected<sim::Model> load_model(const SimulateArgs& args) {
  sim::SceneOptions options;
  options.mesh_loader = ply_mesh_loader();
  if (args.state.project.empty()) {
    if (args.tissue_collider)
      return make_error(ErrorCode::kInvalidArgument, "--tissue-collider", "needs a stored state",
                        "--project, --series and --index");
    return sim::load_scene(args.scene, options);
  }
  auto text = read_file(args.scene);
  if (!text) return text.error();
  nlohmann::json scene;
  try {
    scene = nlohmann::json::parse(*text);
  } catch (const nlohmann::json::parse_error& e) {
    return make_error(ErrorCode::kFormat, args.scene + ":byte " + std::to_string(e.byte),
                      "invalid JSON: " + std::string(e.what()), "a JSON scene document");
  }
  auto s = open_state(args.state);
  if (!s) return s.error();
  auto stored_types = s->project.cell_types(s->state.id);
  if (!stored_types) return stored_types.error();
  auto stored = s->project.load_cells(s->state.id);
  if (!stored) return stored.error();
  if (stored->empty())
    return make_error(ErrorCode::kNotFound, args.state.project, "state " + s->name + " has no cells",
                      "cells placed with 'boodle populate' or 'boodle cells add'");
  std::vector<sim::StateCellType> types;
  for (const population::CellType& t : *stored_types)
    types.push_back({t.name, t.radius_um, t.particles, t.parameters});
  std::vector<sim::StateCell> cells;
  for (const store::StoredCell& c : *stored) {
    const Eigen::Vector3d& p = c.cell.position_um;
    cells.push_back({c.cell.type,
                     {static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z())},
                     static_cast<float>(c.radius_um)});
  }
  std::fprintf(stderr, "simulate: %zu cells of %zu types from %s, state %s\n", cells.size(),
               types.size(), args.state.project.c_str(), s->name.c_str());
  auto spec = sim::read_scene_spec(scene, args.scene + " + " + s->name);
  if (!spec) return spec.error();
  std::optional<sim::MeshFile> tissue;
  if (args.tissue_collider) {
    auto surface = tissue_surface(args);
    if (!surface) return surface.error();
    tissue = std::move(*surface);
  }
  options.base_dir = std::filesystem::path(args.scene).parent_path();
  auto model = sim::compile_with_state(std::move(*spec), types, cells,
                                       args.state.project + ", state " + s->name, std::move(tissue),
                                       options);
  if (model && args.tissue_collider)
    std::fprintf(stderr, "simulate: tissue surface collider, %zu triangles, %.3g um^3 enclosed\n",
                 model->meshes.back().triangles(), model->meshes.back().enclosed_volume_um3);
  return model;
}

std::string stats_header(const sim::Model& model) {
  std::string h =
      "step,time_s,cells,particles,mean_stress,max_stress,total_volume_um3,bonds,divisions,"
      "deaths,kinetic_energy,elastic_energy";
  for (std::size_t f = 0; f < model.fields.size(); ++f)
    h += ",field_" + model.fields[f].name + "_total";
  return h + "\n";
}

std::string stats_row(const sim::Model& model, const sim::World& world) {
  const sim::StepStats s = sim::compute_stats(model, world);
  std::string row =
      fmt::format("{},{:.6f},{},{},{:.6f},{:.6f},{:.3f},{},{},{},{:.6g},{:.6g}", s.step, s.time_s,
                  s.cells, s.particles, s.mean_stress, s.max_stress, s.total_volume_um3, s.bonds,
                  world.divisions, world.deaths, s.kinetic_energy, s.elastic_energy);
  for (std::size_t f = 0; f < model.fields.size(); ++f)
    row += fmt::format(",{:.6g}", s.field_total[f]);
  return row + "\n";
}

int run_simulate(const SimulateArgs& args) {
  auto model = load_model(args);
  if (!model) return report(model.error());
  long long steps = args.steps;
  if (args.until_s >= 0)
    steps = static_cast<long long>(std::ceil(args.until_s / model->dt_s - 1e-9));
  if (steps < 0) steps = 600;
  const std::uint64_t seed = args.seed >= 0 ? static_cast<std::uint64_t>(args.seed) : model->seed;
  const std::filesystem::path out(args.out);
  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  if (ec)
    return report(make_error(ErrorCode::kIo, out.string(),
                             "cannot create the output folder: " + ec.message()));

  sim::World world = sim::make_world(*model, seed);
  ParallelFor pool(args.threads);
  sim::StepContext ctx{&pool};
  sim::VtkSeriesWriter frames(out, "sim");
  std::string stats = stats_header(*model);
  stats += stats_row(*model, world);
  if (!args.no_frames) {
    if (auto r = frames.write_frame(*model, world); !r) return report(r.error());
  }
  auto progress = make_console_progress(stderr);
  progress->begin(fmt::format("simulate {} steps ({} cells, {} particles, {} threads)", steps,
                              world.cells.size(), world.particles.size(), pool.threads()));
  Stopwatch watch;
  double physics_s = 0;
  for (long long s = 1; s <= steps; ++s) {
    Stopwatch step_watch;
    sim::step(*model, world, ctx);
    physics_s += step_watch.seconds();
    stats += stats_row(*model, world);
    if (!args.no_frames && (s % args.every == 0 || s == steps)) {
      if (auto r = frames.write_frame(*model, world); !r) return report(r.error());
    }
    if (s % 10 == 0 || s == steps)
      progress->update(static_cast<double>(s) / static_cast<double>(steps));
  }
  progress->end(fmt::format("{} cells, {} bonds, {} divisions, {} deaths", world.cells.size(),
                            world.bonds.size(), world.divisions, world.deaths));
  if (auto r = write_file_atomic(out / "stats.csv", stats); !r) return report(r.error());
  const double sps = physics_s > 0 ? static_cast<double>(steps) / physics_s : 0;
  std::printf("%lld steps in %.2f s (%.1f steps/s of physics, %.3g particle-substeps/s)\n", steps,
              watch.seconds(), sps,
              sps * static_cast<double>(world.particles.size()) * model->substeps);
  std::printf("final: %zu cells, %zu particles, %zu bonds; state hash %s\n", world.cells.size(),
              world.particles.size(), world.bonds.size(), sim::state_hash(world).hex().c_str());
  std::printf("wrote %s and %s\n", (out / "stats.csv").string().c_str(),
              args.no_frames ? "no frames" : (out / "sim.pvd").string().c_str());
  return 0;
}

}  // namespace

void register_simulate(CLI::App& root, Registry& registry) {
  auto args = std::make_shared<SimulateArgs>();
  CLI::App* sub = root.add_subcommand(
      "simulate",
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
  sub->footer(
      "Examples:\n"
      "  boodle simulate scenes/fig3-growing-sphere.json --steps 600 --out out/fig3\n"
      "  boodle simulate scenes/nine-cells.json --until-s 5 --threads 2 --seed 7 --out out/nine\n"
      "  boodle simulate scenes/tissue.json --project demo-out/project --series phantom --index 0 \\\n"
      "      --tissue-collider --out out/t0\n"
      "Open out/fig3/sim.pvd in ParaView; colour the cells by tensile_stress.");
  registry.add(sub, [args] { return run_simulate(*args); });
}

}  // namespace boodle::cli
