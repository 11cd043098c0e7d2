#pragma once
/// The immutable, compiled description of a cell simulation (the "Model" of Spec -> Model ->
/// World). A scene file (scene.hpp) is validated and compiled into a Model once; the mutable World
/// (world.hpp) is then stepped with step(const Model&, World&, StepContext&) (step.hpp).
///
/// Units: lengths in micrometres (um), time in seconds (s), mass in picograms (pg), so forces are
/// in pg*um/s^2 (1e-21 N). Table 1's distances are in "scene units"; `Model::scene_unit_um`
/// converts them. docs/model.md lists every interpretation of the paper's parameters.

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "boodle/core/error.hpp"
#include "boodle/sim/behaviour.hpp"
#include "boodle/sim/graph.hpp"

namespace boodle::sim {

using Vec3f = std::array<float, 3>;

/// Largest shell a cell type may have (bounds the per-cell scratch of the shell kernel).
inline constexpr int kMaxShellParticles = 1024;
/// Largest Table 1 "max. clusters" (bonds per cell).
inline constexpr int kMaxBondsPerCell = 16;
/// Most colliders of a model: the step keeps their per-substep state on the stack and a 16-bit
/// per-cell mask of the mesh colliders a cell may reach (StepScratch::mesh_skip). compile and
/// compile_model refuse more; step asserts it.
inline constexpr std::size_t kMaxColliders = 16;
/// Cells a model reserves room for unless it says (the scene files' default).
inline constexpr std::uint32_t kDefaultModelMaxCells = 20000;

/// The rest shape of an N-particle cell on the unit sphere: a Fibonacci-sphere point set, its
/// convex-hull triangulation (outward, counter-clockwise) and the hull's unique edges. N = 1 is
/// a centre-based cell: one particle, no edges, no triangles.
struct ShellTemplate {
  int particles = 1;
  std::vector<float> ux, uy, uz;                   ///< unit directions, one per particle
  std::vector<std::uint16_t> edge_a, edge_b;       ///< shell distance constraints
  std::vector<float> edge_length;                  ///< rest lengths on the unit sphere
  std::vector<float> edge_inv_length;              ///< 1 / edge_length
  std::vector<std::uint16_t> tri_a, tri_b, tri_c;  ///< volume constraint triangles
  double volume_unit = 0;    ///< polyhedron volume at scale 1 (4/3 pi for N = 1)
  float mean_edge_unit = 0;  ///< mean edge length at scale 1
  /// Contact radius of one particle divided by the shell scale (N = 1: 1, the cell itself).
  float particle_radius_unit = 1;
};

/// Builds the template for n particles (n == 1 or 4 <= n <= kMaxShellParticles).
[[nodiscard]] Expected<ShellTemplate> make_shell_template(int n);

/// How a shell keeps its shape besides its edges: a volume (pressure) constraint, or shape
/// matching (Mueller et al. 2005) toward the rest sphere.
enum class ShapeModel : std::uint8_t { kVolume, kShapeMatching };

/// One cell type: Table 1's genotype plus the physical parameters the paper leaves implicit.
struct CellType {
  std::string name;
  std::uint32_t shell = 0;  ///< index into Model::shells
  int particles = 64;       ///< N of the Fibonacci shell (1 = centre-based)
  float radius_um = 5;      ///< outer radius at rest, particle contact radius included
  float density_pg_per_um3 = 1;

  // Table 1, as written in the scene (scene units where the paper uses them).
  float cohesion_distance = 60;   ///< [54, 85] scene units: centre distance for a bond to form
  float cohesion_threshold = 50;  ///< [43, 58] scene units: bond extension past rest that breaks it
  float stiffness = 0.5f;         ///< [0.01, 1]: shell edge stiffness = stiffness^2 * max stiffness
  int max_clusters = 6;           ///< [1, 16] bonds per cell (0 disables cohesion, an extension)
  float min_division_interval_s = 1;  ///< refractory time after a division (an extension)
  ShapeModel shape_model = ShapeModel::kVolume;
  std::uint32_t field = 0;  ///< the field sampled at the centre into Cells::field_value (output)

  /// The type's biology: instances of Model::behaviours with their parameter values (Table 1's
  /// switches compile into built-in behaviours; see behaviour.hpp and docs/model.md).
  std::vector<BehaviourInstance> behaviours;
  /// The type's behaviour graph, compiled (empty: none). It runs after the behaviours of each
  /// phase (graph.hpp); its state registers follow the behaviours' attributes in the row.
  GraphProgram graph;
  std::uint32_t attribute_count = 0;  ///< per-cell attributes its behaviours and graph keep

