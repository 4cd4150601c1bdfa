// The one way our gRPC services answer a unary call: the store-bound work
// runs on the server's ThreadPool, never on gRPC's callback threads, and its
// absl::Status becomes a grpc::Status here at the edge.
#ifndef LAMINATE_SERVER_GRPC_UNARY_H_
#define LAMINATE_SERVER_GRPC_UNARY_H_

#include <grpcpp/grpcpp.h>

#include <utility>

#include "server/common/thread_pool.h"
#include "server/grpc/status_mapping.h"

namespace laminate::server {

// Runs `work` (returning absl::StatusOr<T>) on the pool and finishes the call.
template <typename T, typename Work>
grpc::ServerUnaryReactor* Unary(grpc::CallbackServerContext* ctx, ThreadPool* pool, T* response,
                                Work work) {
  grpc::ServerUnaryReactor* reactor = ctx->DefaultReactor();
  pool->Schedule([reactor, response, work = std::move(work)]() mutable {
    auto result = work();
    if (result.ok()) *response = std::move(*result);
    reactor->Finish(ToGrpcStatus(result.status()));
  });
  return reactor;
}

}  // namespace laminate::server

#endif  // LAMINATE_SERVER_GRPC_UNARY_H_
