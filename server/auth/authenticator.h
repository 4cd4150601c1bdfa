// Turns the `authorization` value a call carries ("Bearer <token>", from gRPC
// metadata or the HTTP header the REST gateway forwards) into a Principal.
// Open mode (the default, for one user on loopback) asks for nothing and
// answers OpenModePrincipal(). Tokens are looked up in the store on every
// call (one indexed read), so a revocation counts from the next call.
#ifndef LAMINATE_SERVER_AUTH_AUTHENTICATOR_H_
#define LAMINATE_SERVER_AUTH_AUTHENTICATOR_H_

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "server/auth/principal.h"
#include "server/store/store.h"

namespace laminate::server {

class Authenticator {
 public:
  // `require_tokens` false: open mode.
  Authenticator(Store* store, bool require_tokens)
      : store_(store), require_tokens_(require_tokens) {}

  // Unauthenticated when a token is required and the value is missing,
  // not "Bearer <token>", or the token is unknown, revoked or wrong.
  absl::StatusOr<Principal> Authenticate(absl::string_view authorization) const;
  bool open_mode() const { return !require_tokens_; }

 private:
  Store* const store_;
  const bool require_tokens_;
};

// The caller may use JobService (users and admins; PermissionDenied for
// worker tokens).
absl::Status CheckJobServiceRole(const Principal& p);
// The caller may use WorkerService (workers and admins).
absl::Status CheckWorkerServiceRole(const Principal& p);

}  // namespace laminate::server

#endif  // LAMINATE_SERVER_AUTH_AUTHENTICATOR_H_
