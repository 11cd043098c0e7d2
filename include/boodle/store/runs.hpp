#pragma once
/// Optimisation runs in the project store (schema v3): one row per run, one per evaluated
/// generation, and the GA checkpoint. A generation and the checkpoint that follows it are
/// written in one transaction, so a run killed at any moment resumes from its last whole
/// generation. The store keeps the JSON texts it is given and checks only that they are valid
/// JSON objects; the optimiser (boodle/optimize) owns their meaning.

#include <cstdint>
#include <string>

#include <nlohmann/json_fwd.hpp>

namespace boodle::store {

/// A run as stored.
struct RunRecord {
  std::string name;             ///< unique in the project, non-empty
  std::string experiment_json;  ///< the experiment as the run started it (a JSON object)
  std::string experiment_hash;  ///< of the experiment file's bytes; resume compares it
  std::string settings_json;    ///< the run's settings after command-line overrides (object)
  std::string status = "running";  ///< "running", "finished", "cancelled" or "failed"
  std::int64_t generations_done = 0;  ///< generations stored (set by the store)
  std::string created_utc, updated_utc;  ///< set by the store
};

/// One evaluated generation: its entry of `boodle runs show --json`'s "generations" list.
struct GenerationRecord {
  std::int64_t generation = 0;
  std::string history_json;  ///< a JSON object
};

/// {"name", "status", "generations_done", "experiment_hash", "settings" (object),
/// "created_utc", "updated_utc"} (the experiment itself is left out of listings).
[[nodiscard]] nlohmann::json to_json(const RunRecord& run);

}  // namespace boodle::store
