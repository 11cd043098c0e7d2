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
  auto row = sql::first_row(db, text, where);
  if (!row) return row.error();
  return *row ? (*row)->column_int64(0) : 0;
}

// Whether a query bound to `values` returns any row.
template <class... Values>
Expected<bool> has_row(sqlite3* db, std::string_view text, const std::string& where,
                       const Values&... values) {
  auto row = sql::first_row(db, text, where, values...);
  if (!row) return row.error();
  return row->has_value();
}

Expected<bool> table_exists(sqlite3* db, std::string_view table, const std::string& where) {
  return has_row(db, "SELECT 1 FROM sqlite_master WHERE type = 'table' AND name = ?1", where,
                 table);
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
  if (auto r = sql::run(db, "INSERT INTO schema_version (version, description) VALUES (?1, ?2)",
                        where, m.version, m.description);
      !r)
    return r;
  return tx->commit();
}

Expected<std::string> project_name(sqlite3* db, const std::string& where,
                                   const std::string& default_name) {
  auto read = [&]() -> Expected<std::optional<std::string>> {
    auto row = sql::first_row(db, "SELECT name FROM project WHERE id = 1", where);
    if (!row) return row.error();
    if (!*row) return std::optional<std::string>();
    return std::optional<std::string>((*row)->column_text(0));
  };
  auto name = read();
  if (!name) return name.error();
  if (*name) return **name;
  auto tx = Transaction::begin(db, Transaction::Kind::kWrite, where);
  if (!tx) return tx.error();
  if (auto r =
          sql::run(db, "INSERT INTO project (id, name) VALUES (1, ?1) ON CONFLICT (id) DO NOTHING",
                   where, default_name);
      !r)
    return r.error();
  if (auto r = tx->commit(); !r) return r.error();
  name = read();
  if (!name) return name.error();
  assert(*name);
  return **name;
}

// The blob whose hash, relative_path, size_bytes and media_type are columns first, first + 1, ...
BlobRef blob_at(const Statement& row, int first) {
  return {row.column_text(first), row.column_text(first + 1), row.column_int64(first + 2),
          row.column_text(first + 3)};
}

Expected<std::vector<ScanBlob>> load_scan_blobs(sqlite3* db, std::int64_t scan_id,
                                                const std::string& where) {
  auto stmt = Statement::prepare(db,
                                 "SELECT sb.role, b.hash, b.relative_path, b.size_bytes, "
                                 "b.media_type FROM scan_blobs sb JOIN blobs b ON b.id = "
                                 "sb.blob_id WHERE sb.scan_id = ?1 ORDER BY sb.role",
                                 where);
  if (stmt) stmt->bind(1, scan_id);
  return sql::collect<ScanBlob>(std::move(stmt), [](const Statement& row) {
    return ScanBlob{row.column_text(0), blob_at(row, 1)};
  });
}

