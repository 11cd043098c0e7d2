// Tests of the project store: catalogue, blobs, migrations and crash consistency.

#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cassert>
#include <chrono>
#include <csignal>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <type_traits>
#include <vector>

#include "boodle/core/hash.hpp"
#include "boodle/store/detail/migrations.hpp"
#include "boodle/store/project.hpp"

namespace fs = std::filesystem;
using namespace boodle;
using namespace boodle::store;

namespace {

/// A fresh folder per test, removed afterwards.
class TempDir {
 public:
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = fs::temp_directory_path() /
            ("boodle-store-" + std::string(info->name()) + "-" + std::to_string(::getpid()));
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  [[nodiscard]] const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

/// Writes `size` pseudo-random bytes; returns false on failure (usable in a forked child).
bool write_random_file(const fs::path& path, std::size_t size, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::string bytes(size, '\0');
  for (std::size_t i = 0; i + 8 <= size; i += 8) {
    const std::uint64_t v = rng();
    std::memcpy(&bytes[i], &v, 8);
  }
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.close();
  return static_cast<bool>(out);
}

Project open_or_die(const fs::path& dir, OpenMode mode = OpenMode::kCreateIfMissing) {
  auto project = Project::open(dir, mode);
  if (!project) ADD_FAILURE() << project.error().message();
  assert(project);
  return std::move(*project);
}

/// A new scan with blobs of the given roles, each stored through temp_blob_path + put_blob.
ScanRecord make_scan(Project& project, const std::string& key,
                     const std::vector<std::string>& roles = {"grey", "labels", "mesh"},
                     std::size_t blob_size = 4096) {
  ScanRecord scan;
  scan.source_path = "/data/" + key + ".nrrd";
  scan.content_hash = hash_bytes(key.data(), key.size()).hex();
  scan.pipeline_params_json = R"({"threshold":"otsu","downsample":1.6})";
  scan.pipeline_version = 1;
  scan.code_version = "test";
  scan.cache_key = key;
  scan.stats_json = R"({"kept_voxels":1234})";
  std::uint64_t seed = std::hash<std::string>{}(key);
  for (const auto& role : roles) {
    const fs::path temp = project.temp_blob_path(".bin");
    EXPECT_TRUE(write_random_file(temp, blob_size, ++seed));
    auto blob = project.put_blob(temp, ".bin", "application/octet-stream");
    EXPECT_TRUE(blob) << (blob ? "" : blob.error().message());
    if (blob) scan.blobs.push_back({role, *blob});
  }
  return scan;
}

ImportRecord import_of(std::string series, int index, ScanRecord scan,
                       std::optional<double> time_h = std::nullopt, std::string label = {}) {
  ImportRecord r;
  r.series = std::move(series);
  r.index = index;
  r.time_h = time_h;
  r.label = std::move(label);
  r.scan = std::move(scan);
  return r;
}

std::string dump(const Project& project) {
  auto d = detail::dump_tables(project);
  EXPECT_TRUE(d) << (d ? "" : d.error().message());
  return d ? *d : std::string();
}

std::string query(const Project& project, std::string_view sql) {
  auto r = detail::query_text(project, sql);
  EXPECT_TRUE(r) << (r ? "" : r.error().message());
  return r ? *r : std::string();
}

std::vector<detail::Migration> builtin_plus(std::string_view description, std::string_view sql) {
  const auto builtin = detail::builtin_migrations();
  std::vector<detail::Migration> list(builtin.begin(), builtin.end());
  list.push_back({static_cast<int>(list.size()) + 1, description, sql});
  return list;
}

int builtin_version() { return detail::builtin_migrations().back().version; }

}  // namespace

// ---- open -----------------------------------------------------------------------------------

TEST(StoreOpen, CreatesProjectWithWalForeignKeysAndSchema) {
  TempDir tmp;
  const fs::path dir = tmp.path() / "embryo-2024";
  Project project = open_or_die(dir);
  EXPECT_TRUE(fs::is_regular_file(dir / "boodle.sqlite"));
  EXPECT_TRUE(fs::is_directory(dir / "blobs" / "tmp"));
  EXPECT_EQ(query(project, "PRAGMA journal_mode"), "wal");
  EXPECT_EQ(query(project, "PRAGMA foreign_keys"), "1");
  EXPECT_EQ(project.schema_version(), builtin_version());
  EXPECT_EQ(query(project, "SELECT MAX(version) FROM schema_version"),
            std::to_string(builtin_version()));
  EXPECT_EQ(project.name(), "embryo-2024");
  EXPECT_EQ(project.dir(), dir);
}

TEST(StoreOpen, NonProjectFolderIsAClearError) {
  TempDir tmp;
  for (const fs::path& dir : {tmp.path(), tmp.path() / "missing"}) {
    auto project = Project::open(dir, OpenMode::kOpenExisting);
    ASSERT_FALSE(project);
    EXPECT_EQ(project.error().code, ErrorCode::kNotFound);
    EXPECT_EQ(project.error().where, dir.string());
    EXPECT_EQ(project.error().what, "not a Boodle project (no boodle.sqlite)");
    EXPECT_EQ(project.error().expected, "a folder made by 'boodle import'");
  }
  EXPECT_FALSE(fs::exists(tmp.path() / "boodle.sqlite"));  // opening created nothing
}

TEST(StoreOpen, GarbageCatalogueIsAFormatError) {
  TempDir tmp;
  std::ofstream(tmp.path() / "boodle.sqlite") << "this is not a database, just some text......"
                                                 "................................................";
  auto project = Project::open(tmp.path(), OpenMode::kOpenExisting);
  ASSERT_FALSE(project);
  EXPECT_EQ(project.error().code, ErrorCode::kFormat) << project.error().message();
}

TEST(StoreOpen, TooNewSchemaIsAClearError) {
  TempDir tmp;
  const auto future = builtin_plus("from the future", "CREATE TABLE future_things (x INTEGER);");
  {
    auto project = detail::open_with_migrations(tmp.path(), OpenMode::kCreateIfMissing, future);
    ASSERT_TRUE(project) << project.error().message();
    EXPECT_EQ(project->schema_version(), builtin_version() + 1);
  }
  auto project = Project::open(tmp.path(), OpenMode::kOpenExisting);
  ASSERT_FALSE(project);
  EXPECT_EQ(project.error().code, ErrorCode::kUnsupported);
  EXPECT_NE(project.error().what.find("schema version " + std::to_string(builtin_version() + 1)),
            std::string::npos)
      << project.error().message();
  EXPECT_NE(project.error().what.find("newer than this build"), std::string::npos);
}

TEST(StoreOpen, ProjectIsMovableNotCopyable) {
  static_assert(!std::is_copy_constructible_v<Project>);
  static_assert(!std::is_copy_assignable_v<Project>);
  static_assert(std::is_nothrow_move_constructible_v<Project>);
  TempDir tmp;
  Project a = open_or_die(tmp.path() / "p");
  Project b = std::move(a);
  auto list = b.list();
  ASSERT_TRUE(list);
  EXPECT_EQ(list->project_name, "p");
}

// ---- migrations -----------------------------------------------------------------------------

TEST(StoreMigrations, NewMigrationIsAppliedExactlyOnce) {
  TempDir tmp;
  {
    Project project = open_or_die(tmp.path());
    ASSERT_TRUE(project.commit_import(import_of("s", 0, make_scan(project, "k0"))));
  }
  const auto next = builtin_plus(
      "test table", "CREATE TABLE extra (x INTEGER NOT NULL); INSERT INTO extra VALUES (42);");
  for (int round = 0; round < 2; ++round) {
    auto project = detail::open_with_migrations(tmp.path(), OpenMode::kOpenExisting, next);
    ASSERT_TRUE(project) << project.error().message();
    EXPECT_EQ(project->schema_version(), builtin_version() + 1);
    EXPECT_EQ(query(*project, "SELECT COUNT(*) FROM extra"), "1");
    EXPECT_EQ(query(*project, "SELECT COUNT(*) FROM schema_version"),
              std::to_string(builtin_version() + 1));
    auto state = project->find_state("s", 0);
    ASSERT_TRUE(state && *state);  // data survives the migration
  }
}

TEST(StoreMigrations, FailingMigrationRollsBackCompletely) {
  TempDir tmp;
  { Project project = open_or_die(tmp.path()); }
  const auto broken = builtin_plus("broken", "CREATE TABLE half_done (x); THIS IS NOT SQL;");
  auto failed = detail::open_with_migrations(tmp.path(), OpenMode::kOpenExisting, broken);
  ASSERT_FALSE(failed);
  EXPECT_NE(failed.error().what.find("migration to schema version"), std::string::npos)
      << failed.error().message();
  Project project = open_or_die(tmp.path(), OpenMode::kOpenExisting);
  EXPECT_EQ(project.schema_version(), builtin_version());
  EXPECT_EQ(query(project, "SELECT COUNT(*) FROM sqlite_master WHERE name = 'half_done'"), "0");
}

// ---- blobs ----------------------------------------------------------------------------------

TEST(StoreBlobs, PutBlobMovesFileToContentAddressedPath) {
  TempDir tmp;
  Project project = open_or_die(tmp.path());
  const fs::path temp = project.temp_blob_path(".nrrd");
  EXPECT_EQ(temp.parent_path(), tmp.path() / "blobs" / "tmp");
  EXPECT_EQ(temp.extension(), ".nrrd");
  EXPECT_NE(temp, project.temp_blob_path(".nrrd"));
  ASSERT_TRUE(write_random_file(temp, 10000, 7));
  const std::string hash = hash_file(temp)->hex();

  auto blob = project.put_blob(temp, ".nrrd", "application/x-nrrd");
  ASSERT_TRUE(blob) << blob.error().message();
  EXPECT_EQ(blob->hash, hash);
  EXPECT_EQ(blob->relative_path, "blobs/" + hash.substr(0, 2) + "/" + hash + ".nrrd");
  EXPECT_EQ(blob->size_bytes, 10000);
  EXPECT_EQ(blob->media_type, "application/x-nrrd");
  EXPECT_EQ(project.blob_path(*blob), tmp.path() / blob->relative_path);
  EXPECT_TRUE(fs::is_regular_file(project.blob_path(*blob)));
  EXPECT_FALSE(fs::exists(temp));

  // The same bytes again: the temp file goes, the stored file is reused.
  const fs::path again = project.temp_blob_path(".nrrd");
  ASSERT_TRUE(write_random_file(again, 10000, 7));
  auto blob2 = project.put_blob(again, ".nrrd", "application/x-nrrd");
  ASSERT_TRUE(blob2);
  EXPECT_EQ(*blob2, *blob);
  EXPECT_FALSE(fs::exists(again));
  int files = 0;
  for ([[maybe_unused]] const auto& f :
       fs::directory_iterator(project.blob_path(*blob).parent_path()))
    ++files;
  EXPECT_EQ(files, 1);
  // Handing it the stored file itself keeps that file.
  auto blob3 = project.put_blob(project.blob_path(*blob), ".nrrd", "application/x-nrrd");
  ASSERT_TRUE(blob3) << blob3.error().message();
  EXPECT_EQ(*blob3, *blob);
  EXPECT_TRUE(fs::is_regular_file(project.blob_path(*blob)));
  // put_blob writes no catalogue rows.
  EXPECT_EQ(query(project, "SELECT COUNT(*) FROM blobs"), "0");
}

TEST(StoreBlobs, PutBlobErrors) {
  TempDir tmp;
  Project project = open_or_die(tmp.path());
  auto missing = project.put_blob(tmp.path() / "nope.bin", ".bin", "x");
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.error().code, ErrorCode::kNotFound);
  const fs::path temp = project.temp_blob_path(".bin");
  ASSERT_TRUE(write_random_file(temp, 100, 1));
  auto bad_ext = project.put_blob(temp, "/../x", "x");
  ASSERT_FALSE(bad_ext);
  EXPECT_EQ(bad_ext.error().code, ErrorCode::kInvalidArgument);
  EXPECT_TRUE(fs::exists(temp));  // untouched on error
}

