// The edge's status mapping: absl/gRPC status code -> HTTP status, and the
// JSON error body. Codes are the google.rpc ones (absl::StatusCode and
// grpc::StatusCode share the numbering).
#ifndef LAMINATE_SERVER_REST_REST_STATUS_H_
#define LAMINATE_SERVER_REST_REST_STATUS_H_

#include <string>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"

namespace laminate::server {

// INVALID_ARGUMENT/FAILED_PRECONDITION/OUT_OF_RANGE 400, UNAUTHENTICATED 401,
// PERMISSION_DENIED 403, NOT_FOUND 404, ALREADY_EXISTS/ABORTED 409,
// RESOURCE_EXHAUSTED 429, CANCELLED 499, UNIMPLEMENTED 501, UNAVAILABLE 503,
// DEADLINE_EXCEEDED 504, OK 200, everything else 500.
int HttpStatusFromCode(absl::StatusCode code);

// "INVALID_ARGUMENT", "NOT_FOUND", ...
absl::string_view StatusCodeName(absl::StatusCode code);

// {"error":{"code":400,"status":"INVALID_ARGUMENT","message":"..."}}; `code`
// is the HTTP status. Override the HTTP code with `http_status` > 0 (413, 405).
std::string ErrorBody(const absl::Status& status, int http_status = 0);

// A JSON string literal (quotes included) with RFC 8259 escaping.
std::string JsonQuote(absl::string_view text);

}  // namespace laminate::server

#endif  // LAMINATE_SERVER_REST_REST_STATUS_H_
