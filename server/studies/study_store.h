// The studies table as typed operations on one connection (inside a
// Store::Write transaction for writes). Member runs are not stored here:
// they are jobs with the label study_id.
#ifndef LAMINATE_SERVER_STUDIES_STUDY_STORE_H_
#define LAMINATE_SERVER_STUDIES_STUDY_STORE_H_

#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "laminate/v1/study.pb.h"
#include "server/store/sqlite.h"

namespace laminate::server::study_store {

// The label keys of member jobs.
inline constexpr char kStudyIdLabel[] = "study_id";
inline constexpr char kMemberKeyLabel[] = "study_member";

absl::Status Insert(Db& db, const v1::StudyJob& study, int64_t create_time_us);
// NotFound when absent. `with_result` false leaves out the (large) result.
absl::StatusOr<v1::StudyJob> Load(Db& db, const std::string& id, bool with_result = true);
// Request ids are unique per owner, as for jobs.
absl::StatusOr<std::optional<std::string>> FindByRequestId(Db& db, const std::string& owner,
                                                           const std::string& request_id);
// In submission order after `after_seq`; `*last_seq` is the last one's seq.
// `owner` null: every owner's (an admin).
absl::StatusOr<std::vector<v1::StudyJob>> List(Db& db, const std::string* owner, int64_t after_seq,
                                               int limit, int64_t* last_seq);
absl::StatusOr<std::vector<std::string>> RunningIds(Db& db);
// Writes state, error, end time, counts and result; only while the stored
// study is RUNNING (a cancel wins over a late update). Returns whether a
// row changed.
absl::StatusOr<bool> UpdateRunning(Db& db, const v1::StudyJob& study, int64_t end_time_us);

}  // namespace laminate::server::study_store

#endif  // LAMINATE_SERVER_STUDIES_STUDY_STORE_H_
