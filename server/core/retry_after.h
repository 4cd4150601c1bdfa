// "Try again in this long" carried on an absl::Status (a payload), so that
// the core can say it without knowing the transport: the gRPC edge turns it
// into google.rpc.RetryInfo (grpc-status-details-bin) and `retry-after`
// trailing metadata, the REST gateway into HTTP 429 with Retry-After.
#ifndef LAMINATE_SERVER_CORE_RETRY_AFTER_H_
#define LAMINATE_SERVER_CORE_RETRY_AFTER_H_

#include <optional>
#include <string>

#include "absl/status/status.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/time/time.h"

namespace laminate::server {

inline constexpr char kRetryAfterPayload[] = "laminate/retry_after_ms";

inline void SetRetryAfter(absl::Status* status, absl::Duration delay) {
  status->SetPayload(kRetryAfterPayload,
                     absl::Cord(absl::StrCat(absl::ToInt64Milliseconds(absl::Ceil(
                         delay, absl::Milliseconds(1))))));
}

inline std::optional<absl::Duration> GetRetryAfter(const absl::Status& status) {
  auto payload = status.GetPayload(kRetryAfterPayload);
  if (!payload) return std::nullopt;
  int64_t ms = 0;
  if (!absl::SimpleAtoi(std::string(*payload), &ms)) return std::nullopt;
  return absl::Milliseconds(ms);
}

}  // namespace laminate::server

#endif  // LAMINATE_SERVER_CORE_RETRY_AFTER_H_
