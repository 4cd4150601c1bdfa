// fair_queue_bench: the cost of choosing the next job to lease, fair share
// (server/store/fair_queue) against the plain oldest-first query it
// replaced, side by side on one SQLite file: one user with N queued jobs
// (in S studies), a second user with 1, and U more users with 10 each.
//
//   build/bench/fair_queue_bench [--queued N] [--studies S] [--users U] [--reps R]
//
// Prints the median and p90 of R picks per method (microseconds).
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "server/store/fair_queue.h"
#include "server/store/job_store.h"
#include "server/store/store.h"

namespace {

using laminate::server::Db;
using laminate::server::Store;

double Percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[static_cast<size_t>(q * (v.size() - 1))];
}

}  // namespace

int main(int argc, char** argv) {
  int queued = 5000, studies = 10, users = 10, reps = 500;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    const int value = std::atoi(argv[i + 1]);
    if (flag == "--queued") queued = value;
    else if (flag == "--studies") studies = std::max(1, value);
    else if (flag == "--users") users = value;
    else if (flag == "--reps") reps = std::max(1, value);
  }
  char tmpl[] = "/tmp/fair-queue-bench-XXXXXX";
  const std::string dir = mkdtemp(tmpl);
  auto store = Store::Open({.path = dir + "/bench.db"});
  if (!store.ok()) {
    std::fprintf(stderr, "%s\n", store.status().ToString().c_str());
    return 1;
  }
  int n = 0;
  auto add = [&](laminate::server::Db& db, const std::string& owner, const std::string& study) {
    laminate::server::NewJob job;
    job.id = absl::StrCat("j-", n++);
    job.scene_bytes = "x";
    job.scene_hash = job.id;
    job.owner = owner;
    job.study_id = study;
    job.create_time_us = n;
    return laminate::server::job_store::Insert(db, job);
  };
  absl::Status s = (*store)->Write([&](laminate::server::Txn& txn) -> absl::Status {
    for (int i = 0; i < queued; ++i) {
      if (absl::Status st = add(txn.db(), "big", absl::StrCat("s", i % studies)); !st.ok()) return st;
    }
    if (absl::Status st = add(txn.db(), "small", ""); !st.ok()) return st;
    for (int u = 0; u < users; ++u) {
      for (int i = 0; i < 10; ++i) {
        if (absl::Status st = add(txn.db(), absl::StrCat("user", u), ""); !st.ok()) return st;
      }
    }
    return absl::OkStatus();
  });
  if (!s.ok()) {
    std::fprintf(stderr, "%s\n", s.ToString().c_str());
    return 1;
  }
  std::vector<double> fair_us, fifo_us;
  for (int r = 0; r < reps; ++r) {
    for (int method = 0; method < 2; ++method) {
      auto t0 = std::chrono::steady_clock::now();
      s = (*store)->Read([&](Db& db) -> absl::Status {
        if (method == 0) {
          auto pick = laminate::server::fair_queue::Next(db, 0);
          return pick.ok() && *pick ? absl::OkStatus() : absl::InternalError("no pick");
        }
        auto stmt = db.Prepare(
            "SELECT id FROM jobs WHERE state = 1 AND follows = '' ORDER BY seq LIMIT 1");
        if (!stmt.ok()) return stmt.status();
        auto row = stmt->Step();
        if (!row.ok()) return row.status();
        return stmt->Exec();
      });
      const double us =
          std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
      if (!s.ok()) {
        std::fprintf(stderr, "%s\n", s.ToString().c_str());
        return 1;
      }
      (method == 0 ? fair_us : fifo_us).push_back(us);
    }
  }
  std::printf("queued: %d (user big, %d studies) + 1 (user small) + %d users x 10\n", queued,
              studies, users);
  std::printf("%-28s %10s %10s\n", "pick", "median_us", "p90_us");
  std::printf("%-28s %10.1f %10.1f\n", "fair share (fair_queue)", Percentile(fair_us, 0.5),
              Percentile(fair_us, 0.9));
  std::printf("%-28s %10.1f %10.1f\n", "oldest first (before)", Percentile(fifo_us, 0.5),
              Percentile(fifo_us, 0.9));
  std::printf("ratio fair/oldest (median): %.1f\n",
              Percentile(fair_us, 0.5) / Percentile(fifo_us, 0.5));
  (*store)->Close();
  std::error_code ec;
  std::filesystem::remove_all(dir, ec);
  return 0;
}
