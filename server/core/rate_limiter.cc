#include "server/core/rate_limiter.h"

#include <algorithm>

namespace laminate::server {

absl::Duration RateLimiter::Take(const std::string& user, absl::Time now) {
  if (rate_ <= 0) return absl::ZeroDuration();
  std::lock_guard<std::mutex> lock(mu_);
  auto [it, fresh] = buckets_.try_emplace(user, Bucket{burst_, now});
  Bucket& b = it->second;
  if (!fresh && now > b.updated) {
    b.tokens = std::min(burst_, b.tokens + absl::ToDoubleSeconds(now - b.updated) * rate_);
    b.updated = now;
  }
  if (b.tokens >= 1.0) {
    b.tokens -= 1.0;
    return absl::ZeroDuration();
  }
  return absl::Seconds((1.0 - b.tokens) / rate_);
}

}  // namespace laminate::server
