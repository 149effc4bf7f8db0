#include "ddrive/core/speed_profile.h"

#include <cmath>
#include <cstddef>

namespace ddrive {
namespace {

// The forward and the backward pass, with the length of piece i from `length(i)`.
template <class Length>
void accelerate_and_brake(std::vector<double>& speed, double max_accel, Length length) noexcept {
  if (speed.empty()) return;
  const double two_a = 2.0 * max_accel;
  const std::size_t samples = speed.size();
  for (std::size_t i = 1; i < samples; ++i) {
    speed[i] = std::min(speed[i], std::sqrt(speed[i - 1] * speed[i - 1] + two_a * length(i - 1)));
  }
  for (std::size_t i = samples - 1; i-- > 0;) {
    speed[i] = std::min(speed[i], std::sqrt(speed[i + 1] * speed[i + 1] + two_a * length(i)));
  }
}

}  // namespace

double wheel_limited_scale(const WheelLimits& limits, double margin, const WheelSpeeds& demand,
                           double unit, double cap) noexcept {
  double scale = cap;
  for (int wheel = 0; wheel < 2; ++wheel) {  // left, right
    const double wheel_demand = wheel == 0 ? demand.left : demand.right;
    const double allowed = margin * limits.of(wheel, wheel_demand) * unit;
    if (std::abs(wheel_demand) * scale > allowed) scale = allowed / std::abs(wheel_demand);
  }
  return scale;
}

void limit_acceleration(std::vector<double>& speed, std::span<const double> piece_length,
                        double max_accel) noexcept {
  accelerate_and_brake(speed, max_accel, [piece_length](std::size_t i) { return piece_length[i]; });
}

void limit_acceleration(std::vector<double>& speed, double piece_length,
                        double max_accel) noexcept {
  accelerate_and_brake(speed, max_accel, [piece_length](std::size_t) { return piece_length; });
}

}  // namespace ddrive
