// Who is calling: the user a request acts for and what that user may do.
// Filled by the Authenticator at the transport edge; the JobManager decides
// with it what a call may see (owners, admins) and touch (leases).
#ifndef LAMINATE_SERVER_AUTH_PRINCIPAL_H_
#define LAMINATE_SERVER_AUTH_PRINCIPAL_H_

#include <string>

#include "absl/strings/string_view.h"

namespace laminate::server {

enum class Role {
  kUser,    // JobService on its own jobs
  kAdmin,   // JobService on every job, and WorkerService
  kWorker,  // WorkerService only; touches only the jobs it leased
};

absl::string_view RoleName(Role role);
// "user", "admin", "worker"; false for anything else.
bool ParseRole(absl::string_view text, Role* role);

struct Principal {
  std::string user;
  Role role = Role::kUser;
  // The public id of the token used; empty in open mode. A lease remembers
  // it, so that only the worker holding the lease can report on it.
  std::string token_id;

  bool is_admin() const { return role == Role::kAdmin; }
  // May see and change the jobs of `owner`.
  bool Owns(absl::string_view owner) const { return is_admin() || owner == user; }
};

// The caller in open mode (no authentication: one user on loopback).
Principal OpenModePrincipal();

}  // namespace laminate::server

#endif  // LAMINATE_SERVER_AUTH_PRINCIPAL_H_
