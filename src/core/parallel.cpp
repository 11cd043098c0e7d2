#include "boodle/core/parallel.hpp"

#include <tbb/blocked_range.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>
#include <tbb/task_arena.h>

#include <algorithm>

namespace boodle {

struct ParallelFor::Arena {
  tbb::task_arena arena;
  explicit Arena(int threads) : arena(threads) {}
};

ParallelFor::ParallelFor(int threads) {
  threads_ = threads > 0 ? threads : std::max(1, tbb::info::default_concurrency());
  if (threads_ > 1) arena_ = std::make_unique<Arena>(threads_);
}
ParallelFor::~ParallelFor() = default;
ParallelFor::ParallelFor(ParallelFor&&) noexcept = default;
ParallelFor& ParallelFor::operator=(ParallelFor&&) noexcept = default;

void ParallelFor::run(std::size_t n, std::size_t grain,
                      const std::function<void(std::size_t, std::size_t)>& body) const {
  if (n == 0) return;
  grain = std::max<std::size_t>(1, grain);
  if (!arena_ || n <= grain) {
    body(0, n);
    return;
  }
  const std::size_t chunks = (n + grain - 1) / grain;
  arena_->arena.execute([&] {
    // simple_partitioner with grain 1 over chunk indices: chunk boundaries are fixed.
    tbb::parallel_for(
        tbb::blocked_range<std::size_t>(0, chunks, 1),
        [&](const tbb::blocked_range<std::size_t>& r) {
          for (std::size_t c = r.begin(); c != r.end(); ++c) {
            body(c * grain, std::min(n, (c + 1) * grain));
          }
        },
        tbb::simple_partitioner());
  });
}

}  // namespace boodle
