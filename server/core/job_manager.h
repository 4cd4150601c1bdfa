// The job service: submission (validation, dedup, idempotency), the state
// machine QUEUED -> RUNNING -> SUCCEEDED / FAILED / CANCELLED, leases with
// deadlines and fencing tokens, attempts, cancellation, results, time series
// and watchers. Every state change is one store transaction; the store is the
// only source of truth (a restarted server just reads it back). No transport
// code: the gRPC frontends call this API.
#ifndef LAMINATE_SERVER_CORE_JOB_MANAGER_H_
#define LAMINATE_SERVER_CORE_JOB_MANAGER_H_

#include <atomic>
#include <condition_variable>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/time/time.h"
#include "laminate/v1/jobs.pb.h"
#include "laminate/v1/worker.pb.h"
#include "server/common/histogram.h"
#include "server/core/progress_hub.h"
#include "server/store/store.h"

namespace laminate::server {

struct JobManagerOptions {
  // Lease length; a worker heartbeats at least every third of it.
  absl::Duration lease = absl::Seconds(30);
  // Leases a job may get; when the last one lapses the job FAILS
  // (INFRASTRUCTURE).
  int max_attempts = 3;
  // Longest a LeaseJob long poll is held.
  absl::Duration max_lease_wait = absl::Seconds(10);
  // How often lapsed leases are looked for.
  absl::Duration reap_interval = absl::Milliseconds(250);
  // Live events buffered per watcher. When the buffer fills, the watcher
  // catches up from the store (memory stays bounded, publishers never wait).
  size_t watcher_buffer = 1024;
  // A watcher whose buffer fills while it is more than this many events
  // behind the newest one is told it overflowed (and resumes by itself).
  int64_t watcher_max_lag = 10000;
  // The solver version the scene hashes of this server include.
  std::string solver_version;
};

class JobManager;

// One watcher of one job's events: first what the store holds after the
// resume point, then live events; ends after the final state change.
// Single consumer (not thread-safe), except SetNotify.
class Watcher {
 public:
  enum class Next {
    kEvent,     // *event filled
    kWait,      // nothing now; the notify callback fires when there may be
    kDone,      // the job reached a final state and everything was sent
    kOverflow,  // fell too far behind: tell the client, end the stream
    kGone,      // the job was deleted
  };
  ~Watcher();
  Next Poll(v1::JobEvent* event);
  int64_t last_sequence() const { return last_seq_; }
  void SetNotify(std::function<void()> notify) { sub_->SetNotify(std::move(notify)); }

 private:
  friend class JobManager;
  Watcher(JobManager* manager, std::string job_id, int64_t after)
      : manager_(manager), job_id_(std::move(job_id)), last_seq_(after) {}
  JobManager* manager_;
  const std::string job_id_;
  std::shared_ptr<Subscription> sub_;
  std::deque<v1::JobEvent> pending_;
  int64_t last_seq_;
  bool from_store_ = true;
  // Catching up from the store because the live buffer filled (not the
  // initial catch-up of a resumed watcher).
  bool behind_ = false;
  bool done_ = false;
};

// A GetTimeSeries read in progress.
struct SeriesCursor {
  std::string job_id;
  std::vector<std::string> names;  // selected columns, time_s first
  std::vector<int> columns;        // their indices in the stored rows
  int total_columns = 0;
  double start_time_s = 0, end_time_s = 0;
  int chunk_rows = 1000;
  int64_t next_row = 0;   // stored row index to read next
  int64_t sent_rows = 0;  // rows returned so far
  bool first = true;
  bool done = false;
};

class JobManager {
 public:
  JobManager(Store* store, JobManagerOptions options);
  ~JobManager();

  // Starts the lease dispatcher and the lease reaper.
  void Start();
  // Stops them; pending LeaseJob calls are answered with drain.
  void Stop();

