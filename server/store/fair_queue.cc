#include "server/store/fair_queue.h"

#include <algorithm>
#include <tuple>
#include <vector>

#include "laminate/v1/jobs.pb.h"
#include "server/common/status_macros.h"

namespace laminate::server::fair_queue {
namespace {

constexpr int64_t kQueued = v1::Job::QUEUED;
constexpr int64_t kRunning = v1::Job::RUNNING;

// Jobs routed to a dedicated (cluster) executor are leased only by the
// workers started for them, so the shared pick leaves them out:
// " AND executor NOT IN (?, ...)" bound after the statement's own values.
std::string NotDedicated(const std::vector<std::string>& dedicated) {
  if (dedicated.empty()) return "";
  std::string sql = " AND executor NOT IN (?";
  for (size_t i = 1; i < dedicated.size(); ++i) sql += ", ?";
  return sql + ")";
}

void BindDedicated(Stmt& stmt, int first, const std::vector<std::string>& dedicated) {
  for (size_t i = 0; i < dedicated.size(); ++i) {
    stmt.Bind(first + static_cast<int>(i), dedicated[i]);
  }
}

// Every statement below matches the partial index jobs_fair_queue (state,
// owner, priority, study_id, seq WHERE follows = ''): the distinct owners
// and studies are found by skipping through the index (MIN(x) > previous),
// one probe per distinct value, so a pick costs O((users + studies) log n),
// not a pass over the queue.

// MIN(column) of the queued rows matching `stmt`'s bindings; false at the end.
absl::StatusOr<bool> NextText(Stmt& stmt, std::string* out) {
  ASSIGN_OR_RETURN(bool row, stmt.Step());
  if (!row) return false;
  const bool has = !stmt.IsNull(0);
  if (has) *out = stmt.Text(0);
  RETURN_IF_ERROR(stmt.Exec());
  return has;
}

absl::StatusOr<std::vector<std::string>> QueuedOwners(Db& db,
                                                    const std::vector<std::string>& dedicated) {
  std::vector<std::string> owners;
  const std::string filter = NotDedicated(dedicated);
  ASSIGN_OR_RETURN(Stmt first, db.Prepare("SELECT MIN(owner) FROM jobs WHERE state = ? AND "
                                          "follows = ''" + filter));
  first.Bind(1, kQueued);
  BindDedicated(first, 2, dedicated);
  std::string owner;
  ASSIGN_OR_RETURN(bool more, NextText(first, &owner));
  while (more) {
    owners.push_back(owner);
    ASSIGN_OR_RETURN(Stmt next, db.Prepare("SELECT MIN(owner) FROM jobs WHERE state = ? AND "
                                           "follows = '' AND owner > ?" + filter));
    next.Bind(1, kQueued).Bind(2, owner);
    BindDedicated(next, 3, dedicated);
    ASSIGN_OR_RETURN(more, NextText(next, &owner));
  }
  return owners;
}

absl::StatusOr<std::vector<std::string>> QueuedStudies(Db& db, const std::string& owner,
                                                      int64_t priority,
                                                      const std::vector<std::string>& dedicated) {
  std::vector<std::string> studies;
  const std::string filter = NotDedicated(dedicated);
  ASSIGN_OR_RETURN(Stmt first, db.Prepare("SELECT MIN(study_id) FROM jobs WHERE state = ? AND "
                                          "follows = '' AND owner = ? AND priority = ?" + filter));
  first.Bind(1, kQueued).Bind(2, owner).Bind(3, priority);
  BindDedicated(first, 4, dedicated);
  std::string study;
  ASSIGN_OR_RETURN(bool more, NextText(first, &study));
  while (more) {
    studies.push_back(study);
    ASSIGN_OR_RETURN(Stmt next,
                     db.Prepare("SELECT MIN(study_id) FROM jobs WHERE state = ? AND follows = '' "
                                "AND owner = ? AND priority = ? AND study_id > ?" + filter));
    next.Bind(1, kQueued).Bind(2, owner).Bind(3, priority).Bind(4, study);
    BindDedicated(next, 5, dedicated);
    ASSIGN_OR_RETURN(more, NextText(next, &study));
  }
  return studies;
}

// The fencing token of the last lease recorded for a row of `table`; 0 when
// never served.
absl::StatusOr<int64_t> LastLease(Stmt& stmt) {
  ASSIGN_OR_RETURN(bool row, stmt.Step());
  const int64_t last = row ? stmt.Int(0) : 0;
  if (row) RETURN_IF_ERROR(stmt.Exec());
  return last;
}

}  // namespace

absl::StatusOr<std::optional<Pick>> Next(Db& db, int max_running_per_user,
                                          const std::vector<std::string>& dedicated) {
  const std::string filter = NotDedicated(dedicated);
  ASSIGN_OR_RETURN(std::vector<std::string> owners, QueuedOwners(db, dedicated));
  // Least recently served first; ties by name.
  std::vector<std::pair<int64_t, std::string>> order;
  for (const std::string& owner : owners) {
    ASSIGN_OR_RETURN(Stmt last, db.Prepare("SELECT last_lease FROM sched_users WHERE owner = ?"));
    last.Bind(1, owner);
    ASSIGN_OR_RETURN(int64_t served, LastLease(last));
    order.emplace_back(served, owner);
  }
  std::sort(order.begin(), order.end());
  for (const auto& [served, owner] : order) {
    if (max_running_per_user > 0) {
      ASSIGN_OR_RETURN(Stmt running,
                       db.Prepare("SELECT COUNT(*) FROM jobs WHERE state = ? AND owner = ?"));
      running.Bind(1, kRunning).Bind(2, owner);
      ASSIGN_OR_RETURN(bool row, running.Step());
      const int64_t n = row ? running.Int(0) : 0;
      RETURN_IF_ERROR(running.Exec());
      if (n >= max_running_per_user) continue;
    }
    ASSIGN_OR_RETURN(Stmt top, db.Prepare("SELECT MAX(priority) FROM jobs WHERE state = ? AND "
                                          "follows = '' AND owner = ?" + filter));
    top.Bind(1, kQueued).Bind(2, owner);
    BindDedicated(top, 3, dedicated);
    ASSIGN_OR_RETURN(bool has_top, top.Step());
    if (!has_top || top.IsNull(0)) {
      if (has_top) RETURN_IF_ERROR(top.Exec());
      continue;
    }
    const int64_t priority = top.Int(0);
    RETURN_IF_ERROR(top.Exec());
    ASSIGN_OR_RETURN(std::vector<std::string> studies, QueuedStudies(db, owner, priority, dedicated));
    if (studies.empty()) continue;
    std::pair<int64_t, std::string> best{INT64_MAX, ""};
    for (const std::string& study : studies) {
      ASSIGN_OR_RETURN(Stmt last, db.Prepare("SELECT last_lease FROM sched_studies WHERE "
                                             "owner = ? AND study_id = ?"));
      last.Bind(1, owner).Bind(2, study);
      ASSIGN_OR_RETURN(int64_t study_served, LastLease(last));
      best = std::min(best, {study_served, study});
    }
    Pick pick;
    pick.owner = owner;
    pick.study_id = best.second;
    ASSIGN_OR_RETURN(Stmt job, db.Prepare("SELECT id FROM jobs WHERE state = ? AND follows = '' "
                                          "AND owner = ? AND priority = ? AND study_id = ?" +
                                          filter + " ORDER BY seq LIMIT 1"));
    job.Bind(1, kQueued).Bind(2, owner).Bind(3, priority).Bind(4, pick.study_id);
    BindDedicated(job, 5, dedicated);
    ASSIGN_OR_RETURN(bool has_job, job.Step());
    if (!has_job) continue;
    pick.job_id = job.Text(0);
    RETURN_IF_ERROR(job.Exec());
    return std::optional<Pick>(std::move(pick));
  }
  return std::optional<Pick>();
}

absl::Status RecordLease(Db& db, const Pick& pick, int64_t token) {
  ASSIGN_OR_RETURN(Stmt user, db.Prepare("INSERT INTO sched_users (owner, last_lease) "
                                         "VALUES (?, ?) ON CONFLICT(owner) DO UPDATE SET "
                                         "last_lease = excluded.last_lease"));
  user.Bind(1, pick.owner).Bind(2, token);
  RETURN_IF_ERROR(user.Exec());
  ASSIGN_OR_RETURN(Stmt study,
                   db.Prepare("INSERT INTO sched_studies (owner, study_id, last_lease) "
                              "VALUES (?, ?, ?) ON CONFLICT(owner, study_id) DO UPDATE SET "
                              "last_lease = excluded.last_lease"));
  study.Bind(1, pick.owner).Bind(2, pick.study_id).Bind(3, token);
  return study.Exec();
}

}  // namespace laminate::server::fair_queue
