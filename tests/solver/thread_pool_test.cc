// The fork-join pool (solver/thread_pool.h): every item of every
// ParallelFor runs exactly once, with that call's function, however fast the
// calls follow each other. Cost: ~0.4 s release, ~2 s TSan (400 000 calls,
// up to 8 threads: oversubscribed on purpose).
//
// Two faults this file has caught, both in the hand-off between calls:
// - a worker finishing the last item of a call could take item 0 of the next
//   call before it had synchronised on it (fixed: items are claimed from a
//   ticket that carries the call's number);
// - a worker still draining a call could read the next call's item count
//   and, if that was larger, claim one more item of its own exhausted call:
//   an item run twice, or one past the end of the call (fixed: the count is
//   read together with the call's number). The second test alternates a
//   short and a long call to provoke it.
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

TEST(ThreadPoolTest, ALongCallAfterAShortOneRunsEachItemOnce) {
  constexpr int kShort = 2, kLong = 33;
  struct Call {
    std::array<std::atomic<int>, kLong + 1> hits{};  // one spare: an item past the end
    std::function<void(int)> fn;
  };
  int wrong = 0, calls_done = 0;
  for (int threads : {2, 3, 8}) {
    ThreadPool pool(threads);
    std::deque<Call> calls;
    for (int n = 0; n < 60000; ++n) {
      Call& c = calls.emplace_back();
      c.fn = [&c](int i) { c.hits[i].fetch_add(1, std::memory_order_relaxed); };
      pool.ParallelFor(n % 2 == 0 ? kShort : kLong, c.fn);
      ++calls_done;
    }
    for (size_t n = 0; n < calls.size(); ++n) {
      const int count = n % 2 == 0 ? kShort : kLong;
      for (int i = 0; i <= kLong; ++i)
        if (calls[n].hits[i].load() != (i < count ? 1 : 0)) ++wrong;
    }
  }
  std::printf("[thread_pool] %d alternating calls, %d items not run exactly once\n", calls_done, wrong);
  EXPECT_EQ(wrong, 0);
}

}  // namespace
}  // namespace laminate::solver::internal
