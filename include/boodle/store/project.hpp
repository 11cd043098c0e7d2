#pragma once
/// The project store: one folder holding a SQLite catalogue (`boodle.sqlite`) of series,
/// simulation states and processed scans, plus content-addressed blob files under `blobs/`.
///
/// Crash consistency: blob files are written and renamed into place (fsynced) *before* the
/// catalogue transaction that references them commits, and blob rows are only written inside that
/// transaction. A crash therefore leaves at worst an orphan file (removed by collect_garbage()),
/// never a row that points at a missing or partial file.

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "boodle/core/error.hpp"
#include "boodle/landmarks/edit.hpp"
#include "boodle/landmarks/landmark.hpp"
#include "boodle/landmarks/selection.hpp"
#include "boodle/population/populate.hpp"
#include "boodle/population/rules.hpp"
#include "boodle/store/runs.hpp"

struct sqlite3;

namespace boodle::store {

/// File name of the catalogue inside a project folder.
inline constexpr std::string_view kCatalogueFileName = "boodle.sqlite";
/// Folder of blob files inside a project folder (`blobs/<2 hex>/<hash><ext>`, temp files in
/// `blobs/tmp/`).
inline constexpr std::string_view kBlobFolderName = "blobs";

enum class OpenMode {
  kOpenExisting,     ///< the folder must already hold a boodle.sqlite
  kCreateIfMissing,  ///< create the folder and an empty catalogue when absent
};

/// A content-addressed blob file of the project.
struct BlobRef {
  std::string hash;           ///< XXH3-128 of the file's bytes, 32 lowercase hex digits
  std::string relative_path;  ///< relative to the project folder, '/'-separated
  std::int64_t size_bytes = 0;
  std::string media_type;  ///< e.g. "application/x-nrrd", "model/ply"
  friend bool operator==(const BlobRef&, const BlobRef&) = default;
};

/// A blob attached to a scan under a free-text role ("grey", "labels", "mesh", "cloud").
struct ScanBlob {
  std::string role;
  BlobRef blob;
  friend bool operator==(const ScanBlob&, const ScanBlob&) = default;
};

/// One processed scan: where it came from, how it was processed, and its output blobs.
struct ScanRecord {
  std::int64_t id = 0;               ///< set by the store; ignored when passed in for insertion
  std::string source_path;           ///< the input file or folder as the user named it
  std::string content_hash;          ///< hex hash of the input's bytes
  std::string pipeline_params_json;  ///< JSON text of the pipeline parameters ("" means {})
  int pipeline_version = 0;
  std::string code_version;     ///< e.g. the git hash of the build that processed it
  std::string cache_key;        ///< unique over all scans: (input hash, params, pipeline version)
  std::string stats_json;       ///< JSON text of the pipeline's statistics ("" means {})
  std::vector<ScanBlob> blobs;  ///< at most one per role; returned in role order
};

/// One simulation state: a position `index` in a named series, referencing a scan.
struct StateRecord {
  std::int64_t id = 0;
  std::string series;
  int index = 0;
  std::optional<double> time_h;  ///< developmental time in hours, when known
  std::string label;
  std::int64_t scan_id = 0;
};

/// Refers to a scan that is already in the catalogue (a cache hit).
struct ExistingScan {
  std::int64_t id = 0;
};

/// Everything `boodle import` records for one imported scan.
struct ImportRecord {
  std::string series;  ///< created when missing
  int index = 0;       ///< position in the series, >= 0, unique per series
  std::optional<double> time_h;
  std::string label;
  bool replace = false;  ///< allow pointing an occupied index at a different scan
  /// A scan already stored, or a new one whose blobs were stored with Project::put_blob. A new
  /// scan whose cache_key is already stored reuses the stored scan (its blobs become orphans).
  std::variant<ExistingScan, ScanRecord> scan;
};

struct ImportResult {
  std::int64_t state_id = 0;
  std::int64_t scan_id = 0;
  std::int64_t series_id = 0;
  bool already_present = false;  ///< the index already referenced this scan; nothing changed
  bool scan_inserted = false;    ///< a new scan row was written (false on a cache hit)
  std::optional<std::int64_t> replaced_scan_id;  ///< the scan the state referenced before --replace
};

/// A state as listed by `boodle info`: the state plus the scan it references.
struct CatalogueState {
  int index = 0;
  std::optional<double> time_h;
  std::string label;
  std::int64_t scan_id = 0;
  std::string cache_key;
  std::string source_path;
  std::vector<ScanBlob> blobs;  ///< role order
  std::string stats_json;
};

struct CatalogueSeries {
  std::string name;
  std::vector<CatalogueState> states;  ///< index order
};

/// The whole catalogue of one project, for display.
struct Catalogue {
  std::string project_name;
  std::filesystem::path dir;  ///< absolute project folder
  int schema_version = 0;
  std::vector<CatalogueSeries> series;  ///< name order
};

/// Renders a catalogue for `boodle info --json`:
/// `{"project": {"name", "path", "schema_version"}, "series": [{"name", "states": [{"index",
/// "time_h" (number or null), "label", "scan": {"id", "cache_key", "source_path", "stats" (object),
/// "blobs": {role: {"hash", "path", "size_bytes", "media_type"}}}}]}]}`.
[[nodiscard]] nlohmann::json to_json(const Catalogue& catalogue);

/// How thoroughly check_integrity() looks at blob files.
enum class BlobCheck {
  kSize,     ///< each recorded blob exists with its recorded size
  kContent,  ///< ... and its bytes hash to its recorded hash (reads every blob)
};

struct GcOptions {
  /// Orphan blob files and temp files younger than this are kept: an import in another process
  /// may be about to commit them.
  std::chrono::seconds min_age{3600};
};

struct GcResult {
  std::int64_t removed_files = 0;  ///< orphan blob files plus stale temp files
  std::int64_t removed_bytes = 0;
};

// ---- state data: landmark sets, selections, cells (schema v2) ---------------------------------

/// A landmark set as listed.
struct LandmarkSetInfo {
  std::string name;
  std::size_t landmark_count = 0;
  std::size_t undo_depth = 0;  ///< stored undo steps (across sessions)
  std::size_t redo_depth = 0;
  std::string updated_utc;
};

/// The result of an edit, undo or redo: the set as stored afterwards.
struct LandmarkEditOutcome {
  landmarks::LandmarkSet set;
  std::vector<landmarks::AppliedEdit> applied;  ///< with resolved ids (undo/redo: as re-applied)
  std::size_t undo_depth = 0;
  std::size_t redo_depth = 0;
};

/// A named selection of one state: how it was made, and its result.
struct StoredSelection {
  std::string name;
  std::string landmark_set;  ///< the set the spec refers to ("" for free pins)
  landmarks::SelectionSpec spec;
  landmarks::Selection result;  ///< indices into the state's voxel cloud
  landmarks::SelectionStats stats;
  std::string updated_utc;  ///< set by the store
};

/// A selection as listed (without its voxels).
struct SelectionInfo {
  std::string name;
  std::string landmark_set;
  landmarks::SelectionSpec spec;
  landmarks::SelectionStats stats;
  std::string updated_utc;
};

/// One virtual cell of a state.
struct StoredCell {
  std::int64_t id = 0;  ///< set by the store
  population::PlacedCell cell;
  double radius_um = 0.0;
  std::uint32_t particles = 64;  ///< its type's shell particles when it was stored
  std::string selection;  ///< the selection it was populated from ("" for manual cells)
};

/// JSON for listings: {"name", "landmark_set", "spec", "stats": {"voxel_count", "mean_grey",
/// "per_source": [{"landmark_id", "label", "voxel_count"}]}, "updated_utc"}.
[[nodiscard]] nlohmann::json to_json(const SelectionInfo& info);
[[nodiscard]] nlohmann::json to_json(const landmarks::SelectionStats& stats);
/// {"id", "type", "position_um", "radius_um", "particles", "mean_grey", "voxel_count",
/// "seed_voxel" (or null), "manual", "selection"}.
[[nodiscard]] nlohmann::json to_json(const StoredCell& cell);

namespace detail {
struct ProjectAccess;  // the implementation's and tests' back door (src/store/, detail headers)
}

/// An open project folder. Owns its SQLite connection; movable, not copyable. Not thread-safe:
/// use one Project per thread (several processes may open the same folder; writers serialise on
/// SQLite's lock with a 5 s busy timeout).
class Project {
 public:
  /// Opens (or with kCreateIfMissing creates) the project in `dir` and applies pending schema
  /// migrations. Errors: not a project folder (kNotFound), a catalogue newer than this build
  /// (kUnsupported), a corrupt or foreign database (kFormat), OS failures (kIo).
  [[nodiscard]] static Expected<Project> open(const std::filesystem::path& dir, OpenMode mode);

