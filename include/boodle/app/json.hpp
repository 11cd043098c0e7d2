#pragma once
/// JSON encoders of the workflow results: what `boodle … --json` prints and what the server's
/// REST handlers return. One encoder per result, so every front end writes the same JSON.

#include <nlohmann/json.hpp>

#include "boodle/app/cells.hpp"
#include "boodle/app/landmarks.hpp"
#include "boodle/app/live_simulation.hpp"
#include "boodle/app/optimise.hpp"
#include "boodle/app/ratings.hpp"
#include "boodle/app/report.hpp"
#include "boodle/app/scans.hpp"
#include "boodle/app/selections.hpp"
#include "boodle/app/session.hpp"
#include "boodle/app/simulate.hpp"
#include "boodle/app/view.hpp"
#include "boodle/demo/demo.hpp"

namespace boodle::app {

/// The scan's stats (scans::stats_to_json) plus "cached", "already_present", "cache_key",
/// "content_hash", "scan_id", "state_id", "series", "index", "seconds".
[[nodiscard]] nlohmann::json to_json(const ImportResult& result);
/// {"files": [paths]}.
[[nodiscard]] nlohmann::json to_json(const ExportScanResult& result);
/// {"name", "landmarks", "undo_depth", "redo_depth", "updated_utc"}.
[[nodiscard]] nlohmann::json to_json(const store::LandmarkSetInfo& info);
/// An array of the sets.
[[nodiscard]] nlohmann::json to_json(const LandmarkSetList& list);
/// The set (landmarks::to_json) plus "warnings" (lines read as Latin-1, landmarks outside the
/// volume).
[[nodiscard]] nlohmann::json to_json(const LandmarkSetResult& result);
/// {"set", "undo_depth", "redo_depth", "changed", "warnings"}.
[[nodiscard]] nlohmann::json to_json(const LandmarkEditResult& result);
/// store::to_json of the selection's info.
[[nodiscard]] nlohmann::json to_json(const SelectionResult& result);
/// An array of the selections' infos.
[[nodiscard]] nlohmann::json to_json(const SelectionList& list);
/// The info plus "voxels".
[[nodiscard]] nlohmann::json to_json(const LoadedSelection& loaded);
/// {"selection", "cells", "per_type", "assigned_voxels", "skipped_voxels", "covered",
/// "gather_radius_um", "expected_cells", "seed"}.
[[nodiscard]] nlohmann::json to_json(const PopulateResult& result);
/// The PopulateResult's JSON ("cells" counts the preview's cells) plus "preview_cells": [{"type",
/// "position_um"}] in population order and "cell_types" (as in to_json(CellTypeList)).
[[nodiscard]] nlohmann::json to_json(const PopulationPreview& preview);
/// The cell (store::to_json).
[[nodiscard]] nlohmann::json to_json(const PlaceCellResult& result);
/// {"removed"}.
[[nodiscard]] nlohmann::json to_json(const RemoveCellsResult& result);
/// An array of the cells (store::to_json).
[[nodiscard]] nlohmann::json to_json(const CellList& list);
/// An array of {"name", "radius_um", "particles", "parameters"}.
[[nodiscard]] nlohmann::json to_json(const CellTypeList& list);
/// {"steps", "wall_s", "physics_s", "steps_per_s", "particle_substeps_per_s", "cells",
/// "particles", "bonds", "divisions", "deaths", "state_hash", "stats_csv", "pvd" (null without
/// frames)}.
[[nodiscard]] nlohmann::json to_json(const SimulateResult& result);

// The live simulation, GA runs and the session (src/app/json_live.cpp; docs/protocol.md).
/// {"step", "time_s", "cells", "mean_stress", "max_stress"}.
[[nodiscard]] nlohmann::json to_json(const LiveHistoryRow& row);
/// {"status", "step", "time_s", "cells", "particles", "steps_per_s", "speed": {"steps_per_s"
/// (null: as fast as it goes), "frame_every"}, "history_stride", "last": row, "history": [rows]
/// (only when the status has a history)}.
[[nodiscard]] nlohmann::json to_json(const LiveSimulationStatus& status);
/// {"run", "generations", "evaluated", "best_fitness", "best_bits", "best_values", "wall_s"}.
[[nodiscard]] nlohmann::json to_json(const OptimiseResult& result);
/// A generation as it is reported live: {"run", "generation", "generations" (in all), "best",
/// "mean", "best_genome", "wall_s", "rated", "genomes": [{"fitness", "rating" (when rated),
/// "diverged", "cells": [per target]}], "expected_cells": [per target], "target_times_s"}.
[[nodiscard]] nlohmann::json to_json(const optimize::GenerationReport& report,
                                     const PreparedExperiment& prepared);
/// {"run", "generation", "rated", "stored"}.
[[nodiscard]] nlohmann::json to_json(const RateResult& result);
/// Fig. 8's view of a run's best phenotype: {"run", "generation", "genome", "bits", "fitness",
/// "reproduced", "targets": [{"name", "time_s", "F", "d", "size_um", "cells", "expected_cells",
/// "reached", "hull": {"vertices": [[x,y,z],...], "triangles": [[a,b,c],...]}, "target_hull":
/// {...}, "segments": [[[x,y,z], [x,y,z]], ...]}]} (um).
[[nodiscard]] nlohmann::json to_json(const BestPhenotype& best);
/// {"saved": true, "project", "session_file" (null when none), "series", "states", "runs"}.
[[nodiscard]] nlohmann::json to_json(const SaveResult& result);
/// The demo project's counts: {"project", "phantom", "stages": [...], "cell_radius_um", ...}.
[[nodiscard]] nlohmann::json to_json(const demo::DemoResult& result);

// The viewer's results (view.hpp), encoded in src/app/json_view.cpp; docs/protocol.md
// "Project, states, import and picking" shows them.
/// {"project": path, "exists", "catalogue": store::to_json(Catalogue)}.
[[nodiscard]] nlohmann::json to_json(const ProjectOverview& overview);
/// {"series", "index", "name", "time_h" (or null), "label", "state_id", "scan_id",
/// "source_path", "cache_key", "stats", "voxels", "mesh": {"vertices", "triangles"}, "grid":
/// {"size", "spacing_um", "origin_um", "axes"}, "bounds_um": {"min", "max"}, "grey": {"min",
/// "max"}}.
[[nodiscard]] nlohmann::json to_json(const StateSummary& summary);
/// {"state", "hit", "voxel", "position_um", "entry_um", "grey", "distance_um"}; on a miss every
/// field but "state" and "hit" is null.
[[nodiscard]] nlohmann::json to_json(const PickResult& result);
/// {"path", "parent" (or null), "roots", "entries": [{"name", "kind": "dir"|"file", "format"
/// (or null)}]}.
[[nodiscard]] nlohmann::json to_json(const BrowseListing& listing);

}  // namespace boodle::app
