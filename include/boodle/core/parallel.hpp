#pragma once
/// The one injected parallel-for. Every threaded loop in Boodle goes through a ParallelFor, so a
/// World, a GA island or a server session each choose their own thread count; there is no global
/// pool. Chunk boundaries depend only on (n, grain), never on timing, so kernels that write
/// disjoint ranges give the same result for any thread count.

#include <cstddef>
#include <functional>
#include <memory>

namespace boodle {

class ParallelFor {
 public:
  /// threads <= 0 means all hardware threads.
  explicit ParallelFor(int threads = 0);
  ~ParallelFor();
  ParallelFor(ParallelFor&&) noexcept;
  ParallelFor& operator=(ParallelFor&&) noexcept;
  ParallelFor(const ParallelFor&) = delete;
  ParallelFor& operator=(const ParallelFor&) = delete;

  [[nodiscard]] int threads() const { return threads_; }

  /// Calls body(begin, end) over [0, n) in chunks of `grain` (the last may be shorter).
  void run(std::size_t n, std::size_t grain,
           const std::function<void(std::size_t, std::size_t)>& body) const;

 private:
  struct Arena;
  std::unique_ptr<Arena> arena_;
  int threads_ = 1;
};

}  // namespace boodle
