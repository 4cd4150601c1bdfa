#include "client/job_client.h"

#include <algorithm>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "client/channel.h"
#include "grpcpp/client_context.h"
#include "grpcpp/create_channel.h"
#include "grpcpp/security/credentials.h"
#include "grpcpp/support/channel_arguments.h"

namespace laminate::client {
namespace {

// Codes after which a watch reconnects (a dropped connection, a server
// restart or shutdown); anything else is the caller's problem.
bool Resumable(grpc::StatusCode code) {
  switch (code) {
    case grpc::StatusCode::UNAVAILABLE:
    case grpc::StatusCode::DEADLINE_EXCEEDED:
    case grpc::StatusCode::ABORTED:
    case grpc::StatusCode::CANCELLED:
    case grpc::StatusCode::INTERNAL:
    case grpc::StatusCode::UNKNOWN:
    case grpc::StatusCode::RESOURCE_EXHAUSTED:
      return true;
    default:
      return false;
  }
}

}  // namespace

bool IsFinalState(v1::Job::State state) {
  return state == v1::Job::SUCCEEDED || state == v1::Job::FAILED ||
         state == v1::Job::CANCELLED;
}

absl::Status FromGrpcStatus(const grpc::Status& status) {
  return absl::Status(static_cast<absl::StatusCode>(status.error_code()),
                      status.error_message());
}

std::unique_ptr<JobClient> JobClient::Connect(const ClientOptions& options) {
  ClientOptions plain = options;
  plain.tls_ca_file.clear();
  plain.tls_cert_file.clear();
  plain.tls_key_file.clear();
  return *Open(plain);
}

absl::StatusOr<std::unique_ptr<JobClient>> JobClient::Open(const ClientOptions& options) {
  grpc::ChannelArguments args;
  // Find a dead server under an idle watch: ping every 5 min 10 s (above the
  // gRPC server's default minimum ping interval, so it is never refused).
  args.SetInt(GRPC_ARG_KEEPALIVE_TIME_MS, 310'000);
  args.SetInt(GRPC_ARG_KEEPALIVE_TIMEOUT_MS, 20'000);
  args.SetInt(GRPC_ARG_HTTP2_MAX_PINGS_WITHOUT_DATA, 0);
  args.SetMaxReceiveMessageSize(64 << 20);
  ChannelOptions channel_options;
  channel_options.server = options.server;
  channel_options.tls_ca_file = options.tls_ca_file;
  channel_options.tls_cert_file = options.tls_cert_file;
  channel_options.tls_key_file = options.tls_key_file;
  channel_options.tls_server_name = options.tls_server_name;
  absl::StatusOr<std::shared_ptr<grpc::Channel>> channel = MakeChannel(channel_options, args);
  if (!channel.ok()) return channel.status();
  return std::make_unique<JobClient>(std::move(*channel), options);
}

JobClient::JobClient(std::shared_ptr<grpc::Channel> channel,
                     ClientOptions options)
    : channel_(std::move(channel)),
      stub_(v1::JobService::NewStub(channel_)),
      options_(std::move(options)) {}

void JobClient::Prepare(grpc::ClientContext* context, bool unary) const {
  if (!options_.authorization.empty()) {
    context->AddMetadata("authorization", options_.authorization);
  }
  if (unary) {
    context->set_deadline(
        absl::ToChronoTime(absl::Now() + options_.rpc_timeout));
  }
}

template <typename Call>
grpc::Status JobClient::WithRetry(bool retry, Call call) {
  const int attempts = retry ? std::max(1, options_.attempts) : 1;
  absl::Duration backoff = options_.retry_backoff;
  grpc::Status status;
  for (int attempt = 1; attempt <= attempts; ++attempt) {
    grpc::ClientContext context;
    Prepare(&context, /*unary=*/true);
    status = call(&context);
    if (status.error_code() != grpc::StatusCode::UNAVAILABLE) return status;
    if (attempt < attempts) {
      absl::SleepFor(backoff);
      backoff *= 2;
    }
  }
  return status;
}

absl::StatusOr<v1::Job> JobClient::Submit(const v1::SubmitJobRequest& request) {
  v1::Job job;
  grpc::Status status = WithRetry(!request.request_id().empty(), [&](auto* c) {
    return stub_->SubmitJob(c, request, &job);
  });
  if (!status.ok()) return FromGrpcStatus(status);
  return job;
}

absl::StatusOr<v1::Job> JobClient::Get(absl::string_view id, bool omit_scene) {
  v1::GetJobRequest request;
  request.set_id(std::string(id));
  request.set_omit_scene(omit_scene);
  v1::Job job;
  grpc::Status status = WithRetry(true, [&](auto* c) {
    return stub_->GetJob(c, request, &job);
  });
  if (!status.ok()) return FromGrpcStatus(status);
  return job;
}

absl::StatusOr<v1::ListJobsResponse> JobClient::List(
    const v1::ListJobsRequest& request) {
  v1::ListJobsResponse response;
  grpc::Status status = WithRetry(true, [&](auto* c) {
    return stub_->ListJobs(c, request, &response);
  });
  if (!status.ok()) return FromGrpcStatus(status);
  return response;
}

absl::StatusOr<std::vector<v1::Job>> JobClient::ListAll(
    v1::ListJobsRequest request) {
  std::vector<v1::Job> jobs;
  for (;;) {
    absl::StatusOr<v1::ListJobsResponse> page = List(request);
    if (!page.ok()) return page.status();
    for (v1::Job& job : *page->mutable_jobs()) jobs.push_back(std::move(job));
    if (page->next_page_token().empty()) return jobs;
    if (page->next_page_token() == request.page_token()) {
      return absl::InternalError("ListJobs returned the same page token again");
    }
    request.set_page_token(page->next_page_token());
  }
}

absl::StatusOr<v1::Job> JobClient::Cancel(absl::string_view id) {
  v1::CancelJobRequest request;
  request.set_id(std::string(id));
  v1::Job job;
  grpc::Status status = WithRetry(true, [&](auto* c) {
    return stub_->CancelJob(c, request, &job);
  });
  if (!status.ok()) return FromGrpcStatus(status);
  return job;
}

absl::Status JobClient::Delete(absl::string_view id) {
  v1::DeleteJobRequest request;
  request.set_id(std::string(id));
  v1::DeleteJobResponse response;
  return FromGrpcStatus(WithRetry(true, [&](auto* c) {
    return stub_->DeleteJob(c, request, &response);
  }));
}

absl::StatusOr<v1::GetResultResponse> JobClient::GetResult(
    absl::string_view id) {
  v1::GetResultRequest request;
  request.set_id(std::string(id));
  v1::GetResultResponse response;
  grpc::Status status = WithRetry(true, [&](auto* c) {
    return stub_->GetResult(c, request, &response);
  });
  if (!status.ok()) return FromGrpcStatus(status);
  return response;
}

absl::StatusOr<v1::Plot> JobClient::GetPlot(const v1::GetPlotRequest& request) {
  v1::Plot response;
  grpc::Status status = WithRetry(true, [&](auto* c) {
    return stub_->GetPlot(c, request, &response);
  });
  if (!status.ok()) return FromGrpcStatus(status);
  return response;
}

absl::Status JobClient::GetTimeSeries(
    const v1::GetTimeSeriesRequest& request,
    absl::FunctionRef<bool(const v1::TimeSeriesChunk&)> on_chunk) {
  grpc::ClientContext context;
  Prepare(&context, /*unary=*/false);
  auto reader = stub_->GetTimeSeries(&context, request);
  v1::TimeSeriesChunk chunk;
  bool stopped = false;
  while (reader->Read(&chunk)) {
    if (!on_chunk(chunk)) {
      stopped = true;
      context.TryCancel();
      break;
    }
  }
  grpc::Status status = reader->Finish();
  if (stopped) return absl::OkStatus();
  return FromGrpcStatus(status);
}

absl::StatusOr<WatchOutcome> JobClient::Watch(
    absl::string_view id, const WatchOptions& options,
    absl::FunctionRef<bool(const v1::JobEvent&)> on_event) {
  WatchOutcome outcome;
  outcome.last_sequence = options.after_sequence;
  int failures = 0;
  absl::Duration backoff = options.initial_backoff;
  for (;;) {
    grpc::ClientContext context;
    Prepare(&context, /*unary=*/false);
    v1::WatchJobRequest request;
    request.set_id(std::string(id));
    request.set_after_sequence(outcome.last_sequence);
    auto reader = stub_->WatchJob(&context, request);
    v1::JobEvent event;
    bool progressed = false;
    bool done = false;
    bool overflow = false;
    while (reader->Read(&event)) {
      if (event.has_overflow()) {
        overflow = true;  // resume from our last sequence at once
        break;
      }
      if (event.sequence() <= outcome.last_sequence) continue;  // seen
      outcome.last_sequence = event.sequence();
      progressed = true;
      const bool final = event.has_state_change() &&
                         IsFinalState(event.state_change().state());
      if (final) outcome.final_state = event.state_change().state();
      if (!on_event(event) || final) {
        done = true;
        break;
      }
    }
    if (done || overflow) context.TryCancel();
    grpc::Status status = reader->Finish();
    if (done) return outcome;
    if (progressed) {
      failures = 0;
      backoff = options.initial_backoff;
    }
    if (overflow) {
      if (!progressed && ++failures > options.max_reconnects) {
        return absl::UnavailableError(absl::StrCat(
            "watch of ", id, ": the server keeps reporting overflow"));
      }
      ++outcome.reconnects;
      continue;
    }
    if (status.ok()) {
      // The server ended the stream before a final state (a restart or a
      // drain): see where the job is before resuming.
      absl::StatusOr<v1::Job> job = Get(id, /*omit_scene=*/true);
      if (job.ok()) {
        if (IsFinalState(job->state())) {
          outcome.final_state = job->state();
          return outcome;
        }
        // The server is there and the job alive: not a failure.
        failures = 0;
        backoff = options.initial_backoff;
        absl::SleepFor(backoff);
        ++outcome.reconnects;
        continue;
      }
      if (!Resumable(static_cast<grpc::StatusCode>(job.status().code()))) {
        return job.status();
      }
    } else if (!Resumable(status.error_code())) {
      return FromGrpcStatus(status);
    }
    if (++failures > options.max_reconnects) {
      return status.ok() ? absl::UnavailableError(absl::StrCat(
                               "watch of ", id, ": gave up after ",
                               options.max_reconnects, " reconnections"))
                         : FromGrpcStatus(status);
    }
    absl::SleepFor(backoff);
    backoff = std::min(backoff * 2, options.max_backoff);
    ++outcome.reconnects;
  }
}

}  // namespace laminate::client
