// absl::Status -> grpc::Status at the edge. The codes are the same numbers
// (both follow google.rpc.Code), so the mapping is one to one.
#ifndef LAMINATE_SERVER_GRPC_STATUS_MAPPING_H_
#define LAMINATE_SERVER_GRPC_STATUS_MAPPING_H_

#include <grpcpp/support/status.h>

#include <string>

#include "absl/status/status.h"

namespace laminate::server {

inline grpc::Status ToGrpcStatus(const absl::Status& s) {
  if (s.ok()) return grpc::Status::OK;
  return grpc::Status(static_cast<grpc::StatusCode>(s.code()), std::string(s.message()));
}

}  // namespace laminate::server

#endif  // LAMINATE_SERVER_GRPC_STATUS_MAPPING_H_
