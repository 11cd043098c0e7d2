// What a user adds to a simulation state (schema v2): landmark sets with their undo log,
// selections and virtual cells. Each public call is one SQLite transaction, opened by with_state().

#include <sqlite3.h>

#include <algorithm>
#include <cassert>
#include <nlohmann/json.hpp>
#include <string>
#include <type_traits>
#include <utility>

#include "access.hpp"
#include "boodle/store/project.hpp"
#include "selection_blob.hpp"
#include "sqlite.hpp"

namespace boodle::store {

using detail::ProjectAccess;
using nlohmann::json;
using sql::Statement;
using sql::Transaction;

namespace {

std::string in_quotes(std::string_view name) { return "'" + std::string(name) + "'"; }

// `err` with `where` put in front of its own where (which is relative to the object it names).
Error located(Error err, const std::string& where) {
  err.where = where + (err.where.empty() ? "" : ": " + err.where);
  return err;
}

// "series #index" of a state, or kNotFound.
Expected<std::string> state_name(sqlite3* db, std::int64_t state_id, const std::string& where) {
  auto row = sql::first_row(db,
                            "SELECT se.name, st.idx FROM states st JOIN series se ON se.id = "
                            "st.series_id WHERE st.id = ?1",
                            where, state_id);
  if (!row) return row.error();
  if (!*row) {
    return make_error(ErrorCode::kNotFound, where,
                      "no simulation state with id " + std::to_string(state_id),
                      "a state made by 'boodle import'");
  }
  return (*row)->column_text(0) + " #" + std::to_string((*row)->column_int64(1));
}

// One state-data call: its transaction is open and its state exists. Every state-data table is
// keyed by state_id, so prepare() and run() bind ?1 to it and the caller's values to ?2, ?3, ...
struct StateScope {
  sqlite3* db = nullptr;
  std::int64_t id = 0;
  std::string name;  // "series #index", which starts every message's where

