// What a user adds to a simulation state (schema v2): landmark sets with their undo log,
// selections and virtual cells. Each public call is one SQLite transaction.

#include <sqlite3.h>

#include <algorithm>
#include <cstring>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>

#include "access.hpp"
#include "boodle/store/project.hpp"
#include "sqlite.hpp"

namespace boodle::store {

using detail::ProjectAccess;
using nlohmann::json;
using sql::Statement;
using sql::Transaction;

namespace {

std::string in_quotes(std::string_view name) { return "'" + std::string(name) + "'"; }

// "series #index" of a state, or kNotFound.
Expected<std::string> state_name(sqlite3* db, std::int64_t state_id, const std::string& where) {
  auto stmt = Statement::prepare(db,
                                 "SELECT se.name, st.idx FROM states st JOIN series se ON se.id = "
                                 "st.series_id WHERE st.id = ?1",
                                 where);
  if (!stmt) return stmt.error();
  stmt->bind(1, state_id);
  auto row = stmt->step();
  if (!row) return row.error();
  if (!*row) {
    return make_error(ErrorCode::kNotFound, where,
                      "no simulation state with id " + std::to_string(state_id),
                      "a state made by 'boodle import'");
  }
  return stmt->column_text(0) + " #" + std::to_string(stmt->column_int64(1));
}

// Packs uint32 indices little-endian (the store's blob format for voxel lists).
std::string pack_u32(const std::vector<std::uint32_t>& values) {
  std::string bytes(values.size() * 4, '\0');
  for (std::size_t i = 0; i < values.size(); ++i) {
    const std::uint32_t v = values[i];
    for (int b = 0; b < 4; ++b) bytes[i * 4 + b] = static_cast<char>((v >> (8 * b)) & 0xffu);
  }
  return bytes;
}

std::vector<std::uint32_t> unpack_u32(const std::string& bytes, std::size_t offset,
                                      std::size_t count) {
  std::vector<std::uint32_t> values(count);
  for (std::size_t i = 0; i < count; ++i) {
    std::uint32_t v = 0;
    for (int b = 0; b < 4; ++b)
      v |= static_cast<std::uint32_t>(static_cast<unsigned char>(bytes[offset + i * 4 + b]))
           << (8 * b);
    values[i] = v;
  }
  return values;
}

Expected<json> parse_json(const std::string& text, const std::string& where) {
  json j = json::parse(text, nullptr, false);
  if (j.is_discarded()) {
    return make_error(ErrorCode::kFormat, where, "stored JSON does not parse", "valid JSON");
  }
  return j;
}

struct SetRow {
  std::int64_t id = 0;
  landmarks::LandmarkSet set;
};

// The stored set `name` of a state (nullopt when absent).
Expected<std::optional<SetRow>> read_set(sqlite3* db, std::int64_t state_id, std::string_view name,
                                         const std::string& where) {
  auto stmt = Statement::prepare(
      db, "SELECT id, body FROM landmark_sets WHERE state_id = ?1 AND name = ?2", where);
  if (!stmt) return stmt.error();
  stmt->bind(1, state_id).bind(2, name);
  auto row = stmt->step();
  if (!row) return row.error();
  if (!*row) return std::optional<SetRow>();
  auto j = parse_json(stmt->column_text(1), where);
  if (!j) return j.error();
  auto set = landmarks::landmark_set_from_json(*j, where);
  if (!set) return set.error();
  return std::optional<SetRow>(SetRow{stmt->column_int64(0), std::move(*set)});
}

Expected<std::vector<std::string>> names_in(sqlite3* db, std::string_view table,
                                            std::int64_t state_id, const std::string& where) {
  auto stmt = Statement::prepare(
      db, "SELECT name FROM " + std::string(table) + " WHERE state_id = ?1 ORDER BY name", where);
  if (!stmt) return stmt.error();
  stmt->bind(1, state_id);
  std::vector<std::string> names;
  for (;;) {
    auto row = stmt->step();
    if (!row) return row.error();
    if (!*row) break;
    names.push_back(stmt->column_text(0));
  }
  return names;
}

Error missing_name(sqlite3* db, std::string_view table, std::string_view kind,
                   std::int64_t state_id, std::string_view name, const std::string& where) {
  auto names = names_in(db, table, state_id, where);
  std::string list;
  if (names) {
    for (const auto& n : *names) list += (list.empty() ? "" : ", ") + n;
  }
  return make_error(ErrorCode::kNotFound, where,
                    "no " + std::string(kind) + " " + in_quotes(name),
                    list.empty() ? std::string("none stored in this state yet") : "one of: " + list);
}

Expected<void> write_set_body(sqlite3* db, std::int64_t set_id, const landmarks::LandmarkSet& set,
                              const std::string& where) {
  auto stmt = Statement::prepare(db,
                                 "UPDATE landmark_sets SET body = ?1, updated_utc = "
                                 "strftime('%Y-%m-%dT%H:%M:%SZ', 'now') WHERE id = ?2",
                                 where);
  if (!stmt) return stmt.error();
  const std::string body = landmarks::to_json(set).dump();
  stmt->bind(1, std::string_view(body)).bind(2, set_id);
  return stmt->run();
}

struct Depths {
  std::size_t undo = 0, redo = 0;
};

Expected<Depths> depths(sqlite3* db, std::int64_t set_id, const std::string& where) {
  auto stmt = Statement::prepare(
      db,
      "SELECT COALESCE(SUM(undone = 0), 0), COALESCE(SUM(undone = 1), 0) FROM landmark_edits "
      "WHERE set_id = ?1",
      where);
  if (!stmt) return stmt.error();
  stmt->bind(1, set_id);
  auto row = stmt->step();
  if (!row) return row.error();
  return Depths{static_cast<std::size_t>(stmt->column_int64(0)),
                static_cast<std::size_t>(stmt->column_int64(1))};
}

json step_json(const std::vector<landmarks::AppliedEdit>& applied) {
  json edits = json::array();
  for (const auto& a : applied)
    edits.push_back({{"forward", landmarks::to_json(a.forward)},
                     {"inverse", landmarks::to_json(a.inverse)}});
  return edits;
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

json cell_type_json(const population::CellType& t) {
  return {{"name", t.name},
          {"radius_um", t.radius_um},
          {"particle_count", t.particle_count},
          {"parameters", t.parameters}};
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
          {"particle_count", c.particle_count},
          {"mean_grey", c.cell.mean_grey},
          {"voxel_count", c.cell.voxel_count},
          {"seed_voxel", c.cell.seed_voxel ? json(*c.cell.seed_voxel) : json(nullptr)},
          {"manual", c.cell.manual},
          {"selection", c.selection}};
}

Expected<std::string> Project::describe_state(std::int64_t state_id) const {
  return state_name(ProjectAccess::db(*this), state_id, catalogue_path().string());
}

// ---- landmark sets ----------------------------------------------------------------------------

Expected<void> Project::save_landmark_set(std::int64_t state_id, const landmarks::LandmarkSet& set,
                                          bool replace) {
  sqlite3* db = ProjectAccess::db(*this);
  const std::string base = catalogue_path().string();
  auto tx = Transaction::begin(db, Transaction::Kind::kWrite, base);
  if (!tx) return tx.error();
  auto state = state_name(db, state_id, base);
  if (!state) return state.error();
  const std::string where = *state + ", landmark set " + in_quotes(set.name);
  if (set.name.empty())
    return make_error(ErrorCode::kInvalidArgument, *state + ", landmark set", "the name is empty",
                      "a set name such as 'anatomy'");
  if (auto v = landmarks::validate(set); !v) {
    auto err = v.error();
    err.where = where + (err.where.empty() ? "" : ": " + err.where);
    return err;
  }
  auto existing = read_set(db, state_id, set.name, where);
  if (!existing) return existing.error();
  if (*existing && !replace) {
    return make_error(ErrorCode::kConflict, where, "a set of this name is already stored",
                      "another --set name, or --replace");
  }
  const std::string body = landmarks::to_json(set).dump();
  if (*existing) {
    if (auto r = write_set_body(db, (*existing)->id, set, where); !r) return r;
    auto clear = Statement::prepare(db, "DELETE FROM landmark_edits WHERE set_id = ?1", where);
    if (!clear) return clear.error();
    clear->bind(1, (*existing)->id);
    if (auto r = clear->run(); !r) return r;
  } else {
    auto insert = Statement::prepare(
        db, "INSERT INTO landmark_sets (state_id, name, body) VALUES (?1, ?2, ?3)", where);
    if (!insert) return insert.error();
    insert->bind(1, state_id).bind(2, std::string_view(set.name)).bind(3, std::string_view(body));
    if (auto r = insert->run(); !r) return r;
  }
  return tx->commit();
}

Expected<std::optional<landmarks::LandmarkSet>> Project::find_landmark_set(
    std::int64_t state_id, std::string_view name) const {
  sqlite3* db = ProjectAccess::db(*this);
  const std::string base = catalogue_path().string();
  auto state = state_name(db, state_id, base);
  if (!state) return state.error();
  auto row = read_set(db, state_id, name, *state + ", landmark set " + in_quotes(name));
  if (!row) return row.error();
  if (!*row) return std::optional<landmarks::LandmarkSet>();
  return std::optional<landmarks::LandmarkSet>(std::move((*row)->set));
}

Expected<landmarks::LandmarkSet> Project::load_landmark_set(std::int64_t state_id,
                                                            std::string_view name) const {
  auto set = find_landmark_set(state_id, name);
  if (!set) return set.error();
  if (!*set) {
    auto state = describe_state(state_id);
    return missing_name(ProjectAccess::db(*this), "landmark_sets", "landmark set", state_id, name,
                        state ? *state : catalogue_path().string());
  }
  return std::move(**set);
}

Expected<std::vector<LandmarkSetInfo>> Project::list_landmark_sets(std::int64_t state_id) const {
  sqlite3* db = ProjectAccess::db(*this);
  const std::string base = catalogue_path().string();
  auto tx = Transaction::begin(db, Transaction::Kind::kRead, base);
  if (!tx) return tx.error();
  auto state = state_name(db, state_id, base);
  if (!state) return state.error();
  auto stmt = Statement::prepare(
      db,
      "SELECT s.name, json_array_length(s.body, '$.landmarks'), s.updated_utc, "
      "(SELECT COUNT(*) FROM landmark_edits e WHERE e.set_id = s.id AND e.undone = 0), "
      "(SELECT COUNT(*) FROM landmark_edits e WHERE e.set_id = s.id AND e.undone = 1) "
      "FROM landmark_sets s WHERE s.state_id = ?1 ORDER BY s.name",
      *state);
  if (!stmt) return stmt.error();
  stmt->bind(1, state_id);
  std::vector<LandmarkSetInfo> out;
  for (;;) {
    auto row = stmt->step();
    if (!row) return row.error();
    if (!*row) break;
    out.push_back({stmt->column_text(0), static_cast<std::size_t>(stmt->column_int64(1)),
                   static_cast<std::size_t>(stmt->column_int64(3)),
                   static_cast<std::size_t>(stmt->column_int64(4)), stmt->column_text(2)});
  }
  return out;
}

Expected<void> Project::delete_landmark_set(std::int64_t state_id, std::string_view name) {
  sqlite3* db = ProjectAccess::db(*this);
  const std::string base = catalogue_path().string();
  auto tx = Transaction::begin(db, Transaction::Kind::kWrite, base);
  if (!tx) return tx.error();
  auto state = state_name(db, state_id, base);
  if (!state) return state.error();
  auto stmt =
      Statement::prepare(db, "DELETE FROM landmark_sets WHERE state_id = ?1 AND name = ?2", *state);
  if (!stmt) return stmt.error();
  stmt->bind(1, state_id).bind(2, name);
  if (auto r = stmt->run(); !r) return r;
  if (sqlite3_changes(db) == 0)
    return missing_name(db, "landmark_sets", "landmark set", state_id, name, *state);
  return tx->commit();
}

Expected<LandmarkEditOutcome> Project::edit_landmark_set(
    std::int64_t state_id, std::string_view name,
    const std::vector<landmarks::LandmarkEdit>& edits) {
  sqlite3* db = ProjectAccess::db(*this);
  const std::string base = catalogue_path().string();
  auto tx = Transaction::begin(db, Transaction::Kind::kWrite, base);
  if (!tx) return tx.error();
  auto state = state_name(db, state_id, base);
  if (!state) return state.error();
  const std::string where = *state + ", landmark set " + in_quotes(name);
  auto row = read_set(db, state_id, name, where);
  if (!row) return row.error();
  if (!*row) return missing_name(db, "landmark_sets", "landmark set", state_id, name, *state);
  landmarks::LandmarkSession session((*row)->set);
  auto applied = session.apply(edits);
  if (!applied) {
    auto err = applied.error();
    err.where = where + (err.where.empty() ? "" : ": " + err.where);
    return err;
  }
  const std::int64_t set_id = (*row)->id;
  if (auto r = write_set_body(db, set_id, session.set(), where); !r) return r.error();
  // A new step drops the redo steps, then takes the next step number.
  {
    auto drop =
        Statement::prepare(db, "DELETE FROM landmark_edits WHERE set_id = ?1 AND undone = 1", where);
    if (!drop) return drop.error();
    drop->bind(1, set_id);
    if (auto r = drop->run(); !r) return r.error();
    auto insert = Statement::prepare(
        db,
        "INSERT INTO landmark_edits (set_id, step, edits) VALUES (?1, (SELECT COALESCE(MAX(step), "
        "0) + 1 FROM landmark_edits WHERE set_id = ?1), ?2)",
        where);
    if (!insert) return insert.error();
    const std::string text = step_json(*applied).dump();
    insert->bind(1, set_id).bind(2, std::string_view(text));
    if (auto r = insert->run(); !r) return r.error();
    auto trim = Statement::prepare(
        db,
        "DELETE FROM landmark_edits WHERE set_id = ?1 AND step <= (SELECT MAX(step) FROM "
        "landmark_edits WHERE set_id = ?1) - ?2",
        where);
    if (!trim) return trim.error();
    trim->bind(1, set_id).bind(2, static_cast<std::int64_t>(kMaxUndoSteps));
    if (auto r = trim->run(); !r) return r.error();
  }
  auto d = depths(db, set_id, where);
  if (!d) return d.error();
  if (auto r = tx->commit(); !r) return r.error();
  return LandmarkEditOutcome{session.set(), std::move(*applied), d->undo, d->redo};
}

namespace {

// Undo (newest step with undone = 0, inverses in reverse) or redo (oldest step with undone = 1).
Expected<LandmarkEditOutcome> replay(sqlite3* db, std::int64_t state_id, std::string_view name,
                                     bool undo, const std::string& base) {
  auto tx = Transaction::begin(db, Transaction::Kind::kWrite, base);
  if (!tx) return tx.error();
  auto state = state_name(db, state_id, base);
  if (!state) return state.error();
  const std::string where = *state + ", landmark set " + in_quotes(name);
  auto row = read_set(db, state_id, name, where);
  if (!row) return row.error();
  if (!*row) return missing_name(db, "landmark_sets", "landmark set", state_id, name, *state);
  const std::int64_t set_id = (*row)->id;
  auto stmt = Statement::prepare(
      db,
      undo ? "SELECT id, edits FROM landmark_edits WHERE set_id = ?1 AND undone = 0 ORDER BY step "
             "DESC LIMIT 1"
           : "SELECT id, edits FROM landmark_edits WHERE set_id = ?1 AND undone = 1 ORDER BY step "
             "ASC LIMIT 1",
      where);
  if (!stmt) return stmt.error();
  stmt->bind(1, set_id);
  auto found = stmt->step();
  if (!found) return found.error();
  if (!*found) {
    return make_error(ErrorCode::kInvalidArgument, where,
                      undo ? "nothing to undo" : "nothing to redo",
                      undo ? "an edit made before (add, move, rename, remove, show, hide)"
                           : "an undo before redo");
  }
  const std::int64_t edit_id = stmt->column_int64(0);
  auto j = parse_json(stmt->column_text(1), where);
  if (!j) return j.error();
  auto step = step_from_json(*j, where + ": landmark_edits");
  if (!step) return step.error();
  landmarks::LandmarkSet set = std::move((*row)->set);
  std::vector<landmarks::AppliedEdit> applied;
  auto apply_one = [&](const landmarks::LandmarkEdit& e) -> Expected<void> {
    auto a = landmarks::apply_edit(set, e);
    if (!a) {
      auto err = a.error();
      err.where = where + (err.where.empty() ? "" : ": " + err.where);
      return err;
    }
    applied.push_back(std::move(*a));
    return ok();
  };
  if (undo) {
    for (auto it = step->rbegin(); it != step->rend(); ++it)
      if (auto r = apply_one(it->inverse); !r) return r.error();
  } else {
    for (const auto& e : *step)
      if (auto r = apply_one(e.forward); !r) return r.error();
  }
  if (auto r = write_set_body(db, set_id, set, where); !r) return r.error();
  auto mark = Statement::prepare(db, "UPDATE landmark_edits SET undone = ?1 WHERE id = ?2", where);
  if (!mark) return mark.error();
  mark->bind(1, std::int64_t{undo ? 1 : 0}).bind(2, edit_id);
  if (auto r = mark->run(); !r) return r.error();
  auto d = depths(db, set_id, where);
  if (!d) return d.error();
  if (auto r = tx->commit(); !r) return r.error();
  return LandmarkEditOutcome{std::move(set), std::move(applied), d->undo, d->redo};
}

}  // namespace

Expected<LandmarkEditOutcome> Project::undo_landmark_edit(std::int64_t state_id,
                                                          std::string_view name) {
  return replay(ProjectAccess::db(*this), state_id, name, true, catalogue_path().string());
}

Expected<LandmarkEditOutcome> Project::redo_landmark_edit(std::int64_t state_id,
                                                          std::string_view name) {
  return replay(ProjectAccess::db(*this), state_id, name, false, catalogue_path().string());
}

// ---- selections -------------------------------------------------------------------------------

Expected<void> Project::save_selection(std::int64_t state_id, const StoredSelection& selection,
                                       bool replace) {
  sqlite3* db = ProjectAccess::db(*this);
  const std::string base = catalogue_path().string();
  auto tx = Transaction::begin(db, Transaction::Kind::kWrite, base);
  if (!tx) return tx.error();
  auto state = state_name(db, state_id, base);
  if (!state) return state.error();
  const std::string where = *state + ", selection " + in_quotes(selection.name);
  if (selection.name.empty())
    return make_error(ErrorCode::kInvalidArgument, *state + ", selection", "the name is empty",
                      "a selection name such as 'bud'");
  const auto& result = selection.result;
  if (!std::is_sorted(result.voxels.begin(), result.voxels.end()) ||
      std::adjacent_find(result.voxels.begin(), result.voxels.end()) != result.voxels.end())
    return make_error(ErrorCode::kInvalidArgument, where, "voxels are not sorted and unique",
                      "a Selection from select_* or evaluate");
  if (!replace) {
    auto names = names_in(db, "selections", state_id, where);
    if (!names) return names.error();
    if (std::find(names->begin(), names->end(), selection.name) != names->end())
      return make_error(ErrorCode::kConflict, where, "a selection of this name is already stored",
                        "another --name, or --replace");
  }
  json sources = json::array();
  std::vector<std::uint32_t> source_voxels;
  for (const auto& s : result.sources) {
    sources.push_back(
        {{"landmark_id", s.landmark_id}, {"label", s.label}, {"count", s.voxels.size()}});
    source_voxels.insert(source_voxels.end(), s.voxels.begin(), s.voxels.end());
  }
  auto stmt = Statement::prepare(
      db,
      "INSERT INTO selections (state_id, name, landmark_set, spec, stats, voxel_count, voxels, "
      "sources, source_voxels) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9) "
      "ON CONFLICT (state_id, name) DO UPDATE SET landmark_set = excluded.landmark_set, "
      "spec = excluded.spec, stats = excluded.stats, voxel_count = excluded.voxel_count, "
      "voxels = excluded.voxels, sources = excluded.sources, source_voxels = "
      "excluded.source_voxels, updated_utc = strftime('%Y-%m-%dT%H:%M:%SZ', 'now')",
      where);
  if (!stmt) return stmt.error();
  const std::string spec = landmarks::to_json(selection.spec).dump();
  const std::string stats = to_json(selection.stats).dump();
  const std::string voxels = pack_u32(result.voxels);
  const std::string src = sources.dump();
  const std::string src_voxels = pack_u32(source_voxels);
  stmt->bind(1, state_id)
      .bind(2, std::string_view(selection.name))
      .bind(3, std::string_view(selection.landmark_set))
      .bind(4, std::string_view(spec))
      .bind(5, std::string_view(stats))
      .bind(6, static_cast<std::int64_t>(result.voxels.size()))
      .bind_blob(7, voxels)
      .bind(8, std::string_view(src))
      .bind_blob(9, src_voxels);
  if (auto r = stmt->run(); !r) return r;
  return tx->commit();
}

Expected<StoredSelection> Project::load_selection(std::int64_t state_id,
                                                  std::string_view name) const {
  sqlite3* db = ProjectAccess::db(*this);
  const std::string base = catalogue_path().string();
  auto tx = Transaction::begin(db, Transaction::Kind::kRead, base);
  if (!tx) return tx.error();
  auto state = state_name(db, state_id, base);
  if (!state) return state.error();
  const std::string where = *state + ", selection " + in_quotes(name);
  auto stmt = Statement::prepare(db,
                                 "SELECT landmark_set, spec, stats, voxel_count, voxels, sources, "
                                 "source_voxels, updated_utc FROM selections WHERE state_id = ?1 "
                                 "AND name = ?2",
                                 where);
  if (!stmt) return stmt.error();
  stmt->bind(1, state_id).bind(2, name);
  auto row = stmt->step();
  if (!row) return row.error();
  if (!*row) return missing_name(db, "selections", "selection", state_id, name, *state);
  StoredSelection s;
  s.name = std::string(name);
  s.landmark_set = stmt->column_text(0);
  auto spec_j = parse_json(stmt->column_text(1), where);
  if (!spec_j) return spec_j.error();
  auto spec = landmarks::selection_spec_from_json(*spec_j, where + ": spec");
  if (!spec) return spec.error();
  s.spec = std::move(*spec);
  auto stats_j = parse_json(stmt->column_text(2), where);
  if (!stats_j) return stats_j.error();
  s.stats = stats_from_json(*stats_j);
  const auto count = static_cast<std::size_t>(stmt->column_int64(3));
  const std::string voxels = stmt->column_blob(4);
  if (voxels.size() != count * 4)
    return make_error(ErrorCode::kFormat, where, "stored voxel list has the wrong size");
  s.result.voxels = unpack_u32(voxels, 0, count);
  auto sources = parse_json(stmt->column_text(5), where);
  if (!sources) return sources.error();
  const std::string source_voxels = stmt->column_blob(6);
  std::size_t offset = 0;
  for (const auto& src : *sources) {
    landmarks::SelectionSource source;
    source.landmark_id = src.value("landmark_id", std::uint64_t{0});
    source.label = src.value("label", std::string());
    const auto n = src.value("count", std::size_t{0});
    if ((offset + n) * 4 > source_voxels.size())
      return make_error(ErrorCode::kFormat, where, "stored source voxels are truncated");
    source.voxels = unpack_u32(source_voxels, offset * 4, n);
    offset += n;
    s.result.sources.push_back(std::move(source));
  }
  s.updated_utc = stmt->column_text(7);
  return s;
}

Expected<std::vector<SelectionInfo>> Project::list_selections(std::int64_t state_id) const {
  sqlite3* db = ProjectAccess::db(*this);
  const std::string base = catalogue_path().string();
  auto tx = Transaction::begin(db, Transaction::Kind::kRead, base);
  if (!tx) return tx.error();
  auto state = state_name(db, state_id, base);
  if (!state) return state.error();
  auto stmt = Statement::prepare(db,
                                 "SELECT name, landmark_set, spec, stats, updated_utc FROM "
                                 "selections WHERE state_id = ?1 ORDER BY name",
                                 *state);
  if (!stmt) return stmt.error();
  stmt->bind(1, state_id);
  std::vector<SelectionInfo> out;
  for (;;) {
    auto row = stmt->step();
    if (!row) return row.error();
    if (!*row) break;
    SelectionInfo info;
    info.name = stmt->column_text(0);
    const std::string where = *state + ", selection " + in_quotes(info.name);
    info.landmark_set = stmt->column_text(1);
    auto spec_j = parse_json(stmt->column_text(2), where);
    if (!spec_j) return spec_j.error();
    auto spec = landmarks::selection_spec_from_json(*spec_j, where + ": spec");
    if (!spec) return spec.error();
    info.spec = std::move(*spec);
    auto stats_j = parse_json(stmt->column_text(3), where);
    if (!stats_j) return stats_j.error();
    info.stats = stats_from_json(*stats_j);
    info.updated_utc = stmt->column_text(4);
    out.push_back(std::move(info));
  }
  return out;
}

Expected<void> Project::delete_selection(std::int64_t state_id, std::string_view name) {
  sqlite3* db = ProjectAccess::db(*this);
  const std::string base = catalogue_path().string();
  auto tx = Transaction::begin(db, Transaction::Kind::kWrite, base);
  if (!tx) return tx.error();
  auto state = state_name(db, state_id, base);
  if (!state) return state.error();
  auto stmt =
      Statement::prepare(db, "DELETE FROM selections WHERE state_id = ?1 AND name = ?2", *state);
  if (!stmt) return stmt.error();
  stmt->bind(1, state_id).bind(2, name);
  if (auto r = stmt->run(); !r) return r;
  if (sqlite3_changes(db) == 0)
    return missing_name(db, "selections", "selection", state_id, name, *state);
  return tx->commit();
}

// ---- cells ------------------------------------------------------------------------------------

Expected<std::vector<std::int64_t>> Project::add_cells(
    std::int64_t state_id, const std::vector<population::CellType>& types,
    const std::vector<StoredCell>& cells, const std::optional<std::string>& replace_selection) {
  sqlite3* db = ProjectAccess::db(*this);
  const std::string base = catalogue_path().string();
  auto tx = Transaction::begin(db, Transaction::Kind::kWrite, base);
  if (!tx) return tx.error();
  auto state = state_name(db, state_id, base);
  if (!state) return state.error();
  const std::string where = *state + ", cells";
  for (const auto& t : types) {
    if (t.name.empty() || t.name == population::kSkip || !(t.radius_um > 0.0))
      return make_error(ErrorCode::kInvalidArgument, where + ", cell type " + in_quotes(t.name),
                        "invalid cell type", "a non-empty name other than 'skip' and a radius > 0");
    auto up = Statement::prepare(db,
                                 "INSERT INTO cell_types (state_id, name, body) VALUES (?1, ?2, ?3) "
                                 "ON CONFLICT (state_id, name) DO UPDATE SET body = excluded.body",
                                 where);
    if (!up) return up.error();
    const std::string body = cell_type_json(t).dump();
    up->bind(1, state_id).bind(2, std::string_view(t.name)).bind(3, std::string_view(body));
    if (auto r = up->run(); !r) return r.error();
  }
  if (replace_selection) {
    auto del = Statement::prepare(
        db, "DELETE FROM cells WHERE state_id = ?1 AND selection = ?2 AND manual = 0", where);
    if (!del) return del.error();
    del->bind(1, state_id).bind(2, std::string_view(*replace_selection));
    if (auto r = del->run(); !r) return r.error();
  }
  auto known = names_in(db, "cell_types", state_id, where);
  if (!known) return known.error();
  auto insert = Statement::prepare(
      db,
      "INSERT INTO cells (state_id, type, x_um, y_um, z_um, radius_um, particle_count, "
      "mean_grey, voxel_count, seed_voxel, manual, selection) VALUES (?1, ?2, ?3, ?4, ?5, ?6, "
      "?7, ?8, ?9, ?10, ?11, ?12)",
      where);
  if (!insert) return insert.error();
  std::vector<std::int64_t> ids;
  ids.reserve(cells.size());
  for (const auto& c : cells) {
    if (std::find(known->begin(), known->end(), c.cell.type) == known->end())
      return make_error(ErrorCode::kNotFound, where, "unknown cell type " + in_quotes(c.cell.type),
                        "a type given with the cells or stored before");
    if (!c.cell.position_um.allFinite() || !(c.radius_um > 0.0) || c.particle_count == 0)
      return make_error(ErrorCode::kInvalidArgument, where,
                        "a cell has a non-finite position, a radius <= 0 or no particles",
                        "finite positions, radius > 0, particle_count > 0");
    insert->reset();
    insert->bind(1, state_id)
        .bind(2, std::string_view(c.cell.type))
        .bind(3, c.cell.position_um.x())
        .bind(4, c.cell.position_um.y())
        .bind(5, c.cell.position_um.z())
        .bind(6, c.radius_um)
        .bind(7, static_cast<std::int64_t>(c.particle_count))
        .bind(8, c.cell.mean_grey)
        .bind(9, static_cast<std::int64_t>(c.cell.voxel_count));
    if (c.cell.seed_voxel) insert->bind(10, static_cast<std::int64_t>(*c.cell.seed_voxel));
    else insert->bind_null(10);
    insert->bind(11, std::int64_t{c.cell.manual ? 1 : 0}).bind(12, std::string_view(c.selection));
    if (auto r = insert->run(); !r) return r.error();
    ids.push_back(sqlite3_last_insert_rowid(db));
  }
  if (auto r = tx->commit(); !r) return r.error();
  return ids;
}

Expected<std::vector<StoredCell>> Project::load_cells(std::int64_t state_id) const {
  sqlite3* db = ProjectAccess::db(*this);
  const std::string base = catalogue_path().string();
  auto tx = Transaction::begin(db, Transaction::Kind::kRead, base);
  if (!tx) return tx.error();
  auto state = state_name(db, state_id, base);
  if (!state) return state.error();
  auto stmt = Statement::prepare(db,
                                 "SELECT id, type, x_um, y_um, z_um, radius_um, particle_count, "
                                 "mean_grey, voxel_count, seed_voxel, manual, selection FROM cells "
                                 "WHERE state_id = ?1 ORDER BY id",
                                 *state + ", cells");
  if (!stmt) return stmt.error();
  stmt->bind(1, state_id);
  std::vector<StoredCell> out;
  for (;;) {
    auto row = stmt->step();
    if (!row) return row.error();
    if (!*row) break;
    StoredCell c;
    c.id = stmt->column_int64(0);
    c.cell.type = stmt->column_text(1);
    c.cell.position_um = {stmt->column_double(2), stmt->column_double(3), stmt->column_double(4)};
    c.radius_um = stmt->column_double(5);
    c.particle_count = static_cast<std::uint32_t>(stmt->column_int64(6));
    c.cell.mean_grey = stmt->column_double(7);
    c.cell.voxel_count = static_cast<std::uint32_t>(stmt->column_int64(8));
    if (!stmt->column_is_null(9))
      c.cell.seed_voxel = static_cast<std::uint32_t>(stmt->column_int64(9));
    c.cell.manual = stmt->column_int64(10) != 0;
    c.selection = stmt->column_text(11);
    out.push_back(std::move(c));
  }
  return out;
}

Expected<std::vector<population::CellType>> Project::cell_types(std::int64_t state_id) const {
  sqlite3* db = ProjectAccess::db(*this);
  const std::string base = catalogue_path().string();
  auto state = state_name(db, state_id, base);
  if (!state) return state.error();
  auto stmt = Statement::prepare(
      db, "SELECT name, body FROM cell_types WHERE state_id = ?1 ORDER BY name", *state);
  if (!stmt) return stmt.error();
  stmt->bind(1, state_id);
  std::vector<population::CellType> out;
  for (;;) {
    auto row = stmt->step();
    if (!row) return row.error();
    if (!*row) break;
    const std::string where = *state + ", cell type " + in_quotes(stmt->column_text(0));
    auto j = parse_json(stmt->column_text(1), where);
    if (!j) return j.error();
    auto t = cell_type_from_json(*j, where);
    if (!t) return t.error();
    out.push_back(std::move(*t));
  }
  return out;
}

Expected<std::size_t> Project::remove_cells(std::int64_t state_id,
                                            const std::vector<std::int64_t>& ids) {
  sqlite3* db = ProjectAccess::db(*this);
  const std::string base = catalogue_path().string();
  auto tx = Transaction::begin(db, Transaction::Kind::kWrite, base);
  if (!tx) return tx.error();
  auto state = state_name(db, state_id, base);
  if (!state) return state.error();
  auto del =
      Statement::prepare(db, "DELETE FROM cells WHERE state_id = ?1 AND id = ?2", *state + ", cells");
  if (!del) return del.error();
  for (const auto id : ids) {
    del->reset();
    del->bind(1, state_id).bind(2, id);
    if (auto r = del->run(); !r) return r.error();
    if (sqlite3_changes(db) == 0)
      return make_error(ErrorCode::kNotFound, *state + ", cells",
                        "no cell with id " + std::to_string(id),
                        "an id from 'boodle cells list'");
  }
  if (auto r = tx->commit(); !r) return r.error();
  return ids.size();
}

Expected<std::size_t> Project::clear_cells(std::int64_t state_id,
                                           const std::optional<std::string>& selection) {
  sqlite3* db = ProjectAccess::db(*this);
  const std::string base = catalogue_path().string();
  auto tx = Transaction::begin(db, Transaction::Kind::kWrite, base);
  if (!tx) return tx.error();
  auto state = state_name(db, state_id, base);
  if (!state) return state.error();
  auto del = Statement::prepare(db,
                                selection ? "DELETE FROM cells WHERE state_id = ?1 AND selection = ?2"
                                          : "DELETE FROM cells WHERE state_id = ?1",
                                *state + ", cells");
  if (!del) return del.error();
  del->bind(1, state_id);
  if (selection) del->bind(2, std::string_view(*selection));
  if (auto r = del->run(); !r) return r.error();
  const auto n = static_cast<std::size_t>(sqlite3_changes(db));
  if (auto r = tx->commit(); !r) return r.error();
  return n;
}

}  // namespace boodle::store
