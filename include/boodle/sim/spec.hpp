#pragma once
/// SceneSpec: the editable description of a cell simulation, the "Spec" of Spec -> Model ->
/// World (as MuJoCo's mjSpec -> mjModel -> mjData). It mirrors the scene JSON schema
/// (docs/model.md, "Scene files") as plain values: the JSON reader (scene.hpp) fills one, and the
/// optimiser, the server and the tests build or edit one in code. Cross references are by name
/// (cell types, fields, behaviours), as in the JSON, so a spec is edited without index
/// bookkeeping. compile() is the one place that checks a spec, whatever it came from, and makes
/// the immutable Model; its errors name the spec's field as a JSON pointer
/// ("scene.json#/cell_types/0/stiffness"). Values are kept as the scene writes them (doubles and
/// 64-bit integers), so an out-of-range value is reported as written, not as it was narrowed.

#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "boodle/core/error.hpp"
#include "boodle/sim/behaviour.hpp"
#include "boodle/sim/graph.hpp"
#include "boodle/sim/model.hpp"

namespace boodle::sim {

using Vec3d = std::array<double, 3>;

/// Cells a scene reserves room for when it does not say (Model::max_cells has the same default).
inline constexpr std::int64_t kDefaultMaxCells = kDefaultModelMaxCells;

/// A triangle soup read from a file (um, outward counter-clockwise triangles).
struct MeshFile {
  std::vector<Vec3f> vertices_um;
  std::vector<std::array<std::uint32_t, 3>> triangles;
};
/// Reads the mesh file of a mesh collider's "path". The engine reads no file formats itself; the
/// workflow passes a PLY reader (boodle::io::read_mesh_ply), see app::ply_mesh_loader.
using MeshLoader = std::function<Expected<MeshFile>(const std::filesystem::path&)>;

/// How a spec is compiled.
struct CompileOptions {
  /// The behaviours a spec may name (nullptr: BehaviourRegistry::builtin()). The model keeps a
  /// copy, so the registry need not outlive it.
  const BehaviourRegistry* behaviours = nullptr;
  /// Relative mesh paths (ColliderSpec::path) are taken from here (empty: the working
  /// directory). load_scene sets it to the scene file's folder.
  std::filesystem::path base_dir;
  /// Reads mesh colliders' path (empty: a spec with a mesh file is an error that says so; inline
  /// meshes need no loader).
  MeshLoader mesh_loader;
};

/// One parameter of a behaviour entry, by its ParamSpec name.
struct ParamSetting {
  std::string name;
  double value = 0;   ///< reals and integers; switches are 0 or 1
  std::string field;  ///< ParamKind::kField parameters: the field's name
};

/// One entry of a cell type's "behaviours" list: a registered behaviour and the parameters the
/// scene sets (the others take their ParamSpec default; a field parameter the type's field).
struct BehaviourSpec {
  std::string name;
  std::vector<ParamSetting> params;

  /// The setting of parameter `param`, or nullptr.
  [[nodiscard]] const ParamSetting* find(std::string_view param) const;
  /// Sets number parameter `param` (adds the setting when the entry has none).
  void set(std::string_view param, double value);
};

/// Table 1's "morphogen reaction".
enum class MorphogenReaction : std::uint8_t { kAttraction, kRepulsion };

/// One cell type as the scene writes it: Table 1 (scene units where the paper uses them), the
/// physical parameters the paper leaves implicit, and the extension keys. Table 1's switches and
/// the extension rates enable built-in behaviours at compile time (docs/model.md).
struct CellTypeSpec {
  std::string name;
  std::int64_t particles = 64;  ///< 1 (centre-based) or 4..kMaxShellParticles
  double radius_um = 5;
  double density_pg_per_um3 = 1;
  // Table 1.
  double cohesion_distance = 60;   ///< [54, 85]
  double cohesion_threshold = 50;  ///< [43, 58]
  double stiffness = 0.5;          ///< [0.01, 1]
  std::int64_t max_clusters = 6;   ///< [1, 16] (0 disables cohesion, an extension)
  bool stress_division = false;
  double stress_level = 1.3;  ///< [1.2, 1.5]
  bool bidirectional_division = false;
  bool chemical_division = false;
  double division_signal_strength = 10;  ///< [5, 36]
  double emission_rate = 0;              ///< [0, 127]
  bool morphogen_reactivity = false;
  MorphogenReaction morphogen_reaction = MorphogenReaction::kAttraction;
  // Extensions.
  double growth_rate_per_s = 0;
  double apoptosis_rate_per_s = 0;
  double min_division_interval_s = 1;
  double chemotaxis_accel_um_per_s2 = 50;
  std::optional<std::string> field;  ///< the type's morphogen field; nullopt: the first field
  ShapeModel shape_model = ShapeModel::kVolume;
  std::vector<BehaviourSpec> behaviours;  ///< further behaviours, by name
  /// A behaviour graph (docs/graphs.md): inline, or a file by path (GraphSpec::path).
  std::optional<GraphSpec> graph;
  /// kAdd: the graph runs beside the behaviours the Table 1 keys enable; kReplace: instead of
  /// them (their values are still checked). The behaviours list runs in both modes.
  GraphMode graph_mode = GraphMode::kAdd;