TEST(StoreBlobs, CollectGarbageRemovesOnlyOrphansAndStaleTemps) {
  TempDir tmp;
  Project project = open_or_die(tmp.path());
  const ScanRecord kept = make_scan(project, "kept", {"grey"});
  ASSERT_TRUE(project.commit_import(import_of("s", 0, kept)));
  const ScanRecord orphan = make_scan(project, "orphan", {"grey", "mesh"});  // never committed
  ASSERT_TRUE(write_random_file(project.temp_blob_path(".tmp"), 500, 3));    // a crashed writer

  auto young = project.collect_garbage();  // default: everything is too young to delete
  ASSERT_TRUE(young) << young.error().message();
  EXPECT_EQ(young->removed_files, 0);

  auto gc = project.collect_garbage(GcOptions{std::chrono::seconds(0)});
  ASSERT_TRUE(gc) << gc.error().message();
  EXPECT_EQ(gc->removed_files, 3);
  EXPECT_EQ(gc->removed_bytes, 2 * 4096 + 500);
  EXPECT_TRUE(fs::exists(project.blob_path(kept.blobs[0].blob)));
  for (const auto& b : orphan.blobs) EXPECT_FALSE(fs::exists(project.blob_path(b.blob)));
  EXPECT_TRUE(fs::is_empty(tmp.path() / "blobs" / "tmp"));
  EXPECT_TRUE(project.check_integrity(BlobCheck::kContent));
}

