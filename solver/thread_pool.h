// A small fork-join pool for the per-step stages. The calling thread works
// too; workers spin briefly, then sleep on an atomic wait. Work items are
// independent and write disjoint data, so results never depend on which
// thread ran what.
#ifndef LAMINATE_SOLVER_THREAD_POOL_H_
#define LAMINATE_SOLVER_THREAD_POOL_H_

#include <atomic>
#include <functional>
#include <thread>
#include <vector>

namespace laminate::solver::internal {

class ThreadPool {
 public:
  explicit ThreadPool(int threads);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int threads() const { return static_cast<int>(workers_.size()) + 1; }
  // Runs fn(0..count-1), returns when all are done.
  void ParallelFor(int count, const std::function<void(int)>& fn);

 private:
  void WorkerLoop();
  void Drain();

  std::vector<std::thread> workers_;
  const std::function<void(int)>* fn_ = nullptr;
  int count_ = 0;
  std::atomic<int> next_{0};
  std::atomic<int> done_{0};
  std::atomic<uint32_t> generation_{0};
  std::atomic<bool> stop_{false};
};

}  // namespace laminate::solver::internal

#endif  // LAMINATE_SOLVER_THREAD_POOL_H_