  // Compiled from the above.
  float cohesion_distance_um = 0;
  float cohesion_threshold_um = 0;
  float edge_compliance = 0;    ///< XPBD alpha of shell edges, um / (pg um s^-2)
  float volume_compliance = 0;  ///< XPBD alpha of the volume constraint, um^3 / (pg um s^-2)
  float shape_compliance = 0;   ///< XPBD alpha pulling each particle to its shape-matching goal
  float rest_scale_um = 0;      ///< shell radius (particle centres) at rest
};

enum class ColliderKind : std::uint8_t { kSphere, kPlane, kBox, kMesh };

/// An immutable triangle mesh prepared for particle queries (make_collision_mesh): flat arrays of
/// the vertices, the non-degenerate triangles, their angle-weighted pseudo-normals (Baerentzen &
/// Aanaes 2005, "Signed distance computation using the angle weighted pseudonormal", IEEE TVCG
/// 11(3)) and a uniform grid of triangle indices in CSR form. Triangles face outward
/// (counter-clockwise seen from outside, positive enclosed volume).
struct CollisionMesh {
  std::vector<float> vx, vy, vz;   ///< vertices, um
  std::vector<std::uint32_t> tri;  ///< 3 vertex indices per kept triangle
  std::vector<float> fnx, fny, fnz;  ///< unit face normal per triangle
  std::vector<float> enx, eny, enz;  ///< pseudo-normal of edge e (ab, bc, ca) of triangle t at 3t+e
  std::vector<float> vnx, vny, vnz;  ///< angle-weighted pseudo-normal per vertex
  std::vector<float> tcx, tcy, tcz, trad;  ///< bounding sphere per triangle (query culling)
  // Uniform grid over the bounding box: cell (i, j, k) holds the triangles whose bounding box
  // overlaps it, at cell_tris[cell_start[c] .. cell_start[c + 1]), c = i + dims0 (j + dims1 k).
  Vec3f grid_origin_um{0, 0, 0};
  float grid_cell_um = 1;
  std::array<int, 3> grid_dims{1, 1, 1};
  std::vector<std::uint32_t> cell_start, cell_tris;
  Vec3f min_um{0, 0, 0}, max_um{0, 0, 0};  ///< bounding box of the vertices
  double enclosed_volume_um3 = 0;          ///< signed (positive for outward triangles)
  std::size_t triangles_in = 0;            ///< triangles given
  std::size_t degenerate_skipped = 0;      ///< triangles dropped as (near) zero area
  [[nodiscard]] std::size_t triangles() const { return tri.size() / 3; }
};

/// Builds a collision mesh from a triangle soup. Errors: an index past the vertex list (`where`
/// "triangles/T/C"), a non-finite vertex, or no triangle of non-zero area. Degenerate triangles
/// are skipped and counted.
[[nodiscard]] Expected<CollisionMesh> make_collision_mesh(
    std::vector<Vec3f> vertices, std::vector<std::array<std::uint32_t, 3>> triangles);

/// A rigid collider. Particles are kept outside it, or inside when `inside` is set. Kinematic
/// colliders follow their scripted motion; a `dynamic` sphere or box is a rigid body whose
/// position and velocity live in World::bodies (translation only, see docs/model.md).
struct Collider {
  ColliderKind kind = ColliderKind::kSphere;
  bool inside = false;
  Vec3f center_um{0, 0, 0};          ///< sphere centre (mesh: a translation added to it)
  float radius_um = 10;              ///< sphere radius at t = 0
  float volume_rate_um3_per_s = 0;   ///< sphere: V(t) = V(0) + rate * t (Fig. 3's growing sphere)
  Vec3f velocity_um_per_s{0, 0, 0};  ///< sphere centre / box / mesh translation (dynamic: at t = 0)
  Vec3f normal{0, 0, 1};             ///< plane: n . x >= offset
  float offset_um = 0;
  Vec3f min_um{0, 0, 0}, max_um{0, 0, 0};  ///< box
  std::uint32_t mesh = 0;                  ///< mesh: index into Model::meshes
  float band_um = 1;  ///< mesh: particles within r + band of the surface are tested (tunnelling)
  bool dynamic = false;  ///< sphere or box: a rigid body moved by gravity and particle contacts
  float mass_pg = 0;     ///< dynamic body mass (> 0)

