#pragma once
// Thin RAII helpers over the SQLite C API, private to the store.

#include <sqlite3.h>

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include "boodle/core/error.hpp"

namespace boodle::store::sql {

/// An Error for SQLite result code `rc` on `db`; `doing` says what we were doing.
[[nodiscard]] Error sqlite_error(sqlite3* db, int rc, const std::string& where,
                                 std::string_view doing);

/// Runs one or more statements that return no rows we need.
[[nodiscard]] Expected<void> exec(sqlite3* db, std::string_view sql, const std::string& where);

/// A prepared statement. Bind indices start at 1, column indices at 0.
class Statement {
 public:
  [[nodiscard]] static Expected<Statement> prepare(sqlite3* db, std::string_view sql,
                                                   std::string where);
  Statement(Statement&& other) noexcept;
  Statement& operator=(Statement&& other) noexcept;
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;
  ~Statement();

  Statement& bind(int i, std::int64_t value);
  Statement& bind(int i, int value) { return bind(i, static_cast<std::int64_t>(value)); }
  Statement& bind(int i, double value);
  Statement& bind(int i, std::string_view text);
  Statement& bind(int i, std::optional<double> value);
  Statement& bind_null(int i);
  /// Binds bytes as a BLOB (copied).
  Statement& bind_blob(int i, std::string_view bytes);
  /// Binds `values` to ?1, ?2, ... in order.
  template <class... Values>
  Statement& bind_all(const Values&... values) {
    [[maybe_unused]] int i = 0;  // unused with no values
    (bind(++i, values), ...);
    return *this;
  }

  /// Advances: true with a row ready, false when done.
  [[nodiscard]] Expected<bool> step();
  /// Steps a statement that must finish without returning rows.
  [[nodiscard]] Expected<void> run();
  void reset();
  /// Steps through the remaining rows, calling `on_row()` with each row ready. `on_row` returns
  /// void or Expected<void>; the first error, SQLite's or on_row's, ends the walk and is returned.
  template <class OnRow>
  [[nodiscard]] Expected<void> for_each_row(OnRow&& on_row) {
    for (;;) {
      auto row = step();
      if (!row) return row.error();
      if (!*row) return ok();
      if constexpr (std::is_void_v<std::invoke_result_t<OnRow&>>) {
        on_row();
      } else if (auto r = on_row(); !r) {
        return r.error();
      }
    }
  }

  [[nodiscard]] std::int64_t column_int64(int i) const;
  [[nodiscard]] double column_double(int i) const;
  [[nodiscard]] std::string column_text(int i) const;
  /// A BLOB (or text) column's bytes.
  [[nodiscard]] std::string column_blob(int i) const;
  [[nodiscard]] bool column_is_null(int i) const;
  [[nodiscard]] std::optional<double> column_optional_double(int i) const;
  [[nodiscard]] int column_count() const;

 private:
  Statement(sqlite3* db, sqlite3_stmt* stmt, std::string where)
      : db_(db), stmt_(stmt), where_(std::move(where)) {}
  sqlite3* db_ = nullptr;
  sqlite3_stmt* stmt_ = nullptr;
  std::string where_;
};

/// Every row of `stmt` (a prepare() result, so a failed prepare passes straight through) read by
/// `read_row(const Statement&)`, which returns a T or an Expected<T>.
template <class T, class ReadRow>
[[nodiscard]] Expected<std::vector<T>> collect(Expected<Statement> stmt, ReadRow&& read_row) {
  if (!stmt) return stmt.error();
  std::vector<T> out;
  auto r = stmt->for_each_row([&]() -> Expected<void> {
    Expected<T> value = read_row(std::as_const(*stmt));
    if (!value) return value.error();
    out.push_back(std::move(*value));
    return ok();
  });
  if (!r) return r.error();
  return out;
}

/// Prepares `sql`, binds `values` to ?1, ?2, ... and runs it (it must return no rows).
template <class... Values>
[[nodiscard]] Expected<void> run(sqlite3* db, std::string_view sql, const std::string& where,
                                 const Values&... values) {
  auto stmt = Statement::prepare(db, sql, where);
  if (!stmt) return stmt.error();
  stmt->bind_all(values...);
  return stmt->run();
}

/// Prepares `sql`, binds `values` to ?1, ?2, ... and steps to its first row: the statement with
/// that row ready to read, or nullopt when the query returns no rows.
template <class... Values>
[[nodiscard]] Expected<std::optional<Statement>> first_row(sqlite3* db, std::string_view sql,
                                                           const std::string& where,
                                                           const Values&... values) {
  auto stmt = Statement::prepare(db, sql, where);
  if (!stmt) return stmt.error();
  stmt->bind_all(values...);
  auto row = stmt->step();
  if (!row) return row.error();
  if (!*row) return std::optional<Statement>();
  return std::optional<Statement>(std::move(*stmt));
}

/// A transaction that rolls back on destruction unless committed.
class Transaction {
 public:
  /// BEGIN IMMEDIATE (write lock now) or BEGIN (deferred, for consistent reads).
  enum class Kind { kWrite, kRead };
  [[nodiscard]] static Expected<Transaction> begin(sqlite3* db, Kind kind, std::string where);
  Transaction(Transaction&& other) noexcept;
  Transaction& operator=(Transaction&&) = delete;
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
  ~Transaction();

  [[nodiscard]] Expected<void> commit();

 private:
  Transaction(sqlite3* db, std::string where) : db_(db), where_(std::move(where)) {}
  sqlite3* db_ = nullptr;  ///< null once committed, rolled back or moved from
  std::string where_;
};

/// Runs `body()` (returning an Expected) in one transaction of `kind`: a write commits only when
/// the body succeeded, and on any error the transaction's destructor rolls back, so a body may
/// return at its first error without undoing anything. A read has nothing to commit.
template <class Body>
[[nodiscard]] auto in_transaction(sqlite3* db, Transaction::Kind kind, const std::string& where,
                                  Body&& body) -> std::invoke_result_t<Body&> {
  auto tx = Transaction::begin(db, kind, where);
  if (!tx) return tx.error();
  auto result = body();
  if (!result || kind == Transaction::Kind::kRead) return result;
  if (auto r = tx->commit(); !r) return r.error();
  return result;
}

}  // namespace boodle::store::sql
