// Deadlines of the service tests, stretched under ThreadSanitizer: its
// instrumentation makes the solver in the worker processes 5-15x slower, and
// these deadlines bound runs that must end (a hang fails the test), they do
// not check speed. Measured: under TSan on the 2-core VM with a second build
// running, LongScene(10e-3) took 100-130 s of the 60-90 s deadlines.
#ifndef LAMINATE_TESTS_SERVICE_TEST_DEADLINE_H_
#define LAMINATE_TESTS_SERVICE_TEST_DEADLINE_H_

#include <chrono>

#include "absl/time/time.h"

namespace laminate::testing {

#if defined(__SANITIZE_THREAD__)
inline constexpr int kDeadlineScale = 4;
#else
inline constexpr int kDeadlineScale = 1;
#endif

inline absl::Duration Deadline(absl::Duration d) { return d * kDeadlineScale; }
inline std::chrono::system_clock::time_point DeadlineFromNow(int seconds) {
  return std::chrono::system_clock::now() + std::chrono::seconds(seconds * kDeadlineScale);
}

}  // namespace laminate::testing

#endif  // LAMINATE_TESTS_SERVICE_TEST_DEADLINE_H_