// ---- imports --------------------------------------------------------------------------------

TEST(StoreImport, CommitAndLookups) {
  TempDir tmp;
  Project project = open_or_die(tmp.path());
  const ScanRecord scan = make_scan(project, "key-embryo-24h");
  auto result = project.commit_import(import_of("embryo", 0, scan, 24.5, "E1"));
  ASSERT_TRUE(result) << result.error().message();
  EXPECT_FALSE(result->already_present);
  EXPECT_TRUE(result->scan_inserted);
  EXPECT_FALSE(result->replaced_scan_id);

  auto state = project.find_state("embryo", 0);
  ASSERT_TRUE(state && *state);
  EXPECT_EQ((*state)->id, result->state_id);
  EXPECT_EQ((*state)->series, "embryo");
  EXPECT_EQ((*state)->time_h, 24.5);
  EXPECT_EQ((*state)->label, "E1");
  EXPECT_EQ((*state)->scan_id, result->scan_id);

  auto by_key = project.find_scan_by_cache_key("key-embryo-24h");
  ASSERT_TRUE(by_key && *by_key);
  const ScanRecord& stored = **by_key;
  EXPECT_EQ(stored.id, result->scan_id);
  EXPECT_EQ(stored.source_path, scan.source_path);
  EXPECT_EQ(stored.content_hash, scan.content_hash);
  EXPECT_EQ(stored.pipeline_params_json, scan.pipeline_params_json);
  EXPECT_EQ(stored.pipeline_version, 1);
  EXPECT_EQ(stored.code_version, "test");
  EXPECT_EQ(stored.stats_json, scan.stats_json);
  ASSERT_EQ(stored.blobs.size(), 3u);
  EXPECT_EQ(stored.blobs, scan.blobs);  // grey, labels, mesh: already in role order

  auto by_id = project.scan(result->scan_id);
  ASSERT_TRUE(by_id);
  EXPECT_EQ(by_id->cache_key, "key-embryo-24h");

  auto none = project.find_scan_by_cache_key("nope");
  ASSERT_TRUE(none);
  EXPECT_FALSE(*none);
  auto no_state = project.find_state("embryo", 1);
  ASSERT_TRUE(no_state);
  EXPECT_FALSE(*no_state);
  auto no_scan = project.scan(9999);
  ASSERT_FALSE(no_scan);
  EXPECT_EQ(no_scan.error().code, ErrorCode::kNotFound);
  EXPECT_TRUE(project.check_integrity(BlobCheck::kContent));
}

