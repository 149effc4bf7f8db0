// Per-client token buckets: `rate` requests per second with bursts up to `burst`.
#pragma once

#include <chrono>
#include <mutex>
#include <optional>
#include <string>
#include <unordered_map>

namespace ddrive::server {

class RateLimiter {
 public:
  using Clock = std::chrono::steady_clock;

  RateLimiter(double rate, double burst) : rate_(rate), burst_(burst) {}

  // Takes one token for `client`; when none is left, the seconds until one is (Retry-After).
  std::optional<int> acquire(const std::string& client, Clock::time_point now = Clock::now());
  bool enabled() const { return rate_ > 0.0; }

 private:
  struct Bucket {
    double tokens;
    Clock::time_point last;
  };
  const double rate_;   // [tokens/s]
  const double burst_;  // [tokens]
  std::mutex mutex_;
  std::unordered_map<std::string, Bucket> buckets_;
};

}  // namespace ddrive::server
