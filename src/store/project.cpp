#include "boodle/store/project.hpp"

#include <sqlite3.h>
#include <unistd.h>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <set>
#include <string>
#include <utility>

#include "access.hpp"
#include "blob_names.hpp"
#include "boodle/core/hash.hpp"
#include "boodle/store/detail/migrations.hpp"
#include "sqlite.hpp"

namespace fs = std::filesystem;

namespace boodle::store {

using detail::ProjectAccess;
using sql::Statement;
using sql::Transaction;

namespace {

constexpr int kBusyTimeoutMs = 5000;
constexpr std::size_t kShortKeyLength = 12;

Error not_a_project(const fs::path& dir) {
  return make_error(ErrorCode::kNotFound, dir.string(), "not a Boodle project (no boodle.sqlite)",
                    "a folder made by 'boodle import'");
}

// One integer from a query that returns at most one row (0 when none).
Expected<std::int64_t> query_int(sqlite3* db, std::string_view text, const std::string& where) {
  auto stmt = Statement::prepare(db, text, where);
  if (!stmt) return stmt.error();
  auto row = stmt->step();
  if (!row) return row.error();
  return *row ? stmt->column_int64(0) : 0;
}

Expected<bool> table_exists(sqlite3* db, std::string_view table, const std::string& where) {
  auto stmt = Statement::prepare(
      db, "SELECT 1 FROM sqlite_master WHERE type = 'table' AND name = ?1", where);
  if (!stmt) return stmt.error();
  stmt->bind(1, table);
  return stmt->step();
}

Expected<int> current_schema_version(sqlite3* db, const std::string& where) {
  auto v = query_int(db, "SELECT COALESCE(MAX(version), 0) FROM schema_version", where);
  if (!v) return v.error();
  return static_cast<int>(*v);
}

Error too_new(const std::string& where, int found, int known) {
  return make_error(
      ErrorCode::kUnsupported, where,
      "the catalogue has schema version " + std::to_string(found) +
          ", newer than this build of Boodle understands (" + std::to_string(known) + ")",
      "a Boodle build that knows schema version " + std::to_string(found) + "; update Boodle");
}

// Creates schema_version when the database is new, refusing foreign databases and newer schemas.
Expected<int> prepare_schema_table(sqlite3* db, const std::string& where, int known) {
  auto tx = Transaction::begin(db, Transaction::Kind::kWrite, where);
  if (!tx) return tx.error();
  auto has = table_exists(db, "schema_version", where);
  if (!has) return has.error();
  if (!*has) {
    auto tables = query_int(
        db, "SELECT COUNT(*) FROM sqlite_master WHERE type = 'table' AND name NOT LIKE 'sqlite_%'",
        where);
    if (!tables) return tables.error();
    if (*tables > 0) {
      return make_error(ErrorCode::kFormat, where,
                        "a SQLite database but not a Boodle catalogue (no schema_version table)",
                        "a catalogue made by 'boodle import'");
    }
    if (auto r = sql::exec(db,
                           "CREATE TABLE schema_version ("
                           " version INTEGER PRIMARY KEY,"
                           " description TEXT NOT NULL,"
                           " applied_utc TEXT NOT NULL"
                           "  DEFAULT (strftime('%Y-%m-%dT%H:%M:%SZ', 'now')))",
                           where);
        !r) {
      return r.error();
    }
  }
  auto version = current_schema_version(db, where);
  if (!version) return version.error();
  if (*version > known) return too_new(where, *version, known);
  if (auto r = tx->commit(); !r) return r.error();
  return *version;
}

// Applies one migration unless another process got there first.
Expected<void> apply_migration(sqlite3* db, const detail::Migration& m, const std::string& where) {
  auto tx = Transaction::begin(db, Transaction::Kind::kWrite, where);
  if (!tx) return tx.error();
  auto version = current_schema_version(db, where);
  if (!version) return version.error();
  if (*version >= m.version) return ok();  // applied by someone else meanwhile
  if (*version != m.version - 1) {
    return make_error(ErrorCode::kFormat, where,
                      "schema version " + std::to_string(*version) + " cannot be migrated to " +
                          std::to_string(m.version));
  }
  if (auto r = sql::exec(db, m.sql, where); !r) {
    auto err = r.error();
    err.what = "migration to schema version " + std::to_string(m.version) + " (" +
               std::string(m.description) + ") failed: " + err.what;
    return err;
  }
  auto row = Statement::prepare(
      db, "INSERT INTO schema_version (version, description) VALUES (?1, ?2)", where);
  if (!row) return row.error();
  row->bind(1, m.version).bind(2, m.description);
  if (auto r = row->run(); !r) return r;
  return tx->commit();
}

Expected<std::string> project_name(sqlite3* db, const std::string& where,
                                   const std::string& default_name) {
  auto read = [&]() -> Expected<std::optional<std::string>> {
    auto stmt = Statement::prepare(db, "SELECT name FROM project WHERE id = 1", where);
    if (!stmt) return stmt.error();
    auto row = stmt->step();
    if (!row) return row.error();
    if (!*row) return std::optional<std::string>();
    return std::optional<std::string>(stmt->column_text(0));
  };
  auto name = read();
  if (!name) return name.error();
  if (*name) return **name;
  auto tx = Transaction::begin(db, Transaction::Kind::kWrite, where);
  if (!tx) return tx.error();
  auto insert = Statement::prepare(
      db, "INSERT INTO project (id, name) VALUES (1, ?1) ON CONFLICT (id) DO NOTHING", where);
  if (!insert) return insert.error();
  insert->bind(1, std::string_view(default_name));
  if (auto r = insert->run(); !r) return r.error();
  if (auto r = tx->commit(); !r) return r.error();
  name = read();
  if (!name) return name.error();
  assert(*name);
  return **name;
}

Expected<std::vector<ScanBlob>> load_scan_blobs(sqlite3* db, std::int64_t scan_id,
                                                const std::string& where) {
  auto stmt = Statement::prepare(db,
                                 "SELECT sb.role, b.hash, b.relative_path, b.size_bytes, "
                                 "b.media_type FROM scan_blobs sb JOIN blobs b ON b.id = "
                                 "sb.blob_id WHERE sb.scan_id = ?1 ORDER BY sb.role",
                                 where);
  if (!stmt) return stmt.error();
  stmt->bind(1, scan_id);
  std::vector<ScanBlob> blobs;
  for (;;) {
    auto row = stmt->step();
    if (!row) return row.error();
    if (!*row) break;
    blobs.push_back({stmt->column_text(0),
                     {stmt->column_text(1), stmt->column_text(2), stmt->column_int64(3),
                      stmt->column_text(4)}});
  }
  return blobs;
}

// Loads the scan matching `filter` ("id = ?1" or "cache_key = ?1") after `bind` binds ?1.
template <class Bind>
Expected<std::optional<ScanRecord>> load_scan(sqlite3* db, std::string_view filter, Bind bind,
                                              const std::string& where) {
  auto stmt = Statement::prepare(db,
                                 "SELECT id, source_path, content_hash, pipeline_params, "
                                 "pipeline_version, code_version, cache_key, stats FROM scans "
                                 "WHERE " +
                                     std::string(filter),
                                 where);
  if (!stmt) return stmt.error();
  bind(*stmt);
  auto row = stmt->step();
  if (!row) return row.error();
  if (!*row) return std::optional<ScanRecord>();
  ScanRecord scan;
  scan.id = stmt->column_int64(0);
  scan.source_path = stmt->column_text(1);
  scan.content_hash = stmt->column_text(2);
  scan.pipeline_params_json = stmt->column_text(3);
  scan.pipeline_version = static_cast<int>(stmt->column_int64(4));
  scan.code_version = stmt->column_text(5);
  scan.cache_key = stmt->column_text(6);
  scan.stats_json = stmt->column_text(7);
  auto blobs = load_scan_blobs(db, scan.id, where);
  if (!blobs) return blobs.error();
  scan.blobs = std::move(*blobs);
  return std::optional<ScanRecord>(std::move(scan));
}

// "" stands for an empty object; anything else must parse.
Expected<std::string> json_text(const std::string& text, const std::string& field) {
  if (text.empty()) return std::string("{}");
  if (!nlohmann::json::accept(text)) {
    return make_error(ErrorCode::kInvalidArgument, field, "is not valid JSON", "JSON text");
  }
  return text;
}

Expected<void> validate_new_scan(const ScanRecord& scan) {
  if (scan.cache_key.empty()) {
    return make_error(ErrorCode::kInvalidArgument, "scans.cache_key", "the cache key is empty",
                      "a non-empty cache key");
  }
  std::set<std::string_view> roles;
  for (const auto& b : scan.blobs) {
    const std::string field = "scan_blobs.role '" + b.role + "'";
    if (b.role.empty()) {
      return make_error(ErrorCode::kInvalidArgument, "scan_blobs.role", "a blob has no role",
                        "a role such as grey, labels, mesh or cloud");
    }
    if (!roles.insert(b.role).second) {
      return make_error(ErrorCode::kInvalidArgument, field, "the role appears twice",
                        "at most one blob per role");
    }
    if (!blob_names::is_hash_hex(b.blob.hash)) {
      return make_error(ErrorCode::kInvalidArgument, field,
                        "blob hash '" + b.blob.hash + "' is not 32 lowercase hex digits",
                        "a BlobRef from put_blob()");
    }
    if (!blob_names::is_blob_relative_path(b.blob.relative_path)) {
      return make_error(
          ErrorCode::kInvalidArgument, field,
          "blob path '" + b.blob.relative_path + "' is not inside the project's blobs/ folder",
          "a BlobRef from put_blob()");
    }
  }
  return ok();
}

// The file must be in place before a row may reference it.
Expected<void> check_blob_file(const fs::path& path, const BlobRef& blob) {
  std::error_code ec;
  const auto size = fs::file_size(path, ec);
  if (ec) {
    return make_error(ErrorCode::kNotFound, path.string(), "blob file is missing",
                      "a file stored with put_blob() before commit_import()");
  }
  if (static_cast<std::int64_t>(size) != blob.size_bytes) {
    return make_error(ErrorCode::kFormat, path.string(),
                      "blob file has " + std::to_string(size) + " bytes, the reference says " +
                          std::to_string(blob.size_bytes));
  }
  return ok();
}

}  // namespace

// ---- lifetime -------------------------------------------------------------------------------

void Project::DbCloser::operator()(sqlite3* db) const { sqlite3_close_v2(db); }

Project::Project(fs::path dir, std::unique_ptr<sqlite3, DbCloser> db)
    : dir_(std::move(dir)), db_(std::move(db)) {
  std::random_device entropy;
  temp_salt_ = (static_cast<std::uint64_t>(entropy()) << 32) ^ entropy();
}
Project::Project(Project&&) noexcept = default;
Project& Project::operator=(Project&&) noexcept = default;
Project::~Project() = default;

fs::path Project::catalogue_path() const { return dir_ / kCatalogueFileName; }

Expected<Project> Project::open(const fs::path& dir, OpenMode mode) {
  return detail::open_with_migrations(dir, mode, detail::builtin_migrations());
}

Expected<Project> detail::open_with_migrations(const fs::path& dir_in, OpenMode mode,
                                               std::span<const Migration> migrations) {
  assert(!migrations.empty() && "the first migration creates the catalogue");
  for (std::size_t i = 0; i < migrations.size(); ++i) {
    assert(migrations[i].version == static_cast<int>(i) + 1 && "versions count up from 1");
  }
  const int known = migrations.back().version;

  std::error_code ec;
  fs::path dir = fs::absolute(dir_in, ec).lexically_normal();
  if (ec)
    return make_error(ErrorCode::kIo, dir_in.string(), "cannot resolve path: " + ec.message());
  if (dir.filename().empty() && dir.has_parent_path() && dir != dir.root_path()) {
    dir = dir.parent_path();  // "proj/" -> "proj"
  }
  const fs::path db_path = dir / kCatalogueFileName;
  const std::string where = db_path.string();

  if (mode == OpenMode::kOpenExisting) {
    if (!fs::is_regular_file(db_path, ec)) return not_a_project(dir);
  } else {
    if (fs::exists(dir, ec) && !fs::is_directory(dir, ec)) {
      return make_error(ErrorCode::kInvalidArgument, dir.string(), "exists and is not a folder",
                        "a project folder or a path to create one at");
    }
    fs::create_directories(dir, ec);
    if (ec)
      return make_error(ErrorCode::kIo, dir.string(), "cannot create folder: " + ec.message());
  }
  fs::create_directories(dir / kBlobFolderName / blob_names::kTempFolder, ec);
  if (ec) {
    return make_error(ErrorCode::kIo, (dir / kBlobFolderName).string(),
                      "cannot create blob folder: " + ec.message());
  }

  sqlite3* raw = nullptr;
  const int flags = SQLITE_OPEN_READWRITE |
                    (mode == OpenMode::kCreateIfMissing ? SQLITE_OPEN_CREATE : 0) |
                    SQLITE_OPEN_EXRESCODE;
  const int rc = sqlite3_open_v2(where.c_str(), &raw, flags, nullptr);
  ProjectAccess::DbPtr db(raw);
  if (rc != SQLITE_OK) return sql::sqlite_error(raw, rc, where, "cannot open the catalogue");
  sqlite3_busy_timeout(db.get(), kBusyTimeoutMs);

  // WAL: readers never block the writer and a crash mid-commit leaves the last commit intact.
  // synchronous=FULL: a commit that returned survives power loss too, not just a process crash.
  {
    auto jm = Statement::prepare(db.get(), "PRAGMA journal_mode = WAL", where);
    if (!jm) return jm.error();
    auto row = jm->step();
    if (!row) return row.error();
    if (!*row || jm->column_text(0) != "wal") {
      return make_error(ErrorCode::kIo, where, "cannot switch the catalogue to WAL mode",
                        "a local file system that supports shared memory");
    }
  }
  if (auto r = sql::exec(db.get(), "PRAGMA foreign_keys = ON; PRAGMA synchronous = FULL", where);
      !r) {
    return r.error();
  }
  auto fk = query_int(db.get(), "PRAGMA foreign_keys", where);
  if (!fk) return fk.error();
  if (*fk != 1) {
    return make_error(ErrorCode::kUnsupported, where, "SQLite refuses to enforce foreign keys",
                      "an SQLite built with foreign key support");
  }

  auto version = prepare_schema_table(db.get(), where, known);
  if (!version) return version.error();
  for (const Migration& m : migrations) {
    if (m.version <= *version) continue;
    if (auto r = apply_migration(db.get(), m, where); !r) return r.error();
  }
  version = current_schema_version(db.get(), where);
  if (!version) return version.error();
  if (*version > known) return too_new(where, *version, known);

  std::string default_name = dir.filename().string();
  if (default_name.empty()) default_name = "project";
  auto name = project_name(db.get(), where, default_name);
  if (!name) return name.error();
  return ProjectAccess::make(std::move(dir), std::move(db), std::move(*name), *version);
}

// ---- catalogue ------------------------------------------------------------------------------

Expected<ImportResult> Project::commit_import(const ImportRecord& record) {
  if (record.series.empty()) {
    return make_error(ErrorCode::kInvalidArgument, "series", "the series name is empty",
                      "a non-empty name");
  }
  if (record.index < 0) {
    return make_error(ErrorCode::kInvalidArgument, "index",
                      "index " + std::to_string(record.index) + " is negative", "an index >= 0");
  }
  if (record.time_h && !std::isfinite(*record.time_h)) {
    return make_error(ErrorCode::kInvalidArgument, "time_h", "the time is not a finite number",
                      "hours, e.g. 24.5");
  }
  const ScanRecord* new_scan = std::get_if<ScanRecord>(&record.scan);
  std::string params_json;
  std::string stats_json;
  if (new_scan != nullptr) {
    if (auto r = validate_new_scan(*new_scan); !r) return r.error();
    auto params = json_text(new_scan->pipeline_params_json, "scans.pipeline_params");
    if (!params) return params.error();
    auto stats = json_text(new_scan->stats_json, "scans.stats");
    if (!stats) return stats.error();
    params_json = std::move(*params);
    stats_json = std::move(*stats);
  }

  sqlite3* db = ProjectAccess::db(*this);
  const std::string where = catalogue_path().string();
  auto tx = Transaction::begin(db, Transaction::Kind::kWrite, where);
  if (!tx) return tx.error();
  ImportResult result;

  // The scan this import points at, if it is stored already.
  std::optional<std::int64_t> scan_id;
  if (const auto* existing = std::get_if<ExistingScan>(&record.scan)) {
    auto stmt = Statement::prepare(db, "SELECT id FROM scans WHERE id = ?1", where);
    if (!stmt) return stmt.error();
    stmt->bind(1, existing->id);
    auto row = stmt->step();
    if (!row) return row.error();
    if (!*row) {
      return make_error(ErrorCode::kNotFound, where + ": scans",
                        "no scan with id " + std::to_string(existing->id));
    }
    scan_id = existing->id;
  } else {
    auto stmt = Statement::prepare(db, "SELECT id FROM scans WHERE cache_key = ?1", where);
    if (!stmt) return stmt.error();
    stmt->bind(1, std::string_view(new_scan->cache_key));
    auto row = stmt->step();
    if (!row) return row.error();
    if (*row) scan_id = stmt->column_int64(0);
  }

  // What the index holds now.
  struct Occupant {
    std::int64_t state_id, scan_id, series_id;
    std::string cache_key;
  };
  std::optional<Occupant> occupant;
  {
    auto stmt = Statement::prepare(db,
                                   "SELECT st.id, st.scan_id, se.id, sc.cache_key FROM states st "
                                   "JOIN series se ON se.id = st.series_id "
                                   "JOIN scans sc ON sc.id = st.scan_id "
                                   "WHERE se.project_id = 1 AND se.name = ?1 AND st.idx = ?2",
                                   where);
    if (!stmt) return stmt.error();
    stmt->bind(1, std::string_view(record.series)).bind(2, record.index);
    auto row = stmt->step();
    if (!row) return row.error();
    if (*row) {
      occupant = Occupant{stmt->column_int64(0), stmt->column_int64(1), stmt->column_int64(2),
                          stmt->column_text(3)};
    }
  }
  if (occupant && scan_id && *scan_id == occupant->scan_id) {
    result.state_id = occupant->state_id;
    result.scan_id = occupant->scan_id;
    result.series_id = occupant->series_id;
    result.already_present = true;
    return result;  // the transaction rolls back having written nothing
  }
  if (occupant && !record.replace) {
    return make_error(ErrorCode::kConflict, where,
                      "series '" + record.series + "' already has a state at index " +
                          std::to_string(record.index) + " (scan " +
                          occupant->cache_key.substr(0, kShortKeyLength) +
                          "); choose another --index or pass --replace");
  }

  // Series.
  if (occupant) {
    result.series_id = occupant->series_id;
  } else {
    auto insert = Statement::prepare(db,
                                     "INSERT INTO series (project_id, name) VALUES (1, ?1) "
                                     "ON CONFLICT (project_id, name) DO NOTHING",
                                     where);
    if (!insert) return insert.error();
    insert->bind(1, std::string_view(record.series));
    if (auto r = insert->run(); !r) return r.error();
    auto select =
        Statement::prepare(db, "SELECT id FROM series WHERE project_id = 1 AND name = ?1", where);
    if (!select) return select.error();
    select->bind(1, std::string_view(record.series));
    auto row = select->step();
    if (!row) return row.error();
    assert(*row);
    result.series_id = select->column_int64(0);
  }

  // Scan and its blobs.
  if (!scan_id) {
    assert(new_scan != nullptr);
    auto insert = Statement::prepare(db,
                                     "INSERT INTO scans (source_path, content_hash, "
                                     "pipeline_params, pipeline_version, code_version, "
                                     "cache_key, stats) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)",
                                     where);
    if (!insert) return insert.error();
    insert->bind(1, std::string_view(new_scan->source_path))
        .bind(2, std::string_view(new_scan->content_hash))
        .bind(3, std::string_view(params_json))
        .bind(4, new_scan->pipeline_version)
        .bind(5, std::string_view(new_scan->code_version))
        .bind(6, std::string_view(new_scan->cache_key))
        .bind(7, std::string_view(stats_json));
    if (auto r = insert->run(); !r) return r.error();
    scan_id = sqlite3_last_insert_rowid(db);
    result.scan_inserted = true;

    auto blob_insert = Statement::prepare(db,
                                          "INSERT INTO blobs (hash, relative_path, size_bytes, "
                                          "media_type) VALUES (?1, ?2, ?3, ?4) "
                                          "ON CONFLICT (relative_path) DO NOTHING",
                                          where);
    if (!blob_insert) return blob_insert.error();
    auto blob_select =
        Statement::prepare(db, "SELECT id FROM blobs WHERE relative_path = ?1", where);
    if (!blob_select) return blob_select.error();
    auto link = Statement::prepare(
        db, "INSERT INTO scan_blobs (scan_id, role, blob_id) VALUES (?1, ?2, ?3)", where);
    if (!link) return link.error();
    for (const ScanBlob& b : new_scan->blobs) {
      // Checked while holding the write lock, so collect_garbage() cannot delete it meanwhile.
      if (auto r = check_blob_file(blob_path(b.blob), b.blob); !r) return r.error();
      blob_insert->reset();
      blob_insert->bind(1, std::string_view(b.blob.hash))
          .bind(2, std::string_view(b.blob.relative_path))
          .bind(3, b.blob.size_bytes)
          .bind(4, std::string_view(b.blob.media_type));
      if (auto r = blob_insert->run(); !r) return r.error();
      blob_select->reset();
      blob_select->bind(1, std::string_view(b.blob.relative_path));
      auto row = blob_select->step();
      if (!row) return row.error();
      assert(*row);
      const std::int64_t blob_id = blob_select->column_int64(0);
      link->reset();
      link->bind(1, *scan_id).bind(2, std::string_view(b.role)).bind(3, blob_id);
      if (auto r = link->run(); !r) return r.error();
    }
  }
  result.scan_id = *scan_id;

  // State.
  if (occupant) {
    auto update = Statement::prepare(
        db, "UPDATE states SET scan_id = ?1, time_h = ?2, label = ?3 WHERE id = ?4", where);
    if (!update) return update.error();
    update->bind(1, *scan_id)
        .bind(2, record.time_h)
        .bind(3, std::string_view(record.label))
        .bind(4, occupant->state_id);
    if (auto r = update->run(); !r) return r.error();
    result.state_id = occupant->state_id;
    result.replaced_scan_id = occupant->scan_id;
  } else {
    auto insert = Statement::prepare(db,
                                     "INSERT INTO states (series_id, idx, time_h, label, scan_id) "
                                     "VALUES (?1, ?2, ?3, ?4, ?5)",
                                     where);
    if (!insert) return insert.error();
    insert->bind(1, result.series_id)
        .bind(2, record.index)
        .bind(3, record.time_h)
        .bind(4, std::string_view(record.label))
        .bind(5, *scan_id);
    if (auto r = insert->run(); !r) return r.error();
    result.state_id = sqlite3_last_insert_rowid(db);
  }
  if (auto r = tx->commit(); !r) return r.error();
  return result;
}

Expected<std::optional<ScanRecord>> Project::find_scan_by_cache_key(
    std::string_view cache_key) const {
  return load_scan(
      ProjectAccess::db(*this), "cache_key = ?1", [&](Statement& s) { s.bind(1, cache_key); },
      catalogue_path().string());
}

Expected<ScanRecord> Project::scan(std::int64_t id) const {
  const std::string where = catalogue_path().string();
  auto scan = load_scan(
      ProjectAccess::db(*this), "id = ?1", [&](Statement& s) { s.bind(1, id); }, where);
  if (!scan) return scan.error();
  if (!*scan) {
    return make_error(ErrorCode::kNotFound, where + ": scans",
                      "no scan with id " + std::to_string(id));
  }
  return std::move(**scan);
}

Expected<std::optional<StateRecord>> Project::find_state(std::string_view series, int index) const {
  auto stmt = Statement::prepare(ProjectAccess::db(*this),
                                 "SELECT st.id, st.idx, st.time_h, st.label, st.scan_id "
                                 "FROM states st JOIN series se ON se.id = st.series_id "
                                 "WHERE se.project_id = 1 AND se.name = ?1 AND st.idx = ?2",
                                 catalogue_path().string());
  if (!stmt) return stmt.error();
  stmt->bind(1, series).bind(2, index);
  auto row = stmt->step();
  if (!row) return row.error();
  if (!*row) return std::optional<StateRecord>();
  StateRecord state;
  state.id = stmt->column_int64(0);
  state.series = std::string(series);
  state.index = static_cast<int>(stmt->column_int64(1));
  state.time_h = stmt->column_optional_double(2);
  state.label = stmt->column_text(3);
  state.scan_id = stmt->column_int64(4);
  return std::optional<StateRecord>(std::move(state));
}

Expected<Catalogue> Project::list() const {
  sqlite3* db = ProjectAccess::db(*this);
  const std::string where = catalogue_path().string();
  // One read transaction: a concurrent import is either wholly in the listing or not at all.
  auto tx = Transaction::begin(db, Transaction::Kind::kRead, where);
  if (!tx) return tx.error();

  std::map<std::int64_t, std::vector<ScanBlob>> blobs_by_scan;
  {
    auto stmt = Statement::prepare(db,
                                   "SELECT sb.scan_id, sb.role, b.hash, b.relative_path, "
                                   "b.size_bytes, b.media_type FROM scan_blobs sb "
                                   "JOIN blobs b ON b.id = sb.blob_id "
                                   "WHERE sb.scan_id IN (SELECT scan_id FROM states) "
                                   "ORDER BY sb.scan_id, sb.role",
                                   where);
    if (!stmt) return stmt.error();
    for (;;) {
      auto row = stmt->step();
      if (!row) return row.error();
      if (!*row) break;
      blobs_by_scan[stmt->column_int64(0)].push_back(
          {stmt->column_text(1),
           {stmt->column_text(2), stmt->column_text(3), stmt->column_int64(4),
            stmt->column_text(5)}});
    }
  }

  Catalogue catalogue;
  catalogue.project_name = name_;
  catalogue.dir = dir_;
  catalogue.schema_version = schema_version_;
  auto stmt = Statement::prepare(db,
                                 "SELECT se.name, st.id, st.idx, st.time_h, st.label, sc.id, "
                                 "sc.cache_key, sc.source_path, sc.stats FROM series se "
                                 "LEFT JOIN states st ON st.series_id = se.id "
                                 "LEFT JOIN scans sc ON sc.id = st.scan_id "
                                 "WHERE se.project_id = 1 ORDER BY se.name, st.idx",
                                 where);
  if (!stmt) return stmt.error();
  for (;;) {
    auto row = stmt->step();
    if (!row) return row.error();
    if (!*row) break;
    std::string series = stmt->column_text(0);
    if (catalogue.series.empty() || catalogue.series.back().name != series) {
      catalogue.series.push_back({std::move(series), {}});
    }
    if (stmt->column_is_null(1)) continue;  // a series without states
    CatalogueState state;
    state.index = static_cast<int>(stmt->column_int64(2));
    state.time_h = stmt->column_optional_double(3);
    state.label = stmt->column_text(4);
    state.scan_id = stmt->column_int64(5);
    state.cache_key = stmt->column_text(6);
    state.source_path = stmt->column_text(7);
    state.stats_json = stmt->column_text(8);
    if (auto it = blobs_by_scan.find(state.scan_id); it != blobs_by_scan.end()) {
      state.blobs = it->second;
    }
    catalogue.series.back().states.push_back(std::move(state));
  }
  return catalogue;
}

Expected<void> Project::check_integrity(BlobCheck level) const {
  sqlite3* db = ProjectAccess::db(*this);
  const std::string where = catalogue_path().string();
  auto tx = Transaction::begin(db, Transaction::Kind::kRead, where);
  if (!tx) return tx.error();
  {
    auto stmt = Statement::prepare(db, "PRAGMA integrity_check", where);
    if (!stmt) return stmt.error();
    std::string problems;
    for (;;) {
      auto row = stmt->step();
      if (!row) return row.error();
      if (!*row) break;
      const std::string line = stmt->column_text(0);
      if (line != "ok") problems += (problems.empty() ? "" : "; ") + line;
    }
    if (!problems.empty()) {
      return make_error(ErrorCode::kFormat, where, "integrity check failed: " + problems);
    }
  }
  {
    auto stmt = Statement::prepare(db, "PRAGMA foreign_key_check", where);
    if (!stmt) return stmt.error();
    auto row = stmt->step();
    if (!row) return row.error();
    if (*row) {
      return make_error(
          ErrorCode::kFormat, where + ": " + stmt->column_text(0),
          "row " + stmt->column_text(1) + " references a missing row in " + stmt->column_text(2));
    }
  }
  auto stmt = Statement::prepare(
      db, "SELECT hash, relative_path, size_bytes, media_type FROM blobs ORDER BY id", where);
  if (!stmt) return stmt.error();
  for (;;) {
    auto row = stmt->step();
    if (!row) return row.error();
    if (!*row) break;
    const BlobRef blob{stmt->column_text(0), stmt->column_text(1), stmt->column_int64(2),
                       stmt->column_text(3)};
    const fs::path path = blob_path(blob);
    if (auto r = check_blob_file(path, blob); !r) {
      auto err = r.error();
      err.code = ErrorCode::kFormat;
      return err;
    }
    if (level == BlobCheck::kContent) {
      auto hash = hash_file(path);
      if (!hash) return hash.error();
      if (hash->hex() != blob.hash) {
        return make_error(
            ErrorCode::kFormat, path.string(),
            "blob content hashes to " + hash->hex() + ", not its name's " + blob.hash);
      }
    }
  }
  return ok();
}

// ---- detail ---------------------------------------------------------------------------------

Expected<std::string> detail::dump_tables(const Project& project) {
  sqlite3* db = ProjectAccess::db(project);
  const std::string where = project.catalogue_path().string();
  auto tables = Statement::prepare(
      db,
      "SELECT name FROM sqlite_master WHERE type = 'table' AND name NOT LIKE 'sqlite_%' "
      "ORDER BY name",
      where);
  if (!tables) return tables.error();
  std::vector<std::string> names;
  for (;;) {
    auto row = tables->step();
    if (!row) return row.error();
    if (!*row) break;
    names.push_back(tables->column_text(0));
  }
  std::string out;
  for (const auto& name : names) {
    auto rows = Statement::prepare(db, "SELECT * FROM \"" + name + "\" ORDER BY rowid", where);
    if (!rows) return rows.error();
    out += "[" + name + "]\n";
    for (;;) {
      auto row = rows->step();
      if (!row) return row.error();
      if (!*row) break;
      for (int c = 0; c < rows->column_count(); ++c) {
        if (c > 0) out += " | ";
        out += rows->column_is_null(c) ? "NULL" : rows->column_text(c);
      }
      out += "\n";
    }
  }
  return out;
}

Expected<std::string> detail::query_text(const Project& project, std::string_view text) {
  auto stmt =
      Statement::prepare(ProjectAccess::db(project), text, project.catalogue_path().string());
  if (!stmt) return stmt.error();
  auto row = stmt->step();
  if (!row) return row.error();
  if (!*row || stmt->column_is_null(0)) return std::string();
  return stmt->column_text(0);
}

}  // namespace boodle::store
