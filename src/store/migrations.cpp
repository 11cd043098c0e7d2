// The catalogue's schema, as an ordered list of migrations. To change the schema, append one
// entry: never edit a migration that has shipped.

#include "boodle/store/detail/migrations.hpp"

#include <iterator>
#include <span>

namespace boodle::store::detail {
namespace {

// v1: projects -> series -> states -> scans -> blobs.
constexpr std::string_view kV1Catalogue = R"sql(
CREATE TABLE project (
  id          INTEGER PRIMARY KEY CHECK (id = 1),  -- one project per folder
  name        TEXT NOT NULL,
  created_utc TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%SZ', 'now'))
);
CREATE TABLE series (
  id         INTEGER PRIMARY KEY,
  project_id INTEGER NOT NULL REFERENCES project(id),
  name       TEXT NOT NULL CHECK (name <> ''),
  UNIQUE (project_id, name)
);
CREATE TABLE scans (
  id               INTEGER PRIMARY KEY,
  source_path      TEXT NOT NULL,
  content_hash     TEXT NOT NULL,
  pipeline_params  TEXT NOT NULL CHECK (json_valid(pipeline_params)),
  pipeline_version INTEGER NOT NULL,
  code_version     TEXT NOT NULL,
  cache_key        TEXT NOT NULL UNIQUE CHECK (cache_key <> ''),
  stats            TEXT NOT NULL CHECK (json_valid(stats)),
  created_utc      TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%SZ', 'now'))
);
-- Rows are only written in the transaction that commits the scan referencing them.
CREATE TABLE blobs (
  id            INTEGER PRIMARY KEY,
  hash          TEXT NOT NULL,                     -- XXH3-128, 32 hex digits
  relative_path TEXT NOT NULL UNIQUE,              -- blobs/<2 hex>/<hash><ext>
  size_bytes    INTEGER NOT NULL CHECK (size_bytes >= 0),
  media_type    TEXT NOT NULL
);
CREATE INDEX blobs_hash ON blobs(hash);
CREATE TABLE scan_blobs (
  scan_id INTEGER NOT NULL REFERENCES scans(id) ON DELETE CASCADE,
  role    TEXT NOT NULL CHECK (role <> ''),        -- grey, labels, mesh, cloud, ...
  blob_id INTEGER NOT NULL REFERENCES blobs(id),
  PRIMARY KEY (scan_id, role)
);
CREATE INDEX scan_blobs_blob ON scan_blobs(blob_id);
CREATE TABLE states (
  id        INTEGER PRIMARY KEY,
  series_id INTEGER NOT NULL REFERENCES series(id) ON DELETE CASCADE,
  idx       INTEGER NOT NULL CHECK (idx >= 0),
  time_h    REAL,                                  -- developmental time in hours, NULL if unknown
  label     TEXT NOT NULL DEFAULT '',
  scan_id   INTEGER NOT NULL REFERENCES scans(id),
  UNIQUE (series_id, idx)
);
CREATE INDEX states_scan ON states(scan_id);
)sql";

// v2: what a user adds to a simulation state: landmark sets (with a persistent undo log),
// selections (spec, stats and result) and virtual cells with their types.
constexpr std::string_view kV2StateData = R"sql(
CREATE TABLE landmark_sets (
  id          INTEGER PRIMARY KEY,
  state_id    INTEGER NOT NULL REFERENCES states(id) ON DELETE CASCADE,
  name        TEXT NOT NULL CHECK (name <> ''),
  body        TEXT NOT NULL CHECK (json_valid(body)),  -- landmarks::to_json(LandmarkSet)
  updated_utc TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%SZ', 'now')),
  UNIQUE (state_id, name)
);
-- One undo step per row: its applied edits as [{"forward": edit, "inverse": edit}, ...].
-- Undone steps are always the newest ones (a new edit deletes them), so the undo stack is the
-- rows with undone = 0 and the redo stack those with undone = 1.
CREATE TABLE landmark_edits (
  id          INTEGER PRIMARY KEY,
  set_id      INTEGER NOT NULL REFERENCES landmark_sets(id) ON DELETE CASCADE,
  step        INTEGER NOT NULL,
  edits       TEXT NOT NULL CHECK (json_valid(edits)),
  undone      INTEGER NOT NULL DEFAULT 0 CHECK (undone IN (0, 1)),
  created_utc TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%SZ', 'now')),
  UNIQUE (set_id, step)
);
CREATE TABLE selections (
  id            INTEGER PRIMARY KEY,
  state_id      INTEGER NOT NULL REFERENCES states(id) ON DELETE CASCADE,
  name          TEXT NOT NULL CHECK (name <> ''),
  landmark_set  TEXT NOT NULL,                        -- the set the spec was evaluated against
  spec          TEXT NOT NULL CHECK (json_valid(spec)),   -- landmarks::SelectionSpec
  stats         TEXT NOT NULL CHECK (json_valid(stats)),  -- voxel_count, mean_grey, per_source
  voxel_count   INTEGER NOT NULL CHECK (voxel_count >= 0),
  voxels        BLOB NOT NULL,                        -- uint32 little-endian cloud indices
  sources       TEXT NOT NULL CHECK (json_valid(sources)),  -- [{"landmark_id","label","count"}]
  source_voxels BLOB NOT NULL,                        -- each source's voxels, concatenated
  updated_utc   TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%SZ', 'now')),
  UNIQUE (state_id, name)
);
CREATE TABLE cell_types (
  state_id INTEGER NOT NULL REFERENCES states(id) ON DELETE CASCADE,
  name     TEXT NOT NULL CHECK (name <> ''),
  body     TEXT NOT NULL CHECK (json_valid(body)),  -- population::CellType
  PRIMARY KEY (state_id, name)
);
CREATE TABLE cells (
  id             INTEGER PRIMARY KEY,
  state_id       INTEGER NOT NULL,
  type           TEXT NOT NULL,
  x_um           REAL NOT NULL,
  y_um           REAL NOT NULL,
  z_um           REAL NOT NULL,
  radius_um      REAL NOT NULL CHECK (radius_um > 0),
  particle_count INTEGER NOT NULL CHECK (particle_count > 0),
  mean_grey      REAL NOT NULL,
  voxel_count    INTEGER NOT NULL CHECK (voxel_count >= 0),
  seed_voxel     INTEGER,
  manual         INTEGER NOT NULL CHECK (manual IN (0, 1)),
  selection      TEXT NOT NULL DEFAULT '',            -- the selection it was populated from
  FOREIGN KEY (state_id, type) REFERENCES cell_types(state_id, name) ON DELETE CASCADE
);
CREATE INDEX cells_state ON cells(state_id, selection);
)sql";

