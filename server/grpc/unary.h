// The one way our gRPC services answer a unary call: the caller is
// authenticated and the store-bound work runs on the server's ThreadPool,
// never on gRPC's callback threads, and its absl::Status becomes a
// grpc::Status here at the edge.
#ifndef LAMINATE_SERVER_GRPC_UNARY_H_
#define LAMINATE_SERVER_GRPC_UNARY_H_

#include <grpcpp/grpcpp.h>

#include <string>
#include <utility>

#include "server/auth/authenticator.h"
#include "server/common/thread_pool.h"
#include "server/grpc/status_mapping.h"

namespace laminate::server {

// The `authorization` metadata of the call ("" when absent).
inline std::string AuthorizationOf(const grpc::CallbackServerContext* ctx) {
  auto it = ctx->client_metadata().find("authorization");
  if (it == ctx->client_metadata().end()) return std::string();
  return std::string(it->second.data(), it->second.size());
}

// Which service a call belongs to (the roles allowed differ).
enum class Api { kJobs, kWorkers };

inline absl::StatusOr<Principal> AuthenticateCall(const Authenticator* auth,
                                                  const std::string& authorization, Api api) {
  absl::StatusOr<Principal> p = auth->Authenticate(authorization);
  if (!p.ok()) return p.status();
  absl::Status role = api == Api::kJobs ? CheckJobServiceRole(*p) : CheckWorkerServiceRole(*p);
  if (!role.ok()) return role;
  return p;
}

// Authenticates the caller, then runs `work(principal)` (returning
// absl::StatusOr<T>) on the pool and finishes the call.
template <typename T, typename Work>
grpc::ServerUnaryReactor* Unary(grpc::CallbackServerContext* ctx, ThreadPool* pool,
                                const Authenticator* auth, Api api, T* response, Work work) {
  grpc::ServerUnaryReactor* reactor = ctx->DefaultReactor();
  pool->Schedule([ctx, reactor, response, auth, api, authorization = AuthorizationOf(ctx),
                  work = std::move(work)]() mutable {
    absl::StatusOr<Principal> caller = AuthenticateCall(auth, authorization, api);
    if (!caller.ok()) {
      reactor->Finish(ToGrpcStatus(caller.status()));
      return;
    }
    auto result = work(*caller);
    if (result.ok()) *response = std::move(*result);
    reactor->Finish(ToGrpcStatus(result.status(), ctx));
  });
  return reactor;
}

}  // namespace laminate::server

#endif  // LAMINATE_SERVER_GRPC_UNARY_H_