  Project(Project&&) noexcept;
  Project& operator=(Project&&) noexcept;
  Project(const Project&) = delete;
  Project& operator=(const Project&) = delete;
  ~Project();

  /// Absolute project folder.
  [[nodiscard]] const std::filesystem::path& dir() const { return dir_; }
  [[nodiscard]] std::filesystem::path catalogue_path() const;
  /// The project's display name (defaults to the folder name at creation).
  [[nodiscard]] const std::string& name() const { return name_; }
  /// The schema version after migrations.
  [[nodiscard]] int schema_version() const { return schema_version_; }

  // ---- blobs -------------------------------------------------------------------------------

  /// A fresh, unique path under `blobs/tmp/` ending in `extension` (e.g. ".nrrd", ".ply"), for a
  /// producer to write a file that put_blob() then moves into place. Creates nothing.
  [[nodiscard]] std::filesystem::path temp_blob_path(std::string_view extension);

  /// Moves a finished file into the content-addressed store: hashes and fsyncs it, renames it to
  /// `blobs/<first 2 hex>/<hash><extension>` and fsyncs the folders. If that blob exists already
  /// the file is deleted and the stored one reused. Consumes `produced_file` (it no longer exists
  /// afterwards). Writes no catalogue row: pass the BlobRef in a ScanRecord to commit_import().
  [[nodiscard]] Expected<BlobRef> put_blob(const std::filesystem::path& produced_file,
                                           std::string_view extension, std::string_view media_type);

