// A mutex that ThreadSanitizer can see, with the parts of absl::Mutex's
// interface the service uses (MutexLock, Await and AwaitWithTimeout on an
// absl::Condition) and the same thread-safety annotations.
//
// Why not absl::Mutex: Debian's Abseil is not built with -fsanitize=thread,
// so TSan sees neither its lock nor its unlock and reports every access it
// guards as a race, which buried real reports among false ones. std::mutex
// goes through pthread, which TSan intercepts. The cost is absl's automatic
// wake-up: here every Unlock with a waiter notifies all waiters, who recheck
// their conditions; the service's waits have a handful of waiters at most.
#ifndef LAMINATE_SERVER_COMMON_MUTEX_H_
#define LAMINATE_SERVER_COMMON_MUTEX_H_

#include <chrono>
#include <condition_variable>
#include <mutex>

#include "absl/base/thread_annotations.h"
#include "absl/synchronization/mutex.h"  // absl::Condition only
#include "absl/time/time.h"

namespace laminate::server {

class ABSL_LOCKABLE Mutex {
 public:
  Mutex() = default;
  Mutex(const Mutex&) = delete;
  Mutex& operator=(const Mutex&) = delete;

  void Lock() ABSL_EXCLUSIVE_LOCK_FUNCTION() { m_.lock(); }
  void Unlock() ABSL_UNLOCK_FUNCTION() {
    const bool wake = waiters_ > 0;  // read under the lock
    m_.unlock();
    if (wake) cv_.notify_all();
  }

  // Releases the mutex until `cond` holds (rechecked whenever another thread
  // releases it), then returns holding it again.
  void Await(const absl::Condition& cond) ABSL_EXCLUSIVE_LOCKS_REQUIRED(this) {
    if (cond.Eval()) return;
    std::unique_lock<std::mutex> lock(m_, std::adopt_lock);
    Enter();
    while (!cond.Eval()) cv_.wait(lock);
    --waiters_;
    lock.release();  // still held: the caller's MutexLock unlocks it
  }

  // As Await, giving up after `timeout`; returns whether `cond` holds.
  bool AwaitWithTimeout(const absl::Condition& cond, absl::Duration timeout)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(this) {
    if (cond.Eval()) return true;
    if (timeout == absl::InfiniteDuration()) {
      Await(cond);
      return true;
    }
    const auto deadline = std::chrono::steady_clock::now() + absl::ToChronoNanoseconds(timeout);
    std::unique_lock<std::mutex> lock(m_, std::adopt_lock);
    Enter();
    bool met = cond.Eval();
    while (!met && cv_.wait_until(lock, deadline) != std::cv_status::timeout) met = cond.Eval();
    if (!met) met = cond.Eval();
    --waiters_;
    lock.release();
    return met;
  }

 private:
  // A waiter releases the mutex inside wait() without Unlock(): whatever it
  // changed before waiting may be what another waiter waits for.
  void Enter() {
    if (waiters_ > 0) cv_.notify_all();
    ++waiters_;
  }

  std::mutex m_;
  std::condition_variable cv_;
  int waiters_ = 0;  // guarded by m_
};

class ABSL_SCOPED_LOCKABLE MutexLock {
 public:
  explicit MutexLock(Mutex* mu) ABSL_EXCLUSIVE_LOCK_FUNCTION(mu) : mu_(mu) { mu_->Lock(); }
  ~MutexLock() ABSL_UNLOCK_FUNCTION() { mu_->Unlock(); }
  MutexLock(const MutexLock&) = delete;
  MutexLock& operator=(const MutexLock&) = delete;

 private:
  Mutex* const mu_;
};

}  // namespace laminate::server

#endif  // LAMINATE_SERVER_COMMON_MUTEX_H_
