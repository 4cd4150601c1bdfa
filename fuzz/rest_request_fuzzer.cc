// libFuzzer target: the REST request parser (server/rest/rest_request.h, the
// pure translation of method, path, query, headers and body into a JobService
// request). The input is split into its parts at newlines:
//   method \n path \n query string \n Accept \n Last-Event-ID \n body...
// so the seed corpus stays readable. Any input must route or give NOT_FOUND /
// INVALID_ARGUMENT; never a crash, a hang, a leak or undefined behaviour.
#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include "absl/strings/string_view.h"
#include "server/rest/rest_request.h"

namespace {

absl::string_view NextLine(absl::string_view* rest) {
  const size_t nl = rest->find('\n');
  absl::string_view line = rest->substr(0, nl);
  rest->remove_prefix(nl == absl::string_view::npos ? rest->size() : nl + 1);
  return line;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  absl::string_view rest(reinterpret_cast<const char*>(data), size);
  laminate::server::HttpRequestView view;
  view.method = NextLine(&rest);
  view.path = NextLine(&rest);
  view.query_string = NextLine(&rest);
  view.accept = NextLine(&rest);
  view.last_event_id = NextLine(&rest);
  view.body = rest;
  auto request = laminate::server::ParseRestRequest(view);
  if (!request.ok() && !absl::IsInvalidArgument(request.status()) &&
      !absl::IsNotFound(request.status())) {
    std::abort();
  }
  // The query parser on its own, on the whole input.
  auto params = laminate::server::ParseQueryString(
      absl::string_view(reinterpret_cast<const char*>(data), size));
  if (!params.ok() && !absl::IsInvalidArgument(params.status())) std::abort();
  return 0;
}