  /// Sphere radius at time t.
  [[nodiscard]] float sphere_radius_at(double t_s) const;
};

/// A morphogen grid: values are amounts per voxel, diffused with zero-flux boundaries.
struct FieldSpec {
  std::string name;
  Vec3f origin_um{0, 0, 0};  ///< centre of voxel (0, 0, 0)
  float spacing_um = 5;
  std::array<int, 3> dims{16, 16, 16};
  float diffusion_um2_per_s = 10;
  float decay_per_s = 0;
  float production_per_s = 0;  ///< zero-order source: amount per voxel per second, everywhere
};

/// No field (e.g. a reaction without a product).
inline constexpr std::uint32_t kNoField = 0xffffffffu;

/// A mass-action reaction between two fields on one grid, a + b -> product, at the rate
/// rate_per_amount_s * [a] * [b] (amount per voxel per second; [x] is an amount per voxel).
/// Every unit reacted removes one unit of a and one of b and adds one unit of the product.
struct Reaction {
  std::uint32_t a = 0, b = 0;        ///< indices into Model::fields, a != b
  std::uint32_t product = kNoField;  ///< index into Model::fields, or kNoField (a and b vanish)
  float rate_per_amount_s = 0;       ///< k, per (amount per voxel) per second
};

/// A cell of the initial population (a scene's cell list, or later a stored simulation state).
struct InitialCell {
  std::uint32_t type = 0;
  Vec3f position_um{0, 0, 0};
  Vec3f velocity_um_per_s{0, 0, 0};
  float radius_um = 0;  ///< 0: the type's radius
};

/// A read-only grey-value volume (a state's processed scan) that behaviour graphs sample at a
/// cell's centre (the `grey` node). Axis-aligned: voxel (i, j, k) is centred at origin_um +
/// (i, j, k) * spacing_um; values x fastest.
struct GreyVolume {
  Vec3f origin_um{0, 0, 0};
  Vec3f spacing_um{1, 1, 1};
  std::array<int, 3> dims{0, 0, 0};
  std::vector<float> value;
  /// Trilinear between voxel centres, the edge voxels' value out to the volume's faces, 0 beyond.
  [[nodiscard]] float sample(Vec3f p_um) const;
};

/// Smallest world (particles) that the periodic spatial sort reorders (Model::sort_every_steps).
inline constexpr std::size_t kSortMinParticles = 8192;

/// Everything that does not change while stepping.
struct Model {
  double dt_s = 1.0 / 60.0;
  int substeps = 8;
  Vec3f gravity_um_per_s2{0, 0, 0};
  float damping_per_s = 2;            ///< velocity damping by the medium, v *= exp(-c h)
  float scene_unit_um = 0.2f;         ///< micrometres per Table 1 scene unit
  float max_edge_stiffness = 1e8f;    ///< pg/s^2: shell edge stiffness at Table 1 stiffness 1
  float volume_compliance = 0;        ///< um^3/(pg um s^-2): 0 = incompressible cytoplasm
  float cohesion_compliance = 1e-7f;  ///< XPBD alpha of a bond, um / (pg um s^-2)
  float contact_margin_um = 0.5f;     ///< contact candidates are gathered once per step with it
  /// Largest speed a contact correction may give a particle in one substep (um/s; 0: no
  /// limit). The contact projection removes an overlap in one substep and v = (x - p)/h turns
  /// the jump into a speed, so deeply overlapping cells (centre-based cells placed at a spacing
  /// below their diameter) would otherwise fly apart; with a limit they separate over several
  /// substeps (as PhysX's max depenetration velocity).
  float max_depenetration_um_per_s = 0;
  /// Capacity reserved up front (no allocation while stepping).
  std::uint32_t max_cells = kDefaultModelMaxCells;
  /// Every this many steps (0: never) the cells are re-sorted by type, then in space (row-major
  /// order of their centres on a grid of a cell diameter), so that neighbours stay near in
  /// memory as cells move and divide; only worlds of at least kSortMinParticles particles, which
  /// no longer fit in a core's cache. Dense cell indices change then; handles do not.
  std::uint32_t sort_every_steps = 16;
  std::uint64_t seed = 1;
  std::vector<ShellTemplate> shells;
  std::vector<CellType> types;
  std::vector<Collider> colliders;
  std::vector<CollisionMesh> meshes;  ///< triangle meshes of kMesh colliders
  std::vector<FieldSpec> fields;
  std::vector<Reaction> reactions;  ///< applied in this order after diffusion, every step
  std::vector<InitialCell> cells;
  /// The grey values that `grey` nodes read (null: they read 0). Shared, never written: worlds,
  /// copies of the model and evaluations of the optimiser read one scan.
  std::shared_ptr<const GreyVolume> grey;
  /// The behaviours the types may use (a copy of the registry the scene was compiled with).
  std::vector<Behaviour> behaviours = BehaviourRegistry::builtin().all();

  // Compiled by compile_model.
  std::uint32_t attribute_stride = 0;  ///< attributes per cell (max over types)
  /// behaviour_slot[type * behaviours.size() + b]: the type's instance of behaviour b, or -1.
  std::vector<std::int32_t> behaviour_slot;

  /// The type's instance of the named behaviour, or nullptr.
  [[nodiscard]] const BehaviourInstance* instance(std::uint32_t type, std::string_view name) const;
  [[nodiscard]] BehaviourInstance* instance(std::uint32_t type, std::string_view name);
};

/// Enables behaviour `name` of `registry`-compiled model for `type` with default parameters
/// (or returns the existing instance), for programmatic users; call compile_model afterwards.
/// nullptr when the model has no such behaviour.
BehaviourInstance* enable_behaviour(Model& model, std::uint32_t type, std::string_view name);

/// Fills the compiled members of every type and builds the shell templates the types need.
/// compile (spec.hpp) calls it; programmatic users call it after editing a Model's types.
/// Errors: more than kMaxColliders colliders, a behaviour instance out of range.
[[nodiscard]] Expected<void> compile_model(Model& model);

}  // namespace boodle::sim
