#pragma once
/// A world from a stored simulation state: the state's virtual cells (placed by hand or by the
/// population rule, see population/ and store/) join a scene. Types are matched by name; a
/// stored type the scene does not define is added with the stored radius and particle count,
/// and its stored behaviour parameters (Table 1 keys and "behaviours", as in a scene's
/// cell_types entry). The merged scene is then compiled as usual, so every value is validated.

#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <string_view>

#include "boodle/core/error.hpp"
#include "boodle/sim/model.hpp"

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

/// Returns `scene` with the state's types (those it lacks) and cells appended. `where` names the
/// state in errors ("project P, state S"). Cells of a type the scene defines take the scene's
/// radius; cells of a stored type keep their stored radius. Errors: a cell of an unknown type, stored parameters
/// that are not an object or that redefine name/radius_um/particles.
[[nodiscard]] Expected<nlohmann::json> scene_with_state(nlohmann::json scene,
                                                        std::span<const StateCellType> types,
                                                        std::span<const StateCell> cells,
                                                        std::string_view where);

}  // namespace boodle::sim
