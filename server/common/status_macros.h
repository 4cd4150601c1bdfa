// RETURN_IF_ERROR / ASSIGN_OR_RETURN for absl::Status code.
#ifndef LAMINATE_SERVER_COMMON_STATUS_MACROS_H_
#define LAMINATE_SERVER_COMMON_STATUS_MACROS_H_

#include "absl/status/status.h"
#include "absl/status/statusor.h"

#define LAMINATE_CONCAT_INNER(a, b) a##b
#define LAMINATE_CONCAT(a, b) LAMINATE_CONCAT_INNER(a, b)

#define RETURN_IF_ERROR(expr)                   \
  do {                                          \
    ::absl::Status _status = (expr);            \
    if (!_status.ok()) return _status;          \
  } while (0)

#define ASSIGN_OR_RETURN(lhs, expr) \
  ASSIGN_OR_RETURN_IMPL(LAMINATE_CONCAT(_statusor_, __LINE__), lhs, expr)
#define ASSIGN_OR_RETURN_IMPL(tmp, lhs, expr) \
  auto tmp = (expr);                          \
  if (!tmp.ok()) return tmp.status();         \
  lhs = std::move(*tmp)

#endif  // LAMINATE_SERVER_COMMON_STATUS_MACROS_H_
