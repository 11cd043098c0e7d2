#pragma once
/// Long work of a server session (imports, simulations, GA runs) as jobs: each runs on its own
/// thread with a Progress that publishes events to the Hub and that a cancel request stops.
/// Event: {"type": "job", "id", "kind", "state", "stage", "fraction", "note"?, "result"?,
/// "error"?}; state is "running", "done", "failed" or "cancelled".

#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>

#include "boodle/core/error.hpp"
#include "boodle/core/progress.hpp"
#include "boodle/server/hub.hpp"

namespace boodle::server {

class Jobs {
 public:
  /// The work of a job: runs on the job's thread, reports to (and is stopped through) `progress`,
  /// returns the result JSON or an error.
  using Work = std::function<Expected<nlohmann::json>(Progress& progress)>;

  explicit Jobs(Hub& hub);
  ~Jobs();  ///< requests every job to stop and joins them
  Jobs(const Jobs&) = delete;
  Jobs& operator=(const Jobs&) = delete;

  /// Starts `work` on a new thread; returns the job's id ("job-1", ...).
  std::string start(std::string kind, Work work);
  /// The job's status (the last event's fields), or none for an unknown id.
  [[nodiscard]] std::optional<nlohmann::json> status(const std::string& id) const;
  /// Every job's status, oldest first.
  [[nodiscard]] nlohmann::json list() const;
  /// Asks the job to stop; false for an unknown id. A finished job stays as it ended.
  bool cancel(const std::string& id);
  /// Blocks until the job has ended (tests); false for an unknown id.
  bool wait(const std::string& id);

 private:
  struct Job;
  class JobProgress;
  void publish(const Job& job, const nlohmann::json& status);
  Hub& hub_;
  mutable std::mutex mutex_;
  std::map<std::string, std::shared_ptr<Job>> jobs_;
  std::uint64_t next_id_ = 1;
};

}  // namespace boodle::server