TEST(StoreImport, DuplicateIndexIsAConflictAndChangesNothing) {
  TempDir tmp;
  Project project = open_or_die(tmp.path());
  ASSERT_TRUE(
      project.commit_import(import_of("embryo", 0, make_scan(project, "0123456789abcdef"))));
  const std::string before = dump(project);
  auto clash = project.commit_import(import_of("embryo", 0, make_scan(project, "other-scan")));
  ASSERT_FALSE(clash);
  EXPECT_EQ(clash.error().code, ErrorCode::kConflict);
  EXPECT_EQ(clash.error().what,
            "series 'embryo' already has a state at index 0 (scan 0123456789ab); choose another "
            "--index or pass --replace");
  EXPECT_EQ(dump(project), before);
  auto other = project.find_scan_by_cache_key("other-scan");
  ASSERT_TRUE(other);
  EXPECT_FALSE(*other);
}

TEST(StoreImport, SameScanAtSameIndexIsAlreadyPresent) {
  TempDir tmp;
  Project project = open_or_die(tmp.path());
  const ScanRecord scan = make_scan(project, "k");
  auto first = project.commit_import(import_of("embryo", 3, scan));
  ASSERT_TRUE(first);
  const std::string before = dump(project);

  ImportRecord by_id = import_of("embryo", 3, {}, 99.0, "changed");
  by_id.scan = ExistingScan{first->scan_id};
  auto again = project.commit_import(by_id);
  ASSERT_TRUE(again) << again.error().message();
  EXPECT_TRUE(again->already_present);
  EXPECT_EQ(again->state_id, first->state_id);

  auto by_key = project.commit_import(import_of("embryo", 3, scan));
  ASSERT_TRUE(by_key);
  EXPECT_TRUE(by_key->already_present);
  EXPECT_FALSE(by_key->scan_inserted);
  EXPECT_EQ(dump(project), before);
}

