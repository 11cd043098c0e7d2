#include "boodle/sim/state_cells.hpp"

#include <set>

#include "boodle/sim/scene.hpp"

namespace boodle::sim {

namespace {

/// The scene cell_types entry of a stored type: its name, particles and radius plus its stored
/// parameters (cell_types keys).
Expected<nlohmann::json> stored_type_entry(const StateCellType& t, std::string_view where) {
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
  return entry;
}

Error unknown_type(std::string_view where, std::size_t cell, const std::string& type) {
  return make_error(ErrorCode::kInvalidArgument,
                    std::string(where) + ", cell " + std::to_string(cell),
                    "has type '" + type + "', which neither the scene nor the state defines",
                    "a type of /cell_types or of the state");
}

}  // namespace

Expected<nlohmann::json> scene_with_state(nlohmann::json scene,
                                          std::span<const StateCellType> types,
                                          std::span<const StateCell> cells,
                                          std::string_view where) {
  using json = nlohmann::json;
  if (!scene.is_object())
    return make_error(ErrorCode::kInvalidArgument, "scene", "is not a JSON object",
                      "a scene document (docs/model.md)");
  json& scene_types = scene["cell_types"];
  if (scene_types.is_null()) scene_types = json::array();
  if (!scene_types.is_array())
    return make_error(ErrorCode::kInvalidArgument, "scene#/cell_types", "is not an array",
                      "an array of cell types");
  std::set<std::string> known, scene_defined;
  for (const json& t : scene_types) {
    if (t.is_object() && t.contains("name") && t["name"].is_string())
      known.insert(t["name"].get<std::string>());
  }
  scene_defined = known;
  for (const StateCellType& t : types) {
    if (known.count(t.name)) continue;
    auto entry = stored_type_entry(t, where);
    if (!entry) return entry.error();
    scene_types.push_back(std::move(*entry));
    known.insert(t.name);
  }
  json& scene_cells = scene["cells"];
  if (scene_cells.is_null()) scene_cells = json::array();
  if (!scene_cells.is_array())
    return make_error(ErrorCode::kInvalidArgument, "scene#/cells", "is not an array",
                      "an array of cells");
  for (std::size_t i = 0; i < cells.size(); ++i) {
    const StateCell& c = cells[i];
    if (!known.count(c.type)) return unknown_type(where, i, c.type);
    json cell = {{"type", c.type},
                 {"position_um", {c.position_um[0], c.position_um[1], c.position_um[2]}}};
    // A type the scene defines keeps the scene's radius (the stored one is the population
    // rule's gather radius); stored types keep each cell's stored radius.
    if (c.radius_um > 0 && !scene_defined.count(c.type)) cell["radius_um"] = c.radius_um;
    scene_cells.push_back(std::move(cell));
  }
  return scene;
}

}  // namespace boodle::sim

namespace boodle::sim {

Expected<SceneSpec> spec_with_state(SceneSpec scene, std::span<const StateCellType> types,
                                    std::span<const StateCell> cells, std::string_view where,
                                    const BehaviourRegistry* behaviours) {
  std::set<std::string> known, scene_defined;
  for (const CellTypeSpec& t : scene.cell_types) known.insert(t.name);
  scene_defined = known;
  for (const StateCellType& t : types) {
    if (known.count(t.name)) continue;
    auto entry = stored_type_entry(t, where);
    if (!entry) return entry.error();
    auto type = read_cell_type_spec(*entry, std::string(where) + ", cell type '" + t.name + "'",
                                    behaviours);
    if (!type) return type.error();
    scene.cell_types.push_back(std::move(*type));
    known.insert(t.name);
  }
  for (std::size_t i = 0; i < cells.size(); ++i) {
    const StateCell& c = cells[i];
    if (!known.count(c.type)) return unknown_type(where, i, c.type);
    CellSpec cell;
    cell.type = c.type;
    cell.position_um = {c.position_um[0], c.position_um[1], c.position_um[2]};
    // A type the scene defines keeps the scene's radius (the stored one is the population
    // rule's gather radius); stored types keep each cell's stored radius.
    if (c.radius_um > 0 && !scene_defined.count(c.type)) cell.radius_um = c.radius_um;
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

Expected<Model> compile_with_state(SceneSpec scene, std::span<const StateCellType> types,
                                   std::span<const StateCell> cells, std::string_view where,
                                   std::optional<MeshFile> tissue, const CompileOptions& options) {
  auto spec = spec_with_state(std::move(scene), types, cells, where, options.behaviours);
  if (!spec) return spec.error();
  const std::string tissue_at =
      spec->origin + "#/colliders/" + std::to_string(spec->colliders.size());
  if (tissue) add_surface_collider(*spec, std::move(*tissue));
  auto model = compile(*spec, options);
  if (!model && tissue) {
    Error e = model.error();
    if (e.where.rfind(tissue_at, 0) == 0 || e.where == spec->origin + "#/colliders")
      e.what = "the tissue surface collider: " + e.what;
    return e;
  }
  return model;
}

}  // namespace boodle::sim
