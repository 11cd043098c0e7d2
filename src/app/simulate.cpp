#include "boodle/app/simulate.hpp"

#include <fmt/format.h>

#include <cmath>
#include <memory>
#include <nlohmann/json.hpp>
#include <system_error>

#include "boodle/core/fs.hpp"
#include "boodle/core/parallel.hpp"
#include "boodle/io/mesh_io.hpp"
#include "boodle/scans/scans.hpp"
#include "boodle/sim/scene.hpp"
#include "boodle/sim/state_cells.hpp"
#include "boodle/sim/vtk_writer.hpp"

namespace boodle::app {

sim::MeshLoader ply_mesh_loader() {
  return [](const std::filesystem::path& path) -> Expected<sim::MeshFile> {
    auto mesh = io::read_mesh_ply(path);
    if (!mesh) return mesh.error();
    return sim::MeshFile{std::move(mesh->vertices_um), std::move(mesh->triangles)};
  };
}

// The one place that turns a stored type (population::CellType, shared by population and the
// store) into the engine's cell-type spec.
Expected<sim::CellTypeSpec> stored_type_spec(const population::CellType& t,
                                             std::string_view where) {
  const std::string at = std::string(where) + ", cell type '" + t.name + "'";
  if (!t.parameters.is_object())
    return make_error(ErrorCode::kInvalidArgument, at, "stored parameters are not an object",
                      "a JSON object of cell_types keys");
  nlohmann::json entry = {{"name", t.name}, {"particles", t.particles}};
  if (t.radius_um > 0) entry["radius_um"] = t.radius_um;
  for (const auto& [key, value] : t.parameters.items()) {
    if (entry.contains(key))
      return make_error(ErrorCode::kInvalidArgument, at,
                        "stored parameter '" + key + "' redefines the type's " + key,
                        "the type's own field instead");
    entry[key] = value;
  }
  return sim::read_cell_type_spec(entry, at);
}

sim::CellSpec stored_cell_spec(const store::StoredCell& c) {
  // Rounded to float as the engine stores them, so the spec says what the world will hold.
  const auto f = [](double v) { return static_cast<double>(static_cast<float>(v)); };
  sim::CellSpec cell;
  cell.type = c.cell.type;
  const Eigen::Vector3d& p = c.cell.position_um;
  cell.position_um = {f(p.x()), f(p.y()), f(p.z())};
  cell.radius_um = c.radius_um > 0 ? f(c.radius_um) : 0.0;
  return cell;
}

namespace {

/// The state's types the scene lacks and its cells, as the engine reads them.
struct StateCells {
  std::vector<sim::CellTypeSpec> types;
  std::vector<sim::CellSpec> cells;
  std::size_t stored_types = 0;
};

Expected<StateCells> read_state_cells(const OpenState& s, const StateRef& ref,
                                      const sim::SceneSpec& scene, const std::string& where) {
  auto stored_types = s.project.cell_types(s.state.id);
  if (!stored_types) return stored_types.error();
  auto stored = s.project.load_cells(s.state.id);
  if (!stored) return stored.error();
  if (stored->empty())
    return make_error(ErrorCode::kNotFound, ref.project.string(),
                      "state " + s.name + " has no cells",
                      "cells placed with 'boodle populate' or 'boodle cells add'");
  StateCells out;
  out.stored_types = stored_types->size();
  // Only the types the scene lacks are read: a scene's own definition wins.
  for (const population::CellType& t : *stored_types) {
    if (scene.cell_type(t.name) != nullptr) continue;
    auto type = stored_type_spec(t, where);
    if (!type) return type.error();
    out.types.push_back(std::move(*type));
  }
  for (const store::StoredCell& c : *stored) out.cells.push_back(stored_cell_spec(c));
  return out;
}

}  // namespace

Expected<BuiltSpec> build_spec(const ModelRequest& r) {
  BuiltSpec built;
  built.options.mesh_loader = ply_mesh_loader();
  built.options.base_dir = r.scene.parent_path();
  if (!r.state && r.tissue_collider)
    return make_error(ErrorCode::kInvalidArgument, "--tissue-collider", "needs a stored state",
                      "--project, --series and --index");
  const std::string where =
      r.scene.string() + (r.state ? " + " + r.state->name() : std::string());
  auto spec = r.spec ? Expected<sim::SceneSpec>(*r.spec) : sim::read_scene_spec_file(r.scene, where);
  if (!spec) return spec.error();
  if (!r.state) {
    built.spec = std::move(*spec);
    return built;
  }
  auto s = open_state(*r.state);
  if (!s) return s.error();
  const std::string state_where = r.state->project.string() + ", state " + s->name;
  auto cells = read_state_cells(*s, *r.state, *spec, state_where);
  if (!cells) return cells.error();
  std::optional<sim::MeshFile> tissue;
  if (r.tissue_collider) {
    auto scan = scans::load_scan(s->project, r.state->series, r.state->index);
    if (!scan) return scan.error();
    tissue = sim::MeshFile{{scan->mesh.vertices_um.begin(), scan->mesh.vertices_um.end()},
                           scan->mesh.triangles};
  }
  auto merged = sim::spec_with_state_and_tissue(std::move(*spec), cells->types, cells->cells,
                                                state_where, std::move(tissue));
  if (!merged) return merged.error();
  built.spec = std::move(*merged);
  built.state_name = s->name;
  built.state_cells = cells->cells.size();
  built.state_types = cells->stored_types;
  built.tissue_collider = r.tissue_collider;
  return built;
}

namespace {

/// The state's processed grey values, for the graphs' `grey` nodes (docs/graphs.md). The
/// processed grid is axis-aligned (its direction is not applied).
Expected<std::shared_ptr<const sim::GreyVolume>> state_grey(const StateRef& ref) {
  auto s = open_state(ref);
  if (!s) return s.error();
  auto scan = scans::load_scan(s->project, ref.series, ref.index);
  if (!scan) return scan.error();
  const volume::Geometry& g = scan->grey.geometry;
  auto grey = std::make_shared<sim::GreyVolume>();
  for (int a = 0; a < 3; ++a) {
    grey->origin_um[a] = static_cast<float>(g.origin_um[a]);
    grey->spacing_um[a] = static_cast<float>(g.spacing_um[a]);
    grey->dims[a] = static_cast<int>(g.size[static_cast<std::size_t>(a)]);
  }
  grey->value = std::move(scan->grey.values);
  return std::shared_ptr<const sim::GreyVolume>(std::move(grey));
}

bool samples_grey(const sim::Model& model) {
  for (const sim::CellType& t : model.types)
    if (t.graph.samples_grey) return true;
  return false;
}

}  // namespace

Expected<BuiltModel> build_model(const ModelRequest& r) {
  auto spec = build_spec(r);
  if (!spec) return spec.error();
  auto model = sim::compile_state_spec(spec->spec, spec->tissue_collider, spec->options);
  if (!model) return model.error();
  if (r.state && samples_grey(*model)) {
    auto grey = state_grey(*r.state);
    if (!grey) return grey.error();
    model->grey = std::move(*grey);
  }
  BuiltModel built;
  built.model = std::move(*model);
  built.state_name = spec->state_name;
  built.state_cells = spec->state_cells;
  built.state_types = spec->state_types;
  if (spec->tissue_collider) {
    built.tissue_triangles = built.model.meshes.back().triangles();
    built.tissue_volume_um3 = built.model.meshes.back().enclosed_volume_um3;
  }
  return built;
}

std::string stats_header(const sim::Model& model) {
  std::string h =
      "step,time_s,cells,particles,mean_stress,max_stress,total_volume_um3,bonds,divisions,"
      "deaths,kinetic_energy,elastic_energy";
  for (const auto& field : model.fields) h += ",field_" + field.name + "_total";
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

namespace {

std::int64_t steps_to_run(const sim::Model& model, const SimulateRequest& r) {
  if (r.until_s && *r.until_s >= 0)
    return static_cast<std::int64_t>(std::ceil(*r.until_s / model.dt_s - 1e-9));
  return r.steps && *r.steps >= 0 ? *r.steps : 600;
}

void fill_result(const sim::Model& model, const sim::World& world, SimulateResult& result) {
  result.steps_per_s =
      result.physics_s > 0 ? static_cast<double>(result.steps) / result.physics_s : 0;
  result.particle_substeps_per_s =
      result.steps_per_s * static_cast<double>(world.particles.size()) * model.substeps;
  result.cells = world.cells.size();
  result.particles = world.particles.size();
  result.bonds = world.bonds.size();
  result.divisions = world.divisions;
  result.deaths = world.deaths;
  result.state_hash = sim::state_hash(world).hex();
}

}  // namespace

Expected<SimulateResult> simulate(const sim::Model& model, const SimulateRequest& r,
                                  Progress* progress) {
  NullProgress quiet;
  Progress& p = progress != nullptr ? *progress : quiet;
  const std::int64_t steps = steps_to_run(model, r);
  std::error_code ec;
  std::filesystem::create_directories(r.out, ec);
  if (ec)
    return make_error(ErrorCode::kIo, r.out.string(),
                      "cannot create the output folder: " + ec.message());
  SimulateResult result;
  result.stats_csv = r.out / "stats.csv";
  if (r.frames) result.pvd = r.out / "sim.pvd";
  sim::World world = sim::make_world(model, r.seed ? *r.seed : model.seed);
  ParallelFor pool(r.threads);
  sim::StepContext ctx{&pool};
  sim::VtkSeriesWriter frames(r.out, "sim");
  std::string stats = stats_header(model) + stats_row(model, world);
  if (r.on_step) r.on_step(model, world);
  if (r.frames) {
    if (auto w = frames.write_frame(model, world); !w) return w.error();
  }
  p.begin(fmt::format("simulate {} steps ({} cells, {} particles, {} threads)", steps,
                      world.cells.size(), world.particles.size(), pool.threads()));
  Stopwatch watch;
  for (std::int64_t s = 1; s <= steps; ++s) {
    if (auto stop = check_stop(progress, "simulate", fmt::format("step {}", s)); !stop) {
      // What ran so far is kept: the rows of the finished steps, written whole.
      if (auto w = write_file_atomic(result.stats_csv, stats); !w) return w.error();
      return stop.error();
    }
    Stopwatch step_watch;
    sim::step(model, world, ctx);
    result.physics_s += step_watch.seconds();
    stats += stats_row(model, world);
    if (r.on_step) r.on_step(model, world);
    if (r.frames && (s % r.every == 0 || s == steps)) {
      if (auto w = frames.write_frame(model, world); !w) return w.error();
    }
    if (s % 10 == 0 || s == steps) p.update(static_cast<double>(s) / static_cast<double>(steps));
  }
  p.end(fmt::format("{} cells, {} bonds, {} divisions, {} deaths", world.cells.size(),
                    world.bonds.size(), world.divisions, world.deaths));
  if (auto w = write_file_atomic(result.stats_csv, stats); !w) return w.error();
  result.steps = steps;
  result.wall_s = watch.seconds();
  fill_result(model, world, result);
  return result;
}

}  // namespace boodle::app
