// The kinematic unicycle model of a differential-drive robot (report §2 and §4.3).
#pragma once

#include "ddrive/core/types.h"

namespace ddrive {

// The discrete nonlinear step with a zero-order hold over `dt` [s]:
//   x[k+1] = x[k] + V cos(theta[k]) dt
//   y[k+1] = y[k] + V sin(theta[k]) dt
//   theta[k+1] = wrap(theta[k] + omega dt)
Pose step_unicycle(const Pose& pose, const UnicycleInput& input, double dt);

// Unicycle -> wheel speeds (report §4.3):
//   omega_R = V/r + R omega / r,  omega_L = V/r - R omega / r
WheelSpeeds to_wheel_speeds(const UnicycleInput& input, const RobotGeometry& geometry);

// Wheel speeds -> unicycle (report §2):
//   V = r (omega_L + omega_R) / 2,  omega = r (omega_R - omega_L) / (2 R)
UnicycleInput to_unicycle(const WheelSpeeds& wheels, const RobotGeometry& geometry);

}  // namespace ddrive
