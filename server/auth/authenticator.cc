#include "server/auth/authenticator.h"

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "server/auth/token_store.h"

namespace laminate::server {

absl::StatusOr<Principal> Authenticator::Authenticate(absl::string_view authorization) const {
  if (!require_tokens_) return OpenModePrincipal();
  authorization = absl::StripAsciiWhitespace(authorization);
  if (authorization.empty()) {
    return absl::UnauthenticatedError(
        "missing bearer token: send 'authorization: Bearer <token>' (gRPC metadata) or "
        "'Authorization: Bearer <token>' (HTTP); an admin creates tokens with "
        "'laminate-server token create --user NAME'");
  }
  if (!absl::StartsWithIgnoreCase(authorization, "bearer ")) {
    return absl::UnauthenticatedError("authorization: expected 'Bearer <token>'");
  }
  absl::string_view token = absl::StripAsciiWhitespace(authorization.substr(7));
  absl::StatusOr<Principal> principal;
  absl::Status s = store_->Read([&](Db& db) -> absl::Status {
    principal = token_store::Verify(db, token);
    return absl::OkStatus();
  });
  if (!s.ok()) return absl::UnavailableError(absl::StrCat("token check: ", s.message()));
  return principal;
}

absl::Status CheckJobServiceRole(const Principal& p) {
  if (p.role == Role::kWorker) {
    return absl::PermissionDeniedError(
        "a worker token can only call WorkerService; use a user token for jobs");
  }
  return absl::OkStatus();
}

absl::Status CheckWorkerServiceRole(const Principal& p) {
  if (p.role == Role::kUser) {
    return absl::PermissionDeniedError(
        "WorkerService needs a worker token ('laminate-server token create --user NAME "
        "--worker')");
  }
  return absl::OkStatus();
}

}  // namespace laminate::server
