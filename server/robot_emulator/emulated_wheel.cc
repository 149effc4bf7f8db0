#include "ddrive/emulator/emulated_wheel.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace ddrive::emulator {

EmulatedWheel::EmulatedWheel(const WheelPhysics& physics, std::uint64_t seed)
    : physics_(physics), random_(seed) {}

void EmulatedWheel::set_command(int counts) {
  command_ = std::clamp(counts, -kMaxCommand, kMaxCommand);
  target_ = to_speed(physics_.motor, command_);
}

void EmulatedWheel::advance(double dt) {
  if (dt <= 0.0) return;
  if (stalled_) {
    speed_ = 0.0;
    return;
  }
  double target = target_ * battery_;
  if (target != 0.0 && physics_.noise > 0.0) target += physics_.noise * normal_(random_);
  // Exact solution of the lag over dt with a constant target: speed relaxes exponentially.
  const double tau = std::max(physics_.time_constant, 1e-6);
  const double decay = std::exp(-dt / tau);
  angle_ += target * dt + (speed_ - target) * tau * (1.0 - decay);
  speed_ = target + (speed_ - target) * decay;
  if (target == 0.0 && std::abs(speed_) < 1e-6) speed_ = 0.0;
  if (target_ != 0.0) {
    battery_ = std::max(physics_.min_battery, battery_ - physics_.battery_sag * dt / 3600.0);
  }
}

std::int64_t EmulatedWheel::ticks() const {
  const double ticks_per_rad =
      static_cast<double>(physics_.ticks_per_rev) / (2.0 * std::numbers::pi);
  return static_cast<std::int64_t>(std::floor(angle_ * ticks_per_rad));
}

}  // namespace ddrive::emulator
