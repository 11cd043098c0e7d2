// Optimisation runs in the project store (schema v3): the run rows, their generations and the GA
// checkpoint. The store checks that the JSON texts are objects and keeps them as given; the
// optimiser owns their meaning.

#include <sqlite3.h>

#include <array>
#include <nlohmann/json.hpp>
#include <string>
#include <type_traits>
#include <utility>

#include "access.hpp"
#include "boodle/store/project.hpp"
#include "sqlite.hpp"

namespace boodle::store {

using detail::ProjectAccess;
using nlohmann::json;
using sql::Statement;

namespace {

using Kind = sql::Transaction::Kind;
constexpr auto kRead = Kind::kRead;
constexpr auto kWrite = Kind::kWrite;

constexpr std::array<std::string_view, 4> kStatuses = {"running", "finished", "cancelled",
                                                       "failed"};

constexpr std::string_view kRunColumns =
    "name, experiment, experiment_hash, settings, status, generations_done, created_utc, "
    "updated_utc";

std::string in_quotes(std::string_view name) { return "'" + std::string(name) + "'"; }

// Where a run's messages start: "run 'name' in project 'P' (dir)".
std::string run_where(const Project& project, std::string_view name) {
  return "run " + in_quotes(name) + " in project " + in_quotes(project.name()) + " (" +
         project.dir().string() + ")";
}

// A row of kRunColumns.
RunRecord read_run(const Statement& row) {
  RunRecord r;
  r.name = row.column_text(0);
  r.experiment_json = row.column_text(1);
  r.experiment_hash = row.column_text(2);
  r.settings_json = row.column_text(3);
  r.status = row.column_text(4);
  r.generations_done = row.column_int64(5);
  r.created_utc = row.column_text(6);
  r.updated_utc = row.column_text(7);
  return r;
}

// kInvalidArgument unless `text` is a JSON object; `field` names it in the message.
Expected<void> check_object(std::string_view text, std::string_view field,
                            const std::string& where) {
  const json j = json::parse(text, nullptr, false);
  if (j.is_discarded())
    return make_error(ErrorCode::kInvalidArgument, where,
                      std::string(field) + " is not valid JSON", "a JSON object");
  if (!j.is_object())
    return make_error(ErrorCode::kInvalidArgument, where,
                      std::string(field) + " is a JSON " + j.type_name(), "a JSON object");
  return ok();
}

Expected<void> check_status(std::string_view status, const std::string& where) {
  for (std::string_view s : kStatuses) {
    if (s == status) return ok();
  }
  return make_error(ErrorCode::kInvalidArgument, where, "status " + in_quotes(status),
                    "running, finished, cancelled or failed");
}

// kNotFound for run `name`, naming the project's runs.
Error missing_run(const Project& project, std::string_view name) {
  auto names = sql::collect<std::string>(
      Statement::prepare(ProjectAccess::db(project), "SELECT name FROM runs ORDER BY id",
                         project.catalogue_path().string()),
      [](const Statement& row) { return row.column_text(0); });
  std::string list;
  if (names) {
    for (const auto& n : *names) list += (list.empty() ? "" : ", ") + n;
  }
  return make_error(ErrorCode::kNotFound, project.dir().string(),
                    "no run " + in_quotes(name) + " in project " + in_quotes(project.name()),
                    list.empty() ? std::string("a run; the project has none yet")
                                 : "one of its runs: " + list);
}

// A stored run's id and generation count.
struct RunScope {
  sqlite3* db = nullptr;
  std::int64_t id = 0;
  std::int64_t generations_done = 0;
  std::string where;  // run_where()
};

// Runs `body(RunScope&)` in one transaction on run `name` (sql::in_transaction): the run is
// looked up first (kNotFound, the same from every method, when absent).
template <class Body>
auto with_run(const Project& project, std::string_view name, Kind kind, Body&& body)
    -> std::invoke_result_t<Body&, RunScope&> {
  sqlite3* db = ProjectAccess::db(project);
  const std::string base = project.catalogue_path().string();
  return sql::in_transaction(db, kind, base, [&]() -> std::invoke_result_t<Body&, RunScope&> {
    auto row = sql::first_row(db, "SELECT id, generations_done FROM runs WHERE name = ?1", base,
                              name);
    if (!row) return row.error();
    if (!*row) return missing_run(project, name);
    RunScope run{db, (*row)->column_int64(0), (*row)->column_int64(1), run_where(project, name)};
    return body(run);
  });
}

}  // namespace

json to_json(const RunRecord& run) {
  json settings = json::parse(run.settings_json, nullptr, false);
  if (settings.is_discarded()) settings = nullptr;  // the store only holds objects
  return {{"name", run.name},
          {"status", run.status},
          {"generations_done", run.generations_done},
          {"experiment_hash", run.experiment_hash},
          {"settings", std::move(settings)},
          {"created_utc", run.created_utc},
          {"updated_utc", run.updated_utc}};
}

Expected<void> Project::create_run(const RunRecord& run) {
  const std::string where = run_where(*this, run.name);
  if (run.name.empty())
    return make_error(ErrorCode::kInvalidArgument, where, "the run has no name", "a non-empty name");
  if (auto r = check_object(run.experiment_json, "the experiment", where); !r) return r;
  if (auto r = check_object(run.settings_json, "the settings", where); !r) return r;
  if (auto r = check_status(run.status, where); !r) return r;
  sqlite3* db = ProjectAccess::db(*this);
  return sql::in_transaction(db, kWrite, catalogue_path().string(), [&]() -> Expected<void> {
    auto taken = sql::first_row(db, "SELECT 1 FROM runs WHERE name = ?1", where, run.name);
    if (!taken) return taken.error();
    if (*taken)
      return make_error(ErrorCode::kConflict, where, "a run of this name exists",
                        "a new name, or --resume " + run.name);
    return sql::run(db,
                    "INSERT INTO runs (name, experiment, experiment_hash, settings, status) "
                    "VALUES (?1, ?2, ?3, ?4, ?5)",
                    where, run.name, run.experiment_json, run.experiment_hash, run.settings_json,
                    run.status);
  });
}

Expected<void> Project::append_generation(std::string_view name,
                                          const GenerationRecord& generation,
                                          std::string_view checkpoint_json) {
  return with_run(*this, name, kWrite, [&](RunScope& run) -> Expected<void> {
    const std::string where = run.where + ", generation " + std::to_string(generation.generation);
    if (generation.generation != run.generations_done)
      return make_error(ErrorCode::kConflict, where,
                        "the run has " + std::to_string(run.generations_done) +
                            " generations stored",
                        "generation " + std::to_string(run.generations_done) + " next");
    if (auto r = check_object(generation.history_json, "the history", where); !r) return r;
    if (auto r = check_object(checkpoint_json, "the checkpoint", where); !r) return r;
    if (auto r = sql::run(run.db,
                          "INSERT INTO run_generations (run_id, generation, history) VALUES "
                          "(?1, ?2, ?3)",
                          where, run.id, generation.generation, generation.history_json);
        !r)
      return r;
    return sql::run(run.db,
                    "UPDATE runs SET checkpoint = ?2, generations_done = generations_done + 1, "
                    "updated_utc = strftime('%Y-%m-%dT%H:%M:%SZ', 'now') WHERE id = ?1",
                    where, run.id, checkpoint_json);
  });
}

Expected<void> Project::set_run_status(std::string_view name, std::string_view status) {
  return with_run(*this, name, kWrite, [&](RunScope& run) -> Expected<void> {
    if (auto r = check_status(status, run.where); !r) return r;
    return sql::run(run.db,
                    "UPDATE runs SET status = ?2, updated_utc = strftime('%Y-%m-%dT%H:%M:%SZ', "
                    "'now') WHERE id = ?1",
                    run.where, run.id, status);
  });
}

Expected<std::optional<RunRecord>> Project::find_run(std::string_view name) const {
  auto row = sql::first_row(ProjectAccess::db(*this),
                            "SELECT " + std::string(kRunColumns) + " FROM runs WHERE name = ?1",
                            catalogue_path().string(), name);
  if (!row) return row.error();
  if (!*row) return std::optional<RunRecord>();
  return std::optional<RunRecord>(read_run(**row));
}

Expected<RunRecord> Project::load_run(std::string_view name) const {
  auto run = find_run(name);
  if (!run) return run.error();
  if (!*run) return missing_run(*this, name);
  return std::move(**run);
}

Expected<std::vector<RunRecord>> Project::list_runs() const {
  return sql::collect<RunRecord>(
      Statement::prepare(ProjectAccess::db(*this),
                         "SELECT " + std::string(kRunColumns) + " FROM runs ORDER BY id",
                         catalogue_path().string()),
      read_run);
}

Expected<std::vector<GenerationRecord>> Project::run_generations(std::string_view name) const {
  using Records = std::vector<GenerationRecord>;
  return with_run(*this, name, kRead, [&](RunScope& run) -> Expected<Records> {
    auto stmt = Statement::prepare(
        run.db,
        "SELECT generation, history FROM run_generations WHERE run_id = ?1 ORDER BY generation",
        run.where);
    if (stmt) stmt->bind(1, run.id);
    return sql::collect<GenerationRecord>(std::move(stmt), [](const Statement& row) {
      return GenerationRecord{row.column_int64(0), row.column_text(1)};
    });
  });
}

Expected<std::string> Project::run_checkpoint(std::string_view name) const {
  return with_run(*this, name, kRead, [&](RunScope& run) -> Expected<std::string> {
    auto row = sql::first_row(run.db, "SELECT checkpoint FROM runs WHERE id = ?1", run.where,
                              run.id);
    if (!row) return row.error();
    return (*row)->column_text(0);  // the run exists: with_run found it in this transaction
  });
}

Expected<void> Project::delete_run(std::string_view name) {
  return with_run(*this, name, kWrite, [&](RunScope& run) -> Expected<void> {
    return sql::run(run.db, "DELETE FROM runs WHERE id = ?1", run.where, run.id);
  });
}

}  // namespace boodle::store