TEST(StoreImport, ReplacePointsTheStateAtTheNewScan) {
  TempDir tmp;
  Project project = open_or_die(tmp.path());
  auto first = project.commit_import(import_of("embryo", 0, make_scan(project, "old"), 10.0));
  ASSERT_TRUE(first);
  ImportRecord again = import_of("embryo", 0, make_scan(project, "new"), 12.0, "redo");
  again.replace = true;
  auto replaced = project.commit_import(again);
  ASSERT_TRUE(replaced) << replaced.error().message();
  EXPECT_EQ(replaced->replaced_scan_id, first->scan_id);
  EXPECT_NE(replaced->scan_id, first->scan_id);
  EXPECT_EQ(replaced->state_id, first->state_id);
  auto state = project.find_state("embryo", 0);
  ASSERT_TRUE(state && *state);
  EXPECT_EQ((*state)->scan_id, replaced->scan_id);
  EXPECT_EQ((*state)->time_h, 12.0);
  EXPECT_EQ((*state)->label, "redo");
  EXPECT_EQ(query(project, "SELECT COUNT(*) FROM states"), "1");
  auto old_scan = project.find_scan_by_cache_key("old");  // still cached for reuse
  ASSERT_TRUE(old_scan && *old_scan);
  EXPECT_TRUE(project.check_integrity(BlobCheck::kContent));
}

TEST(StoreImport, CacheHitReusesTheScan) {
  TempDir tmp;
  Project project = open_or_die(tmp.path());
  auto first = project.commit_import(import_of("a", 0, make_scan(project, "shared")));
  ASSERT_TRUE(first);
  auto second = project.commit_import(import_of("b", 0, make_scan(project, "shared")));
  ASSERT_TRUE(second);
  EXPECT_FALSE(second->scan_inserted);
  EXPECT_EQ(second->scan_id, first->scan_id);
  ImportRecord by_id = import_of("b", 1, {});
  by_id.scan = ExistingScan{first->scan_id};
  auto third = project.commit_import(by_id);
  ASSERT_TRUE(third);
  EXPECT_EQ(third->scan_id, first->scan_id);
  EXPECT_EQ(query(project, "SELECT COUNT(*) FROM scans"), "1");
  EXPECT_EQ(query(project, "SELECT COUNT(*) FROM states"), "3");
}