  /// The entry of behaviour `name`, or nullptr.
  [[nodiscard]] const BehaviourSpec* behaviour(std::string_view name) const;
  [[nodiscard]] BehaviourSpec* behaviour(std::string_view name);
};

/// A mass-action reaction a + b -> product between fields named on one grid.
struct ReactionSpec {
  std::string a, b;
  std::optional<std::string> product;  ///< nullopt: a and b vanish
  double rate = 0;                     ///< per (amount per voxel) per second
};

/// A cell of the initial population.
struct CellSpec {
  std::string type;  ///< a CellTypeSpec name
  Vec3d position_um{0, 0, 0};
  Vec3d velocity_um_per_s{0, 0, 0};
  double radius_um = 0;  ///< 0: the type's radius
};

enum class PopulateShape : std::uint8_t { kSphereSurface, kGrid };

/// A population generator, expanded by compile after the explicit cells.
struct PopulateSpec {
  std::string type;  ///< a CellTypeSpec name
  PopulateShape shape = PopulateShape::kSphereSurface;
  // kSphereSurface: count cells evenly over a sphere (Fibonacci spiral), Fig. 3's population.
  Vec3d center_um{0, 0, 0};
  double radius_um = 10;
  std::int64_t count = 100;
  // kGrid: counts[0] x counts[1] x counts[2] cells, jittered deterministically.
  Vec3d origin_um{0, 0, 0};
  double spacing_um = 10;
  std::array<std::int64_t, 3> counts{1, 1, 1};
  double jitter_um = 0;
};

/// A rigid collider (Collider in the Model). Mesh colliders name a file (`path`, read through
/// CompileOptions::mesh_loader) or carry their triangles inline (`mesh`).
struct ColliderSpec {
  ColliderKind kind = ColliderKind::kSphere;
  bool inside = false;
  Vec3d center_um{0, 0, 0};  ///< sphere
  double radius_um = 10;     ///< sphere
  double volume_rate_um3_per_s = 0;
  Vec3d velocity_um_per_s{0, 0, 0};          ///< sphere, box, mesh
  Vec3d normal{0, 0, 1};                     ///< plane (normalised by compile)
  double offset_um = 0;                      ///< plane
  Vec3d min_um{0, 0, 0}, max_um{0, 0, 0};    ///< box
  bool dynamic = false;                      ///< sphere or box: a rigid body
  std::optional<double> mass_pg;             ///< dynamic: the mass, or
  std::optional<double> density_pg_per_um3;  ///< dynamic: the density (default 1)
  std::string path;  ///< mesh: a file (relative to CompileOptions::base_dir), or
  MeshFile mesh;     ///< mesh: inline triangles
  double scale = 1;  ///< mesh: vertices * scale + translate_um
  Vec3d translate_um{0, 0, 0};
  double band_um = 1;  ///< mesh
};

/// A whole scene. The defaults are the scene file's defaults.
struct SceneSpec {
  /// Names the spec in errors: the file name for a scene file ("scene.json#/dt_s").
  std::string origin = "spec";
  std::string name, description;
  double scene_unit_um = 0.2;
  double dt_s = 1.0 / 60.0;
  std::int64_t substeps = 8;
  std::int64_t seed = 1;
  Vec3d gravity_um_per_s2{0, 0, 0};
  double damping_per_s = 2;
  double max_edge_stiffness_pg_per_s2 = 1e8;
  double volume_compliance = 0;
  double cohesion_compliance = 1e-7;
  double contact_margin_um = 0.5;
  double max_depenetration_um_per_s = 0;  ///< 0: no limit (Model::max_depenetration_um_per_s)
  std::int64_t max_cells = kDefaultMaxCells;
  std::int64_t sort_every_steps = 16;
  std::vector<CellTypeSpec> cell_types;
  std::vector<FieldSpec> fields;
  std::vector<ReactionSpec> reactions;
  std::vector<CellSpec> cells;
  std::vector<PopulateSpec> populate;
  std::vector<ColliderSpec> colliders;

