#pragma once
/// Internals of the project store exposed for tests and diagnostics: the schema migrations and
/// the runner that applies them, plus a dump of every table. Not part of the stable API.

#include <filesystem>
#include <span>
#include <string>
#include <string_view>

#include "boodle/core/error.hpp"
#include "boodle/store/project.hpp"

namespace boodle::store::detail {

/// One schema step. Versions start at 1 and increase by one along the list.
struct Migration {
  int version = 0;
  std::string_view description;
  std::string_view sql;  ///< one or more statements, run in one transaction
};

/// The migrations this build knows, oldest first (src/store/migrations.cpp). The last version is
/// the newest schema this build can open.
[[nodiscard]] std::span<const Migration> builtin_migrations();

/// Project::open with an explicit migration list. Each pending migration (version above the
/// database's) runs in its own transaction together with its `schema_version` row, so it is
/// applied exactly once even with several processes opening the folder at the same time.
[[nodiscard]] Expected<Project> open_with_migrations(const std::filesystem::path& dir,
                                                     OpenMode mode,
                                                     std::span<const Migration> migrations);

/// Every table's rows (tables by name, rows by rowid), one line per row. For "nothing changed"
/// checks in tests.
[[nodiscard]] Expected<std::string> dump_tables(const Project& project);

/// The first column of the first row of `sql` as text ("" for NULL or no row). For tests.
[[nodiscard]] Expected<std::string> query_text(const Project& project, std::string_view sql);

}  // namespace boodle::store::detail
