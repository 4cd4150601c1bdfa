// Per-user token buckets for submissions: `burst` submissions at once, then
// `rate_per_s` on average. In memory (a restart refills every bucket: the
// limit is about load, not accounting). Thread-safe.
#ifndef LAMINATE_SERVER_CORE_RATE_LIMITER_H_
#define LAMINATE_SERVER_CORE_RATE_LIMITER_H_

#include <algorithm>
#include <map>
#include <mutex>
#include <string>

#include "absl/base/thread_annotations.h"
#include "absl/time/clock.h"
#include "absl/time/time.h"

namespace laminate::server {

class RateLimiter {
 public:
  // rate_per_s <= 0: no limit.
  RateLimiter(double rate_per_s, double burst) : rate_(rate_per_s), burst_(std::max(1.0, burst)) {}

  // Takes one submission from `user`'s bucket: zero when allowed, else how
  // long until the next one would be (nothing is taken then).
  absl::Duration Take(const std::string& user, absl::Time now = absl::Now());
  double rate_per_s() const { return rate_; }
  double burst() const { return burst_; }

 private:
  struct Bucket {
    double tokens;
    absl::Time updated;
  };
  const double rate_, burst_;
  std::mutex mu_;
  std::map<std::string, Bucket> buckets_ ABSL_GUARDED_BY(mu_);
};

}  // namespace laminate::server

#endif  // LAMINATE_SERVER_CORE_RATE_LIMITER_H_
