#pragma once
/// An interactive simulation (the UI's Simulate menu, `boodle serve`): a compiled model and its
/// world, stepped on the simulation's own thread, which a person starts, pauses, steps and stops
/// and whose speed they set. Frames (the world every `frame_every` steps) and status changes
/// reach the caller through callbacks on the stepping thread. Stepping is app::simulate's:
/// sim::step through one injected ParallelFor, so the same seed and thread count give the same
/// world whatever the pausing.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string_view>
#include <vector>

#include "boodle/app/simulate.hpp"
#include "boodle/core/error.hpp"
#include "boodle/core/hash.hpp"
#include "boodle/sim/model.hpp"
#include "boodle/sim/world.hpp"

namespace boodle::app {

/// Where a live simulation stands. kRunning covers start() and a step(n) in progress.
enum class LiveStatus : std::uint8_t { kReady, kRunning, kPaused, kFinished };
/// "ready", "running", "paused", "finished".
[[nodiscard]] std::string_view live_status_name(LiveStatus status);

/// How fast it runs: `steps_per_s` (none: as fast as it goes) and a frame every `frame_every`
/// steps (>= 1).
struct LiveSpeed {
  std::optional<double> steps_per_s;
  std::int64_t frame_every = 1;
};

/// One row of the status history.
struct LiveHistoryRow {
  std::uint64_t step = 0;
  double time_s = 0;
  std::uint32_t cells = 0;
  double mean_stress = 0, max_stress = 0;  ///< sim::StepStats' (1 = rest)
};

/// The simulation as it is now.
struct LiveSimulationStatus {
  LiveStatus status = LiveStatus::kReady;
  std::uint64_t step = 0;
  double time_s = 0;
  std::size_t cells = 0, particles = 0;
  double steps_per_s = 0;  ///< measured over the last status interval; 0 when not running
  LiveSpeed speed;
  /// Bounded and downsampled: one row every `history_stride` steps from step 0, at most
  /// LiveSimulationOptions::history_capacity rows (when full, every other row goes and the
  /// stride doubles). Empty when the status was asked without history.
  std::vector<LiveHistoryRow> history;
  std::uint64_t history_stride = 1;
  LiveHistoryRow last;  ///< the current step's row (whether or not the history keeps it)
};

struct LiveSimulationOptions {
  int threads = 0;                    ///< 0: all cores
  std::optional<std::uint64_t> seed;  ///< default: the model's
  LiveSpeed speed;
  std::size_t history_capacity = 1024;  ///< >= 2
  /// Status callbacks while running come at most this often (plus one at every status change).
  double status_interval_s = 0.25;
  /// Called on the stepping thread with the world every `frame_every` steps, at every pause,
  /// at the end of a step(n), and on request_frame(). The world must not be kept.
  std::function<void(const sim::Model&, const sim::World&)> on_frame;
  /// Called (without history) on the stepping thread at every status change and speed change,
  /// and at most every `status_interval_s` while running, in the order they happened (changes
  /// faster than the thread delivers them coalesce: the newest status comes). Neither callback
  /// may call back into the simulation.
  std::function<void(const LiveSimulationStatus&)> on_status;
};

/// A model, its world and the thread that steps it. Thread-safe: every member may be called
/// from any thread. Destroying it stops and joins the thread.
class LiveSimulation {
 public:
  /// A simulation of `model` (owned) at step 0, ready. Errors: threads, speed or history
  /// capacity out of range (kInvalidArgument, naming the field).
  [[nodiscard]] static Expected<std::unique_ptr<LiveSimulation>> create(
      sim::Model model, LiveSimulationOptions options);
  ~LiveSimulation();
  LiveSimulation(const LiveSimulation&) = delete;
  LiveSimulation& operator=(const LiveSimulation&) = delete;

  /// Runs until pause() or stop(). Errors: a finished simulation (kConflict).
  Expected<void> start();
  /// Stops stepping after the current step (a frame of it follows). Idempotent; no-op when
  /// finished.
  Expected<void> pause();
  /// Runs `steps` (>= 1) more steps, then pauses. Errors: running (kConflict), finished
  /// (kConflict), steps < 1 (kInvalidArgument).
  Expected<void> step(std::int64_t steps);
  /// Ends the simulation for good (status finished; the world stays as it is). Idempotent.
  void stop();
  /// Changes the speed at once. Errors: steps_per_s <= 0 or not finite, frame_every < 1.
  Expected<void> set_speed(const LiveSpeed& speed);
  /// Asks for a frame of the world as it is (the UI's first view). Asynchronous.
  void request_frame();

  [[nodiscard]] LiveSimulationStatus status(bool with_history = true) const;
  /// The world's state hash after the steps taken so far (waits for a step in progress).
  [[nodiscard]] Hash128 state_hash() const;
  /// Blocks until the simulation is not running (a step(n) done, paused or stopped) or the
  /// timeout passes; returns whether it is not running. For tests and scripts.
  bool wait_until_idle(double timeout_s) const;
  [[nodiscard]] const sim::Model& model() const;

 private:
  struct Impl;
  explicit LiveSimulation(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

/// What the server's POST /api/v1/simulation builds: the model (app::build_model; no scene
/// means default_live_scene()) and the simulation.
struct LiveSimulationRequest {
  ModelRequest model;
  LiveSimulationOptions options;
};

/// The scene used when none is given: no cell types of its own (the state's stored types are
/// used), scenes/tissue.json's world settings (dt 1/60 s, 8 substeps, damping 5 /s, 8000 cells).
[[nodiscard]] sim::SceneSpec default_live_scene();

/// build_model, then LiveSimulation::create. Errors: build_model's and create's.
[[nodiscard]] Expected<std::unique_ptr<LiveSimulation>> make_live_simulation(
    LiveSimulationRequest request);

}  // namespace boodle::app