TEST(StoreImport, EveryFailureLeavesTheStoreUnchanged) {
  TempDir tmp;
  Project project = open_or_die(tmp.path());
  ASSERT_TRUE(project.commit_import(import_of("embryo", 0, make_scan(project, "base"))));
  const std::string before = dump(project);

  // A blob file vanished: fails after the series and scan rows were written, so this checks the
  // rollback, not an early return.
  ScanRecord lost = make_scan(project, "lost-blob");
  fs::remove(project.blob_path(lost.blobs.back().blob));
  auto r1 = project.commit_import(import_of("new-series", 0, lost));
  ASSERT_FALSE(r1);
  EXPECT_EQ(r1.error().code, ErrorCode::kNotFound);
  EXPECT_EQ(dump(project), before);

  ScanRecord bad_json = make_scan(project, "bad-json", {"grey"});
  bad_json.stats_json = "{not json";
  auto r2 = project.commit_import(import_of("new-series", 0, bad_json));
  ASSERT_FALSE(r2);
  EXPECT_EQ(r2.error().code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(r2.error().where, "scans.stats");

  ImportRecord missing_scan = import_of("new-series", 0, {});
  missing_scan.scan = ExistingScan{424242};
  auto r3 = project.commit_import(missing_scan);
  ASSERT_FALSE(r3);
  EXPECT_EQ(r3.error().code, ErrorCode::kNotFound);

  auto r4 = project.commit_import(import_of("new-series", -1, make_scan(project, "neg", {"grey"})));
  ASSERT_FALSE(r4);
  EXPECT_EQ(r4.error().code, ErrorCode::kInvalidArgument);

  auto r5 = project.commit_import(import_of("", 0, make_scan(project, "empty", {"grey"})));
  ASSERT_FALSE(r5);

  ScanRecord dup_role = make_scan(project, "dup", {"grey", "grey"});
  auto r6 = project.commit_import(import_of("new-series", 0, dup_role));
  ASSERT_FALSE(r6);
  EXPECT_EQ(r6.error().code, ErrorCode::kInvalidArgument);

  EXPECT_EQ(dump(project), before);
  EXPECT_TRUE(project.check_integrity(BlobCheck::kContent));
}

// ---- listing --------------------------------------------------------------------------------

TEST(StoreList, ListAndJsonAreOrderedAndComplete) {
  TempDir tmp;
  const fs::path dir = tmp.path() / "zebrafish";
  Project project = open_or_die(dir);
  ASSERT_TRUE(project.commit_import(import_of("b-late", 2, make_scan(project, "k-b2"), 48.0)));
  ASSERT_TRUE(
      project.commit_import(import_of("a-early", 1, make_scan(project, "k-a1"), 30.0, "L")));
  ASSERT_TRUE(project.commit_import(import_of("b-late", 0, make_scan(project, "k-b0", {"cloud"}))));
  ASSERT_TRUE(project.commit_import(import_of("a-early", 0, make_scan(project, "k-a0"), 24.0)));

  auto catalogue = project.list();
  ASSERT_TRUE(catalogue) << catalogue.error().message();
  EXPECT_EQ(catalogue->project_name, "zebrafish");
  ASSERT_EQ(catalogue->series.size(), 2u);
  EXPECT_EQ(catalogue->series[0].name, "a-early");
  EXPECT_EQ(catalogue->series[1].name, "b-late");
  ASSERT_EQ(catalogue->series[0].states.size(), 2u);
  EXPECT_EQ(catalogue->series[0].states[0].index, 0);
  EXPECT_EQ(catalogue->series[0].states[1].index, 1);
  EXPECT_EQ(catalogue->series[0].states[1].label, "L");
  EXPECT_EQ(catalogue->series[1].states[0].index, 0);
  EXPECT_EQ(catalogue->series[1].states[0].time_h, std::nullopt);
  EXPECT_EQ(catalogue->series[1].states[0].blobs.size(), 1u);
  EXPECT_EQ(catalogue->series[1].states[1].cache_key, "k-b2");

  const nlohmann::json j = to_json(*catalogue);
  EXPECT_EQ(j["project"]["name"], "zebrafish");
  EXPECT_EQ(j["project"]["path"], dir.string());
  EXPECT_EQ(j["project"]["schema_version"], builtin_version());
  ASSERT_EQ(j["series"].size(), 2u);
  const auto& s0 = j["series"][0];
  EXPECT_EQ(s0["name"], "a-early");
  EXPECT_EQ(s0["states"][0]["index"], 0);
  EXPECT_EQ(s0["states"][0]["time_h"], 24.0);
  EXPECT_EQ(s0["states"][1]["label"], "L");
  const auto& scan = s0["states"][0]["scan"];
  EXPECT_EQ(scan["cache_key"], "k-a0");
  EXPECT_EQ(scan["source_path"], "/data/k-a0.nrrd");
  EXPECT_TRUE(scan["id"].is_number_integer());
  EXPECT_EQ(scan["stats"]["kept_voxels"], 1234);
  EXPECT_EQ(scan["blobs"]["grey"]["size_bytes"], 4096);
  EXPECT_EQ(scan["blobs"]["mesh"]["media_type"], "application/octet-stream");
  EXPECT_EQ(scan["blobs"]["labels"]["hash"].get<std::string>().size(), 32u);
  EXPECT_TRUE(scan["blobs"]["grey"]["path"].get<std::string>().starts_with("blobs/"));
  EXPECT_TRUE(j["series"][1]["states"][0]["time_h"].is_null());
}

TEST(StoreList, ReopeningKeepsEverything) {
  TempDir tmp;
  nlohmann::json before;
  {
    Project project = open_or_die(tmp.path());
    for (int i = 0; i < 5; ++i) {
      ASSERT_TRUE(project.commit_import(
          import_of("s", i, make_scan(project, "k" + std::to_string(i)), 10.0 * i)));
    }
    before = to_json(*project.list());
  }
  Project project = open_or_die(tmp.path(), OpenMode::kOpenExisting);
  auto after = project.list();
  ASSERT_TRUE(after);
  EXPECT_EQ(to_json(*after), before);
  EXPECT_EQ(before["series"][0]["states"].size(), 5u);
  EXPECT_TRUE(project.check_integrity(BlobCheck::kContent));
}

// ---- crash consistency ----------------------------------------------------------------------

namespace {

constexpr char kAckReady = 'o';
constexpr char kAckState = 's';  ///< a commit that added a state returned

// The child: imports forever (each with 2-3 blobs of a few hundred KB) until SIGKILLed, writing
// one byte to `ack_fd` after each commit returns. Never returns; _exit on failure.
[[noreturn]] void crash_child(const fs::path& dir, int ack_fd, std::uint64_t seed) {
  auto project = Project::open(dir, OpenMode::kCreateIfMissing);
  if (!project) ::_exit(10);
  int next = 0;
  {
    auto catalogue = project->list();
    if (!catalogue) ::_exit(11);
    for (const auto& s : catalogue->series) {
      if (s.name == "crash" && !s.states.empty()) next = s.states.back().index + 1;
    }
  }
  if (::write(ack_fd, &kAckReady, 1) != 1) ::_exit(12);
  std::mt19937_64 rng(seed);
  for (int i = next;; ++i) {
    ScanRecord scan;
    scan.source_path = "/crash/" + std::to_string(i);
    scan.cache_key = "crash-" + std::to_string(seed) + "-" + std::to_string(i);
    scan.pipeline_version = 1;
    const int blobs = 2 + static_cast<int>(rng() % 2);
    for (int b = 0; b < blobs; ++b) {
      const fs::path temp = project->temp_blob_path(".raw");
      const std::size_t size = 100'000 + rng() % 300'000;
      if (!write_random_file(temp, size, rng())) ::_exit(13);
      auto blob = project->put_blob(temp, ".raw", "application/octet-stream");
      if (!blob) ::_exit(14);
      scan.blobs.push_back({"role" + std::to_string(b), *blob});
    }
    ImportRecord record;
    record.series = "crash";
    record.index = i;
    record.time_h = 0.5 * i;
    record.scan = std::move(scan);
    auto result = project->commit_import(record);
    if (!result || result->already_present) ::_exit(15);
    if (::write(ack_fd, &kAckState, 1) != 1) ::_exit(16);
    if (i % 3 == 0) {  // also exercise replace and cache-hit paths
      ImportRecord replace;
      replace.series = "crash";
      replace.index = 0;
      replace.replace = true;
      replace.scan = ExistingScan{result->scan_id};
      if (!project->commit_import(replace)) ::_exit(17);
    }
  }
}

/// Kills and reaps the child when a test assertion returns early.
struct ChildGuard {
  explicit ChildGuard(pid_t child) : pid(child) {}
  pid_t pid = -1;
  int kill_and_reap() {
    int status = 0;
    if (pid > 0) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      pid = -1;
    }
    return status;
  }
  ~ChildGuard() { kill_and_reap(); }
  ChildGuard(const ChildGuard&) = delete;
  ChildGuard& operator=(const ChildGuard&) = delete;
};

// Verifies a project after a crash; returns the number of states.
std::size_t verify_after_crash(const fs::path& dir) {
  auto project = Project::open(dir, OpenMode::kCreateIfMissing);
  EXPECT_TRUE(project) << project.error().message();
  if (!project) return 0;
  EXPECT_EQ(query(*project, "PRAGMA integrity_check"), "ok");
  EXPECT_EQ(query(*project, "PRAGMA foreign_key_check"), "");
  // The child's scans all have 2-3 blobs: fewer means half an import was committed.
  EXPECT_EQ(query(*project,
                  "SELECT COUNT(*) FROM scans WHERE "
                  "(SELECT COUNT(*) FROM scan_blobs WHERE scan_id = scans.id) < 2"),
            "0");
  auto check = project->check_integrity(BlobCheck::kSize);
  EXPECT_TRUE(check) << check.error().message();
  auto catalogue = project->list();
  EXPECT_TRUE(catalogue);
  if (!catalogue) return 0;
  std::size_t states = 0;
  for (const auto& s : catalogue->series) {
    for (const auto& st : s.states) {
      ++states;
      EXPECT_GE(st.blobs.size(), 2u);
      for (const auto& b : st.blobs) {
        const fs::path path = project->blob_path(b.blob);
        std::error_code ec;
        EXPECT_EQ(static_cast<std::int64_t>(fs::file_size(path, ec)), b.blob.size_bytes) << path;
        EXPECT_FALSE(ec) << path;
        auto hash = hash_file(path);
        EXPECT_TRUE(hash && hash->hex() == b.blob.hash) << path;
      }
    }
  }
  return states;
}

}  // namespace