// Loads the scan matching `filter` ("id = ?1" or "cache_key = ?1") with ?1 bound to `key`.
template <class Key>
Expected<std::optional<ScanRecord>> load_scan(sqlite3* db, std::string_view filter, const Key& key,
                                              const std::string& where) {
  auto found = sql::first_row(db,
                              "SELECT id, source_path, content_hash, pipeline_params, "
                              "pipeline_version, code_version, cache_key, stats FROM scans "
                              "WHERE " +
                                  std::string(filter),
                              where, key);
  if (!found) return found.error();
  if (!*found) return std::optional<ScanRecord>();
  const Statement& row = **found;
  ScanRecord scan;
  scan.id = row.column_int64(0);
  scan.source_path = row.column_text(1);
  scan.content_hash = row.column_text(2);
  scan.pipeline_params_json = row.column_text(3);
  scan.pipeline_version = static_cast<int>(row.column_int64(4));
  scan.code_version = row.column_text(5);
  scan.cache_key = row.column_text(6);
  scan.stats_json = row.column_text(7);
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

namespace {

// The absolute project folder for `dir_in`, created with kCreateIfMissing, with its blob temp
// folder in place.
Expected<fs::path> project_folder(const fs::path& dir_in, OpenMode mode) {
  std::error_code ec;
  fs::path dir = fs::absolute(dir_in, ec).lexically_normal();
  if (ec)
    return make_error(ErrorCode::kIo, dir_in.string(), "cannot resolve path: " + ec.message());
  if (dir.filename().empty() && dir.has_parent_path() && dir != dir.root_path()) {
    dir = dir.parent_path();  // "proj/" -> "proj"
  }
  if (mode == OpenMode::kOpenExisting) {
    if (!fs::is_regular_file(dir / kCatalogueFileName, ec)) return not_a_project(dir);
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
  return dir;
}

// Opens the catalogue file `where` and sets the connection up for crash-safe use.
Expected<ProjectAccess::DbPtr> open_catalogue(const std::string& where, OpenMode mode) {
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
  auto mode_row = sql::first_row(db.get(), "PRAGMA journal_mode = WAL", where);
  if (!mode_row) return mode_row.error();
  if (!*mode_row || (*mode_row)->column_text(0) != "wal") {
    return make_error(ErrorCode::kIo, where, "cannot switch the catalogue to WAL mode",
                      "a local file system that supports shared memory");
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
  return db;
}

// Brings the schema up to the newest of `migrations`; returns the version reached.
Expected<int> migrate(sqlite3* db, const std::string& where,
                      std::span<const detail::Migration> migrations) {
  const int known = migrations.back().version;
  auto version = prepare_schema_table(db, where, known);
  if (!version) return version.error();
  for (const detail::Migration& m : migrations) {
    if (m.version <= *version) continue;
    if (auto r = apply_migration(db, m, where); !r) return r.error();
  }
  // Another process may have migrated further meanwhile.
  version = current_schema_version(db, where);
  if (!version) return version.error();
  if (*version > known) return too_new(where, *version, known);
  return version;
}

}  // namespace

Expected<Project> detail::open_with_migrations(const fs::path& dir_in, OpenMode mode,
                                               std::span<const Migration> migrations) {
  assert(!migrations.empty() && "the first migration creates the catalogue");
  for (std::size_t i = 0; i < migrations.size(); ++i) {
    assert(migrations[i].version == static_cast<int>(i) + 1 && "versions count up from 1");
  }
  auto dir = project_folder(dir_in, mode);
  if (!dir) return dir.error();
  const std::string where = (*dir / kCatalogueFileName).string();
  auto db = open_catalogue(where, mode);
  if (!db) return db.error();
  auto version = migrate(db->get(), where, migrations);
  if (!version) return version.error();
  std::string default_name = dir->filename().string();
  if (default_name.empty()) default_name = "project";
  auto name = project_name(db->get(), where, default_name);
  if (!name) return name.error();
  return ProjectAccess::make(std::move(*dir), std::move(*db), std::move(*name), *version);
}

// ---- catalogue ------------------------------------------------------------------------------

namespace {

// A new scan of an import, checked, with its JSON texts normalised ("" -> "{}").
struct NewScan {
  const ScanRecord* scan = nullptr;  // null when the import names an ExistingScan
  std::string params_json;
  std::string stats_json;
};

// Everything about an import that can be checked before the catalogue is touched.
Expected<NewScan> check_import(const ImportRecord& record) {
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
  NewScan out;
  out.scan = std::get_if<ScanRecord>(&record.scan);
  if (out.scan == nullptr) return out;
  if (auto r = validate_new_scan(*out.scan); !r) return r.error();
  auto params = json_text(out.scan->pipeline_params_json, "scans.pipeline_params");
  if (!params) return params.error();
  auto stats = json_text(out.scan->stats_json, "scans.stats");
  if (!stats) return stats.error();
  out.params_json = std::move(*params);
  out.stats_json = std::move(*stats);
  return out;
}

// The stored scan an import points at: the ExistingScan (kNotFound when absent), or a stored
// scan with the new scan's cache key (nullopt when there is none, so the scan is new).
Expected<std::optional<std::int64_t>> stored_scan_id(sqlite3* db, const ImportRecord& record,
                                                     const std::string& where) {
  if (const auto* existing = std::get_if<ExistingScan>(&record.scan)) {
    auto found = has_row(db, "SELECT id FROM scans WHERE id = ?1", where, existing->id);
    if (!found) return found.error();
    if (!*found) {
      return make_error(ErrorCode::kNotFound, where + ": scans",
                        "no scan with id " + std::to_string(existing->id));
    }
    return std::optional<std::int64_t>(existing->id);
  }
  auto row = sql::first_row(db, "SELECT id FROM scans WHERE cache_key = ?1", where,
                            std::get<ScanRecord>(record.scan).cache_key);
  if (!row) return row.error();
  if (!*row) return std::optional<std::int64_t>();
  return std::optional<std::int64_t>((*row)->column_int64(0));
}

// The state that holds an import's (series, index) already.
struct Occupant {
  std::int64_t state_id = 0, scan_id = 0, series_id = 0;
  std::string cache_key;
};

Expected<std::optional<Occupant>> find_occupant(sqlite3* db, const ImportRecord& record,
                                                const std::string& where) {
  auto row = sql::first_row(db,
                            "SELECT st.id, st.scan_id, se.id, sc.cache_key FROM states st "
                            "JOIN series se ON se.id = st.series_id "
                            "JOIN scans sc ON sc.id = st.scan_id "
                            "WHERE se.project_id = 1 AND se.name = ?1 AND st.idx = ?2",
                            where, record.series, record.index);
  if (!row) return row.error();
  if (!*row) return std::optional<Occupant>();
  const Statement& r = **row;
  return std::optional<Occupant>(
      Occupant{r.column_int64(0), r.column_int64(1), r.column_int64(2), r.column_text(3)});
}

// The id of series `name`, inserted when missing.
Expected<std::int64_t> ensure_series(sqlite3* db, const std::string& name,
                                     const std::string& where) {
  if (auto r = sql::run(db,
                        "INSERT INTO series (project_id, name) VALUES (1, ?1) "
                        "ON CONFLICT (project_id, name) DO NOTHING",
                        where, name);
      !r)
    return r.error();
  auto row =
      sql::first_row(db, "SELECT id FROM series WHERE project_id = 1 AND name = ?1", where, name);
  if (!row) return row.error();
  assert(*row);
  return (*row)->column_int64(0);
}

// Records the scan's blob files (one row per file, shared between scans) and links them to the
// scan under their roles. Each file is checked while this transaction holds the write lock, so
// collect_garbage() cannot delete it between the check and the commit.
Expected<void> link_scan_blobs(const Project& project, sqlite3* db, std::int64_t scan_id,
                               const std::vector<ScanBlob>& blobs, const std::string& where) {
  for (const ScanBlob& b : blobs) {
    if (auto r = check_blob_file(project.blob_path(b.blob), b.blob); !r) return r.error();
    if (auto r = sql::run(db,
                          "INSERT INTO blobs (hash, relative_path, size_bytes, media_type) VALUES "
                          "(?1, ?2, ?3, ?4) ON CONFLICT (relative_path) DO NOTHING",
                          where, b.blob.hash, b.blob.relative_path, b.blob.size_bytes,
                          b.blob.media_type);
        !r)
      return r;
    auto row = sql::first_row(db, "SELECT id FROM blobs WHERE relative_path = ?1", where,
                              b.blob.relative_path);
    if (!row) return row.error();
    assert(*row);
    if (auto r = sql::run(db, "INSERT INTO scan_blobs (scan_id, role, blob_id) VALUES (?1, ?2, ?3)",
                          where, scan_id, b.role, (*row)->column_int64(0));
        !r)
      return r;
  }
  return ok();
}

// Inserts a new scan row and its blob rows; returns the scan's id.
Expected<std::int64_t> insert_scan(const Project& project, sqlite3* db, const NewScan& scan,
                                   const std::string& where) {
  assert(scan.scan != nullptr && "only a new scan is inserted");
  const ScanRecord& s = *scan.scan;
  if (auto r = sql::run(db,
                        "INSERT INTO scans (source_path, content_hash, pipeline_params, "
                        "pipeline_version, code_version, cache_key, stats) VALUES (?1, ?2, ?3, "
                        "?4, ?5, ?6, ?7)",
                        where, s.source_path, s.content_hash, scan.params_json, s.pipeline_version,
                        s.code_version, s.cache_key, scan.stats_json);
      !r)
    return r.error();
  const std::int64_t scan_id = sqlite3_last_insert_rowid(db);
  if (auto r = link_scan_blobs(project, db, scan_id, s.blobs, where); !r) return r.error();
  return scan_id;
}

// Points the occupant at the scan (--replace), or inserts a new state; fills in result.state_id.
Expected<void> place_state(sqlite3* db, const ImportRecord& record,
                           const std::optional<Occupant>& occupant, ImportResult& result,
                           const std::string& where) {
  if (occupant) {
    if (auto r =
            sql::run(db, "UPDATE states SET scan_id = ?1, time_h = ?2, label = ?3 WHERE id = ?4",
                     where, result.scan_id, record.time_h, record.label, occupant->state_id);
        !r)
      return r;
    result.state_id = occupant->state_id;
    result.replaced_scan_id = occupant->scan_id;
    return ok();
  }
  if (auto r = sql::run(db,
                        "INSERT INTO states (series_id, idx, time_h, label, scan_id) VALUES (?1, "
                        "?2, ?3, ?4, ?5)",
                        where, result.series_id, record.index, record.time_h, record.label,
                        result.scan_id);
      !r)
    return r;
  result.state_id = sqlite3_last_insert_rowid(db);
  return ok();
}

}  // namespace

// The order is what makes an import crash-consistent. The blob files were hashed, fsynced and
// renamed into place by put_blob() before this call; here every row (series, scan, blobs, links,
// state) is written inside ONE write transaction, each blob file is checked under its lock, and
// the single commit at the end publishes them together. A crash before the commit leaves only
// orphan files (collect_garbage() removes them), never a row that names a missing file. The write
// lock is taken before the lookups, so two imports cannot both find the same index free.
Expected<ImportResult> Project::commit_import(const ImportRecord& record) {
  auto new_scan = check_import(record);
  if (!new_scan) return new_scan.error();
  sqlite3* db = ProjectAccess::db(*this);
  const std::string where = catalogue_path().string();
  auto tx = Transaction::begin(db, Transaction::Kind::kWrite, where);
  if (!tx) return tx.error();

  auto scan_id = stored_scan_id(db, record, where);
  if (!scan_id) return scan_id.error();
  auto occupant = find_occupant(db, record, where);
  if (!occupant) return occupant.error();
  ImportResult result;
  if (*occupant && *scan_id && **scan_id == (*occupant)->scan_id) {
    result.state_id = (*occupant)->state_id;
    result.scan_id = (*occupant)->scan_id;
    result.series_id = (*occupant)->series_id;
    result.already_present = true;
    return result;  // the transaction rolls back having written nothing
  }
  if (*occupant && !record.replace) {
    return make_error(ErrorCode::kConflict, where,
                      "series '" + record.series + "' already has a state at index " +
                          std::to_string(record.index) + " (scan " +
                          (*occupant)->cache_key.substr(0, kShortKeyLength) +
                          "); choose another --index or pass --replace");
  }

  if (*occupant) {
    result.series_id = (*occupant)->series_id;
  } else {
    auto series_id = ensure_series(db, record.series, where);
    if (!series_id) return series_id.error();
    result.series_id = *series_id;
  }
  if (*scan_id) {
    result.scan_id = **scan_id;
  } else {
    auto inserted = insert_scan(*this, db, *new_scan, where);
    if (!inserted) return inserted.error();
    result.scan_id = *inserted;
    result.scan_inserted = true;
  }
  if (auto r = place_state(db, record, *occupant, result, where); !r) return r.error();
  if (auto r = tx->commit(); !r) return r.error();
  return result;
}

Expected<std::optional<ScanRecord>> Project::find_scan_by_cache_key(
    std::string_view cache_key) const {
  return load_scan(ProjectAccess::db(*this), "cache_key = ?1", cache_key,
                   catalogue_path().string());
}

Expected<ScanRecord> Project::scan(std::int64_t id) const {
  const std::string where = catalogue_path().string();
  auto scan = load_scan(ProjectAccess::db(*this), "id = ?1", id, where);
  if (!scan) return scan.error();
  if (!*scan) {
    return make_error(ErrorCode::kNotFound, where + ": scans",
                      "no scan with id " + std::to_string(id));
  }
  return std::move(**scan);
}

Expected<std::optional<StateRecord>> Project::find_state(std::string_view series, int index) const {
  auto found = sql::first_row(ProjectAccess::db(*this),
                              "SELECT st.id, st.idx, st.time_h, st.label, st.scan_id "
                              "FROM states st JOIN series se ON se.id = st.series_id "
                              "WHERE se.project_id = 1 AND se.name = ?1 AND st.idx = ?2",
                              catalogue_path().string(), series, index);
  if (!found) return found.error();
  if (!*found) return std::optional<StateRecord>();
  const Statement& row = **found;
  StateRecord state;
  state.id = row.column_int64(0);
  state.series = std::string(series);
  state.index = static_cast<int>(row.column_int64(1));
  state.time_h = row.column_optional_double(2);
  state.label = row.column_text(3);
  state.scan_id = row.column_int64(4);
  return std::optional<StateRecord>(std::move(state));
}

namespace {

// The blobs of every scan that a state references, by scan id, each in role order.
Expected<std::map<std::int64_t, std::vector<ScanBlob>>> blobs_of_listed_scans(
    sqlite3* db, const std::string& where) {
  auto stmt = Statement::prepare(db,
                                 "SELECT sb.scan_id, sb.role, b.hash, b.relative_path, "
                                 "b.size_bytes, b.media_type FROM scan_blobs sb "
                                 "JOIN blobs b ON b.id = sb.blob_id "
                                 "WHERE sb.scan_id IN (SELECT scan_id FROM states) "
                                 "ORDER BY sb.scan_id, sb.role",
                                 where);
  if (!stmt) return stmt.error();
  std::map<std::int64_t, std::vector<ScanBlob>> by_scan;
  auto r = stmt->for_each_row([&] {
    by_scan[stmt->column_int64(0)].push_back({stmt->column_text(1), blob_at(*stmt, 2)});
  });
  if (!r) return r.error();
  return by_scan;
}

// PRAGMA integrity_check's complaints, joined ("" when it says ok).
Expected<std::string> integrity_problems(sqlite3* db, const std::string& where) {
  auto stmt = Statement::prepare(db, "PRAGMA integrity_check", where);
  if (!stmt) return stmt.error();
  std::string problems;
  auto r = stmt->for_each_row([&] {
    const std::string line = stmt->column_text(0);
    if (line != "ok") problems += (problems.empty() ? "" : "; ") + line;
  });
  if (!r) return r.error();
  return problems;
}

}  // namespace

Expected<Catalogue> Project::list() const {
  sqlite3* db = ProjectAccess::db(*this);
  const std::string where = catalogue_path().string();
  // One read transaction: a concurrent import is either wholly in the listing or not at all.
  auto tx = Transaction::begin(db, Transaction::Kind::kRead, where);
  if (!tx) return tx.error();
  auto blobs_by_scan = blobs_of_listed_scans(db, where);
  if (!blobs_by_scan) return blobs_by_scan.error();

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
  auto r = stmt->for_each_row([&] {
    std::string series = stmt->column_text(0);
    if (catalogue.series.empty() || catalogue.series.back().name != series) {
      catalogue.series.push_back({std::move(series), {}});
    }
    if (stmt->column_is_null(1)) return;  // a series without states
    CatalogueState state;
    state.index = static_cast<int>(stmt->column_int64(2));
    state.time_h = stmt->column_optional_double(3);
    state.label = stmt->column_text(4);
    state.scan_id = stmt->column_int64(5);
    state.cache_key = stmt->column_text(6);
    state.source_path = stmt->column_text(7);
    state.stats_json = stmt->column_text(8);
    if (auto it = blobs_by_scan->find(state.scan_id); it != blobs_by_scan->end()) {
      state.blobs = it->second;
    }
    catalogue.series.back().states.push_back(std::move(state));
  });
  if (!r) return r.error();
  return catalogue;
}

Expected<void> Project::check_integrity(BlobCheck level) const {
  sqlite3* db = ProjectAccess::db(*this);
  const std::string where = catalogue_path().string();
  auto tx = Transaction::begin(db, Transaction::Kind::kRead, where);
  if (!tx) return tx.error();
  auto problems = integrity_problems(db, where);
  if (!problems) return problems.error();
  if (!problems->empty()) {
    return make_error(ErrorCode::kFormat, where, "integrity check failed: " + *problems);
  }
  auto dangling = sql::first_row(db, "PRAGMA foreign_key_check", where);
  if (!dangling) return dangling.error();
  if (*dangling) {
    const Statement& row = **dangling;
    return make_error(
        ErrorCode::kFormat, where + ": " + row.column_text(0),
        "row " + row.column_text(1) + " references a missing row in " + row.column_text(2));
  }
  auto stmt = Statement::prepare(
      db, "SELECT hash, relative_path, size_bytes, media_type FROM blobs ORDER BY id", where);
  if (!stmt) return stmt.error();
  return stmt->for_each_row([&]() -> Expected<void> {
    const BlobRef blob = blob_at(*stmt, 0);
    const fs::path path = blob_path(blob);
    if (auto r = check_blob_file(path, blob); !r) {
      auto err = r.error();
      err.code = ErrorCode::kFormat;
      return err;
    }
    if (level != BlobCheck::kContent) return ok();
    auto hash = hash_file(path);
    if (!hash) return hash.error();
    if (hash->hex() != blob.hash) {
      return make_error(ErrorCode::kFormat, path.string(),
                        "blob content hashes to " + hash->hex() + ", not its name's " + blob.hash);
    }
    return ok();
  });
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
  auto names = sql::collect<std::string>(std::move(tables),
                                         [](const Statement& row) { return row.column_text(0); });
  if (!names) return names.error();
  std::string out;
  for (const auto& name : *names) {
    auto rows = Statement::prepare(db, "SELECT * FROM \"" + name + "\" ORDER BY rowid", where);
    if (!rows) return rows.error();
    out += "[" + name + "]\n";
    auto r = rows->for_each_row([&] {
      for (int c = 0; c < rows->column_count(); ++c) {
        if (c > 0) out += " | ";
        out += rows->column_is_null(c) ? "NULL" : rows->column_text(c);
      }
      out += "\n";
    });
    if (!r) return r.error();
  }
  return out;
}

Expected<std::string> detail::query_text(const Project& project, std::string_view text) {
  auto row = sql::first_row(ProjectAccess::db(project), text, project.catalogue_path().string());
  if (!row) return row.error();
  if (!*row || (*row)->column_is_null(0)) return std::string();
  return (*row)->column_text(0);
}

}  // namespace boodle::store
