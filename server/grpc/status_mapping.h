// absl::Status -> grpc::Status at the edge. The codes are the same numbers
// (both follow google.rpc.Code), so the mapping is one to one. A retry
// delay on the status (server/core/retry_after.h) becomes a
// google.rpc.RetryInfo detail and, given the call's context, `retry-after`
// trailing metadata (seconds, decimal).
#ifndef LAMINATE_SERVER_GRPC_STATUS_MAPPING_H_
#define LAMINATE_SERVER_GRPC_STATUS_MAPPING_H_

#include <grpcpp/server_context.h>
#include <grpcpp/support/status.h>

#include <string>

#include "absl/status/status.h"
#include "absl/strings/str_format.h"
#include "server/core/retry_after.h"
#include "server/grpc/retry_details.h"

namespace laminate::server {

inline grpc::Status ToGrpcStatus(const absl::Status& s,
                                 grpc::ServerContextBase* ctx = nullptr) {
  if (s.ok()) return grpc::Status::OK;
  const auto code = static_cast<grpc::StatusCode>(s.code());
  std::string message(s.message());
  if (std::optional<absl::Duration> delay = GetRetryAfter(s)) {
    if (ctx != nullptr) {
      ctx->AddTrailingMetadata("retry-after",
                               absl::StrFormat("%.3f", absl::ToDoubleSeconds(*delay)));
    }
    return grpc::Status(code, message,
                        RetryInfoStatusDetails(static_cast<int>(code), message, *delay));
  }
  return grpc::Status(code, message);
}

}  // namespace laminate::server

#endif  // LAMINATE_SERVER_GRPC_STATUS_MAPPING_H_