  /// The cell type named `name`, or nullptr.
  [[nodiscard]] const CellTypeSpec* cell_type(std::string_view name) const;
  [[nodiscard]] CellTypeSpec* cell_type(std::string_view name);
};

/// Checks every value of the spec (ranges, names that resolve, duplicates, the diffusion
/// stability limit, one grid per reaction, the collider limit, max_cells and the 32-bit particle
/// indices, mesh building) and compiles it: population generators expanded, Table 1 switches
/// enabled as built-in behaviours, shells built (compile_model). The first error found is
/// returned, its `where` naming `spec.origin` and the field's JSON pointer.
[[nodiscard]] Expected<Model> compile(const SceneSpec& spec, const CompileOptions& options = {});

/// Reads the graph files that the spec's cell types name by path only (GraphSpec::loaded false),
/// relative to `base_dir` (a scene file's folder). read_scene_spec_file calls it; compile reads
/// such files itself through CompileOptions::base_dir. Errors: the graph reader's, at the file.
[[nodiscard]] Expected<void> load_graph_files(SceneSpec& spec, const std::filesystem::path& base_dir);

/// What an optimisable parameter is.
enum class SpecParameterKind : std::uint8_t { kReal, kInteger, kBool, kChoice };

/// One parameter a genome may set: a stable path into the spec and its range.
struct SpecParameter {
  /// "cell_types/<type>/<key>" (Table 1), "cell_types/<type>/behaviours/<behaviour>/<param>"
  /// or "cell_types/<type>/graph/<node id>/<param>" (a graph parameter with a gene annotation).
  std::string path;
  SpecParameterKind kind = SpecParameterKind::kReal;
  double min = 0, max = 1;  ///< kBool: [0, 1]; kChoice: 0 attraction, 1 repulsion
  double value = 0;         ///< the spec's current value
};

/// The spec's optimisable parameters: Table 1 per cell type with the paper's ranges, then the
/// gene parameters (ParamSpec::gene, kind != kField) of each type's behaviours list, then the
/// gene-annotated parameters of its graph (in node and parameter order, the gene's range; a
/// graph known by path only, not yet read, lists none), in type and list order. `registry`
/// nullptr: BehaviourRegistry::builtin().
[[nodiscard]] std::vector<SpecParameter> optimisable_parameters(
    const SceneSpec& spec, const BehaviourRegistry* registry = nullptr);
/// Writes `value` at `path` (a SpecParameter path; a cell type name is escaped as a JSON
/// pointer token). Range checks are left to compile, which names the field. Errors (kNotFound):
/// no such type, Table 1 key, behaviour entry, or gene parameter of `registry`'s behaviour.
[[nodiscard]] Expected<void> set_parameter(SceneSpec& spec, std::string_view path, double value,
                                           const BehaviourRegistry* registry = nullptr);
/// Gives every cell type of `spec` the graph `table1` (scenes/graphs/table1.json: the paper's
/// Table 1 behaviour as a graph) in place of its built-in Table 1 behaviours (GraphMode::kReplace),
/// the graph's gene parameters set from the type's Table 1 keys, so that the spec runs the same
/// biology through the graph (the bit-identity tests, bench_graph). Errors: set_parameter's, when
/// `table1` lacks one of the nodes.
[[nodiscard]] Expected<void> use_table1_graph(SceneSpec& spec, const GraphSpec& table1);

/// Reads the value at `path` (switches 0/1, morphogen_reaction 0 attraction, 1 repulsion; a
/// behaviour parameter the entry does not set: its default).
[[nodiscard]] Expected<double> get_parameter(const SceneSpec& spec, std::string_view path,
                                             const BehaviourRegistry* registry = nullptr);

}  // namespace boodle::sim
