// The fork-join pool (solver/thread_pool.h): every item of every
// ParallelFor runs exactly once, with that call's function, however fast the
// calls follow each other. Cost: ~0.4 s release, ~2 s TSan (400 000 calls,
// up to 8 threads: oversubscribed on purpose).
//
// KNOWN BUG (solver/thread_pool.cc): a worker that finishes the last item of
// a call does done_.fetch_add and then next_.fetch_add. Between the two the
// caller can see done_ == count, return, and start the next call (writing
// fn_ and count_, resetting next_ = 0, bumping generation_). The straggler's
// next_.fetch_add then takes item 0 of the NEW call without having
// synchronised on generation_, and runs it with whatever fn_ it reads: the
// new one (a data race on fn_, count_) or the old one (a std::function that
// may be destroyed: a call through a dangling pointer). Its done_.fetch_add
// counts for the new call, so the caller returns with an item never run by
// its own function. ThreadSanitizer reports the races on fn_/count_ in
// ParallelFor/WorkerLoop and, in DeterminismTest, a SEGV (pc = 0) in a
// worker. In the x86 Release build the straggler happens to reload fn_ and
// count_ after its lock xadd and so runs the new call's function: this test
// passes there, and FAILS under -DLAMINATE_SANITIZE=thread (10 race reports,
// exit code 66). The stores of fn_/count_ are plain and next_/done_ are
// relaxed, so nothing stops a compiler from making next_ = 0 visible before
// fn_: then the straggler calls the previous, destroyed std::function. Fix: per-call generation tagging of items (e.g. pack the
// generation into next_), or have workers acknowledge the generation before
// the caller may reuse the pool.
#include "solver/thread_pool.h"

#include <array>
#include <atomic>
#include <cstdio>
#include <deque>
#include <functional>

#include "gtest/gtest.h"

namespace laminate::solver::internal {
namespace {

TEST(ThreadPoolTest, EveryItemRunsOnceWithItsOwnFunction) {
  constexpr int kItems = 4;
  struct Call {
    std::array<std::atomic<int>, kItems> hits{};
    std::function<void(int)> fn;
  };
  int wrong = 0, calls_done = 0;
  for (int threads : {2, 3, 4, 8}) {
    ThreadPool pool(threads);
    // All calls stay alive to the end: a stray call through an old fn_
    // lands in its own (still valid) counters instead of undefined behaviour.
    std::deque<Call> calls;
    for (int n = 0; n < 100000; ++n) {
      Call& c = calls.emplace_back();
      c.fn = [&c](int i) { c.hits[i].fetch_add(1, std::memory_order_relaxed); };
      pool.ParallelFor(kItems, c.fn);
      ++calls_done;
    }
    for (const Call& c : calls)
      for (int i = 0; i < kItems; ++i)
        if (c.hits[i].load() != 1) ++wrong;
  }
  std::printf("[thread_pool] %d calls, %d items not run exactly once by their own call\n",
              calls_done, wrong);
  EXPECT_EQ(wrong, 0) << "ParallelFor ran items with another call's function (see the comment "
                         "at the top of this file)";
}

}  // namespace
}  // namespace laminate::solver::internal
