// API tokens in SQLite. A token is "lmt_<id>_<secret>": the id (64 random
// bits, hex) is the row key and is not secret (it appears in `token list`
// and logs); the secret (256 random bits, hex) is never stored, only
// SHA-256(salt || secret) with 16 bytes of random salt per token, and it is
// compared in constant time. Losing the database therefore loses no token.
#ifndef LAMINATE_SERVER_AUTH_TOKEN_STORE_H_
#define LAMINATE_SERVER_AUTH_TOKEN_STORE_H_

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "server/auth/principal.h"
#include "server/store/sqlite.h"

namespace laminate::server {

struct TokenInfo {
  std::string id;
  std::string user;
  Role role = Role::kUser;
  int64_t create_time_us = 0;
  int64_t revoke_time_us = 0;  // 0: valid
};

struct NewToken {
  TokenInfo info;
  std::string token;  // the whole token: shown once, stored nowhere
};

namespace token_store {

// A user name: 1-64 of [A-Za-z0-9._@-].
absl::Status ValidateUserName(absl::string_view user);
// Creates a token (call inside a write transaction).
absl::StatusOr<NewToken> Create(Db& db, const std::string& user, Role role);
// Revokes one token by id; NotFound when there is none.
absl::Status RevokeId(Db& db, const std::string& id);
// Revokes every valid token of `user`; returns how many.
absl::StatusOr<int64_t> RevokeUser(Db& db, const std::string& user);
absl::StatusOr<std::vector<TokenInfo>> List(Db& db);
// The principal of a presented token; Unauthenticated when it is malformed,
// unknown, revoked or does not match.
absl::StatusOr<Principal> Verify(Db& db, absl::string_view token);

}  // namespace token_store
}  // namespace laminate::server

#endif  // LAMINATE_SERVER_AUTH_TOKEN_STORE_H_