// v3: optimisation runs (boodle/store/runs.hpp). One row per run with its latest GA checkpoint,
// one per evaluated generation; a generation and the checkpoint that follows it are written in
// one transaction, so generations_done always equals the run's generation rows.
constexpr std::string_view kV3Runs = R"sql(
CREATE TABLE runs (
  id               INTEGER PRIMARY KEY,
  name             TEXT NOT NULL UNIQUE CHECK (name <> ''),
  experiment       TEXT NOT NULL CHECK (json_valid(experiment) AND json_type(experiment) = 'object'),
  experiment_hash  TEXT NOT NULL,
  settings         TEXT NOT NULL CHECK (json_valid(settings) AND json_type(settings) = 'object'),
  status           TEXT NOT NULL CHECK (status IN ('running', 'finished', 'cancelled', 'failed')),
  generations_done INTEGER NOT NULL DEFAULT 0 CHECK (generations_done >= 0),
  checkpoint       TEXT NOT NULL DEFAULT '' CHECK (checkpoint = '' OR json_valid(checkpoint)),
  created_utc      TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%SZ', 'now')),
  updated_utc      TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%SZ', 'now'))
);
CREATE TABLE run_generations (
  run_id     INTEGER NOT NULL REFERENCES runs(id) ON DELETE CASCADE,
  generation INTEGER NOT NULL CHECK (generation >= 0),
  history    TEXT NOT NULL CHECK (json_valid(history)),  -- the generation's entry of runs show
  PRIMARY KEY (run_id, generation)
);
)sql";

// Append new migrations here, one line each; versions count up from 1.
constexpr Migration kMigrations[] = {
    {1, "catalogue: project, series, states, scans, blobs", kV1Catalogue},
    {2, "state data: landmark sets, edit log, selections, cell types, cells", kV2StateData},
    {3, "optimisation runs: runs, run generations", kV3Runs},
};

}  // namespace

std::span<const Migration> builtin_migrations() { return kMigrations; }

}  // namespace boodle::store::detail
