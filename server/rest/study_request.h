// Pure translation of the REST mirror of StudyService (no I/O):
//   POST /v1/studies                 body: SubmitStudyRequest JSON
//   GET  /v1/studies?page_size=&page_token=
//   GET  /v1/studies/{id}?omit_scene=true|false   (default true)
//   POST /v1/studies/{id}:cancel
//   GET  /v1/studies/{id}/events?after_sequence=N  (or Last-Event-ID): the
//        WatchStudy stream as Server-Sent Events, like /v1/jobs/{id}/events
#ifndef LAMINATE_SERVER_REST_STUDY_REQUEST_H_
#define LAMINATE_SERVER_REST_STUDY_REQUEST_H_

#include <variant>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "laminate/v1/study.pb.h"
#include "server/rest/rest_request.h"

namespace laminate::server {

struct StudyRestRequest {
  std::variant<std::monostate, v1::SubmitStudyRequest, v1::ListStudiesRequest, v1::GetStudyRequest,
               v1::CancelStudyRequest, v1::WatchStudyRequest>
      message;
  std::string allow;  // set (with `message` empty) for a method not allowed
};

bool IsStudyPath(absl::string_view path);

// NOT_FOUND for an unknown path, INVALID_ARGUMENT naming the bad parameter.
// `last_event_id` is the Last-Event-ID header ("" if absent; events only).
absl::StatusOr<StudyRestRequest> ParseStudyRequest(absl::string_view method, absl::string_view path,
                                                   absl::string_view query_string, absl::string_view body,
                                                   absl::string_view last_event_id = "");

}  // namespace laminate::server

#endif  // LAMINATE_SERVER_REST_STUDY_REQUEST_H_
