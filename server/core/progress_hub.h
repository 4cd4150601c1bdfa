// Fan-out of job events to watchers. Publishing never blocks: each watcher has
// a bounded buffer; when it is full the watcher is marked overflowed (its
// buffer is dropped) and the frontend tells the client to resume from the
// last sequence it received. Events are also persisted (job_events), so a
// resumed watcher reads what it missed from the store.
#ifndef LAMINATE_SERVER_CORE_PROGRESS_HUB_H_
#define LAMINATE_SERVER_CORE_PROGRESS_HUB_H_

#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>

#include "absl/base/thread_annotations.h"
#include "laminate/v1/jobs.pb.h"

namespace laminate::server {

class Subscription {
 public:
  enum class Next { kEvent, kEmpty, kOverflow, kClosed };
  Subscription(std::string job_id, size_t capacity)
      : job_id_(std::move(job_id)), capacity_(capacity) {}
  const std::string& job_id() const { return job_id_; }
  // Takes the oldest buffered event.
  Next Pop(v1::JobEvent* event);
  // Clears an overflow (the caller catches up from the store instead).
  void ClearOverflow();
  // The highest sequence published to this subscription so far.
  int64_t latest_sequence();
  // Called (from the publishing thread, no lock held) after each event
  // pushed and on close. Must be cheap and must not call back into the hub.
  void SetNotify(std::function<void()> notify);

 private:
  friend class ProgressHub;
  void Push(const v1::JobEvent& event);
  void Close();

  const std::string job_id_;
  const size_t capacity_;
  std::mutex mu_;
  std::deque<v1::JobEvent> buffer_ ABSL_GUARDED_BY(mu_);
  bool overflowed_ ABSL_GUARDED_BY(mu_) = false;
  int64_t latest_seq_ ABSL_GUARDED_BY(mu_) = 0;
  bool closed_ ABSL_GUARDED_BY(mu_) = false;
  std::function<void()> notify_ ABSL_GUARDED_BY(mu_);
};

class ProgressHub {
 public:
  explicit ProgressHub(size_t capacity) : capacity_(capacity) {}
  std::shared_ptr<Subscription> Subscribe(const std::string& job_id);
  void Unsubscribe(const std::shared_ptr<Subscription>& sub);
  void Publish(const v1::JobEvent& event);
  // The job is gone: every watcher of it is closed.
  void CloseJob(const std::string& job_id);
  size_t watchers() const;

 private:
  const size_t capacity_;
  mutable std::mutex mu_;
  std::map<std::string, std::set<std::shared_ptr<Subscription>>> subs_ ABSL_GUARDED_BY(mu_);
};

}  // namespace laminate::server

#endif  // LAMINATE_SERVER_CORE_PROGRESS_HUB_H_
