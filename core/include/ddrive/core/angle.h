// Angle helpers: every angle in the controller is kept in [-pi, pi] (report §4.1).
#pragma once

#include <cmath>
#include <numbers>

namespace ddrive {

inline constexpr double kPi = std::numbers::pi;

// Wraps `angle` [rad] into [-pi, pi]. Non-finite input stays non-finite.
inline double wrap_angle(double angle) {
  if (angle >= -kPi && angle <= kPi) return angle;
  double wrapped = std::remainder(angle, 2.0 * kPi);  // in [-pi, pi]
  return wrapped;
}

// Folds an angle difference [rad] into [-pi/2, pi/2]: the change of a line's direction,
// which ignores a reversal of the direction of travel along it.
inline double fold_half_turn(double angle) {
  double folded = std::remainder(angle, kPi);  // in [-pi/2, pi/2]
  return folded;
}

}  // namespace ddrive
