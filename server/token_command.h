// `laminate-server token create|revoke|list`: API tokens in the --db file.
// Safe beside a running server (SQLite WAL; the server reads tokens on every
// call, so a revocation counts from the next call).
#ifndef LAMINATE_SERVER_TOKEN_COMMAND_H_
#define LAMINATE_SERVER_TOKEN_COMMAND_H_

#include <string>

namespace laminate::server {

struct TokenCommand {
  enum class Action { kCreate, kRevoke, kList } action = Action::kList;
  std::string user;      // create; revoke --user
  bool admin = false;    // create
  bool worker = false;   // create
  std::string token_id;  // revoke ID
};

// Prints the result (create: the token alone on stdout, shown once);
// returns the process exit code.
int RunTokenCommand(const std::string& db_path, const TokenCommand& command);

}  // namespace laminate::server

#endif  // LAMINATE_SERVER_TOKEN_COMMAND_H_
