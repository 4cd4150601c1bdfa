// A thin RAII wrapper over one SQLite connection and its prepared statements.
// A Db is used by one thread at a time (the Store hands connections out).
#ifndef LAMINATE_SERVER_STORE_SQLITE_H_
#define LAMINATE_SERVER_STORE_SQLITE_H_

#include <sqlite3.h>

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <string_view>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace laminate::server {

class Db;

// A prepared statement, reset on every Exec/first Step. Borrowed from the
// Db's cache: valid while the Db lives.
class Stmt {
 public:
  explicit Stmt(sqlite3_stmt* stmt, sqlite3* db) : stmt_(stmt), db_(db) {}
  // Bind by 1-based index.
  Stmt& Bind(int i, int64_t v);
  Stmt& Bind(int i, int v) { return Bind(i, static_cast<int64_t>(v)); }
  Stmt& Bind(int i, double v);
  Stmt& Bind(int i, std::string_view text);
  Stmt& Bind(int i, const char* text) { return Bind(i, std::string_view(text)); }
  Stmt& BindBlob(int i, std::string_view bytes);
  Stmt& BindNull(int i);
  // Next row: true with a row, false when done.
  absl::StatusOr<bool> Step();
  // Runs to completion (statements without rows).
  absl::Status Exec();
  int64_t Int(int col) const { return sqlite3_column_int64(stmt_, col); }
  double Double(int col) const { return sqlite3_column_double(stmt_, col); }
  std::string Text(int col) const;
  std::string Blob(int col) const;
  bool IsNull(int col) const { return sqlite3_column_type(stmt_, col) == SQLITE_NULL; }

 private:
  void ResetIfDone();
  sqlite3_stmt* stmt_;
  sqlite3* db_;
  bool stepping_ = false;
};

class Db {
 public:
  static absl::StatusOr<std::unique_ptr<Db>> Open(const std::string& path, bool read_only);
  ~Db();
  Db(const Db&) = delete;
  Db& operator=(const Db&) = delete;

  // Runs SQL text (several statements, no parameters).
  absl::Status ExecScript(const std::string& sql);
  // A cached prepared statement for `sql`, reset and with bindings cleared.
  absl::StatusOr<Stmt> Prepare(const std::string& sql);
  int64_t Changes() const { return sqlite3_changes64(db_); }
  // Resets every cached statement. A statement left mid-row keeps the
  // connection's read transaction open, pinning the snapshot of that moment
  // for every later read on the connection; the Store calls this after each
  // read operation.
  void ResetStatements();
  sqlite3* raw() const { return db_; }

 private:
  explicit Db(sqlite3* db) : db_(db) {}
  sqlite3* db_;
  std::map<std::string, sqlite3_stmt*> cache_;
};

absl::Status SqliteError(sqlite3* db, int rc, std::string_view what);

}  // namespace laminate::server

#endif  // LAMINATE_SERVER_STORE_SQLITE_H_
