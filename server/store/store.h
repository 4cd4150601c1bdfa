// The SQLite store: one writer connection on its own thread that batches
// operations into transactions, and a pool of read-only connections alongside
// (WAL mode). Schema versioned with ordered migrations.
//
//   auto store = Store::Open({.path = "laminate.db"});
//   (*store)->Write([&](Txn& txn) { ... txn.db() ...; return absl::OkStatus(); });
//   (*store)->Read([&](Db& db) { ...; return absl::OkStatus(); });
#ifndef LAMINATE_SERVER_STORE_STORE_H_
#define LAMINATE_SERVER_STORE_STORE_H_

#include <condition_variable>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "server/common/histogram.h"
#include "server/store/sqlite.h"

namespace laminate::server {

struct StoreOptions {
  // Database file; created when missing.
  std::string path = "laminate.db";
  // Read-only connections used by Read().
  int readers = 4;
  // Most operations committed in one transaction.
  int max_batch_ops = 512;
  // PRAGMA synchronous: true FULL (survives power loss), false NORMAL
  // (survives a process crash).
  bool sync_full = true;
  // PRAGMA max_page_count of the writer when > 0: a cap on the file's size in
  // pages, so that tests can fill the "disk" (SQLITE_FULL) without privileges.
  int64_t max_page_count = 0;
};

// One write operation's view of the open transaction.
class Txn {
 public:
  explicit Txn(Db* db) : db_(db) {}
  Db& db() { return *db_; }
  // Runs `fn` on the writer thread after the transaction committed, in the
  // order operations were queued (before Write() returns). Not run if the
  // operation failed or the commit failed.
  void OnCommit(std::function<void()> fn) { on_commit_.push_back(std::move(fn)); }
  std::vector<std::function<void()>>& on_commit() { return on_commit_; }

 private:
  Db* db_;
  std::vector<std::function<void()>> on_commit_;
};

class Store {
 public:
  static absl::StatusOr<std::unique_ptr<Store>> Open(const StoreOptions& options);
  ~Store();

  // Runs `op` inside a batched transaction (rolled back alone, via a
  // savepoint, when it fails) and returns once the batch committed.
  absl::Status Write(std::function<absl::Status(Txn&)> op);
  // Runs `op` on a read-only connection (a consistent snapshot per statement
  // sequence inside an implicit read transaction when `op` starts one).
  absl::Status Read(const std::function<absl::Status(Db&)>& op);
  // "ok" when PRAGMA integrity_check finds nothing.
  absl::StatusOr<std::string> IntegrityCheck();
  int schema_version() const { return schema_version_; }
  const std::string& path() const { return options_.path; }

  // Latency of Write() calls (queue + transaction + commit), seconds.
  const Histogram& write_latency() const { return write_latency_; }

  // Stops the writer after the queued operations. Later writes fail.
  void Close();

 private:
  // Completion of one queued operation (a mutex and condition variable, not
  // std::promise, so that thread sanitizers see the hand-over).
  struct Done {
    std::mutex mu;
    std::condition_variable cv;
    bool done = false;
    absl::Status status;
  };
  struct Op {
    std::function<absl::Status(Txn&)> fn;
    std::shared_ptr<Done> done;
  };
  explicit Store(const StoreOptions& options) : options_(options) {}
  absl::Status Migrate();
  void WriterLoop();

  const StoreOptions options_;
  std::unique_ptr<Db> writer_;  // used by the writer thread only (after Open)
  int schema_version_ = 0;

  std::mutex mu_;
  std::condition_variable cv_;
  std::deque<Op> queue_ ABSL_GUARDED_BY(mu_);
  bool closing_ ABSL_GUARDED_BY(mu_) = false;
  std::thread writer_thread_;

  std::mutex readers_mu_;
  std::condition_variable readers_cv_;
  std::vector<std::unique_ptr<Db>> idle_readers_ ABSL_GUARDED_BY(readers_mu_);

  Histogram write_latency_{{0.0005, 0.001, 0.002, 0.005, 0.01, 0.02, 0.05, 0.1, 0.25, 0.5, 1,
                            2.5}};
};

}  // namespace laminate::server

#endif  // LAMINATE_SERVER_STORE_STORE_H_
