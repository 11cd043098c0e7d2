#pragma once
/// Progress reporting and cancellation for long work: a bar on a TTY, plain lines otherwise, or
/// events for a server. The caller supplies the Progress; long operations report named stages to
/// it and ask it, between stages or steps, whether to stop.

#include <atomic>
#include <chrono>
#include <cstdio>
#include <memory>
#include <string>
#include <string_view>

#include "boodle/core/error.hpp"

namespace boodle {

/// Receives progress of named stages. Implementations must tolerate update() from one thread at
/// a time (callers serialise).
class Progress {
 public:
  virtual ~Progress() = default;
  virtual void begin(std::string_view stage) = 0;
  /// fraction in [0, 1] of the current stage.
  virtual void update(double fraction) = 0;
  /// Ends the current stage with a short summary ("3 components removed").
  virtual void end(std::string_view summary) = 0;
  /// A line of information between stages.
  virtual void note(std::string_view line) = 0;
  /// Whether the caller wants the operation to stop. Long operations ask between stages or steps
  /// and then return an ErrorCode::kCancelled error, leaving stored data as it was. May be called
  /// from the operation's thread while another thread asks to stop (use an atomic).
  [[nodiscard]] virtual bool stop_requested() const { return false; }
};

/// A stop request that one thread (a server's request handler, a signal) sets and a long
/// operation reads through its Progress. Lives as long as the operation it may stop.
class StopToken {
 public:
  void request_stop() { stop_.store(true, std::memory_order_relaxed); }
  [[nodiscard]] bool stop_requested() const { return stop_.load(std::memory_order_relaxed); }

 private:
  std::atomic<bool> stop_{false};
};

/// The cancellation check of long operations: a kCancelled error naming `where` (the operation)
/// and `stage` (the step it did not start) when `progress` asks to stop; success otherwise or
/// when null. Steps that finished before stay done (each stores atomically); the stopped step and
/// those after it store nothing.
[[nodiscard]] inline Expected<void> check_stop(const Progress* progress, std::string_view where,
                                               std::string_view stage) {
  if (progress == nullptr || !progress->stop_requested()) return ok();
  return make_error(ErrorCode::kCancelled, std::string(where),
                    "cancelled before " + std::string(stage));
}

/// Discards everything.
class NullProgress final : public Progress {
 public:
  void begin(std::string_view) override {}
  void update(double) override {}
  void end(std::string_view) override {}
  void note(std::string_view) override {}
};

/// Writes to `out` (stderr by default): an updating bar when `out` is a TTY, otherwise one line
/// per stage start and end, plus a line every 25 %. With a `stop` token (not owned; it must
/// outlive the Progress), stop_requested() reads it.
std::unique_ptr<Progress> make_console_progress(std::FILE* out = stderr,
                                                const StopToken* stop = nullptr);

/// Wall-clock stopwatch in seconds.
class Stopwatch {
 public:
  Stopwatch() : start_(std::chrono::steady_clock::now()) {}
  [[nodiscard]] double seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

 private:
  std::chrono::steady_clock::time_point start_;
};

}  // namespace boodle
