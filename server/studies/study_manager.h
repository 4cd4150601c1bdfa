// The study service: submission (validated by planning it), storage, and a
// driver thread that advances every RUNNING study from what the store holds:
// it lists the study's member jobs (label study_id), plans the study from
// them (server/studies/plan), submits the members the plan wants that do not
// exist yet (request_id "study:<id>:<key>", so a resubmission after a crash
// returns the same job), and writes the state and the result. No transport
// code, and no in-memory state that a restart could lose: a restarted server
// just carries on from the stored members. Members go through
// JobManager::Submit like any job (validation, scene-hash cache, followers).
#ifndef LAMINATE_SERVER_STUDIES_STUDY_MANAGER_H_
#define LAMINATE_SERVER_STUDIES_STUDY_MANAGER_H_

#include <condition_variable>
#include <map>
#include <mutex>
#include <string>
#include <thread>

#include "absl/base/thread_annotations.h"
#include "absl/status/statusor.h"
#include "absl/time/time.h"
#include "laminate/v1/study.pb.h"
#include "server/common/id_generator.h"
#include "server/core/job_manager.h"
#include "server/store/store.h"

namespace laminate::server {

struct StudyManagerOptions {
  // How often RUNNING studies are looked at (also woken by submissions).
  absl::Duration tick = absl::Milliseconds(200);
  // Members submitted per study per tick (keeps one tick short).
  int max_submissions_per_tick = 256;
};

class StudyManager {
 public:
  StudyManager(Store* store, JobManager* jobs, StudyManagerOptions options = {});
  ~StudyManager();

  void Start();
  void Stop();

  // A study belongs to its submitter (`caller.user`); its members are that
  // user's jobs, submitted with study_id = the study's id, so the fair-share
  // scheduler treats the study as one unit within the user. Another user's
  // study id answers NOT_FOUND, as for jobs; admins see all.
  absl::StatusOr<v1::StudyJob> Submit(const Principal& caller,
                                      const v1::SubmitStudyRequest& request);
  absl::StatusOr<v1::StudyJob> Get(const Principal& caller, const std::string& id,
                                   bool omit_scene);
  absl::StatusOr<v1::ListStudiesResponse> List(const Principal& caller,
                                               const v1::ListStudiesRequest& request);
  // Marks it CANCELLED and cancels its unfinished members.
  absl::StatusOr<v1::StudyJob> Cancel(const Principal& caller, const std::string& id);

  // Advances every RUNNING study once (the driver thread calls it).
  void Tick();

  // Blocks until a study changed after `generation` or `timeout` passed;
  // returns the current generation (watchers poll with it).
  int64_t WaitForChange(int64_t generation, absl::Duration timeout);

 private:
  absl::Status Advance(const std::string& id);
  // The study's owner acting on its members (the driver thread).
  static Principal OwnerOf(const v1::StudyJob& study);
  void Loop();
  void Changed();
  std::string NewStudyId();

  Store* const store_;
  JobManager* const jobs_;
  const StudyManagerOptions options_;

  std::mutex mu_;
  std::condition_variable cv_;
  bool stopping_ ABSL_GUARDED_BY(mu_) = false;
  bool wake_ ABSL_GUARDED_BY(mu_) = false;
  int64_t generation_ ABSL_GUARDED_BY(mu_) = 0;
  std::thread driver_;

  // Driver thread only. Members refused at submission, per study (re-derived
  // after a restart by submitting them again: they are refused again), and
  // series norms of finished jobs (a cache of what the store holds).
  std::map<std::string, std::map<std::string, std::string>> rejected_;
  std::map<std::string, double> series_norms_;

  IdGenerator ids_;
};

}  // namespace laminate::server

#endif  // LAMINATE_SERVER_STUDIES_STUDY_MANAGER_H_
