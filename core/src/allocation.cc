#include "ddrive/core/allocation.h"

#include <algorithm>
#include <cmath>

namespace ddrive {

Allocated allocate(const WheelSpeeds& demand, const WheelLimits& limits,
                   Allocation allocation) noexcept {
  const double limit_left = limits.of(0, demand.left);
  const double limit_right = limits.of(1, demand.right);
  Allocated out{demand, std::abs(demand.left) > limit_left || std::abs(demand.right) > limit_right};
  if (!out.limited || allocation == Allocation::kClip) return out;

  if (allocation == Allocation::kDesaturate) {
    const double f =
        std::min({1.0, limit_left / std::abs(demand.left), limit_right / std::abs(demand.right)});
    out.wheels = WheelSpeeds{f * demand.left, f * demand.right};
    return out;
  }

  // Turn first: right = m + d within [-limit_R reverse, limit_R forward], left = m - d within
  // [-limit_L reverse, limit_L forward].
  const double m = 0.5 * (demand.left + demand.right);
  const double d = 0.5 * (demand.right - demand.left);
  const double low = std::max(-limits.right_reverse - d, -limits.left_reverse + d);
  const double high = std::min(limits.right_forward - d, limits.left_forward + d);
  if (low <= high) {
    const double kept = std::clamp(m, low, high);
    out.wheels = WheelSpeeds{kept - d, kept + d};
    return out;
  }
  // Even turning in place asks too much: turn in place as fast as both wheels allow.
  const double f = std::min(limits.of(1, d) / std::abs(d), limits.of(0, -d) / std::abs(d));
  out.wheels = WheelSpeeds{-f * d, f * d};
  return out;
}

}  // namespace ddrive
