// When a robot sent a line, on this server's clock, from the line's own stamp (t_ms, the
// robot's clock). Silence is measured from there: measured from the reading, any time the line
// waited (in the robot's queue, the socket, or for this server's thread) would be added to the
// encoder timeout.
#pragma once

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <optional>

namespace ddrive::robot {

class LinkClock {
 public:
  using Clock = std::chrono::steady_clock;

  // The estimate of (arrival - t_ms) may rise by 1/kDriftDivisor of the time since the last
  // line: a robot clock that slow is still read as on time. Hobby boards' ceramic resonators are
  // within 0.5 %; 5 % leaves them a margin of ten, and lets a wait of 0.35 s raise the estimate
  // by at most 17.5 ms, well inside the encoder timeout.
  static constexpr Clock::rep kDriftDivisor = 20;  // 1 / (allowed drift): 5 %

  // When the line stamped `t_ms` [ms, the robot's clock] that arrived at `now` was sent; never
  // after `now`. The least delay seen is taken as the link's own (loopback, a UART's bytes).
  Clock::time_point sent(std::int64_t t_ms, Clock::time_point now) noexcept {
    const Clock::duration stamp =
        std::chrono::duration_cast<Clock::duration>(std::chrono::milliseconds(t_ms));
    const Clock::duration offset = now.time_since_epoch() - stamp;
    if (!offset_) {
      offset_ = offset;
    } else {
      const Clock::duration allowed = *offset_ + (now - offset_at_) / kDriftDivisor;
      offset_ = std::min(allowed, offset);
    }
    offset_at_ = now;
    return std::min(Clock::time_point(stamp) + *offset_, now);
  }

  // A new link may be a restarted robot, its clock from zero.
  void reset() noexcept { offset_.reset(); }

 private:
  std::optional<Clock::duration> offset_;
  Clock::time_point offset_at_{};
};

}  // namespace ddrive::robot
