#include "solver/thread_pool.h"

#if defined(__x86_64__)
#include <immintrin.h>
#endif

namespace laminate::solver::internal {
namespace {
inline void CpuRelax() {
#if defined(__x86_64__)
  _mm_pause();
#endif
}
}  // namespace

ThreadPool::ThreadPool(int threads) {
  for (int i = 1; i < threads; ++i) workers_.emplace_back([this] { WorkerLoop(); });
}

ThreadPool::~ThreadPool() {
  stop_.store(true);
  generation_.fetch_add(1);
  generation_.notify_all();
  for (auto& t : workers_) t.join();
}

void ThreadPool::Drain() {
  for (;;) {
    const int i = next_.fetch_add(1, std::memory_order_relaxed);
    if (i >= count_) break;
    (*fn_)(i);
    done_.fetch_add(1, std::memory_order_release);
  }
}

void ThreadPool::ParallelFor(int count, const std::function<void(int)>& fn) {
  if (workers_.empty() || count <= 1) {
    for (int i = 0; i < count; ++i) fn(i);
    return;
  }
  fn_ = &fn;
  count_ = count;
  done_.store(0, std::memory_order_relaxed);
  next_.store(0, std::memory_order_relaxed);
  generation_.fetch_add(1, std::memory_order_release);
  generation_.notify_all();
  Drain();
  while (done_.load(std::memory_order_acquire) < count) CpuRelax();
}

void ThreadPool::WorkerLoop() {
  uint32_t seen = generation_.load();
  for (;;) {
    // Spin a little (steps come every few tens of microseconds), then sleep.
    int spins = 0;
    uint32_t g;
    while ((g = generation_.load(std::memory_order_acquire)) == seen) {
      if (++spins < 20000) {
        CpuRelax();
      } else {
        generation_.wait(seen);
      }
    }
    seen = g;
    if (stop_.load()) return;
    Drain();
  }
}

}  // namespace laminate::solver::internal
