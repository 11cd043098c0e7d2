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

// Append new migrations here, one line each; versions count up from 1.
constexpr Migration kMigrations[] = {
    {1, "catalogue: project, series, states, scans, blobs", kV1Catalogue},
};

}  // namespace

std::span<const Migration> builtin_migrations() { return kMigrations; }

}  // namespace boodle::store::detail
