#include "boodle/core/progress.hpp"

#include <unistd.h>

#include <algorithm>
#include <string>

namespace boodle {
namespace {

class ConsoleProgress final : public Progress {
 public:
  ConsoleProgress(std::FILE* out, const StopToken* stop)
      : out_(out), stop_(stop), tty_(isatty(fileno(out)) == 1) {}

  void begin(std::string_view stage) override {
    stage_ = std::string(stage);
    watch_ = Stopwatch();
    last_quarter_ = 0;
    last_drawn_ = -1;
    if (tty_) {
      draw(0.0);
    } else {
      std::fprintf(out_, "[%s] started\n", stage_.c_str());
    }
    std::fflush(out_);
  }

  void update(double fraction) override {
    fraction = std::clamp(fraction, 0.0, 1.0);
    if (tty_) {
      const int pct = static_cast<int>(fraction * 100.0);
      if (pct != last_drawn_) draw(fraction);
    } else {
      const int quarter = static_cast<int>(fraction * 4.0);
      if (quarter > last_quarter_ && quarter < 4) {
        last_quarter_ = quarter;
        std::fprintf(out_, "[%s] %d%%\n", stage_.c_str(), quarter * 25);
        std::fflush(out_);
      }
    }
  }

  void end(std::string_view summary) override {
    if (tty_) std::fprintf(out_, "\r\033[K");
    std::fprintf(out_, "[%s] done in %.2f s%s%.*s\n", stage_.c_str(), watch_.seconds(),
                 summary.empty() ? "" : ": ", static_cast<int>(summary.size()), summary.data());
    std::fflush(out_);
  }

  void note(std::string_view line) override {
    std::fprintf(out_, "%.*s\n", static_cast<int>(line.size()), line.data());
    std::fflush(out_);
  }

  [[nodiscard]] bool stop_requested() const override {
    return stop_ != nullptr && stop_->stop_requested();
  }

 private:
  void draw(double fraction) {
    constexpr int kWidth = 30;
    const int filled = static_cast<int>(fraction * kWidth);
    last_drawn_ = static_cast<int>(fraction * 100.0);
    std::string bar(static_cast<std::size_t>(filled), '#');
    bar.resize(kWidth, '.');
    std::fprintf(out_, "\r\033[K%-14s [%s] %3d%%", stage_.c_str(), bar.c_str(), last_drawn_);
    std::fflush(out_);
  }

  std::FILE* out_;
  const StopToken* stop_;
  bool tty_;
  std::string stage_;
  Stopwatch watch_;
  int last_quarter_ = 0;
  int last_drawn_ = -1;
};

}  // namespace

std::unique_ptr<Progress> make_console_progress(std::FILE* out, const StopToken* stop) {
  return std::make_unique<ConsoleProgress>(out, stop);
}

}  // namespace boodle
