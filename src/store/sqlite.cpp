#include "sqlite.hpp"

#include <cassert>
#include <string>
#include <utility>

namespace boodle::store::sql {

Error sqlite_error(sqlite3* db, int rc, const std::string& where, std::string_view doing) {
  ErrorCode code = ErrorCode::kInternal;
  std::string detail = db != nullptr ? sqlite3_errmsg(db) : sqlite3_errstr(rc);
  switch (rc & 0xff) {
    case SQLITE_BUSY:
    case SQLITE_LOCKED:
      code = ErrorCode::kIo;
      detail += " (another process holds the catalogue's lock)";
      break;
    case SQLITE_CONSTRAINT:
      code = ErrorCode::kConflict;
      break;
    case SQLITE_CORRUPT:
    case SQLITE_NOTADB:
    case SQLITE_SCHEMA:
      code = ErrorCode::kFormat;
      break;
    case SQLITE_IOERR:
    case SQLITE_FULL:
    case SQLITE_CANTOPEN:
    case SQLITE_READONLY:
    case SQLITE_PERM:
    case SQLITE_NOMEM:
      code = ErrorCode::kIo;
      break;
    default:
      break;
  }
  return make_error(code, where, std::string(doing) + ": " + detail);
}

Expected<void> exec(sqlite3* db, std::string_view sql, const std::string& where) {
  const std::string text(sql);
  char* message = nullptr;
  const int rc = sqlite3_exec(db, text.c_str(), nullptr, nullptr, &message);
  if (rc != SQLITE_OK) {
    std::string what = message != nullptr ? message : sqlite3_errstr(rc);
    sqlite3_free(message);
    auto err = sqlite_error(db, rc, where, "SQL failed");
    err.what = "SQL failed: " + what;
    return err;
  }
  return ok();
}

Expected<Statement> Statement::prepare(sqlite3* db, std::string_view sql, std::string where) {
  sqlite3_stmt* stmt = nullptr;
  const int rc = sqlite3_prepare_v2(db, sql.data(), static_cast<int>(sql.size()), &stmt, nullptr);
  if (rc != SQLITE_OK) {
    sqlite3_finalize(stmt);
    return sqlite_error(db, rc, where, "cannot prepare SQL");
  }
  return Statement(db, stmt, std::move(where));
}

Statement::Statement(Statement&& other) noexcept
    : db_(other.db_), stmt_(std::exchange(other.stmt_, nullptr)), where_(std::move(other.where_)) {}

Statement& Statement::operator=(Statement&& other) noexcept {
  if (this != &other) {
    sqlite3_finalize(stmt_);
    db_ = other.db_;
    stmt_ = std::exchange(other.stmt_, nullptr);
    where_ = std::move(other.where_);
  }
  return *this;
}

Statement::~Statement() { sqlite3_finalize(stmt_); }

// Bind failures (bad index, out of memory) are programming errors here: indices are literals.
Statement& Statement::bind(int i, std::int64_t value) {
  [[maybe_unused]] const int rc = sqlite3_bind_int64(stmt_, i, value);
  assert(rc == SQLITE_OK);
  return *this;
}
Statement& Statement::bind(int i, double value) {
  [[maybe_unused]] const int rc = sqlite3_bind_double(stmt_, i, value);
  assert(rc == SQLITE_OK);
  return *this;
}
Statement& Statement::bind(int i, std::string_view text) {
  [[maybe_unused]] const int rc =
      sqlite3_bind_text64(stmt_, i, text.data(), text.size(), SQLITE_TRANSIENT, SQLITE_UTF8);
  assert(rc == SQLITE_OK);
  return *this;
}
Statement& Statement::bind(int i, std::optional<double> value) {
  return value ? bind(i, *value) : bind_null(i);
}
Statement& Statement::bind_null(int i) {
  [[maybe_unused]] const int rc = sqlite3_bind_null(stmt_, i);
  assert(rc == SQLITE_OK);
  return *this;
}

Statement& Statement::bind_blob(int i, std::string_view bytes) {
  [[maybe_unused]] const int rc =
      sqlite3_bind_blob64(stmt_, i, bytes.empty() ? "" : bytes.data(), bytes.size(),
                          SQLITE_TRANSIENT);
  assert(rc == SQLITE_OK);
  return *this;
}

Expected<bool> Statement::step() {
  const int rc = sqlite3_step(stmt_);
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  return sqlite_error(db_, rc, where_, "SQL failed");
}

Expected<void> Statement::run() {
  auto r = step();
  if (!r) return r.error();
  return ok();
}

void Statement::reset() {
  sqlite3_reset(stmt_);
  sqlite3_clear_bindings(stmt_);
}

std::int64_t Statement::column_int64(int i) const { return sqlite3_column_int64(stmt_, i); }
double Statement::column_double(int i) const { return sqlite3_column_double(stmt_, i); }
std::string Statement::column_text(int i) const {
  const auto* text = sqlite3_column_text(stmt_, i);
  if (text == nullptr) return {};
  return {reinterpret_cast<const char*>(text),
          static_cast<std::size_t>(sqlite3_column_bytes(stmt_, i))};
}
std::string Statement::column_blob(int i) const {
  const void* bytes = sqlite3_column_blob(stmt_, i);
  if (bytes == nullptr) return {};
  return {static_cast<const char*>(bytes), static_cast<std::size_t>(sqlite3_column_bytes(stmt_, i))};
}
bool Statement::column_is_null(int i) const { return sqlite3_column_type(stmt_, i) == SQLITE_NULL; }
std::optional<double> Statement::column_optional_double(int i) const {
  if (column_is_null(i)) return std::nullopt;
  return column_double(i);
}
int Statement::column_count() const { return sqlite3_column_count(stmt_); }

Expected<Transaction> Transaction::begin(sqlite3* db, Kind kind, std::string where) {
  if (auto r = exec(db, kind == Kind::kWrite ? "BEGIN IMMEDIATE" : "BEGIN", where); !r) {
    return r.error();
  }
  return Transaction(db, std::move(where));
}

Transaction::Transaction(Transaction&& other) noexcept
    : db_(std::exchange(other.db_, nullptr)), where_(std::move(other.where_)) {}

Transaction::~Transaction() {
  // Rollback only fails when there is no transaction left (SQLite already rolled it back).
  if (db_ != nullptr) (void)exec(db_, "ROLLBACK", where_);
}

Expected<void> Transaction::commit() {
  assert(db_ != nullptr);
  auto r = exec(db_, "COMMIT", where_);
  if (!r) return r;  // the destructor rolls back
  db_ = nullptr;
  return ok();
}

}  // namespace boodle::store::sql
