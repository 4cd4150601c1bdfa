// A server-streaming gRPC call read into a bounded queue, for frontends that
// must wait with a timeout (keep-alives, shutdown checks) instead of blocking
// in a synchronous Read. At most `capacity` messages are buffered; when the
// queue is full no read is outstanding, so gRPC flow control pushes back on
// the server (whose own bounded buffers then apply). Internal to server/rest.
#ifndef LAMINATE_SERVER_REST_STREAM_PUMP_H_
#define LAMINATE_SERVER_REST_STREAM_PUMP_H_

#include <cstddef>
#include <deque>
#include <utility>

#include "absl/base/thread_annotations.h"
#include "server/common/mutex.h"
#include "server/common/tsan_handoff.h"
#include "absl/time/time.h"
#include "grpcpp/client_context.h"
#include "grpcpp/support/client_callback.h"
#include "grpcpp/support/status.h"

namespace laminate::server {

template <typename Response>
class StreamPump final : public grpc::ClientReadReactor<Response> {
 public:
  enum class Next { kItem, kTimeout, kDone };

  explicit StreamPump(size_t capacity) : capacity_(capacity) {}
  // Call Cancel() and WaitDone() first: gRPC holds a pointer until OnDone.
  ~StreamPump() override = default;

  StreamPump(const StreamPump&) = delete;
  StreamPump& operator=(const StreamPump&) = delete;

  grpc::ClientContext* context() { return &context_; }

  // `bind(context, reactor)` calls the generated async method, for example
  // stub->async()->WatchJob(context, &request, reactor). Call once.
  template <typename Bind>
  void Start(Bind bind) {
    {
      MutexLock lock(&mu_);
      started_ = true;
    }
    bind(&context_, this);
    this->AddHold();  // OnDone waits until every message has been read
    HandOff(this);
    this->StartRead(&buffer_);
    this->StartCall();
  }

  // The next message into *out, waiting up to `timeout`. kDone once the
  // stream has ended and every message was taken; then status() is final.
  Next WaitNext(absl::Duration timeout, Response* out) {
    bool resume = false;
    {
      MutexLock lock(&mu_);
      mu_.AwaitWithTimeout(absl::Condition(this, &StreamPump::Ready), timeout);
      if (queue_.empty()) return done_ ? Next::kDone : Next::kTimeout;
      *out = std::move(queue_.front());
      queue_.pop_front();
      if (paused_ && !cancelled_) {
        paused_ = false;
        resume = true;
      }
    }
    if (resume) {
      HandOff(this);
      this->StartRead(&buffer_);
    }
    return Next::kItem;
  }

  // Ends the call early (idempotent). Messages already queued stay readable.
  void Cancel() {
    context_.TryCancel();
    bool release = false;
    {
      MutexLock lock(&mu_);
      cancelled_ = true;
      if (paused_) {
        paused_ = false;
        release = true;
      }
    }
    if (release) {
      HandOff(this);
      this->RemoveHold();
    }
  }

  // Returns at once if Start() was never called.
  void WaitDone() {
    MutexLock lock(&mu_);
    mu_.Await(absl::Condition(this, &StreamPump::DoneOrNeverStarted));
  }

  grpc::Status status() {
    MutexLock lock(&mu_);
    return status_;
  }

  void OnReadDone(bool ok) override {
    TakeOver(this);
    if (!ok) {
      HandOff(this);
      this->RemoveHold();
      return;
    }
    bool more = false;
    bool release = false;
    {
      MutexLock lock(&mu_);
      queue_.push_back(std::move(buffer_));
      buffer_.Clear();
      if (cancelled_) {
        release = true;
      } else if (queue_.size() < capacity_) {
        more = true;
      } else {
        paused_ = true;
      }
    }
    if (more || release) HandOff(this);
    if (more) this->StartRead(&buffer_);
    if (release) this->RemoveHold();
  }

  void OnDone(const grpc::Status& status) override {
    TakeOver(this);
    MutexLock lock(&mu_);
    status_ = status;
    done_ = true;
  }

 private:
  bool Ready() const ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_) {
    return !queue_.empty() || done_;
  }
  bool DoneOrNeverStarted() const ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_) {
    return done_ || !started_;
  }

  const size_t capacity_;
  grpc::ClientContext context_;
  Response buffer_;  // owned by the outstanding read

  Mutex mu_;
  std::deque<Response> queue_ ABSL_GUARDED_BY(mu_);
  bool started_ ABSL_GUARDED_BY(mu_) = false;
  bool paused_ ABSL_GUARDED_BY(mu_) = false;  // full: no read outstanding
  bool cancelled_ ABSL_GUARDED_BY(mu_) = false;
  bool done_ ABSL_GUARDED_BY(mu_) = false;
  grpc::Status status_ ABSL_GUARDED_BY(mu_);
};

}  // namespace laminate::server

#endif  // LAMINATE_SERVER_REST_STREAM_PUMP_H_