  // --- Public API (JobService) ---
  absl::StatusOr<v1::Job> Submit(const v1::SubmitJobRequest& request);
  absl::StatusOr<v1::Job> Get(const std::string& id, bool omit_scene);
  absl::StatusOr<v1::ListJobsResponse> List(const v1::ListJobsRequest& request);
  absl::StatusOr<v1::Job> Cancel(const std::string& id);
  absl::Status Delete(const std::string& id);
  absl::StatusOr<v1::GetResultResponse> GetResult(const std::string& id);
  absl::StatusOr<std::unique_ptr<Watcher>> Watch(const std::string& id, int64_t after_sequence);
  // Rows per chunk: as asked (default 1000, max 10000), and at most 1 MiB of
  // values per chunk.
  absl::StatusOr<SeriesCursor> OpenSeries(const v1::GetTimeSeriesRequest& request);
  // The next chunk; false when the series is exhausted (the first call
  // always gives a chunk, with the column names, even for no rows).
  absl::StatusOr<bool> NextSeriesChunk(SeriesCursor* cursor, v1::TimeSeriesChunk* chunk);

  // --- Worker API (WorkerService) ---
  using LeaseCallback = std::function<void(absl::StatusOr<v1::LeaseJobResponse>)>;
  // Long poll: `done` is called (from the dispatcher thread) with a lease,
  // with none after the wait, or with drain. `cancelled` says the caller
  // went away (no lease is given to it then).
  void LeaseAsync(const v1::LeaseJobRequest& request, std::function<bool()> cancelled,
                  LeaseCallback done);
  absl::StatusOr<v1::HeartbeatResponse> Heartbeat(const v1::HeartbeatRequest& request);
  absl::Status UploadSeries(const v1::UploadSeriesRequest& request);
  absl::Status UploadSnapshot(const v1::UploadSnapshotRequest& request);
  absl::StatusOr<v1::CompleteJobResponse> Complete(const v1::CompleteJobRequest& request);

  // --- Operations ---
  // Stop accepting jobs and giving leases (SIGTERM).
  void BeginDrain();
  // Waits until no job is RUNNING or `grace` passed; true when none runs.
  bool WaitForRunning(absl::Duration grace);
  // Returns every RUNNING job to the queue (their attempt is not counted).
  absl::Status RequeueRunning(const std::string& why);
  // Runs the lapsed-lease sweep now (also done periodically).
  absl::Status ReapLapsedLeases();
  // Prometheus text exposition of the service's metrics.
  std::string MetricsText();
  // Workers heard from within two lease lengths.
  int ActiveWorkers();

 private:
  friend class Watcher;
  struct LeaseWaiter {
    v1::LeaseJobRequest request;
    absl::Time deadline;
    std::function<bool()> cancelled;
    LeaseCallback done;
  };
  absl::StatusOr<v1::LeaseJobResponse> TryLease(const v1::LeaseJobRequest& request);
  // Inside the transaction that ended `leader` (state final, or
  // STATE_UNSPECIFIED when it is deleted): its followers take its result
  // when it SUCCEEDED, else they are released to run themselves.
  absl::Status SettleFollowers(Txn& txn, const std::string& leader, v1::Job::State state);
  // `written` is what a write of the worker holding `token` returned. When the
  // store is full (RESOURCE_EXHAUSTED, SQLITE_FULL) the job cannot finish:
  // it FAILS (INFRASTRUCTURE) with the store's reason and its partial uploads
  // are dropped (which frees the pages that transaction needs). Returns
  // `written` unchanged.
  absl::Status FailIfStoreFull(const std::string& id, int64_t token, absl::Status written);
  void DispatchLoop();
  void NotifyWork();
  void SawWorker(const std::string& worker_id);
  std::string NewJobId();

  Store* const store_;
  const JobManagerOptions options_;
  ProgressHub hub_;

  std::mutex mu_;
  std::condition_variable cv_;
  std::deque<LeaseWaiter> waiters_ ABSL_GUARDED_BY(mu_);
  bool work_hint_ ABSL_GUARDED_BY(mu_) = true;
  bool draining_ ABSL_GUARDED_BY(mu_) = false;
  bool stopping_ ABSL_GUARDED_BY(mu_) = false;
  std::map<std::string, absl::Time> workers_seen_ ABSL_GUARDED_BY(mu_);
  std::thread dispatcher_;
  std::atomic<bool> accepting_{true};

  std::mutex id_mu_;
  uint64_t id_state_ ABSL_GUARDED_BY(id_mu_);

  Histogram run_seconds_{{0.01, 0.05, 0.1, 0.5, 1, 5, 10, 30, 60, 300, 900, 3600}};
  std::atomic<int64_t> submitted_{0}, cached_{0}, completed_{0}, lapsed_{0};
};

}  // namespace laminate::server

#endif  // LAMINATE_SERVER_CORE_JOB_MANAGER_H_
