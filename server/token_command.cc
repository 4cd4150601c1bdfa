#include "server/token_command.h"

#include <cstdio>

#include "absl/time/time.h"
#include "server/auth/token_store.h"
#include "server/store/store.h"

namespace laminate::server {
namespace {

std::string Utc(int64_t us) {
  return absl::FormatTime("%Y-%m-%dT%H:%M:%SZ", absl::FromUnixMicros(us), absl::UTCTimeZone());
}

}  // namespace

int RunTokenCommand(const std::string& db_path, const TokenCommand& command) {
  StoreOptions options;
  options.path = db_path;
  options.readers = 1;
  auto store = Store::Open(options);
  if (!store.ok()) {
    std::fprintf(stderr, "laminate-server token: %s: %s\n", db_path.c_str(),
                 store.status().ToString().c_str());
    return 1;
  }
  absl::Status s;
  switch (command.action) {
    case TokenCommand::Action::kCreate: {
      if (command.admin && command.worker) {
        std::fprintf(stderr, "laminate-server token create: --admin and --worker exclude each other\n");
        return 2;
      }
      if (command.user == "local-workers") {
        std::fprintf(stderr,
                     "laminate-server token create: user 'local-workers' is reserved for the "
                     "server's own workers (their token is made and revoked by the server)\n");
        return 2;
      }
      const Role role = command.admin ? Role::kAdmin : command.worker ? Role::kWorker : Role::kUser;
      NewToken created;
      s = (*store)->Write([&](Txn& txn) -> absl::Status {
        absl::StatusOr<NewToken> t = token_store::Create(txn.db(), command.user, role);
        if (!t.ok()) return t.status();
        created = std::move(*t);
        return absl::OkStatus();
      });
      if (!s.ok()) break;
      std::printf("%s\n", created.token.c_str());
      std::fprintf(stderr,
                   "created token id=%s user=%s role=%s; it is shown only this once (the "
                   "database keeps a salted hash)\n",
                   created.info.id.c_str(), created.info.user.c_str(),
                   std::string(RoleName(role)).c_str());
      break;
    }
    case TokenCommand::Action::kRevoke: {
      if (command.token_id.empty() == command.user.empty()) {
        std::fprintf(stderr, "laminate-server token revoke: give a token ID or --user NAME\n");
        return 2;
      }
      int64_t revoked = 0;
      s = (*store)->Write([&](Txn& txn) -> absl::Status {
        if (!command.token_id.empty()) {
          revoked = 1;
          return token_store::RevokeId(txn.db(), command.token_id);
        }
        absl::StatusOr<int64_t> n = token_store::RevokeUser(txn.db(), command.user);
        if (!n.ok()) return n.status();
        revoked = *n;
        return absl::OkStatus();
      });
      if (s.ok()) std::printf("revoked %lld token(s)\n", static_cast<long long>(revoked));
      break;
    }
    case TokenCommand::Action::kList: {
      std::vector<TokenInfo> tokens;
      s = (*store)->Read([&](Db& db) -> absl::Status {
        absl::StatusOr<std::vector<TokenInfo>> t = token_store::List(db);
        if (!t.ok()) return t.status();
        tokens = std::move(*t);
        return absl::OkStatus();
      });
      if (!s.ok()) break;
      std::printf("%-16s  %-20s  %-6s  %-20s  %s\n", "ID", "USER", "ROLE", "CREATED", "REVOKED");
      for (const TokenInfo& t : tokens) {
        std::printf("%-16s  %-20s  %-6s  %-20s  %s\n", t.id.c_str(), t.user.c_str(),
                    std::string(RoleName(t.role)).c_str(), Utc(t.create_time_us).c_str(),
                    t.revoke_time_us ? Utc(t.revoke_time_us).c_str() : "-");
      }
      break;
    }
  }
  (*store)->Close();
  if (!s.ok()) {
    std::fprintf(stderr, "laminate-server token: %s\n", s.ToString().c_str());
    return 1;
  }
  return 0;
}

}  // namespace laminate::server
