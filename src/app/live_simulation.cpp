#include "boodle/app/live_simulation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <mutex>
#include <string>
#include <thread>

#include "boodle/core/parallel.hpp"
#include "boodle/sim/step.hpp"

namespace boodle::app {

std::string_view live_status_name(LiveStatus status) {
  switch (status) {
    case LiveStatus::kReady:
      return "ready";
    case LiveStatus::kRunning:
      return "running";
    case LiveStatus::kPaused:
      return "paused";
    case LiveStatus::kFinished:
      return "finished";
  }
  return "ready";
}

namespace {

using Clock = std::chrono::steady_clock;

Expected<void> check_speed(const LiveSpeed& speed, std::string_view where) {
  if (speed.steps_per_s && !(std::isfinite(*speed.steps_per_s) && *speed.steps_per_s > 0))
    return make_error(ErrorCode::kInvalidArgument, std::string(where) + "/steps_per_s",
                      std::to_string(*speed.steps_per_s),
                      "a number of steps per second > 0, or null (as fast as it goes)");
  if (speed.frame_every < 1)
    return make_error(ErrorCode::kInvalidArgument, std::string(where) + "/frame_every",
                      std::to_string(speed.frame_every), "a whole number of steps >= 1");
  return ok();
}

LiveHistoryRow row_of(const sim::StepStats& s) {
  return {s.step, s.time_s, s.cells, s.mean_stress, s.max_stress};
}

}  // namespace

struct LiveSimulation::Impl {
  Impl(sim::Model m, LiveSimulationOptions o)
      : model(std::move(m)),
        options(std::move(o)),
        pool(options.threads),
        world(sim::make_world(model, options.seed ? *options.seed : model.seed)),
        speed(options.speed) {
    sim::compute_stats(model, world, stats);
    record(stats);
  }

  sim::Model model;
  LiveSimulationOptions options;
  ParallelFor pool;
  sim::StepStats stats;  ///< the stepping thread's (after construction)

  mutable std::mutex world_mutex;  ///< held while the world changes (lock order: mutex first)
  sim::World world;

  mutable std::mutex mutex;              ///< guards everything below
  mutable std::condition_variable wake;  ///< commands for the stepping thread
  mutable std::condition_variable idle;  ///< not running any more
  LiveStatus mode = LiveStatus::kReady;
  std::int64_t steps_left = 0;  ///< > 0: a step(n) in progress; 0: running free
  bool stepping = false;        ///< a step is in progress
  bool quit = false, frame_requested = false, status_changed = false;
  LiveSpeed speed;
  Clock::time_point next_tick{};
  std::vector<LiveHistoryRow> history;
  std::uint64_t stride = 1;
  LiveHistoryRow last;
  std::size_t cells = 0, particles = 0;
  double steps_per_s = 0;
  Clock::time_point window_start{};
  std::uint64_t window_steps = 0;
  std::thread thread;

  /// Keeps the row in the bounded history (under mutex, or before the thread starts).
  void record(const sim::StepStats& s) {
    last = row_of(s);
    cells = s.cells;
    particles = s.particles;
    if (s.step % stride != 0) return;
    history.push_back(last);
    if (history.size() < options.history_capacity) return;
    // Full: keep every other row (those on the doubled stride), so the rows stay evenly spaced.
    stride *= 2;
    std::erase_if(history, [&](const LiveHistoryRow& r) { return r.step % stride != 0; });
  }

  [[nodiscard]] LiveSimulationStatus snapshot(bool with_history) const {
    LiveSimulationStatus s;
    s.status = mode;
    s.step = last.step;
    s.time_s = last.time_s;
    s.cells = cells;
    s.particles = particles;
    s.steps_per_s = mode == LiveStatus::kRunning ? steps_per_s : 0;
    s.speed = speed;
    if (with_history) s.history = history;
    s.history_stride = stride;
    s.last = last;
    return s;
  }

  [[nodiscard]] bool runnable(Clock::time_point now) const {
    return mode == LiveStatus::kRunning && (!speed.steps_per_s || now >= next_tick);
  }

