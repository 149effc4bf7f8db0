#include "rate_limiter.h"

#include <algorithm>
#include <cmath>

namespace ddrive::server {

std::optional<int> RateLimiter::acquire(const std::string& client, Clock::time_point now) {
  if (!enabled()) return std::nullopt;
  std::lock_guard lock(mutex_);
  if (buckets_.size() > 100000) {
    // Forget full buckets so a scan of many addresses cannot grow the table without bound.
    std::erase_if(buckets_, [&](const auto& item) {
      return item.second.tokens +
                 std::chrono::duration<double>(now - item.second.last).count() * rate_ >=
             burst_;
    });
  }
  auto [it, inserted] = buckets_.try_emplace(client, Bucket{burst_, now});
  Bucket& bucket = it->second;
  const double elapsed = std::chrono::duration<double>(now - bucket.last).count();
  bucket.tokens = std::min(burst_, bucket.tokens + elapsed * rate_);
  bucket.last = now;
  if (bucket.tokens >= 1.0) {
    bucket.tokens -= 1.0;
    return std::nullopt;
  }
  return std::max(1, static_cast<int>(std::ceil((1.0 - bucket.tokens) / rate_)));
}

}  // namespace ddrive::server