  /// Absolute path of a blob file.
  [[nodiscard]] std::filesystem::path blob_path(const BlobRef& blob) const;

  /// Deletes blob files that no scan references and stale temp files (older than
  /// `options.min_age`), and blob rows that no scan references.
  [[nodiscard]] Expected<GcResult> collect_garbage(const GcOptions& options = {});

  // ---- catalogue ---------------------------------------------------------------------------

  /// Records one import in a single transaction: ensures the series, inserts the scan when new
  /// (or reuses one with the same cache_key), and inserts the state. An occupied index holding the
  /// same scan gives `already_present`; holding another scan it is a kConflict unless `replace`.
  /// On any error the catalogue is unchanged.
  [[nodiscard]] Expected<ImportResult> commit_import(const ImportRecord& record);

  [[nodiscard]] Expected<std::optional<ScanRecord>> find_scan_by_cache_key(
      std::string_view cache_key) const;
  /// The scan with this id; kNotFound when absent.
  [[nodiscard]] Expected<ScanRecord> scan(std::int64_t id) const;
  [[nodiscard]] Expected<std::optional<StateRecord>> find_state(std::string_view series,
                                                                int index) const;
  /// Every series and state, for `boodle info`.
  [[nodiscard]] Expected<Catalogue> list() const;

  /// Checks the database (PRAGMA integrity_check and foreign_key_check) and the blob files the
  /// catalogue records. kFormat names the first problem found.
  [[nodiscard]] Expected<void> check_integrity(BlobCheck level = BlobCheck::kSize) const;

  // ---- state data ----------------------------------------------------------------------------
  // Every call is one transaction; `state_id` is StateRecord::id (find_state). Errors name the
  // state as "series #index" and the set, selection or cell: an unknown state, set or selection is
  // kNotFound, an existing name without `replace` kConflict. On error nothing changes.

  /// "series #index" of a state, for messages.
  [[nodiscard]] Expected<std::string> describe_state(std::int64_t state_id) const;

  /// Stores a set under set.name (validated). `replace` overwrites a stored set of that name and
  /// clears its undo log; otherwise an existing name is kConflict.
  [[nodiscard]] Expected<void> save_landmark_set(std::int64_t state_id,
                                                 const landmarks::LandmarkSet& set,
                                                 bool replace = false);
  [[nodiscard]] Expected<std::optional<landmarks::LandmarkSet>> find_landmark_set(
      std::int64_t state_id, std::string_view name) const;
  /// The set; kNotFound (naming the sets the state has) when absent.
  [[nodiscard]] Expected<landmarks::LandmarkSet> load_landmark_set(std::int64_t state_id,
                                                                   std::string_view name) const;
  [[nodiscard]] Expected<std::vector<LandmarkSetInfo>> list_landmark_sets(
      std::int64_t state_id) const;
  /// Deletes a set and its undo log.
  [[nodiscard]] Expected<void> delete_landmark_set(std::int64_t state_id, std::string_view name);

  /// Applies edits to a stored set as one undo step (all or nothing) and logs the step, so undo
  /// works across sessions; a new step drops the redo steps. At most kMaxUndoSteps are kept.
  [[nodiscard]] Expected<LandmarkEditOutcome> edit_landmark_set(
      std::int64_t state_id, std::string_view name,
      const std::vector<landmarks::LandmarkEdit>& edits);
  /// Reverts the newest logged step; kInvalidArgument when there is nothing to undo.
  [[nodiscard]] Expected<LandmarkEditOutcome> undo_landmark_edit(std::int64_t state_id,
                                                                 std::string_view name);
  /// Re-applies the most recently undone step; kInvalidArgument when there is nothing to redo.
  [[nodiscard]] Expected<LandmarkEditOutcome> redo_landmark_edit(std::int64_t state_id,
                                                                 std::string_view name);
  static constexpr std::size_t kMaxUndoSteps = 1000;

