// A typed client of laminate.v1.JobService for tools and scripts: every call
// returns absl::Status / StatusOr, and Watch reconnects and resumes after a
// dropped stream with nothing lost or repeated. Used by laminatectl.
#ifndef LAMINATE_CLIENT_JOB_CLIENT_H_
#define LAMINATE_CLIENT_JOB_CLIENT_H_

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "absl/functional/function_ref.h"
#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "absl/time/time.h"
#include "grpcpp/channel.h"
#include "laminate/v1/jobs.grpc.pb.h"

namespace laminate::client {

struct ClientOptions {
  // HOST:PORT of the gRPC server.
  std::string server = "127.0.0.1:50051";
  // Deadline of each unary call.
  absl::Duration rpc_timeout = absl::Seconds(30);
  // Sent as the `authorization` metadata when not empty ("Bearer ...").
  std::string authorization;
  // TLS (see client/channel.h): the server's CA (empty: plaintext), a
  // client certificate and key, a name to check the certificate against.
  std::string tls_ca_file, tls_cert_file, tls_key_file, tls_server_name;
  // Attempts of a call that failed with UNAVAILABLE (1 = no retry). Submit is
  // retried only when it carries a request id (so a retry is idempotent).
  int attempts = 3;
  absl::Duration retry_backoff = absl::Milliseconds(250);
};

struct WatchOptions {
  // Only events with sequence > after_sequence.
  int64_t after_sequence = 0;
  // Consecutive failed (re)connections before giving up with the last error.
  int max_reconnects = 30;
  absl::Duration initial_backoff = absl::Milliseconds(200);
  absl::Duration max_backoff = absl::Seconds(5);
};

// What a finished Watch saw.
struct WatchOutcome {
  // The last event's sequence (after_sequence when none arrived).
  int64_t last_sequence = 0;
  // The final state seen (STATE_UNSPECIFIED if the watch was stopped first).
  v1::Job::State final_state = v1::Job::STATE_UNSPECIFIED;
  int reconnects = 0;
};

bool IsFinalState(v1::Job::State state);

// absl::Status from a grpc::Status (same code, same message).
absl::Status FromGrpcStatus(const grpc::Status& status);

class JobClient {
 public:
  // An insecure channel to options.server (a token-bearing channel comes
  // with authentication).
  static std::unique_ptr<JobClient> Connect(const ClientOptions& options);
  // Plaintext or TLS as the options say; InvalidArgument when a TLS file
  // cannot be read.
  static absl::StatusOr<std::unique_ptr<JobClient>> Open(const ClientOptions& options);
  JobClient(std::shared_ptr<grpc::Channel> channel, ClientOptions options);

  absl::StatusOr<v1::Job> Submit(const v1::SubmitJobRequest& request);
  absl::StatusOr<v1::Job> Get(absl::string_view id, bool omit_scene = false);
  absl::StatusOr<v1::ListJobsResponse> List(const v1::ListJobsRequest& request);
  // Follows next_page_token to the end.
  absl::StatusOr<std::vector<v1::Job>> ListAll(v1::ListJobsRequest request);
  absl::StatusOr<v1::Job> Cancel(absl::string_view id);
  absl::Status Delete(absl::string_view id);
  absl::StatusOr<v1::GetResultResponse> GetResult(absl::string_view id);
  // A figure of a finished job (PNG bytes in Plot.png).
  absl::StatusOr<v1::Plot> GetPlot(const v1::GetPlotRequest& request);

  // Streams the time series; `on_chunk` returns false to stop early. The
  // columns are in the first chunk.
  absl::Status GetTimeSeries(
      const v1::GetTimeSeriesRequest& request,
      absl::FunctionRef<bool(const v1::TimeSeriesChunk&)> on_chunk);

  // Calls `on_event` for each event in sequence order until the job reaches
  // a final state (that event included) or `on_event` returns false. A
  // dropped stream or an overflow is resumed from the last sequence seen;
  // events are never repeated. Errors other than UNAVAILABLE-like ones
  // (NOT_FOUND, INVALID_ARGUMENT, ...) end the watch at once.
  absl::StatusOr<WatchOutcome> Watch(
      absl::string_view id, const WatchOptions& options,
      absl::FunctionRef<bool(const v1::JobEvent&)> on_event);

 private:
  void Prepare(grpc::ClientContext* context, bool unary) const;
  template <typename Call>
  grpc::Status WithRetry(bool retry, Call call);

  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::JobService::Stub> stub_;
  const ClientOptions options_;
};

}  // namespace laminate::client

#endif  // LAMINATE_CLIENT_JOB_CLIENT_H_
