#include "server/store/store.h"

#include <chrono>

#include "absl/strings/str_cat.h"
#include "server/store/schema.h"

namespace laminate::server {

absl::StatusOr<std::unique_ptr<Store>> Store::Open(const StoreOptions& options) {
  std::unique_ptr<Store> store(new Store(options));
  auto writer = Db::Open(options.path, /*read_only=*/false);
  if (!writer.ok()) return writer.status();
  store->writer_ = std::move(*writer);
  absl::Status s = store->writer_->ExecScript(absl::StrCat(
      "PRAGMA journal_mode=WAL; PRAGMA synchronous=", options.sync_full ? "FULL" : "NORMAL",
      "; PRAGMA foreign_keys=OFF; PRAGMA temp_store=MEMORY;"));
  if (!s.ok()) return s;
  if (s = store->Migrate(); !s.ok()) return s;
  if (options.max_page_count > 0) {
    s = store->writer_->ExecScript(
        absl::StrCat("PRAGMA max_page_count=", options.max_page_count, ";"));
    if (!s.ok()) return s;
  }
  for (int i = 0; i < std::max(1, options.readers); ++i) {
    auto reader = Db::Open(options.path, /*read_only=*/true);
    if (!reader.ok()) return reader.status();
    store->idle_readers_.push_back(std::move(*reader));
  }
  store->writer_thread_ = std::thread([s = store.get()] { s->WriterLoop(); });
  return store;
}

Store::~Store() { Close(); }

void Store::Close() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (closing_ && !writer_thread_.joinable()) return;
    closing_ = true;
  }
  cv_.notify_all();
  if (writer_thread_.joinable()) writer_thread_.join();
}

absl::Status Store::Migrate() {
  Db& db = *writer_;
  absl::Status s = db.ExecScript(
      "CREATE TABLE IF NOT EXISTS schema_version (version INTEGER NOT NULL);");
  if (!s.ok()) return s;
  int version = 0;
  {
    auto stmt = db.Prepare("SELECT MAX(version) FROM schema_version");
    if (!stmt.ok()) return stmt.status();
    auto row = stmt->Step();
    if (!row.ok()) return row.status();
    if (*row && !stmt->IsNull(0)) version = static_cast<int>(stmt->Int(0));
    (void)stmt->Exec();
  }
  const std::vector<std::string>& migrations = SchemaMigrations();
  if (version > static_cast<int>(migrations.size())) {
    return absl::FailedPreconditionError(absl::StrCat(
        "database schema version ", version, " is newer than this server (",
        migrations.size(), ")"));
  }
  for (int v = version; v < static_cast<int>(migrations.size()); ++v) {
    std::string script = absl::StrCat("BEGIN IMMEDIATE;", migrations[v],
                                      "; INSERT INTO schema_version(version) VALUES(", v + 1,
                                      "); COMMIT;");
    if (s = db.ExecScript(script); !s.ok()) {
      (void)db.ExecScript("ROLLBACK;");
      return absl::Status(s.code(), absl::StrCat("migration ", v + 1, ": ", s.message()));
    }
  }
  schema_version_ = static_cast<int>(migrations.size());
  return absl::OkStatus();
}

absl::Status Store::Write(std::function<absl::Status(Txn&)> op) {
  auto start = std::chrono::steady_clock::now();
  auto done = std::make_shared<Done>();
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (closing_) return absl::UnavailableError("store closed");
    queue_.push_back(Op{std::move(op), done});
  }
  cv_.notify_one();
  absl::Status s;
  {
    std::unique_lock<std::mutex> lock(done->mu);
    done->cv.wait(lock, [&] { return done->done; });
    s = done->status;
  }
  write_latency_.Record(
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  return s;
}

void Store::WriterLoop() {
  Db& db = *writer_;
  while (true) {
    std::vector<Op> batch;
    {
      std::unique_lock<std::mutex> lock(mu_);
      cv_.wait(lock, [&] { return closing_ || !queue_.empty(); });
      if (queue_.empty() && closing_) return;
      while (!queue_.empty() && static_cast<int>(batch.size()) < options_.max_batch_ops) {
        batch.push_back(std::move(queue_.front()));
        queue_.pop_front();
      }
    }
    std::vector<absl::Status> results(batch.size());
    std::vector<Txn> txns;
    txns.reserve(batch.size());
    absl::Status begin = db.ExecScript("BEGIN IMMEDIATE");
    for (size_t i = 0; i < batch.size(); ++i) {
      txns.emplace_back(&db);
      if (!begin.ok()) {
        results[i] = begin;
        continue;
      }
      absl::Status s = db.ExecScript("SAVEPOINT op");
      if (s.ok()) s = batch[i].fn(txns[i]);
      if (!s.ok()) {
        (void)db.ExecScript("ROLLBACK TO op");
        txns[i].on_commit().clear();
      }
      (void)db.ExecScript("RELEASE op");
      results[i] = s;
    }
    if (begin.ok()) {
      absl::Status commit = db.ExecScript("COMMIT");
      if (!commit.ok()) {
        (void)db.ExecScript("ROLLBACK");
        for (size_t i = 0; i < batch.size(); ++i) {
          if (results[i].ok()) results[i] = commit;
          txns[i].on_commit().clear();
        }
      }
    }
    for (size_t i = 0; i < batch.size(); ++i) {
      for (auto& fn : txns[i].on_commit()) fn();
      {
        std::lock_guard<std::mutex> lock(batch[i].done->mu);
        batch[i].done->status = results[i];
        batch[i].done->done = true;
      }
      batch[i].done->cv.notify_all();
    }
  }
}

absl::Status Store::Read(const std::function<absl::Status(Db&)>& op) {
  std::unique_ptr<Db> db;
  {
    std::unique_lock<std::mutex> lock(readers_mu_);
    readers_cv_.wait(lock, [&] { return !idle_readers_.empty(); });
    db = std::move(idle_readers_.back());
    idle_readers_.pop_back();
  }
  absl::Status s = op(*db);
  db->ResetStatements();
  {
    std::lock_guard<std::mutex> lock(readers_mu_);
    idle_readers_.push_back(std::move(db));
  }
  readers_cv_.notify_one();
  return s;
}

absl::StatusOr<std::string> Store::IntegrityCheck() {
  std::string result;
  absl::Status s = Read([&](Db& db) -> absl::Status {
    auto stmt = db.Prepare("PRAGMA integrity_check");
    if (!stmt.ok()) return stmt.status();
    while (true) {
      auto row = stmt->Step();
      if (!row.ok()) return row.status();
      if (!*row) break;
      if (!result.empty()) result += "\n";
      result += stmt->Text(0);
    }
    return absl::OkStatus();
  });
  if (!s.ok()) return s;
  return result;
}

}  // namespace laminate::server