  /// Stores a selection under selection.name.
  [[nodiscard]] Expected<void> save_selection(std::int64_t state_id,
                                              const StoredSelection& selection,
                                              bool replace = false);
  [[nodiscard]] Expected<StoredSelection> load_selection(std::int64_t state_id,
                                                         std::string_view name) const;
  [[nodiscard]] Expected<std::vector<SelectionInfo>> list_selections(std::int64_t state_id) const;
  [[nodiscard]] Expected<void> delete_selection(std::int64_t state_id, std::string_view name);

  /// Adds cells and upserts their types (every cell's type must be in `types` or already stored).
  /// With `replace_selection`, first removes the automatic cells populated from that selection.
  /// Returns the new cells' ids in order.
  [[nodiscard]] Expected<std::vector<std::int64_t>> add_cells(
      std::int64_t state_id, const std::vector<population::CellType>& types,
      const std::vector<StoredCell>& cells,
      const std::optional<std::string>& replace_selection = std::nullopt);
  /// The state's cells in id order.
  [[nodiscard]] Expected<std::vector<StoredCell>> load_cells(std::int64_t state_id) const;
  [[nodiscard]] Expected<std::vector<population::CellType>> cell_types(
      std::int64_t state_id) const;
  /// Removes cells by id, all or nothing (an unknown id is kNotFound). Returns how many.
  [[nodiscard]] Expected<std::size_t> remove_cells(std::int64_t state_id,
                                                   const std::vector<std::int64_t>& ids);
  /// Removes every cell of the state, or those populated from `selection`. Returns how many.
  [[nodiscard]] Expected<std::size_t> clear_cells(
      std::int64_t state_id, const std::optional<std::string>& selection = std::nullopt);

  // ---- optimisation runs (schema v3, runs.hpp) -------------------------------------------------
  /// Creates a run with no generations (status from `run`). kConflict when the name is taken,
  /// kInvalidArgument for an empty name, JSON texts that are not objects or an unknown status.
  /// Errors name the run and the project.
  [[nodiscard]] Expected<void> create_run(const RunRecord& run);
  /// Stores generation `generation` of run `name` and replaces its checkpoint, in one
  /// transaction. `generation` must be the run's generations_done (kConflict otherwise: a
  /// generation is never stored twice or out of order); kInvalidArgument when the history or the
  /// checkpoint is not a JSON object; kNotFound for an unknown run. On error nothing changes.
  [[nodiscard]] Expected<void> append_generation(std::string_view name,
                                                 const GenerationRecord& generation,
                                                 std::string_view checkpoint_json);
  /// Sets the status ("running", "finished", "cancelled" or "failed"; else kInvalidArgument).
  [[nodiscard]] Expected<void> set_run_status(std::string_view name, std::string_view status);
  [[nodiscard]] Expected<std::optional<RunRecord>> find_run(std::string_view name) const;
  /// The run; kNotFound naming the project's runs when absent (as every run method does).
  [[nodiscard]] Expected<RunRecord> load_run(std::string_view name) const;
  /// Runs in creation order.
  [[nodiscard]] Expected<std::vector<RunRecord>> list_runs() const;
  /// The run's generations in order.
  [[nodiscard]] Expected<std::vector<GenerationRecord>> run_generations(
      std::string_view name) const;
  /// The checkpoint stored with the last generation ("" when the run has none yet).
  [[nodiscard]] Expected<std::string> run_checkpoint(std::string_view name) const;
  /// Removes the run and its generations (kNotFound when absent).
  [[nodiscard]] Expected<void> delete_run(std::string_view name);

 private:
  struct DbCloser {
    void operator()(sqlite3* db) const;
  };
  Project(std::filesystem::path dir, std::unique_ptr<sqlite3, DbCloser> db);
  friend struct detail::ProjectAccess;

  std::filesystem::path dir_;
  std::unique_ptr<sqlite3, DbCloser> db_;
  std::string name_;
  int schema_version_ = 0;
  std::uint64_t temp_salt_ = 0;     ///< random per Project, keeps temp names unique across objects
  std::uint64_t temp_counter_ = 0;  ///< next temp blob number
};

}  // namespace boodle::store