  // Where for an object of the state, e.g. "chick #3, landmark set 'anatomy'".
  [[nodiscard]] std::string about(std::string_view kind, std::string_view object) const {
    return name + ", " + std::string(kind) + " " + in_quotes(object);
  }
  template <class... Values>
  [[nodiscard]] Expected<Statement> prepare(std::string_view sql, const std::string& where,
                                            const Values&... values) const {
    auto stmt = Statement::prepare(db, sql, where);
    if (stmt) stmt->bind_all(id, values...);
    return stmt;
  }
  template <class... Values>
  [[nodiscard]] Expected<std::optional<Statement>> first_row(std::string_view sql,
                                                             const std::string& where,
                                                             const Values&... values) const {
    return sql::first_row(db, sql, where, id, values...);
  }
  template <class... Values>
  [[nodiscard]] Expected<void> run(std::string_view sql, const std::string& where,
                                   const Values&... values) const {
    return sql::run(db, sql, where, id, values...);
  }
  // Rows the last statement changed (DELETE of a named object: 0 means it was not there).
  [[nodiscard]] int changes() const { return sqlite3_changes(db); }
};

// Runs `body(StateScope&)` in one transaction on state `state_id` (sql::in_transaction): the
// state is looked up first (kNotFound, the same from every method, when absent).
template <class Body>
auto with_state(const Project& project, std::int64_t state_id, Transaction::Kind kind, Body&& body)
    -> std::invoke_result_t<Body&, StateScope&> {
  sqlite3* db = ProjectAccess::db(project);
  const std::string base = project.catalogue_path().string();
  return sql::in_transaction(db, kind, base, [&]() -> std::invoke_result_t<Body&, StateScope&> {
    auto state = state_name(db, state_id, base);
    if (!state) return state.error();
    StateScope scope{db, state_id, std::move(*state)};
    return body(scope);
  });
}

constexpr auto kRead = Transaction::Kind::kRead;
constexpr auto kWrite = Transaction::Kind::kWrite;

Expected<json> parse_json(const std::string& text, const std::string& where) {
  json j = json::parse(text, nullptr, false);
  if (j.is_discarded()) {
    return make_error(ErrorCode::kFormat, where, "stored JSON does not parse", "valid JSON");
  }
  return j;
}

Expected<std::vector<std::string>> names_in(const StateScope& state, std::string_view table,
                                            const std::string& where) {
  return sql::collect<std::string>(
      state.prepare("SELECT name FROM " + std::string(table) + " WHERE state_id = ?1 ORDER BY name",
                    where),
      [](const Statement& row) { return row.column_text(0); });
}

// kNotFound for object `name` of `kind` stored in `table`, listing the names the state has.
Error missing_name(const StateScope& state, std::string_view table, std::string_view kind,
                   std::string_view name) {
  auto names = names_in(state, table, state.name);
  std::string list;
  if (names) {
    for (const auto& n : *names) list += (list.empty() ? "" : ", ") + n;
  }
  return make_error(
      ErrorCode::kNotFound, state.name, "no " + std::string(kind) + " " + in_quotes(name),
      list.empty() ? std::string("none stored in this state yet") : "one of: " + list);
}

Error missing_set(const StateScope& state, std::string_view name) {
  return missing_name(state, "landmark_sets", "landmark set", name);
}

struct SetRow {
  std::int64_t id = 0;
  landmarks::LandmarkSet set;
};

// The stored set `name` of a state (nullopt when absent).
Expected<std::optional<SetRow>> find_set(const StateScope& state, std::string_view name,
                                         const std::string& where) {
  auto row = state.first_row("SELECT id, body FROM landmark_sets WHERE state_id = ?1 AND name = ?2",
                             where, name);
  if (!row) return row.error();
  if (!*row) return std::optional<SetRow>();
  auto j = parse_json((*row)->column_text(1), where);
  if (!j) return j.error();
  auto set = landmarks::landmark_set_from_json(*j, where);
  if (!set) return set.error();
  return std::optional<SetRow>(SetRow{(*row)->column_int64(0), std::move(*set)});
}

// The stored set `name`; kNotFound naming the state's sets when absent.
Expected<SetRow> read_set(const StateScope& state, std::string_view name,
                          const std::string& where) {
  auto row = find_set(state, name, where);
  if (!row) return row.error();
  if (!*row) return missing_set(state, name);
  return std::move(**row);
}

Expected<void> write_set_body(sqlite3* db, std::int64_t set_id, const landmarks::LandmarkSet& set,
                              const std::string& where) {
  return sql::run(db,
                  "UPDATE landmark_sets SET body = ?1, updated_utc = "
                  "strftime('%Y-%m-%dT%H:%M:%SZ', 'now') WHERE id = ?2",
                  where, landmarks::to_json(set).dump(), set_id);
}

struct Depths {
  std::size_t undo = 0, redo = 0;
};

Expected<Depths> depths(sqlite3* db, std::int64_t set_id, const std::string& where) {
  // An aggregate: always one row.
  auto row = sql::first_row(
      db,
      "SELECT COALESCE(SUM(undone = 0), 0), COALESCE(SUM(undone = 1), 0) FROM landmark_edits "
      "WHERE set_id = ?1",
      where, set_id);
  if (!row) return row.error();
  assert(*row);
  return Depths{static_cast<std::size_t>((*row)->column_int64(0)),
                static_cast<std::size_t>((*row)->column_int64(1))};
}

// Writes the set after an edit, undo or redo and reports it with the undo and redo depths.
Expected<LandmarkEditOutcome> store_outcome(sqlite3* db, std::int64_t set_id,
                                            landmarks::LandmarkSet set,
                                            std::vector<landmarks::AppliedEdit> applied,
                                            const std::string& where) {
  if (auto r = write_set_body(db, set_id, set, where); !r) return r.error();
  auto d = depths(db, set_id, where);
  if (!d) return d.error();
  return LandmarkEditOutcome{std::move(set), std::move(applied), d->undo, d->redo};
}

json step_json(const std::vector<landmarks::AppliedEdit>& applied) {
  json edits = json::array();
  for (const auto& a : applied)
    edits.push_back(
        {{"forward", landmarks::to_json(a.forward)}, {"inverse", landmarks::to_json(a.inverse)}});
  return edits;
}

// Logs `applied` as the set's newest undo step: drops the redo steps, takes the next step number
// and keeps at most kMaxUndoSteps steps.
Expected<void> log_edit_step(sqlite3* db, std::int64_t set_id,
                             const std::vector<landmarks::AppliedEdit>& applied,
                             const std::string& where) {
  if (auto r = sql::run(db, "DELETE FROM landmark_edits WHERE set_id = ?1 AND undone = 1", where,
                        set_id);
      !r)
    return r;
  if (auto r = sql::run(db,
                        "INSERT INTO landmark_edits (set_id, step, edits) VALUES (?1, (SELECT "
                        "COALESCE(MAX(step), 0) + 1 FROM landmark_edits WHERE set_id = ?1), ?2)",
                        where, set_id, step_json(applied).dump());
      !r)
    return r;
  return sql::run(db,
                  "DELETE FROM landmark_edits WHERE set_id = ?1 AND step <= (SELECT MAX(step) FROM "
                  "landmark_edits WHERE set_id = ?1) - ?2",
                  where, set_id, static_cast<std::int64_t>(Project::kMaxUndoSteps));
}

Expected<std::vector<landmarks::AppliedEdit>> step_from_json(const json& j,
                                                             const std::string& where) {
  std::vector<landmarks::AppliedEdit> out;
  if (!j.is_array())
    return make_error(ErrorCode::kFormat, where, "stored edit step is not an array");
  for (std::size_t i = 0; i < j.size(); ++i) {
    const std::string w = where + "/" + std::to_string(i);
    if (!j[i].is_object() || !j[i].contains("forward") || !j[i].contains("inverse"))
      return make_error(ErrorCode::kFormat, w, "stored edit lacks forward/inverse");
    auto f = landmarks::landmark_edit_from_json(j[i]["forward"], w + "/forward");
    if (!f) return f.error();
    auto inv = landmarks::landmark_edit_from_json(j[i]["inverse"], w + "/inverse");
    if (!inv) return inv.error();
    out.push_back({std::move(*f), std::move(*inv)});
  }
  return out;
}


Expected<population::CellType> cell_type_from_json(const json& j, const std::string& where) {
  json rules = {{"cell_types", json::array({j})}};
  auto r = population::rules_from_json(rules, where);
  if (!r) return r.error();
  return r->cell_types.front();
}

landmarks::SelectionStats stats_from_json(const json& j) {
  landmarks::SelectionStats s;
  s.voxel_count = j.value("voxel_count", std::size_t{0});
  s.mean_grey = j.value("mean_grey", 0.0);
  for (const auto& p : j.value("per_source", json::array()))
    s.per_source.push_back({p.value("landmark_id", std::uint64_t{0}),
                            p.value("label", std::string()),
                            p.value("voxel_count", std::size_t{0})});
  return s;
}

// A selection's listing from a row whose columns from `first` are name, landmark_set, spec and
// stats (JSON text) and updated_utc.
Expected<SelectionInfo> selection_info(const StateScope& state, const Statement& row, int first) {
  SelectionInfo info;
  info.name = row.column_text(first);
  const std::string where = state.about("selection", info.name);
  info.landmark_set = row.column_text(first + 1);
  auto spec_j = parse_json(row.column_text(first + 2), where);
  if (!spec_j) return spec_j.error();
  auto spec = landmarks::selection_spec_from_json(*spec_j, where + ": spec");
  if (!spec) return spec.error();
  info.spec = std::move(*spec);
  auto stats_j = parse_json(row.column_text(first + 3), where);
  if (!stats_j) return stats_j.error();
  info.stats = stats_from_json(*stats_j);
  info.updated_utc = row.column_text(first + 4);
  return info;
}

// A selection's voxels from a row whose columns from `first` are voxel_count, voxels (packed),
// sources (JSON text) and source_voxels (packed).
Expected<landmarks::Selection> selection_voxels(const Statement& row, int first,
                                                const std::string& where) {
  return detail::decode_selection(row.column_blob(first + 1), row.column_int64(first),
                                  row.column_text(first + 2), row.column_blob(first + 3), where);
}

Expected<void> check_new_cell(const StoredCell& c, const std::vector<std::string>& known_types,
                              const std::string& where) {
  if (std::find(known_types.begin(), known_types.end(), c.cell.type) == known_types.end())
    return make_error(ErrorCode::kNotFound, where, "unknown cell type " + in_quotes(c.cell.type),
                      "a type given with the cells or stored before");
  if (!c.cell.position_um.allFinite() || !(c.radius_um > 0.0) || c.particles == 0)
    return make_error(ErrorCode::kInvalidArgument, where,
                      "a cell has a non-finite position, a radius <= 0 or no particles",
                      "finite positions, radius > 0, particles > 0");
  return ok();
}

Expected<void> upsert_cell_types(const StateScope& state,
                                 const std::vector<population::CellType>& types,
                                 const std::string& where) {
  for (const auto& t : types) {
    if (t.name.empty() || t.name == population::kSkip || !(t.radius_um > 0.0))
      return make_error(ErrorCode::kInvalidArgument, where + ", cell type " + in_quotes(t.name),
                        "invalid cell type", "a non-empty name other than 'skip' and a radius > 0");
    if (auto r = state.run("INSERT INTO cell_types (state_id, name, body) VALUES (?1, ?2, ?3) "
                           "ON CONFLICT (state_id, name) DO UPDATE SET body = excluded.body",
                           where, t.name, population::to_json(t).dump());
        !r)
      return r;
  }
  return ok();
}

}  // namespace

json to_json(const landmarks::SelectionStats& stats) {
  json per = json::array();
  for (const auto& p : stats.per_source)
    per.push_back(
        {{"landmark_id", p.landmark_id}, {"label", p.label}, {"voxel_count", p.voxel_count}});
  return {{"voxel_count", stats.voxel_count}, {"mean_grey", stats.mean_grey}, {"per_source", per}};
}

json to_json(const SelectionInfo& info) {
  return {{"name", info.name},
          {"landmark_set", info.landmark_set},
          {"spec", landmarks::to_json(info.spec)},
          {"stats", to_json(info.stats)},
          {"updated_utc", info.updated_utc}};
}

json to_json(const StoredCell& c) {
  return {{"id", c.id},
          {"type", c.cell.type},
          {"position_um", {c.cell.position_um.x(), c.cell.position_um.y(), c.cell.position_um.z()}},
          {"radius_um", c.radius_um},
          {"particles", c.particles},
          {"mean_grey", c.cell.mean_grey},
          {"voxel_count", c.cell.voxel_count},
          {"seed_voxel", c.cell.seed_voxel ? json(*c.cell.seed_voxel) : json(nullptr)},
          {"manual", c.cell.manual},
          {"selection", c.selection}};
}

Expected<std::string> Project::describe_state(std::int64_t state_id) const {
  return with_state(*this, state_id, kRead,
                    [](StateScope& state) -> Expected<std::string> { return state.name; });
}

// ---- landmark sets ----------------------------------------------------------------------------

Expected<void> Project::save_landmark_set(std::int64_t state_id, const landmarks::LandmarkSet& set,
                                          bool replace) {
  return with_state(*this, state_id, kWrite, [&](StateScope& state) -> Expected<void> {
    if (set.name.empty())
      return make_error(ErrorCode::kInvalidArgument, state.name + ", landmark set",
                        "the name is empty", "a set name such as 'anatomy'");
    const std::string where = state.about("landmark set", set.name);
    if (auto v = landmarks::validate(set); !v) return located(v.error(), where);
    auto existing = find_set(state, set.name, where);
    if (!existing) return existing.error();
    if (*existing && !replace) {
      return make_error(ErrorCode::kConflict, where, "a set of this name is already stored",
                        "another --set name, or --replace");
    }
    if (!*existing) {
      return state.run("INSERT INTO landmark_sets (state_id, name, body) VALUES (?1, ?2, ?3)",
                       where, set.name, landmarks::to_json(set).dump());
    }
    // Replaced: the old set's undo steps do not apply to the new one.
    const std::int64_t set_id = (*existing)->id;
    if (auto r = write_set_body(state.db, set_id, set, where); !r) return r;
    return sql::run(state.db, "DELETE FROM landmark_edits WHERE set_id = ?1", where, set_id);
  });
}

Expected<std::optional<landmarks::LandmarkSet>> Project::find_landmark_set(
    std::int64_t state_id, std::string_view name) const {
  using Found = std::optional<landmarks::LandmarkSet>;
  return with_state(*this, state_id, kRead, [&](StateScope& state) -> Expected<Found> {
    auto row = find_set(state, name, state.about("landmark set", name));
    if (!row) return row.error();
    if (!*row) return Found();
    return Found(std::move((*row)->set));
  });
}

Expected<landmarks::LandmarkSet> Project::load_landmark_set(std::int64_t state_id,
                                                            std::string_view name) const {
  return with_state(*this, state_id, kRead,
                    [&](StateScope& state) -> Expected<landmarks::LandmarkSet> {
                      auto row = read_set(state, name, state.about("landmark set", name));
                      if (!row) return row.error();
                      return std::move(row->set);
                    });
}

Expected<std::vector<LandmarkSetInfo>> Project::list_landmark_sets(std::int64_t state_id) const {
  return with_state(*this, state_id, kRead, [&](StateScope& state) {
    return sql::collect<LandmarkSetInfo>(
        state.prepare(
            "SELECT s.name, json_array_length(s.body, '$.landmarks'), s.updated_utc, "
            "(SELECT COUNT(*) FROM landmark_edits e WHERE e.set_id = s.id AND e.undone = 0), "
            "(SELECT COUNT(*) FROM landmark_edits e WHERE e.set_id = s.id AND e.undone = 1) "
            "FROM landmark_sets s WHERE s.state_id = ?1 ORDER BY s.name",
            state.name),
        [](const Statement& row) {
          return LandmarkSetInfo{row.column_text(0), static_cast<std::size_t>(row.column_int64(1)),
                                 static_cast<std::size_t>(row.column_int64(3)),
                                 static_cast<std::size_t>(row.column_int64(4)), row.column_text(2)};
        });
  });
}

Expected<void> Project::delete_landmark_set(std::int64_t state_id, std::string_view name) {
  return with_state(*this, state_id, kWrite, [&](StateScope& state) -> Expected<void> {
    if (auto r = state.run("DELETE FROM landmark_sets WHERE state_id = ?1 AND name = ?2",
                           state.name, name);
        !r)
      return r;
    if (state.changes() == 0) return missing_set(state, name);
    return ok();
  });
}

Expected<LandmarkEditOutcome> Project::edit_landmark_set(
    std::int64_t state_id, std::string_view name,
    const std::vector<landmarks::LandmarkEdit>& edits) {
  return with_state(
      *this, state_id, kWrite, [&](StateScope& state) -> Expected<LandmarkEditOutcome> {
        const std::string where = state.about("landmark set", name);
        auto row = read_set(state, name, where);
        if (!row) return row.error();
        landmarks::LandmarkSession session(row->set);
        auto applied = session.apply(edits);
        if (!applied) return located(applied.error(), where);
        if (auto r = log_edit_step(state.db, row->id, *applied, where); !r) return r.error();
        return store_outcome(state.db, row->id, session.set(), std::move(*applied), where);
      });
}

namespace {

struct LoggedStep {
  std::int64_t edit_id = 0;
  std::vector<landmarks::AppliedEdit> edits;
};

// The step undo reverts (the newest not undone) or redo re-applies (the oldest undone).
Expected<LoggedStep> step_to_replay(sqlite3* db, std::int64_t set_id, bool undo,
                                    const std::string& where) {
  auto found = sql::first_row(
      db,
      undo ? "SELECT id, edits FROM landmark_edits WHERE set_id = ?1 AND undone = 0 ORDER BY step "
             "DESC LIMIT 1"
           : "SELECT id, edits FROM landmark_edits WHERE set_id = ?1 AND undone = 1 ORDER BY step "
             "ASC LIMIT 1",
      where, set_id);
  if (!found) return found.error();
  if (!*found) {
    return make_error(ErrorCode::kInvalidArgument, where,
                      undo ? "nothing to undo" : "nothing to redo",
                      undo ? "an edit made before (add, move, rename, remove, show, hide)"
                           : "an undo before redo");
  }
  const Statement& row = **found;
  auto j = parse_json(row.column_text(1), where);
  if (!j) return j.error();
  auto edits = step_from_json(*j, where + ": landmark_edits");
  if (!edits) return edits.error();
  return LoggedStep{row.column_int64(0), std::move(*edits)};
}

// Undo (the step's inverses in reverse) or redo (its forward edits in order).
Expected<LandmarkEditOutcome> replay(const StateScope& state, std::string_view name, bool undo) {
  const std::string where = state.about("landmark set", name);
  auto row = read_set(state, name, where);
  if (!row) return row.error();
  auto step = step_to_replay(state.db, row->id, undo, where);
  if (!step) return step.error();
  landmarks::LandmarkSet set = std::move(row->set);
  std::vector<landmarks::AppliedEdit> applied;
  auto apply_one = [&](const landmarks::LandmarkEdit& e) -> Expected<void> {
    auto a = landmarks::apply_edit(set, e);
    if (!a) return located(a.error(), where);
    applied.push_back(std::move(*a));
    return ok();
  };
  if (undo) {
    for (auto it = step->edits.rbegin(); it != step->edits.rend(); ++it)
      if (auto r = apply_one(it->inverse); !r) return r.error();
  } else {
    for (const auto& e : step->edits)
      if (auto r = apply_one(e.forward); !r) return r.error();
  }
  if (auto r = sql::run(state.db, "UPDATE landmark_edits SET undone = ?1 WHERE id = ?2", where,
                        std::int64_t{undo ? 1 : 0}, step->edit_id);
      !r)
    return r.error();
  return store_outcome(state.db, row->id, std::move(set), std::move(applied), where);
}

}  // namespace

Expected<LandmarkEditOutcome> Project::undo_landmark_edit(std::int64_t state_id,
                                                          std::string_view name) {
  return with_state(*this, state_id, kWrite,
                    [&](StateScope& state) { return replay(state, name, true); });
}

Expected<LandmarkEditOutcome> Project::redo_landmark_edit(std::int64_t state_id,
                                                          std::string_view name) {
  return with_state(*this, state_id, kWrite,
                    [&](StateScope& state) { return replay(state, name, false); });
}

// ---- selections -------------------------------------------------------------------------------

namespace {

Expected<void> check_new_selection(const StateScope& state, const StoredSelection& selection,
                                   bool replace, const std::string& where) {
  if (selection.name.empty())
    return make_error(ErrorCode::kInvalidArgument, state.name + ", selection", "the name is empty",
                      "a selection name such as 'bud'");
  const auto& voxels = selection.result.voxels;
  if (!std::is_sorted(voxels.begin(), voxels.end()) ||
      std::adjacent_find(voxels.begin(), voxels.end()) != voxels.end())
    return make_error(ErrorCode::kInvalidArgument, where, "voxels are not sorted and unique",
                      "a Selection from select_* or evaluate");
  if (replace) return ok();
  auto names = names_in(state, "selections", where);
  if (!names) return names.error();
  if (std::find(names->begin(), names->end(), selection.name) != names->end())
    return make_error(ErrorCode::kConflict, where, "a selection of this name is already stored",
                      "another --name, or --replace");
  return ok();
}

}  // namespace

Expected<void> Project::save_selection(std::int64_t state_id, const StoredSelection& selection,
                                       bool replace) {
  return with_state(*this, state_id, kWrite, [&](StateScope& state) -> Expected<void> {
    const std::string where = state.about("selection", selection.name);
    if (auto r = check_new_selection(state, selection, replace, where); !r) return r;
    const auto& result = selection.result;
    const detail::SelectionColumns columns = detail::encode_selection(result);
    auto stmt = state.prepare(
        "INSERT INTO selections (state_id, name, landmark_set, spec, stats, voxel_count, voxels, "
        "sources, source_voxels) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9) "
        "ON CONFLICT (state_id, name) DO UPDATE SET landmark_set = excluded.landmark_set, "
        "spec = excluded.spec, stats = excluded.stats, voxel_count = excluded.voxel_count, "
        "voxels = excluded.voxels, sources = excluded.sources, source_voxels = "
        "excluded.source_voxels, updated_utc = strftime('%Y-%m-%dT%H:%M:%SZ', 'now')",
        where, selection.name, selection.landmark_set, landmarks::to_json(selection.spec).dump(),
        to_json(selection.stats).dump(), columns.voxel_count);
    if (!stmt) return stmt.error();
    stmt->bind_blob(7, columns.voxels)
        .bind(8, std::string_view(columns.sources_json))
        .bind_blob(9, columns.source_voxels);
    return stmt->run();
  });
}

Expected<StoredSelection> Project::load_selection(std::int64_t state_id,
                                                  std::string_view name) const {
  return with_state(*this, state_id, kRead, [&](StateScope& state) -> Expected<StoredSelection> {
    const std::string where = state.about("selection", name);
    auto row = state.first_row(
        "SELECT name, landmark_set, spec, stats, updated_utc, voxel_count, voxels, sources, "
        "source_voxels FROM selections WHERE state_id = ?1 AND name = ?2",
        where, name);
    if (!row) return row.error();
    if (!*row) return missing_name(state, "selections", "selection", name);
    auto info = selection_info(state, **row, 0);
    if (!info) return info.error();
    auto voxels = selection_voxels(**row, 5, where);
    if (!voxels) return voxels.error();
    return StoredSelection{std::move(info->name),  std::move(info->landmark_set),
                           std::move(info->spec),  std::move(*voxels),
                           std::move(info->stats), std::move(info->updated_utc)};
  });
}

Expected<std::vector<SelectionInfo>> Project::list_selections(std::int64_t state_id) const {
  return with_state(*this, state_id, kRead, [&](StateScope& state) {
    return sql::collect<SelectionInfo>(
        state.prepare("SELECT name, landmark_set, spec, stats, updated_utc FROM selections WHERE "
                      "state_id = ?1 ORDER BY name",
                      state.name),
        [&](const Statement& row) { return selection_info(state, row, 0); });
  });
}

Expected<void> Project::delete_selection(std::int64_t state_id, std::string_view name) {
  return with_state(*this, state_id, kWrite, [&](StateScope& state) -> Expected<void> {
    if (auto r =
            state.run("DELETE FROM selections WHERE state_id = ?1 AND name = ?2", state.name, name);
        !r)
      return r;
    if (state.changes() == 0) return missing_name(state, "selections", "selection", name);
    return ok();
  });
}

// ---- cells ------------------------------------------------------------------------------------

Expected<std::vector<std::int64_t>> Project::add_cells(
    std::int64_t state_id, const std::vector<population::CellType>& types,
    const std::vector<StoredCell>& cells, const std::optional<std::string>& replace_selection) {
  using Ids = std::vector<std::int64_t>;
  return with_state(*this, state_id, kWrite, [&](StateScope& state) -> Expected<Ids> {
    const std::string where = state.name + ", cells";
    if (auto r = upsert_cell_types(state, types, where); !r) return r.error();
    if (replace_selection) {
      if (auto r = state.run("DELETE FROM cells WHERE state_id = ?1 AND selection = ?2 AND "
                             "manual = 0",
                             where, *replace_selection);
          !r)
        return r.error();
    }
    auto known = names_in(state, "cell_types", where);
    if (!known) return known.error();
    auto insert = Statement::prepare(
        state.db,
        "INSERT INTO cells (state_id, type, x_um, y_um, z_um, radius_um, particle_count, "
        "mean_grey, voxel_count, seed_voxel, manual, selection) VALUES (?1, ?2, ?3, ?4, ?5, ?6, "
        "?7, ?8, ?9, ?10, ?11, ?12)",
        where);
    if (!insert) return insert.error();
    Ids ids;
    ids.reserve(cells.size());
    for (const auto& c : cells) {
      if (auto r = check_new_cell(c, *known, where); !r) return r.error();
      insert->reset();
      insert->bind_all(state.id, c.cell.type, c.cell.position_um.x(), c.cell.position_um.y(),
                       c.cell.position_um.z(), c.radius_um,
                       static_cast<std::int64_t>(c.particles), c.cell.mean_grey,
                       static_cast<std::int64_t>(c.cell.voxel_count));
      if (c.cell.seed_voxel)
        insert->bind(10, static_cast<std::int64_t>(*c.cell.seed_voxel));
      else
        insert->bind_null(10);
      insert->bind(11, std::int64_t{c.cell.manual ? 1 : 0}).bind(12, std::string_view(c.selection));
      if (auto r = insert->run(); !r) return r.error();
      ids.push_back(sqlite3_last_insert_rowid(state.db));
    }
    return ids;
  });
}

Expected<std::vector<StoredCell>> Project::load_cells(std::int64_t state_id) const {
  return with_state(*this, state_id, kRead, [&](StateScope& state) {
    return sql::collect<StoredCell>(
        state.prepare("SELECT id, type, x_um, y_um, z_um, radius_um, particle_count, mean_grey, "
                      "voxel_count, seed_voxel, manual, selection FROM cells WHERE state_id = ?1 "
                      "ORDER BY id",
                      state.name + ", cells"),
        [](const Statement& row) {
          StoredCell c;
          c.id = row.column_int64(0);
          c.cell.type = row.column_text(1);
          c.cell.position_um = {row.column_double(2), row.column_double(3), row.column_double(4)};
          c.radius_um = row.column_double(5);
          c.particles = static_cast<std::uint32_t>(row.column_int64(6));
          c.cell.mean_grey = row.column_double(7);
          c.cell.voxel_count = static_cast<std::uint32_t>(row.column_int64(8));
          if (!row.column_is_null(9))
            c.cell.seed_voxel = static_cast<std::uint32_t>(row.column_int64(9));
          c.cell.manual = row.column_int64(10) != 0;
          c.selection = row.column_text(11);
          return c;
        });
  });
}

Expected<std::vector<population::CellType>> Project::cell_types(std::int64_t state_id) const {
  return with_state(*this, state_id, kRead, [&](StateScope& state) {
    return sql::collect<population::CellType>(
        state.prepare("SELECT name, body FROM cell_types WHERE state_id = ?1 ORDER BY name",
                      state.name),
        [&](const Statement& row) -> Expected<population::CellType> {
          const std::string where = state.about("cell type", row.column_text(0));
          auto j = parse_json(row.column_text(1), where);
          if (!j) return j.error();
          return cell_type_from_json(*j, where);
        });
  });
}

Expected<std::size_t> Project::remove_cells(std::int64_t state_id,
                                            const std::vector<std::int64_t>& ids) {
  return with_state(*this, state_id, kWrite, [&](StateScope& state) -> Expected<std::size_t> {
    const std::string where = state.name + ", cells";
    auto del =
        Statement::prepare(state.db, "DELETE FROM cells WHERE state_id = ?1 AND id = ?2", where);
    if (!del) return del.error();
    for (const auto id : ids) {
      del->reset();
      del->bind_all(state.id, id);
      if (auto r = del->run(); !r) return r.error();
      if (state.changes() == 0)
        return make_error(ErrorCode::kNotFound, where, "no cell with id " + std::to_string(id),
                          "an id from 'boodle cells list'");
    }
    return ids.size();
  });
}

Expected<std::size_t> Project::clear_cells(std::int64_t state_id,
                                           const std::optional<std::string>& selection) {
  return with_state(*this, state_id, kWrite, [&](StateScope& state) -> Expected<std::size_t> {
    const std::string where = state.name + ", cells";
    auto r = selection ? state.run("DELETE FROM cells WHERE state_id = ?1 AND selection = ?2",
                                   where, *selection)
                       : state.run("DELETE FROM cells WHERE state_id = ?1", where);
    if (!r) return r.error();
    return static_cast<std::size_t>(state.changes());
  });
}

}  // namespace boodle::store
