// Wheel commands beyond the motors' limits, brought back within them (constraints on).
#pragma once

#include "ddrive/core/config.h"
#include "ddrive/core/feasibility.h"

namespace ddrive {

struct Allocated {
  WheelSpeeds wheels;    // [rad/s] within the limits (clip: as asked, the motor map caps them)
  bool limited = false;  // a wheel asked for more than its limit
};

// With the demand omega_L, omega_R [rad/s], its mean m = (omega_L + omega_R) / 2 (the forward
// part, V / r) and half difference d = (omega_R - omega_L) / 2 (the turn, R omega / r):
// - clip: unchanged; each wheel is capped alone by the motor map, which bends the path.
// - desaturate: both scaled by f = min(1, limit_L / |omega_L|, limit_R / |omega_R|), which keeps
//   omega_R / omega_L, so the curvature omega / V (WPILib's DifferentialDriveWheelSpeeds::
//   desaturate, with limits per wheel and direction).
// - turn_first: d kept and m brought to the nearest value within both wheels' limits (the
//   forward speed shed first); when no m fits, m = 0 and d scaled to fit.
// Limits are per wheel and direction (WheelLimits::of). Never throws.
Allocated allocate(const WheelSpeeds& demand, const WheelLimits& limits,
                   Allocation allocation) noexcept;

}  // namespace ddrive
