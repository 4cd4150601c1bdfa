// An in-memory JobService for transport tests: the far end of the REST
// gateway and of the client library. Jobs change state only when a test says
// so (AddEvent / Finish), or by themselves in `auto_run` mode.
#ifndef LAMINATE_TESTS_REST_FAKE_JOB_SERVICE_H_
#define LAMINATE_TESTS_REST_FAKE_JOB_SERVICE_H_

#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "server/common/mutex.h"
#include "grpcpp/grpcpp.h"
#include "laminate/v1/jobs.grpc.pb.h"

namespace laminate::testing {

class FakeJobService final : public v1::JobService::CallbackService {
 public:
  FakeJobService();
  ~FakeJobService() override;

  // auto_run: a submitted job runs by itself on a thread: RUNNING, `steps`
  // progress events, then SUCCEEDED with a summary (or FAILED / CANCELLED
  // when the scene's name is "fail" / "cancel").
  void set_auto_run(bool on, int steps = 5);

  // Appends an event to the job's log (its sequence is assigned) and sends it
  // to the watchers; a state change also changes the job's state.
  void AddEvent(const std::string& id, v1::JobEvent event);
  void AddProgress(const std::string& id, double fraction);
  void AddStateChange(const std::string& id, v1::Job::State state);
  // Sends `event` to the current watchers only (not logged), e.g. overflow.
  void InjectToWatchers(const std::string& id, v1::JobEvent event,
                        bool then_finish);
  // Ends every open WatchJob stream with UNAVAILABLE (a dropped connection).
  void DropWatchers();
  // Ends every open WatchJob stream with OK before the job's end (a drain).
  void EndWatchers();
  int watcher_count();
  // Events every watcher has written so far (each write completed by gRPC,
  // so it reaches the client before any later end of its stream).
  int events_written();
  // GetTimeSeries fails with INTERNAL after this many chunks (-1: never).
  void set_series_failure_after(int chunks);
  // Replaces the stored time series of a job.
  void SetTimeSeries(const std::string& id, v1::TimeSeries series);
  // A job in the given state, without the submit path.
  std::string CreateJob(v1::Job::State state);

  // Metadata of the last unary call ("" if absent).
  std::string last_authorization();
  int submit_calls();

  // Ids "code-N" make every unary method fail with grpc::StatusCode N.
  grpc::ServerUnaryReactor* SubmitJob(grpc::CallbackServerContext* context,
                                      const v1::SubmitJobRequest* request,
                                      v1::Job* reply) override;
  grpc::ServerUnaryReactor* GetJob(grpc::CallbackServerContext* context,
                                   const v1::GetJobRequest* request,
                                   v1::Job* reply) override;
  grpc::ServerUnaryReactor* ListJobs(grpc::CallbackServerContext* context,
                                     const v1::ListJobsRequest* request,
                                     v1::ListJobsResponse* reply) override;
  grpc::ServerUnaryReactor* CancelJob(grpc::CallbackServerContext* context,
                                      const v1::CancelJobRequest* request,
                                      v1::Job* reply) override;
  grpc::ServerUnaryReactor* DeleteJob(grpc::CallbackServerContext* context,
                                      const v1::DeleteJobRequest* request,
                                      v1::DeleteJobResponse* reply) override;
  grpc::ServerWriteReactor<v1::JobEvent>* WatchJob(
      grpc::CallbackServerContext* context,
      const v1::WatchJobRequest* request) override;
  grpc::ServerUnaryReactor* GetResult(grpc::CallbackServerContext* context,
                                      const v1::GetResultRequest* request,
                                      v1::GetResultResponse* reply) override;
  grpc::ServerWriteReactor<v1::TimeSeriesChunk>* GetTimeSeries(
      grpc::CallbackServerContext* context,
      const v1::GetTimeSeriesRequest* request) override;

  class Watcher;

 private:
  struct Entry {
    v1::Job job;
    std::vector<v1::JobEvent> events;
    v1::TimeSeries series;
  };

  grpc::ServerUnaryReactor* Reply(grpc::CallbackServerContext* context,
                                  grpc::Status status);
  void Remember(grpc::CallbackServerContext* context);
  void AddEventLocked(const std::string& id, v1::JobEvent event)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  void RemoveWatcher(Watcher* watcher);
  void RunJob(std::string id);

  server::Mutex mu_;
  std::map<std::string, Entry> jobs_ ABSL_GUARDED_BY(mu_);
  std::map<std::string, std::string> by_request_id_ ABSL_GUARDED_BY(mu_);
  std::set<Watcher*> watchers_ ABSL_GUARDED_BY(mu_);
  std::atomic<int> events_written_{0};
  std::multimap<std::string, Watcher*> watcher_jobs_ ABSL_GUARDED_BY(mu_);
  int next_id_ ABSL_GUARDED_BY(mu_) = 1;
  std::string last_authorization_ ABSL_GUARDED_BY(mu_);
  int submit_calls_ ABSL_GUARDED_BY(mu_) = 0;
  bool auto_run_ ABSL_GUARDED_BY(mu_) = false;
  int auto_steps_ ABSL_GUARDED_BY(mu_) = 5;
  bool shutting_down_ ABSL_GUARDED_BY(mu_) = false;
  int series_failure_after_ ABSL_GUARDED_BY(mu_) = -1;
  std::vector<std::thread> runners_ ABSL_GUARDED_BY(mu_);
};

// A real grpc::Server on 127.0.0.1 (a free port) serving a FakeJobService.
class FakeServer {
 public:
  FakeServer();
  ~FakeServer();
  FakeJobService& service() { return service_; }
  std::shared_ptr<grpc::Channel> InProcessChannel();
  std::string address() const;  // "127.0.0.1:PORT"
  void Shutdown();

 private:
  FakeJobService service_;
  std::unique_ptr<grpc::Server> server_;
  int port_ = 0;
};

}  // namespace laminate::testing

#endif  // LAMINATE_TESTS_REST_FAKE_JOB_SERVICE_H_