TEST(StoreCrash, KilledImportsNeverLoseOrCorruptCommittedStates) {
  TempDir tmp;
  const fs::path dir = tmp.path() / "crashy";
  std::mt19937 rng(20240607);
  std::uniform_int_distribution<int> delay_ms(5, 150);
  constexpr int kRounds = 8;
  std::size_t acknowledged = 0;  // commits the child saw return, over all rounds
  std::size_t previous = 0;
  for (int round = 0; round < kRounds; ++round) {
    const int delay = delay_ms(rng);
    SCOPED_TRACE("round " + std::to_string(round) + ", kill after " + std::to_string(delay) +
                 " ms");
    int fds[2];
    ASSERT_EQ(::pipe(fds), 0);
    const pid_t child = ::fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      ::close(fds[0]);
      crash_child(dir, fds[1], 1000 + static_cast<std::uint64_t>(round));
    }
    ::close(fds[1]);
    ChildGuard guard{child};
    // Round 0 may kill the child while it creates the project; later rounds wait until it has
    // opened it, so the kill lands among imports. The last round also waits for one commit, so
    // the test cannot pass vacuously on a slow disk.
    if (round > 0) {
      const char wanted = round == kRounds - 1 ? kAckState : kAckReady;
      for (char got = 0; got != wanted;) {
        pollfd pfd{fds[0], POLLIN, 0};
        ASSERT_EQ(::poll(&pfd, 1, 30'000), 1) << "child made no progress in 30 s";
        ASSERT_EQ(::read(fds[0], &got, 1), 1) << "child died on its own";
        acknowledged += got == kAckState ? 1 : 0;
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(delay));
    const int status = guard.kill_and_reap();
    ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL)
        << "child failed on its own: exit code " << (WIFEXITED(status) ? WEXITSTATUS(status) : -1);
    char buf[4096];
    for (ssize_t n; (n = ::read(fds[0], buf, sizeof buf)) > 0;) {
      for (ssize_t i = 0; i < n; ++i) acknowledged += buf[i] == kAckState ? 1 : 0;
    }
    ::close(fds[0]);

    const std::size_t states = verify_after_crash(dir);
    EXPECT_GE(states, previous) << "a committed state was lost";
    EXPECT_GE(states, acknowledged) << "a commit that returned was lost";
    previous = states;
  }
  EXPECT_GT(previous, 0u) << "no import committed in any round; the test proved nothing";

  // Orphans from interrupted imports are collectable, and collecting them breaks nothing.
  Project project = open_or_die(dir, OpenMode::kOpenExisting);
  auto gc = project.collect_garbage(GcOptions{std::chrono::seconds(0)});
  ASSERT_TRUE(gc) << gc.error().message();
  std::size_t files = 0;
  for (const auto& entry : fs::recursive_directory_iterator(dir / "blobs")) {
    files += entry.is_regular_file() ? 1 : 0;
  }
  EXPECT_EQ(std::to_string(files), query(project, "SELECT COUNT(*) FROM blobs"));
  EXPECT_TRUE(project.check_integrity(BlobCheck::kContent));
  std::printf("crash test: %zu states committed, %zu acknowledged, %lld orphan files collected\n",
              previous, acknowledged, static_cast<long long>(gc->removed_files));
}
