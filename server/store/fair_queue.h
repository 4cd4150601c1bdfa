// Which queued job gets the next lease: fair share between users, then
// priority, then fairness between a user's studies, then submission order.
//
//   1. Users with runnable queued work (QUEUED, not following an identical
//      job, under their running limit) take turns: the one whose last lease
//      is oldest (or who never had one) goes first. A user with 5000 queued
//      jobs and one with 1 therefore alternate: each gets one lease of
//      every two while both have work.
//   2. Within that user, the highest `priority` among their queued jobs.
//   3. Among that user's studies with a job at that priority (the jobs
//      without a study together form one), the least recently served.
//   4. Within the study, the oldest submission.
//
// Turns are remembered in SQLite (sched_users, sched_studies: the fencing
// token of each one's last lease), so they survive a restart.
#ifndef LAMINATE_SERVER_STORE_FAIR_QUEUE_H_
#define LAMINATE_SERVER_STORE_FAIR_QUEUE_H_

#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "server/store/sqlite.h"

namespace laminate::server::fair_queue {

struct Pick {
  std::string job_id;
  std::string owner;
  std::string study_id;
};

// The next job to lease; none when nothing is runnable. Users with
// `max_running_per_user` (> 0) RUNNING jobs are skipped, and so are jobs
// routed to a `dedicated` executor (a cluster's workers lease those by id).
absl::StatusOr<std::optional<Pick>> Next(Db& db, int max_running_per_user,
                                          const std::vector<std::string>& dedicated = {});
// Records that `pick` got the lease with fencing token `token` (call in the
// same transaction as the lease).
absl::Status RecordLease(Db& db, const Pick& pick, int64_t token);

}  // namespace laminate::server::fair_queue

#endif  // LAMINATE_SERVER_STORE_FAIR_QUEUE_H_
