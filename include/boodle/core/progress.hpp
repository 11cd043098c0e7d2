#pragma once
/// Progress reporting for long work: a bar on a TTY, plain lines otherwise.

#include <chrono>
#include <cstdio>
#include <memory>
#include <string>
#include <string_view>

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
};

/// Discards everything.
class NullProgress final : public Progress {
 public:
  void begin(std::string_view) override {}
  void update(double) override {}
  void end(std::string_view) override {}
  void note(std::string_view) override {}
};

/// Writes to `out` (stderr by default): an updating bar when `out` is a TTY, otherwise one line
/// per stage start and end, plus a line every 25 %.
std::unique_ptr<Progress> make_console_progress(std::FILE* out = stderr);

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