  void change(LiveStatus to) {  // under mutex
    mode = to;
    status_changed = true;
    if (to == LiveStatus::kRunning) {
      next_tick = Clock::now();
      window_start = next_tick;
      window_steps = 0;
      steps_per_s = 0;
    }
    wake.notify_all();
    if (to != LiveStatus::kRunning) idle.notify_all();
  }

  /// After a step (under mutex): the pacing, a step(n)'s end, frames and status intervals.
  void after_step(Clock::time_point now) {
    record(stats);
    stepping = false;
    ++window_steps;
    if (speed.steps_per_s) {
      const auto period = std::chrono::duration_cast<Clock::duration>(
          std::chrono::duration<double>(1.0 / *speed.steps_per_s));
      // Catch up after a slow step, but never by more than one step's worth.
      next_tick = std::max(next_tick + period, now - period);
    }
    if (last.step % static_cast<std::uint64_t>(speed.frame_every) == 0) frame_requested = true;
    if (steps_left > 0 && --steps_left == 0) {
      frame_requested = true;
      change(LiveStatus::kPaused);
    }
    const double window_s = std::chrono::duration<double>(now - window_start).count();
    if (window_s >= options.status_interval_s) {
      steps_per_s = static_cast<double>(window_steps) / window_s;
      window_start = now;
      window_steps = 0;
      status_changed = true;
    }
    if (mode != LiveStatus::kRunning) idle.notify_all();
  }

  /// Delivers pending frames and status events (called with `lock` held; releases it meanwhile).
  void deliver(std::unique_lock<std::mutex>& lock) {
    const bool frame = std::exchange(frame_requested, false);
    const bool status = std::exchange(status_changed, false);
    const LiveSimulationStatus s = snapshot(false);
    lock.unlock();
    // The stepping thread is the only writer of the world, so reading it here needs no lock.
    if (frame && options.on_frame) options.on_frame(model, world);
    if (status && options.on_status) options.on_status(s);
    lock.lock();
  }

