#pragma once
/// A world from a stored simulation state: the state's virtual cells (placed by hand or by the
/// population rule, see population/ and store/) join a scene. Types are matched by name; a
/// stored type the scene does not define is added with the stored radius and particle count,
/// and its stored behaviour parameters (Table 1 keys and "behaviours", as in a scene's
/// cell_types entry). The merged spec is then compiled as usual, so every value is validated.

#include <nlohmann/json.hpp>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "boodle/core/error.hpp"
#include "boodle/sim/model.hpp"
#include "boodle/sim/spec.hpp"

namespace boodle::sim {

/// A stored cell type (population::CellType, without the store dependency).
struct StateCellType {
  std::string name;
  double radius_um = 0;
  std::uint32_t particles = 64;
  nlohmann::json parameters = nlohmann::json::object();  ///< extra cell_types keys
};

/// A stored cell.
struct StateCell {
  std::string type;
  Vec3f position_um{0, 0, 0};  ///< LPS um, the scan's frame
  float radius_um = 0;         ///< 0: the type's radius
};

/// Returns `scene` with the state's types (those it lacks, each read with read_cell_type_spec
/// from its stored parameters) and cells appended. `where` names the state in errors
/// ("project P, state S"). Cells of a type the scene defines take the scene's radius; cells of
/// a stored type keep their stored radius. Errors: a cell of an unknown type, stored parameters
/// that are not an object, redefine name/radius_um/particles, or are not cell_types keys.
[[nodiscard]] Expected<SceneSpec> spec_with_state(SceneSpec scene,
                                                  std::span<const StateCellType> types,
                                                  std::span<const StateCell> cells,
                                                  std::string_view where,
                                                  const BehaviourRegistry* behaviours = nullptr);

/// Keeps the cells inside `surface` (um, outward counter-clockwise triangles, e.g. a stored
/// state's tissue surface): appended to `scene` as an inside mesh collider, which compile checks
/// (a closed surface, the collider limit) and builds.
void add_surface_collider(SceneSpec& scene, MeshFile surface);

/// A stored state's world description: spec_with_state, plus the tissue surface as an inside
/// mesh collider when `tissue` is given, then compile. An error of the tissue collider says so.
[[nodiscard]] Expected<Model> compile_with_state(
    SceneSpec scene, std::span<const StateCellType> types, std::span<const StateCell> cells,
    std::string_view where, std::optional<MeshFile> tissue, const CompileOptions& options = {});

/// The JSON form of spec_with_state (kept for JSON callers): returns `scene` with the state's types
/// (those it lacks) and cells appended. `where` names the state in errors ("project P, state S").
/// Cells of a type the scene defines take the scene's radius; cells of a stored type keep their
/// stored radius. Errors: a cell of an unknown type, stored parameters that are not an object or
/// that redefine name/radius_um/particles.
[[nodiscard]] Expected<nlohmann::json> scene_with_state(nlohmann::json scene,
                                                        std::span<const StateCellType> types,
                                                        std::span<const StateCell> cells,
                                                        std::string_view where);

}  // namespace boodle::sim
