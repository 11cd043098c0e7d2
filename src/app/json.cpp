#include "boodle/app/json.hpp"

namespace boodle::app {

using nlohmann::json;

json to_json(const ImportResult& r) {
  const auto& o = r.outcome;
  json j = scans::stats_to_json(o.stats);
  j["cached"] = o.cached;
  j["already_present"] = o.already_present;
  j["cache_key"] = o.cache_key;
  j["content_hash"] = o.content_hash;
  j["scan_id"] = o.scan_id;
  j["state_id"] = o.state_id;
  j["series"] = r.series;
  j["index"] = r.index;
  j["seconds"] = o.seconds;
  return j;
}

json to_json(const ExportScanResult& r) {
  json files = json::array();
  for (const auto& f : r.files) files.push_back(f.string());
  return {{"files", files}};
}

json to_json(const store::LandmarkSetInfo& i) {
  return {{"name", i.name},
          {"landmarks", i.landmark_count},
          {"undo_depth", i.undo_depth},
          {"redo_depth", i.redo_depth},
          {"updated_utc", i.updated_utc}};
}

json to_json(const LandmarkSetList& list) {
  json j = json::array();
  for (const auto& i : list.sets) j.push_back(to_json(i));
  return j;
}

json to_json(const LandmarkSetResult& r) {
  json j = landmarks::to_json(r.set);
  j["warnings"] = r.warnings;
  return j;
}

json to_json(const LandmarkEditResult& r) {
  return {{"set", landmarks::to_json(r.outcome.set)},
          {"undo_depth", r.outcome.undo_depth},
          {"redo_depth", r.outcome.redo_depth},
          {"changed", r.changed},
          {"warnings", r.warnings}};
}

json to_json(const SelectionResult& r) { return store::to_json(r.info); }

json to_json(const SelectionList& list) {
  json j = json::array();
  for (const auto& i : list.selections) j.push_back(store::to_json(i));
  return j;
}

json to_json(const LoadedSelection& loaded) {
  const auto& s = loaded.selection;
  json j = store::to_json(store::SelectionInfo{s.name, s.landmark_set, s.spec, s.stats,
                                               s.updated_utc});
  j["voxels"] = s.result.voxels;
  return j;
}

json to_json(const PopulateResult& r) {
  return {{"selection", r.selection},
          {"cells", r.ids.size()},
          {"per_type", r.per_type},
          {"assigned_voxels", r.assigned_voxels},
          {"skipped_voxels", r.skipped_voxels},
          {"covered", r.covered},
          {"gather_radius_um", r.gather_radius_um},
          {"expected_cells", r.expected_cells},
          {"seed", r.seed}};
}

json to_json(const PopulationPreview& p) {
  json j = to_json(p.summary);
  j["cells"] = p.population.cells.size();
  json cells = json::array();
  for (const auto& c : p.population.cells)
    cells.push_back({{"type", c.type},
                     {"position_um", {c.position_um.x(), c.position_um.y(), c.position_um.z()}}});
  j["preview_cells"] = std::move(cells);
  j["cell_types"] = to_json(CellTypeList{p.summary.state_name, p.cell_types});
  return j;
}

json to_json(const PlaceCellResult& r) { return store::to_json(r.cell); }

json to_json(const RemoveCellsResult& r) { return {{"removed", r.removed}}; }

json to_json(const CellList& list) {
  json j = json::array();
  for (const auto& c : list.cells) j.push_back(store::to_json(c));
  return j;
}

json to_json(const CellTypeList& list) {
  // The types as the rules file writes them (population owns that encoding).
  json j = json::array();
  for (const auto& t : list.types) j.push_back(population::to_json(t));
  return j;
}

json to_json(const demo::DemoResult& r) {
  json stages = json::array();
  for (const auto& s : r.stages) {
    json& row = stages.emplace_back(json::object());
    row["index"] = s.stage.index;
    row["import"] = to_json(ImportResult{s.import, std::string(demo::kSeries), s.stage.index});
    row["landmarks"] = s.landmarks;
    row["landmark_warnings"] = s.landmark_warnings;
    row["near"] = store::to_json(s.near);
    row["expected_cells"] = s.stage.expected_cells;
    row["tissue_volume_um3"] = s.stage.tissue_volume_um3;
  }
  json j = {{"project", r.project_dir.string()}, {"phantom", r.phantom_dir.string()},
            {"phantom_reused", r.phantom_reused}, {"stages", stages},
            {"formula_radius_um", r.formula_radius_um}, {"cell_radius_um", r.cell_radius_um},
            {"expected_cells", r.expected_cells}, {"tissue_voxels", r.tissue_voxels},
            {"cells_per_type", r.cells_per_type}, {"cells", r.cells}};
  return j;
}

json to_json(const SimulateResult& r) {
  return {{"steps", r.steps},
          {"wall_s", r.wall_s},
          {"physics_s", r.physics_s},
          {"steps_per_s", r.steps_per_s},
          {"particle_substeps_per_s", r.particle_substeps_per_s},
          {"cells", r.cells},
          {"particles", r.particles},
          {"bonds", r.bonds},
          {"divisions", r.divisions},
          {"deaths", r.deaths},
          {"state_hash", r.state_hash},
          {"stats_csv", r.stats_csv.string()},
          {"pvd", r.pvd ? json(r.pvd->string()) : json(nullptr)}};
}

}  // namespace boodle::app
