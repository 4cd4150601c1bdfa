#include "server/studies/study_store.h"

#include "absl/strings/str_cat.h"
#include "google/protobuf/util/time_util.h"
#include "server/common/status_macros.h"

namespace laminate::server::study_store {
namespace {

constexpr char kColumns[] =
    "id, request_id, state, study, error, owner, create_time_us, end_time_us, members_total, "
    "members_finished, members_cached, seq, result";

absl::Status FromRow(const Stmt& s, bool with_result, v1::StudyJob* out) {
  out->set_id(s.Text(0));
  out->set_request_id(s.Text(1));
  out->set_state(static_cast<v1::StudyJob::State>(s.Int(2)));
  if (!out->mutable_study()->ParseFromString(s.Blob(3))) {
    return absl::DataLossError(absl::StrCat("study ", out->id(), ": stored definition unreadable"));
  }
  out->set_error(s.Text(4));
  out->set_owner(s.Text(5));
  *out->mutable_create_time() = google::protobuf::util::TimeUtil::MicrosecondsToTimestamp(s.Int(6));
  if (s.Int(7) != 0) {
    *out->mutable_end_time() = google::protobuf::util::TimeUtil::MicrosecondsToTimestamp(s.Int(7));
  }
  out->set_members_total(static_cast<int32_t>(s.Int(8)));
  out->set_members_finished(static_cast<int32_t>(s.Int(9)));
  out->set_members_cached(static_cast<int32_t>(s.Int(10)));
  if (with_result && !s.IsNull(12) && !out->mutable_result()->ParseFromString(s.Blob(12))) {
    return absl::DataLossError(absl::StrCat("study ", out->id(), ": stored result unreadable"));
  }
  return absl::OkStatus();
}

// Steps a one-row query to its end. A statement left mid-row keeps its
// connection's read transaction open, and every later read on that pooled
// connection would see the snapshot of that moment.
absl::Status Finish(Stmt& stmt) {
  while (true) {
    absl::StatusOr<bool> more = stmt.Step();
    if (!more.ok()) return more.status();
    if (!*more) return absl::OkStatus();
  }
}

}  // namespace

absl::Status Insert(Db& db, const v1::StudyJob& study, int64_t create_time_us) {
  ASSIGN_OR_RETURN(Stmt stmt, db.Prepare("INSERT INTO studies (id, request_id, state, study, owner, "
                                         "create_time_us) VALUES (?, ?, ?, ?, ?, ?)"));
  stmt.Bind(1, study.id())
      .Bind(2, study.request_id())
      .Bind(3, static_cast<int64_t>(study.state()))
      .BindBlob(4, study.study().SerializeAsString())
      .Bind(5, study.owner())
      .Bind(6, create_time_us);
  return stmt.Exec();
}

absl::StatusOr<v1::StudyJob> Load(Db& db, const std::string& id, bool with_result) {
  ASSIGN_OR_RETURN(Stmt stmt, db.Prepare(absl::StrCat("SELECT ", kColumns, " FROM studies WHERE id = ?")));
  stmt.Bind(1, id);
  ASSIGN_OR_RETURN(bool row, stmt.Step());
  if (!row) return absl::NotFoundError(absl::StrCat("study ", id, " not found"));
  v1::StudyJob out;
  RETURN_IF_ERROR(FromRow(stmt, with_result, &out));
  RETURN_IF_ERROR(Finish(stmt));
  return out;
}

absl::StatusOr<std::optional<std::string>> FindByRequestId(Db& db, const std::string& owner,
                                                           const std::string& request_id) {
  ASSIGN_OR_RETURN(Stmt stmt,
                   db.Prepare("SELECT id FROM studies WHERE owner = ? AND request_id = ?"));
  stmt.Bind(1, owner).Bind(2, request_id);
  ASSIGN_OR_RETURN(bool row, stmt.Step());
  if (!row) return std::optional<std::string>();
  std::optional<std::string> id(stmt.Text(0));
  RETURN_IF_ERROR(Finish(stmt));
  return id;
}

absl::StatusOr<std::vector<v1::StudyJob>> List(Db& db, const std::string* owner, int64_t after_seq,
                                               int limit, int64_t* last_seq) {
  ASSIGN_OR_RETURN(Stmt stmt,
                   db.Prepare(absl::StrCat("SELECT ", kColumns, " FROM studies WHERE seq > ?",
                                           owner ? " AND owner = ?" : "", " ORDER BY seq LIMIT ?")));
  stmt.Bind(1, after_seq);
  if (owner) stmt.Bind(2, *owner);
  stmt.Bind(owner ? 3 : 2, static_cast<int64_t>(limit));
  std::vector<v1::StudyJob> out;
  *last_seq = after_seq;
  while (true) {
    ASSIGN_OR_RETURN(bool row, stmt.Step());
    if (!row) break;
    RETURN_IF_ERROR(FromRow(stmt, false, &out.emplace_back()));
    *last_seq = stmt.Int(11);
  }
  return out;
}

absl::StatusOr<std::vector<std::string>> RunningIds(Db& db) {
  ASSIGN_OR_RETURN(Stmt stmt, db.Prepare("SELECT id FROM studies WHERE state = ? ORDER BY seq"));
  stmt.Bind(1, static_cast<int64_t>(v1::StudyJob::RUNNING));
  std::vector<std::string> out;
  while (true) {
    ASSIGN_OR_RETURN(bool row, stmt.Step());
    if (!row) break;
    out.push_back(stmt.Text(0));
  }
  return out;
}

absl::StatusOr<bool> UpdateRunning(Db& db, const v1::StudyJob& study, int64_t end_time_us) {
  ASSIGN_OR_RETURN(Stmt stmt,
                   db.Prepare("UPDATE studies SET state = ?, error = ?, end_time_us = ?, "
                              "members_total = ?, members_finished = ?, members_cached = ?, "
                              "result = ? WHERE id = ? AND state = ?"));
  stmt.Bind(1, static_cast<int64_t>(study.state()))
      .Bind(2, study.error())
      .Bind(3, end_time_us)
      .Bind(4, static_cast<int64_t>(study.members_total()))
      .Bind(5, static_cast<int64_t>(study.members_finished()))
      .Bind(6, static_cast<int64_t>(study.members_cached()))
      .BindBlob(7, study.result().SerializeAsString())
      .Bind(8, study.id())
      .Bind(9, static_cast<int64_t>(v1::StudyJob::RUNNING));
  RETURN_IF_ERROR(stmt.Exec());
  return db.Changes() > 0;
}

}  // namespace laminate::server::study_store
