#include "boodle/core/parallel.hpp"

#include <algorithm>

// ThreadSanitizer cannot see the synchronisation inside libtbb (not instrumented), so every
// handover of a chunk between TBB's threads reads as a data race. Under it, ParallelFor runs the
// same chunks on a small pool of std::threads that it does see: races in the loop bodies (the
// code that must write disjoint ranges) are still found, none are invented. Everywhere else: TBB.
#if defined(__SANITIZE_THREAD__)
#define BOODLE_STD_THREAD_POOL 1
#elif defined(__has_feature)
#if __has_feature(thread_sanitizer)
#define BOODLE_STD_THREAD_POOL 1
#endif
#endif

#ifdef BOODLE_STD_THREAD_POOL
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>
#else
#include <tbb/blocked_range.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>
#include <tbb/task_arena.h>
#endif

namespace boodle {

namespace {

/// The chunk of `grain` indices with index c: [c * grain, min(n, (c + 1) * grain)).
struct Chunks {
  std::size_t n, grain;
  [[nodiscard]] std::size_t count() const { return (n + grain - 1) / grain; }
  void run(std::size_t c, const std::function<void(std::size_t, std::size_t)>& body) const {
    body(c * grain, std::min(n, (c + 1) * grain));
  }
};

int hardware_threads() {
#ifdef BOODLE_STD_THREAD_POOL
  return static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
#else
  return std::max(1, tbb::info::default_concurrency());
#endif
}

}  // namespace

#ifdef BOODLE_STD_THREAD_POOL

/// threads - 1 workers and the caller take chunks from one counter; run() returns when every
/// worker has left the job. A run() while another is in progress (nested, or from a second
/// thread) runs its chunks on its own thread: the same chunks, so the same result.
struct ParallelFor::Arena {
  explicit Arena(int threads) {
    for (int i = 1; i < threads; ++i) workers_.emplace_back([this] { work(); });
  }
  ~Arena() {
    {
      std::lock_guard lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    for (auto& t : workers_) t.join();
  }
  Arena(const Arena&) = delete;
  Arena& operator=(const Arena&) = delete;

  void run(const Chunks& chunks, const std::function<void(std::size_t, std::size_t)>& body) {
    if (busy_.exchange(true)) {
      for (std::size_t c = 0; c < chunks.count(); ++c) chunks.run(c, body);
      return;
    }
    {
      std::lock_guard lock(mutex_);
      chunks_ = &chunks;
      body_ = &body;
      next_ = 0;
      failure_ = nullptr;
      active_ = workers_.size();
      ++generation_;
    }
    wake_.notify_all();
    take_chunks();
    std::exception_ptr failure;
    {
      std::unique_lock lock(mutex_);
      done_.wait(lock, [&] { return active_ == 0; });
      failure = failure_;
      chunks_ = nullptr;
      body_ = nullptr;
    }
    busy_ = false;
    if (failure) std::rethrow_exception(failure);
  }

 private:
  void take_chunks() {
    try {
      for (std::size_t c; (c = next_.fetch_add(1)) < chunks_->count();) chunks_->run(c, *body_);
    } catch (...) {
      std::lock_guard lock(mutex_);
      if (!failure_) failure_ = std::current_exception();
      next_ = chunks_->count();  // the others stop taking chunks
    }
  }
  void work() {
    std::unique_lock lock(mutex_);
    std::uint64_t seen = 0;
    for (;;) {
      wake_.wait(lock, [&] { return stop_ || generation_ != seen; });
      if (stop_) return;
      seen = generation_;
      lock.unlock();
      take_chunks();
      lock.lock();
      if (--active_ == 0) done_.notify_all();
    }
  }

  std::mutex mutex_;
  std::condition_variable wake_, done_;
  const Chunks* chunks_ = nullptr;
  const std::function<void(std::size_t, std::size_t)>* body_ = nullptr;
  std::atomic<std::size_t> next_{0};
  std::size_t active_ = 0;
  std::uint64_t generation_ = 0;
  bool stop_ = false;
  std::exception_ptr failure_;
  std::atomic<bool> busy_{false};
  std::vector<std::thread> workers_;
};

#else

struct ParallelFor::Arena {
  tbb::task_arena arena;
  explicit Arena(int threads) : arena(threads) {}
  void run(const Chunks& chunks, const std::function<void(std::size_t, std::size_t)>& body) {
    arena.execute([&] {
      // simple_partitioner with grain 1 over chunk indices: chunk boundaries are fixed.
      tbb::parallel_for(
          tbb::blocked_range<std::size_t>(0, chunks.count(), 1),
          [&](const tbb::blocked_range<std::size_t>& r) {
            for (std::size_t c = r.begin(); c != r.end(); ++c) chunks.run(c, body);
          },
          tbb::simple_partitioner());
    });
  }
};

#endif

ParallelFor::ParallelFor(int threads) {
  threads_ = threads > 0 ? threads : hardware_threads();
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
  arena_->run(Chunks{n, grain}, body);
}

}  // namespace boodle
