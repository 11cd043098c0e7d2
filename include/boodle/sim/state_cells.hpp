#pragma once
/// A world from a stored simulation state: the state's virtual cells (placed by hand or by the
/// population rule, see population/ and store/) join a scene. Types are matched by name; a
/// stored type the scene does not define is added (app::stored_type_spec reads it, with its
/// stored radius, particle count and behaviour parameters, as a scene's cell_types entry). The
/// merged spec is then compiled as usual, so every value is validated.

#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "boodle/core/error.hpp"
#include "boodle/sim/model.hpp"
#include "boodle/sim/spec.hpp"

namespace boodle::sim {

/// Returns `scene` with the state's types (those whose name it lacks; the caller reads each from
/// its stored form with read_cell_type_spec, see app::stored_type_spec) and cells appended.
/// `where` names the state in errors ("project P, state S"). Cells of a type the scene defines
/// take the scene's radius; cells of a stored type keep their own radius. Errors: a cell of a type
/// neither the scene nor `types` defines.
[[nodiscard]] Expected<SceneSpec> spec_with_state(SceneSpec scene,
                                                  std::span<const CellTypeSpec> types,
                                                  std::span<const CellSpec> cells,
                                                  std::string_view where);

/// Keeps the cells inside `surface` (um, outward counter-clockwise triangles, e.g. a stored
/// state's tissue surface): appended to `scene` as an inside mesh collider, which compile checks
/// (a closed surface, the collider limit) and builds.
void add_surface_collider(SceneSpec& scene, MeshFile surface);

/// spec_with_state, plus the tissue surface as an inside mesh collider (the spec's last) when
/// `tissue` is given: the spec compile_with_state compiles, for callers that edit it first (the
/// optimiser writes each genome into it).
[[nodiscard]] Expected<SceneSpec> spec_with_state_and_tissue(SceneSpec scene,
                                                             std::span<const CellTypeSpec> types,
                                                             std::span<const CellSpec> cells,
                                                             std::string_view where,
                                                             std::optional<MeshFile> tissue);
/// compile; with `tissue` (the spec's last collider is the tissue surface), an error of that
/// collider says so.
[[nodiscard]] Expected<Model> compile_state_spec(const SceneSpec& spec, bool tissue,
                                                 const CompileOptions& options = {});

/// A stored state's world description: spec_with_state, plus the tissue surface as an inside
/// mesh collider when `tissue` is given, then compile. An error of the tissue collider says so.
[[nodiscard]] Expected<Model> compile_with_state(
    SceneSpec scene, std::span<const CellTypeSpec> types, std::span<const CellSpec> cells,
    std::string_view where, std::optional<MeshFile> tissue, const CompileOptions& options = {});

}  // namespace boodle::sim
