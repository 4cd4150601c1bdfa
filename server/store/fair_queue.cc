#include "server/store/fair_queue.h"

#include <vector>

#include "laminate/v1/jobs.pb.h"
#include "server/common/status_macros.h"

namespace laminate::server::fair_queue {
namespace {

constexpr int64_t kQueued = v1::Job::QUEUED;
constexpr int64_t kRunning = v1::Job::RUNNING;

}  // namespace

absl::StatusOr<std::optional<Pick>> Next(Db& db, int max_running_per_user) {
  // Users with runnable work, least recently served first (index
  // jobs_fair_queue: one pass over the queued rows' index entries).
  ASSIGN_OR_RETURN(Stmt users,
                   db.Prepare("SELECT q.owner FROM (SELECT DISTINCT owner FROM jobs "
                              "WHERE state = ? AND follows = '') q "
                              "LEFT JOIN sched_users u ON u.owner = q.owner "
                              "ORDER BY COALESCE(u.last_lease, 0), q.owner"));
  users.Bind(1, kQueued);
  std::vector<std::string> owners;
  while (true) {
    ASSIGN_OR_RETURN(bool row, users.Step());
    if (!row) break;
    owners.push_back(users.Text(0));
  }
  for (const std::string& owner : owners) {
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
                                          "owner = ? AND follows = ''"));
    top.Bind(1, kQueued).Bind(2, owner);
    ASSIGN_OR_RETURN(bool has_top, top.Step());
    if (!has_top || top.IsNull(0)) {
      RETURN_IF_ERROR(top.Exec());
      continue;
    }
    const int64_t priority = top.Int(0);
    RETURN_IF_ERROR(top.Exec());
    ASSIGN_OR_RETURN(Stmt study,
                     db.Prepare("SELECT q.study_id FROM (SELECT DISTINCT study_id FROM jobs "
                                "WHERE state = ? AND owner = ? AND priority = ? AND "
                                "follows = '') q LEFT JOIN sched_studies s ON s.owner = ? AND "
                                "s.study_id = q.study_id "
                                "ORDER BY COALESCE(s.last_lease, 0), q.study_id LIMIT 1"));
    study.Bind(1, kQueued).Bind(2, owner).Bind(3, priority).Bind(4, owner);
    ASSIGN_OR_RETURN(bool has_study, study.Step());
    if (!has_study) continue;
    Pick pick;
    pick.owner = owner;
    pick.study_id = study.Text(0);
    RETURN_IF_ERROR(study.Exec());
    ASSIGN_OR_RETURN(Stmt job, db.Prepare("SELECT id FROM jobs WHERE state = ? AND owner = ? "
                                          "AND priority = ? AND study_id = ? AND follows = '' "
                                          "ORDER BY seq LIMIT 1"));
    job.Bind(1, kQueued).Bind(2, owner).Bind(3, priority).Bind(4, pick.study_id);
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
