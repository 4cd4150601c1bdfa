#include "server/rest/study_request.h"

#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/strip.h"
#include "google/protobuf/util/json_util.h"

namespace laminate::server {
namespace {

absl::StatusOr<std::string> Single(const QueryParams& q, const std::string& key) {
  if (q.count(key) > 1) return absl::InvalidArgumentError(absl::StrCat(key, ": given more than once"));
  auto it = q.find(key);
  return it == q.end() ? std::string() : it->second;
}

absl::Status OnlyKnown(const QueryParams& q, std::initializer_list<absl::string_view> known) {
  for (const auto& [k, v] : q) {
    bool ok = false;
    for (absl::string_view n : known) ok |= k == n;
    if (!ok) return absl::InvalidArgumentError(absl::StrCat("query parameter '", k, "': unknown"));
  }
  return absl::OkStatus();
}

}  // namespace

bool IsStudyPath(absl::string_view path) {
  return path == "/v1/studies" || absl::StartsWith(path, "/v1/studies/");
}

absl::StatusOr<StudyRestRequest> ParseStudyRequest(absl::string_view method, absl::string_view path,
                                                   absl::string_view query_string, absl::string_view body,
                                                   absl::string_view last_event_id) {
  absl::StatusOr<QueryParams> query = ParseQueryString(query_string);
  if (!query.ok()) return query.status();
  StudyRestRequest out;
  if (path == "/v1/studies") {
    if (method == "POST") {
      if (absl::Status s = OnlyKnown(*query, {}); !s.ok()) return s;
      v1::SubmitStudyRequest request;
      google::protobuf::util::JsonParseOptions options;
      options.ignore_unknown_fields = false;
      auto status = google::protobuf::util::JsonStringToMessage(
          google::protobuf::StringPiece(body.data(), body.size()), &request, options);
      if (!status.ok()) {
        return absl::InvalidArgumentError(absl::StrCat("request body: ", std::string(status.message())));
      }
      out.message = std::move(request);
      return out;
    }
    if (method == "GET") {
      if (absl::Status s = OnlyKnown(*query, {"page_size", "page_token"}); !s.ok()) return s;
      v1::ListStudiesRequest request;
      absl::StatusOr<std::string> size = Single(*query, "page_size");
      if (!size.ok()) return size.status();
      int32_t n = 0;
      if (!size->empty() && (!absl::SimpleAtoi(*size, &n) || n < 0)) {
        return absl::InvalidArgumentError("page_size: must be a non-negative integer");
      }
      request.set_page_size(n);
      absl::StatusOr<std::string> token = Single(*query, "page_token");
      if (!token.ok()) return token.status();
      request.set_page_token(*token);
      out.message = std::move(request);
      return out;
    }
    out.allow = "GET, POST";
    return out;
  }
  absl::string_view rest = path;
  if (!absl::ConsumePrefix(&rest, "/v1/studies/") || rest.empty()) {
    return absl::NotFoundError(absl::StrCat("no route ", path));
  }
  if (absl::ConsumeSuffix(&rest, ":cancel")) {
    if (absl::Status s = ValidateJobId(rest); !s.ok()) return s;
    if (method != "POST") {
      out.allow = "POST";
      return out;
    }
    v1::CancelStudyRequest request;
    request.set_id(std::string(rest));
    out.message = std::move(request);
    return out;
  }
  if (absl::ConsumeSuffix(&rest, "/events")) {
    if (absl::Status s = ValidateJobId(rest); !s.ok()) {
      return absl::NotFoundError(absl::StrCat("no route ", path));
    }
    if (method != "GET") {
      out.allow = "GET";
      return out;
    }
    if (absl::Status s = OnlyKnown(*query, {"after_sequence"}); !s.ok()) return s;
    absl::StatusOr<int64_t> after = ParseAfterSequence(*query, last_event_id);
    if (!after.ok()) return after.status();
    v1::WatchStudyRequest request;
    request.set_id(std::string(rest));
    request.set_after_sequence(*after);
    out.message = std::move(request);
    return out;
  }
  if (absl::Status s = ValidateJobId(rest); !s.ok()) {
    return absl::NotFoundError(absl::StrCat("no route ", path));
  }
  if (method != "GET") {
    out.allow = "GET";
    return out;
  }
  if (absl::Status s = OnlyKnown(*query, {"omit_scene"}); !s.ok()) return s;
  v1::GetStudyRequest request;
  request.set_id(std::string(rest));
  absl::StatusOr<std::string> omit = Single(*query, "omit_scene");
  if (!omit.ok()) return omit.status();
  if (omit->empty() || *omit == "true" || *omit == "1") {
    request.set_omit_scene(true);
  } else if (*omit != "false" && *omit != "0") {
    return absl::InvalidArgumentError("omit_scene: true or false");
  }
  out.message = std::move(request);
  return out;
}

}  // namespace laminate::server
