#include "jobs.hpp"

#include <chrono>
#include <condition_variable>
#include <utility>

#include "boodle/server/http.hpp"

namespace boodle::server {

struct Jobs::Job {
  std::string id, kind;
  StopToken stop;
  std::thread thread;
  mutable std::mutex mutex;
  std::condition_variable ended_cv;
  bool ended = false;
  nlohmann::json status;  ///< guarded by mutex
  std::uint64_t order = 0;
};

/// Publishes stage starts and ends, and fraction updates at most every 100 ms or 1 %.
class Jobs::JobProgress final : public Progress {
 public:
  JobProgress(Jobs& jobs, Job& job) : jobs_(jobs), job_(job) {}
  void begin(std::string_view stage) override {
    set({{"stage", std::string(stage)}, {"fraction", 0.0}}, true);
  }
  void update(double fraction) override {
    const auto now = std::chrono::steady_clock::now();
    if (fraction - last_fraction_ < 0.01 && now - last_ < std::chrono::milliseconds(100)) return;
    last_fraction_ = fraction;
    last_ = now;
    set({{"fraction", fraction}}, true);
  }
  void end(std::string_view summary) override {
    set({{"fraction", 1.0}, {"note", std::string(summary)}}, true);
  }
  void note(std::string_view line) override { set({{"note", std::string(line)}}, true); }
  [[nodiscard]] bool stop_requested() const override { return job_.stop.stop_requested(); }

  void set(const nlohmann::json& fields, bool publish) {
    nlohmann::json copy;
    {
      std::lock_guard lock(job_.mutex);
      for (const auto& [k, v] : fields.items()) job_.status[k] = v;
      copy = job_.status;
    }
    if (publish) jobs_.publish(job_, copy);
  }

 private:
  Jobs& jobs_;
  Job& job_;
  double last_fraction_ = -1;
  std::chrono::steady_clock::time_point last_{};
};

Jobs::Jobs(Hub& hub) : hub_(hub) {}

Jobs::~Jobs() {
  std::map<std::string, std::shared_ptr<Job>> jobs;
  {
    std::lock_guard lock(mutex_);
    jobs = jobs_;
  }
  for (auto& [id, job] : jobs) job->stop.request_stop();
  for (auto& [id, job] : jobs)
    if (job->thread.joinable()) job->thread.join();
}

void Jobs::publish(const Job&, const nlohmann::json& status) {
  nlohmann::json event = status;
  event["type"] = "job";
  hub_.publish_event(event.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace));
}

std::string Jobs::start(std::string kind, Work work) {
  auto job = std::make_shared<Job>();
  {
    std::lock_guard lock(mutex_);
    job->order = next_id_++;
    job->id = "job-" + std::to_string(job->order);
    job->kind = std::move(kind);
    job->status = {{"id", job->id}, {"kind", job->kind}, {"state", "running"},
                   {"stage", ""},   {"fraction", 0.0}};
    jobs_[job->id] = job;
  }
  publish(*job, job->status);
  job->thread = std::thread([this, job, work = std::move(work)] {
    JobProgress progress(*this, *job);
    auto result = work(progress);
    if (result) {
      progress.set({{"state", "done"}, {"result", *result}}, false);
    } else {
      const bool cancelled = result.error().code == ErrorCode::kCancelled;
      auto error = nlohmann::json::parse(error_response(result.error()).body)["error"];
      progress.set({{"state", cancelled ? "cancelled" : "failed"}, {"error", error}}, false);
    }
    nlohmann::json final_status;
    {
      std::lock_guard lock(job->mutex);
      job->ended = true;
      final_status = job->status;
    }
    job->ended_cv.notify_all();
    publish(*job, final_status);
  });
  return job->id;
}

std::optional<nlohmann::json> Jobs::status(const std::string& id) const {
  std::shared_ptr<Job> job;
  {
    std::lock_guard lock(mutex_);
    auto it = jobs_.find(id);
    if (it == jobs_.end()) return std::nullopt;
    job = it->second;
  }
  std::lock_guard lock(job->mutex);
  return job->status;
}

nlohmann::json Jobs::list() const {
  std::map<std::uint64_t, std::shared_ptr<Job>> ordered;
  {
    std::lock_guard lock(mutex_);
    for (const auto& [id, job] : jobs_) ordered[job->order] = job;
  }
  nlohmann::json out = nlohmann::json::array();
  for (const auto& [order, job] : ordered) {
    std::lock_guard lock(job->mutex);
    out.push_back(job->status);
  }
  return out;
}

bool Jobs::cancel(const std::string& id) {
  std::lock_guard lock(mutex_);
  auto it = jobs_.find(id);
  if (it == jobs_.end()) return false;
  it->second->stop.request_stop();
  return true;
}

bool Jobs::wait(const std::string& id) {
  std::shared_ptr<Job> job;
  {
    std::lock_guard lock(mutex_);
    auto it = jobs_.find(id);
    if (it == jobs_.end()) return false;
    job = it->second;
  }
  std::unique_lock lock(job->mutex);
  job->ended_cv.wait(lock, [&] { return job->ended; });
  return true;
}

}  // namespace boodle::server