  /// The stepping thread: waits for work, steps, delivers callbacks. Everything it calls back
  /// runs here, so events arrive in the order they happened.
  void run() {
    sim::StepContext ctx{&pool};
    std::unique_lock lock(mutex);
    for (;;) {
      while (!(quit || frame_requested || status_changed || runnable(Clock::now()))) {
        if (mode == LiveStatus::kRunning && speed.steps_per_s)
          wake.wait_until(lock, next_tick);
        else
          wake.wait(lock);
      }
      // What happened is delivered before quitting, so the last events (a stop's) arrive.
      if (frame_requested || status_changed) {
        deliver(lock);
        if ((quit || mode == LiveStatus::kFinished) && !frame_requested && !status_changed) return;
        continue;
      }
      if (quit) return;
      stepping = true;
      {
        std::lock_guard world_lock(world_mutex);
        lock.unlock();
        sim::step(model, world, ctx);
        sim::compute_stats(model, world, stats);
      }
      lock.lock();
      after_step(Clock::now());
    }
  }
};

LiveSimulation::LiveSimulation(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {
  impl_->thread = std::thread([impl = impl_.get()] { impl->run(); });
}

Expected<std::unique_ptr<LiveSimulation>> LiveSimulation::create(sim::Model model,
                                                                 LiveSimulationOptions options) {
  if (auto ok = check_speed(options.speed, "speed"); !ok) return ok.error();
  if (options.history_capacity < 2)
    return make_error(ErrorCode::kInvalidArgument, "history_capacity",
                      std::to_string(options.history_capacity), "at least 2 rows");
  if (!(options.status_interval_s > 0))
    return make_error(ErrorCode::kInvalidArgument, "status_interval_s",
                      std::to_string(options.status_interval_s), "seconds > 0");
  if (options.threads < 0)
    return make_error(ErrorCode::kInvalidArgument, "threads", std::to_string(options.threads),
                      "0 (all cores) or more");
  auto impl = std::make_unique<Impl>(std::move(model), std::move(options));
  return std::unique_ptr<LiveSimulation>(new LiveSimulation(std::move(impl)));
}

LiveSimulation::~LiveSimulation() {
  {
    std::lock_guard lock(impl_->mutex);
    impl_->quit = true;
    impl_->wake.notify_all();
  }
  impl_->thread.join();
}

namespace {
Error finished_error(std::string_view what) {
  return make_error(ErrorCode::kConflict, "simulation",
                    "cannot " + std::string(what) + " a stopped simulation",
                    "a new simulation (POST /api/v1/simulation)");
}
}  // namespace

Expected<void> LiveSimulation::start() {
  std::lock_guard lock(impl_->mutex);
  if (impl_->mode == LiveStatus::kFinished) return finished_error("start");
  impl_->steps_left = 0;
  if (impl_->mode != LiveStatus::kRunning) impl_->change(LiveStatus::kRunning);
  return ok();
}

Expected<void> LiveSimulation::pause() {
  std::unique_lock lock(impl_->mutex);
  if (impl_->mode == LiveStatus::kRunning) {
    impl_->steps_left = 0;
    impl_->frame_requested = true;
    impl_->change(LiveStatus::kPaused);
  }
  // Returns once the step in progress is done, so status() then tells where it stopped.
  impl_->idle.wait(lock, [&] { return !impl_->stepping; });
  return ok();
}

Expected<void> LiveSimulation::step(std::int64_t steps) {
  std::lock_guard lock(impl_->mutex);
  if (steps < 1)
    return make_error(ErrorCode::kInvalidArgument, "steps", std::to_string(steps),
                      "a whole number of steps >= 1");
  if (impl_->mode == LiveStatus::kFinished) return finished_error("step");
  if (impl_->mode == LiveStatus::kRunning)
    return make_error(ErrorCode::kConflict, "simulation", "it is running",
                      "a paused or ready simulation (pause first)");
  impl_->steps_left = steps;
  impl_->change(LiveStatus::kRunning);
  return ok();
}

void LiveSimulation::stop() {
  std::unique_lock lock(impl_->mutex);
  if (impl_->mode == LiveStatus::kFinished) return;
  impl_->steps_left = 0;
  impl_->frame_requested = true;
  impl_->change(LiveStatus::kFinished);
  impl_->idle.wait(lock, [&] { return !impl_->stepping; });
}

Expected<void> LiveSimulation::set_speed(const LiveSpeed& speed) {
  if (auto ok = check_speed(speed, "speed"); !ok) return ok.error();
  std::lock_guard lock(impl_->mutex);
  impl_->speed = speed;
  impl_->next_tick = Clock::now();
  impl_->status_changed = true;
  impl_->wake.notify_all();
  return ok();
}

void LiveSimulation::request_frame() {
  std::lock_guard lock(impl_->mutex);
  impl_->frame_requested = true;
  impl_->wake.notify_all();
}

LiveSimulationStatus LiveSimulation::status(bool with_history) const {
  std::lock_guard lock(impl_->mutex);
  return impl_->snapshot(with_history);
}

Hash128 LiveSimulation::state_hash() const {
  std::lock_guard lock(impl_->world_mutex);
  return sim::state_hash(impl_->world);
}

bool LiveSimulation::wait_until_idle(double timeout_s) const {
  std::unique_lock lock(impl_->mutex);
  return impl_->idle.wait_for(lock, std::chrono::duration<double>(timeout_s), [&] {
    return impl_->mode != LiveStatus::kRunning && !impl_->stepping;
  });
}

const sim::Model& LiveSimulation::model() const { return impl_->model; }

sim::SceneSpec default_live_scene() {
  sim::SceneSpec spec;
  spec.origin = "built-in scene";
  spec.name = "live";
  spec.description = "The server's default scene: the state's own cell types, tissue.json's world";
  spec.scene_unit_um = 0.75;
  spec.dt_s = 1.0 / 60.0;
  spec.substeps = 8;
  spec.damping_per_s = 5;
  spec.max_cells = 8000;
  return spec;
}

Expected<std::unique_ptr<LiveSimulation>> make_live_simulation(LiveSimulationRequest request) {
  if (request.model.scene.empty() && !request.model.spec) {
    request.model.scene = "built-in scene";  // names the scene in errors; no relative paths
    request.model.spec = default_live_scene();
  }
  auto built = build_model(request.model);
  if (!built) return built.error();
  return LiveSimulation::create(std::move(built->model), std::move(request.options));
}

}  // namespace boodle::app
