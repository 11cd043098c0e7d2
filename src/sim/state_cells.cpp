#include "boodle/sim/state_cells.hpp"

#include <set>


namespace boodle::sim {

namespace {

Error unknown_type(std::string_view where, std::size_t cell, const std::string& type) {
  return make_error(ErrorCode::kInvalidArgument,
                    std::string(where) + ", cell " + std::to_string(cell),
                    "has type '" + type + "', which neither the scene nor the state defines",
                    "a type of /cell_types or of the state");
}

}  // namespace

Expected<SceneSpec> spec_with_state(SceneSpec scene, std::span<const CellTypeSpec> types,
                                    std::span<const CellSpec> cells, std::string_view where) {
  std::set<std::string> known;
  for (const CellTypeSpec& t : scene.cell_types) known.insert(t.name);
  const std::set<std::string> scene_defined = known;
  for (const CellTypeSpec& t : types) {
    if (!known.insert(t.name).second) continue;
    scene.cell_types.push_back(t);
  }
  for (std::size_t i = 0; i < cells.size(); ++i) {
    if (!known.count(cells[i].type)) return unknown_type(where, i, cells[i].type);
    CellSpec cell = cells[i];
    // A type the scene defines keeps the scene's radius (the stored one is the population
    // rule's gather radius); stored types keep each cell's stored radius.
    if (scene_defined.count(cell.type)) cell.radius_um = 0;
    scene.cells.push_back(std::move(cell));
  }
  return scene;
}

void add_surface_collider(SceneSpec& scene, MeshFile surface) {
  ColliderSpec c;
  c.kind = ColliderKind::kMesh;
  c.inside = true;
  c.mesh = std::move(surface);
  scene.colliders.push_back(std::move(c));
}

Expected<SceneSpec> spec_with_state_and_tissue(SceneSpec scene,
                                               std::span<const CellTypeSpec> types,
                                               std::span<const CellSpec> cells,
                                               std::string_view where,
                                               std::optional<MeshFile> tissue) {
  auto spec = spec_with_state(std::move(scene), types, cells, where);
  if (!spec) return spec.error();
  if (tissue) add_surface_collider(*spec, std::move(*tissue));
  return spec;
}

Expected<Model> compile_state_spec(const SceneSpec& spec, bool tissue,
                                   const CompileOptions& options) {
  auto model = compile(spec, options);
  if (!model && tissue && !spec.colliders.empty()) {
    const std::string tissue_at =
        spec.origin + "#/colliders/" + std::to_string(spec.colliders.size() - 1);
    Error e = model.error();
    if (e.where.rfind(tissue_at, 0) == 0 || e.where == spec.origin + "#/colliders")
      e.what = "the tissue surface collider: " + e.what;
    return e;
  }
  return model;
}

Expected<Model> compile_with_state(SceneSpec scene, std::span<const CellTypeSpec> types,
                                   std::span<const CellSpec> cells, std::string_view where,
                                   std::optional<MeshFile> tissue, const CompileOptions& options) {
  const bool has_tissue = tissue.has_value();
  auto spec = spec_with_state_and_tissue(std::move(scene), types, cells, where, std::move(tissue));
  if (!spec) return spec.error();
  return compile_state_spec(*spec, has_tissue, options);
}

}  // namespace boodle::sim
