#include "boodle/app/cells.hpp"

#include "boodle/scans/scans.hpp"

namespace boodle::app {
namespace {

constexpr std::string_view kPopulate = "populate";

// The request's rules without a graph: given, read from a file, or one type from the flags.
Expected<population::PopulationRules> base_rules_of(const PopulateRequest& r) {
  if (r.rules) {
    if (auto v = population::validate(*r.rules, "rules"); !v) return v.error();
    return *r.rules;
  }
  if (!r.rules_file.empty()) return population::read_rules(r.rules_file);
  auto rules = population::single_type_rules(r.radius_um, r.type, r.particles);
  if (auto v = population::validate(rules, "--radius/--type"); !v) return v.error();
  return rules;
}

// The request's rules, with its population-rule graph when it has one (checked here, so a bad
// graph fails before the scan is read).
Expected<population::PopulationRules> rules_of(const PopulateRequest& r) {
  auto rules = base_rules_of(r);
  if (!rules) return rules;
  if (r.rules_graph) {
    rules->graph = *r.rules_graph;
  } else if (!r.rules_graph_file.empty()) {
    auto g = sim::read_graph_file(r.rules_graph_file);
    if (!g) return g.error();
    rules->graph = std::move(*g);
  }
  if (rules->graph) {
    if (auto p = population::compile_rules(*rules); !p) return p.error();
  }
  return rules;
}

// The rules of a hand-placed cell: the stored type, or a new one made by `radius_um`.
Expected<population::PopulationRules> place_rules(const OpenState& s, const PlaceCellRequest& r) {
  auto stored_types = s.project.cell_types(s.state.id);
  if (!stored_types) return stored_types.error();
  population::PopulationRules rules;
  for (const auto& t : *stored_types)
    if (t.name == r.type) rules.cell_types.push_back(t);
  if (r.radius_um) {
    // Parameters are an empty object, not null: the store reads a type's parameters back as an
    // object (null made the state's types unreadable, e.g. for `boodle simulate`).
    if (rules.cell_types.empty())
      rules.cell_types.push_back({r.type, *r.radius_um, r.particles, nlohmann::json::object()});
    rules.cell_types.front().radius_um = *r.radius_um;
  }
  if (rules.cell_types.empty())
    return make_error(ErrorCode::kNotFound, "--type", "no cell type '" + r.type + "' in " + s.name,
                      "a type from 'boodle cells list', or --radius R to make one");
  return rules;
}

// A population of the request's selection and its summary (without ids), before storing.
struct Populated {
  PopulateResult summary;
  population::Population population;
  population::PopulationRules rules;
};

Expected<Populated> populate_state(const OpenState& s, const PopulateRequest& r,
                                   Progress* progress) {
  if (r.selection.empty())
    return make_error(ErrorCode::kInvalidArgument, "--selection", "missing",
                      "a stored selection (see boodle select list)");
  auto rules = rules_of(r);
  if (!rules) return rules.error();
  auto sel = s.project.load_selection(s.state.id, r.selection);
  if (!sel) return sel.error();
  if (sel->result.empty())
    return make_error(ErrorCode::kInvalidArgument, "selection '" + r.selection + "' of " + s.name,
                      "the selection is empty, so no cells were placed",
                      "a selection with at least one voxel");
  auto scan = state_scan(s, r.state, r.cache);
  if (!scan) return scan.error();
  if (auto c = check_stop(progress, kPopulate, "populating"); !c) return c.error();
  population::PopulateOptions options;
  options.seed = r.seed;
  options.target_count = r.count;
  auto placed = population::populate((*scan)->cloud, sel->result, *rules, options);
  if (!placed) return placed.error();
  Populated out{{}, std::move(placed->population), std::move(*rules)};
  PopulateResult& sum = out.summary;
  sum.state_name = s.name;
  sum.selection = r.selection;
  for (const auto& c : out.population.cells) ++sum.per_type[c.type];
  sum.assigned_voxels = placed->assigned_voxels;
  sum.skipped_voxels = placed->skipped_voxels;
  sum.covered = placed->covered;
  sum.gather_radius_um = out.rules.gather_radius();
  sum.expected_cells = population::expected_cell_count(
      static_cast<double>(sel->result.size()) * (*scan)->grey.geometry.voxel_volume_um3(),
      sum.gather_radius_um);
  sum.seed = r.seed;
  return out;
}

}  // namespace

Expected<StoredPopulation> store_population(store::Project& project, std::int64_t state_id,
                                            const population::PopulationRules& rules,
                                            const population::Population& population,
                                            const std::string& selection, bool replace) {
  StoredPopulation out;
  std::vector<store::StoredCell> cells;
  cells.reserve(population.cells.size());
  for (const auto& c : population.cells) {
    const auto* t = rules.find(c.type);
    cells.push_back({0, c, t->radius_um, t->particles, selection});
    ++out.per_type[c.type];
  }
  auto ids = project.add_cells(state_id, rules.cell_types, cells,
                               replace ? std::optional<std::string>(selection) : std::nullopt);
  if (!ids) return ids.error();
  out.ids = std::move(*ids);
  return out;
}

Expected<PopulateResult> populate_selection(const PopulateRequest& r, Progress* progress) {
  auto s = open_state(r.state);
  if (!s) return s.error();
  auto placed = populate_state(*s, r, progress);
  if (!placed) return placed.error();
  // Repopulating a selection replaces its automatic cells, unless `keep`.
  if (auto c = check_stop(progress, kPopulate, "storing the cells"); !c) return c.error();
  auto stored = store_population(s->project, s->state.id, placed->rules, placed->population,
                                 r.selection, !r.keep);
  if (!stored) return stored.error();
  placed->summary.ids = std::move(stored->ids);
  return std::move(placed->summary);
}

Expected<PopulationPreview> preview_population(const PopulateRequest& r, Progress* progress) {
  auto s = open_state(r.state);
  if (!s) return s.error();
  auto placed = populate_state(*s, r, progress);
  if (!placed) return placed.error();
  return PopulationPreview{std::move(placed->summary), std::move(placed->population),
                           std::move(placed->rules.cell_types)};
}

Expected<PlaceCellResult> place_cell(const PlaceCellRequest& r) {
  auto s = open_state(r.state);
  if (!s) return s.error();
  if (r.type.empty())
    return make_error(ErrorCode::kInvalidArgument, "--type", "missing", "a cell type name");
  auto rules = place_rules(*s, r);
  if (!rules) return rules.error();
  Expected<population::PlacedCell> cell =
      make_error(ErrorCode::kInvalidArgument, "cells place", "no position", "--at x,y,z or --voxel I");
  if (r.voxel) {
    auto scan = scans::load_scan(s->project, r.state.series, r.state.index);
    if (!scan) return scan.error();
    cell = population::place_cell_at_voxel(scan->cloud, *r.voxel, *rules, r.type);
  } else if (r.at_um) {
    cell = population::place_cell(*rules, r.type, *r.at_um);
  }
  if (!cell) return cell.error();
  const auto& t = rules->cell_types.front();
  store::StoredCell stored{0, *cell, t.radius_um, t.particles, ""};
  auto ids = s->project.add_cells(s->state.id, rules->cell_types, {stored});
  if (!ids) return ids.error();
  stored.id = ids->front();
  return PlaceCellResult{s->name, std::move(stored)};
}

Expected<RemoveCellsResult> remove_cells(const RemoveCellsRequest& r) {
  auto s = open_state(r.state);
  if (!s) return s.error();
  Expected<std::size_t> n = std::size_t{0};
  if (r.all) {
    n = s->project.clear_cells(s->state.id);
  } else if (!r.selection.empty()) {
    n = s->project.clear_cells(s->state.id, r.selection);
  } else if (!r.ids.empty()) {
    n = s->project.remove_cells(s->state.id, r.ids);
  } else {
    return make_error(ErrorCode::kInvalidArgument, "cells remove", "which cells?",
                      "--id 3,4,5, --selection S or --all");
  }
  if (!n) return n.error();
  return RemoveCellsResult{s->name, *n};
}

Expected<CellList> list_cells(const ListCellsRequest& r) {
  auto s = open_state(r.state);
  if (!s) return s.error();
  auto cells = s->project.load_cells(s->state.id);
  if (!cells) return cells.error();
  CellList out;
  out.state_name = s->name;
  for (auto& c : *cells) {
    if (!r.type.empty() && c.cell.type != r.type) continue;
    ++out.per_type[c.cell.type];
    out.cells.push_back(std::move(c));
  }
  return out;
}

Expected<CellTypeList> list_cell_types(const StateRef& ref) {
  return on_state<CellTypeList>(ref,
                                [](const OpenState& s) { return s.project.cell_types(s.state.id); });
}

}  // namespace boodle::app
