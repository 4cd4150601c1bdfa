// The submission token bucket with explicit times (no clock in the test).
#include "server/core/rate_limiter.h"

#include "gtest/gtest.h"

namespace laminate::server {
namespace {

TEST(RateLimiterTest, BurstThenRateAndTheDelayToTheNextToken) {
  RateLimiter limiter(/*rate_per_s=*/2, /*burst=*/3);
  const absl::Time t0 = absl::FromUnixSeconds(1000);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(limiter.Take("a", t0), absl::ZeroDuration()) << i;
  // Empty: the next token comes in 1 / rate.
  EXPECT_EQ(limiter.Take("a", t0), absl::Milliseconds(500));
  // A refused call takes nothing: 0.25 s later half a token is there.
  EXPECT_EQ(limiter.Take("a", t0 + absl::Milliseconds(250)), absl::Milliseconds(250));
  EXPECT_EQ(limiter.Take("a", t0 + absl::Milliseconds(500)), absl::ZeroDuration());
  // Buckets are per user.
  EXPECT_EQ(limiter.Take("b", t0), absl::ZeroDuration());
  // Refill stops at the burst.
  const absl::Time later = t0 + absl::Hours(1);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(limiter.Take("a", later), absl::ZeroDuration()) << i;
  EXPECT_GT(limiter.Take("a", later), absl::ZeroDuration());
}

TEST(RateLimiterTest, ZeroRateMeansNoLimit) {
  RateLimiter limiter(0, 1);
  const absl::Time t0 = absl::FromUnixSeconds(1000);
  for (int i = 0; i < 10000; ++i) ASSERT_EQ(limiter.Take("a", t0), absl::ZeroDuration());
}

}  // namespace
}  // namespace laminate::server
