#pragma once
/// Workflow operations of the cell engine: build a model from a scene (a file or an edited spec),
/// optionally with a stored state's cells and its tissue surface as a collider, and run it,
/// writing stats.csv and a ParaView series (`boodle simulate`).

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "boodle/app/state.hpp"
#include "boodle/core/progress.hpp"
#include "boodle/population/rules.hpp"
#include "boodle/sim/model.hpp"
#include "boodle/sim/spec.hpp"
#include "boodle/sim/step.hpp"

namespace boodle::app {

/// The mesh loader the workflow gives the engine for mesh colliders' "path": PLY files
/// (io::read_mesh_ply; the engine itself reads no file formats).
[[nodiscard]] sim::MeshLoader ply_mesh_loader();

/// A stored cell type as the engine reads it: the cell_types entry {name, radius_um (when > 0),
/// particles} plus the stored parameters, read with sim::read_cell_type_spec. `where` names the
/// state ("project P, state S"); errors at `where` + ", cell type 'T'" (+ "#/<key>"): parameters
/// that are not an object, redefine name/radius_um/particles, or are not cell_types keys.
[[nodiscard]] Expected<sim::CellTypeSpec> stored_type_spec(const population::CellType& type,
                                                           std::string_view where);

/// A stored cell as the engine reads it (position and radius rounded to float, the engine's
/// precision).
[[nodiscard]] sim::CellSpec stored_cell_spec(const store::StoredCell& cell);

/// Which model to build: the scene (`spec` when set, else read from `scene`; `scene`'s folder
/// resolves relative mesh paths either way), plus a stored state's cells when `state` is set,
/// plus that state's tissue surface (its scan mesh) as an inside collider with `tissue_collider`.
struct ModelRequest {
  std::filesystem::path scene;
  std::optional<sim::SceneSpec> spec;
  std::optional<StateRef> state;
  bool tissue_collider = false;
};

/// A compiled model and where its cells came from.
struct BuiltModel {
  sim::Model model;
  std::string state_name;          ///< "series #index"; empty without a state
  std::size_t state_cells = 0;     ///< cells that came from the state
  std::size_t state_types = 0;     ///< the state's cell types
  std::size_t tissue_triangles = 0;  ///< of the tissue collider; 0 without one
  double tissue_volume_um3 = 0;      ///< enclosed by the tissue collider
};

/// The scene a request describes, before compile: the scene, plus the state's cells and its
/// tissue collider (the spec's last collider) when asked. The optimiser edits it per genome.
struct BuiltSpec {
  sim::SceneSpec spec;
  sim::CompileOptions options;  ///< the mesh loader and the scene's folder
  std::string state_name;
  std::size_t state_cells = 0, state_types = 0;
  bool tissue_collider = false;
};
[[nodiscard]] Expected<BuiltSpec> build_spec(const ModelRequest& request);

/// Builds the model (build_spec, then compile). Errors: the scene's (file, JSON, spec, compile), a missing state, a state
/// with no cells (kNotFound), `tissue_collider` without a state (kInvalidArgument), the scan's.
[[nodiscard]] Expected<BuiltModel> build_model(const ModelRequest& request);

/// How to run a model.
struct SimulateRequest {
  std::filesystem::path out;          ///< created if missing: stats.csv, sim.pvd + frames
  std::optional<std::int64_t> steps;  ///< default 600 (with neither this nor until_s)
  std::optional<double> until_s;      ///< run ceil(until_s / dt) steps instead
  int threads = 0;                    ///< 0: all cores
  std::optional<std::uint64_t> seed;  ///< default: the model's
  std::int64_t every = 10;            ///< a frame every this many steps (and the last)
  bool frames = true;                 ///< false: stats.csv only
  /// Called after make_world (step 0) and after every step; may be empty. The server's frame
  /// stream hooks here.
  std::function<void(const sim::Model&, const sim::World&)> on_step;
};

struct SimulateResult {
  std::int64_t steps = 0;       ///< steps run
  double wall_s = 0;            ///< the whole run, output included
  double physics_s = 0;         ///< inside sim::step
  double steps_per_s = 0;       ///< of physics
  double particle_substeps_per_s = 0;
  std::size_t cells = 0, particles = 0, bonds = 0;  ///< final
  std::uint64_t divisions = 0, deaths = 0;
  std::string state_hash;       ///< hex, sim::state_hash of the final world
  std::filesystem::path stats_csv;
  std::optional<std::filesystem::path> pvd;  ///< none with frames = false
};

/// stats.csv's header: the step statistics and one "field_<name>_total" column per field.
[[nodiscard]] std::string stats_header(const sim::Model& model);
/// One stats.csv row of the world as it is now.
[[nodiscard]] std::string stats_row(const sim::Model& model, const sim::World& world);

/// Runs `model`: a world from its seed (or request.seed), the steps, stats.csv (one row per step
/// from step 0) and the frames. `progress` may stop it between steps: kCancelled, and stats.csv
/// holds the steps run so far (written atomically; the frames written so far stay).
[[nodiscard]] Expected<SimulateResult> simulate(const sim::Model& model,
                                                const SimulateRequest& request,
                                                Progress* progress = nullptr);

}  // namespace boodle::app
