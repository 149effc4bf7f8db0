#include "ddrive/core/motor_map.h"

#include <cmath>
#include <sstream>

namespace ddrive {

WheelCommand to_command(const WheelMotor& motor, double omega) noexcept {
  if (omega == 0.0 || !std::isfinite(omega)) return WheelCommand{0, false};
  const MotorDirection& direction = omega > 0.0 ? motor.forward : motor.reverse;
  const double sign = omega > 0.0 ? 1.0 : -1.0;
  // n = round(omega * slope + sign(omega) * L): with slope = (255 - L) / omega_255 this maps
  // omega_255 to 255 and the smallest speed to just past the deadband.
  const double counts = std::round(omega * direction.slope + sign * direction.deadband);
  if (std::abs(counts) > kMaxCommand) {
    return WheelCommand{omega > 0.0 ? kMaxCommand : -kMaxCommand, true};
  }
  return WheelCommand{static_cast<int>(counts), false};
}

double to_speed(const WheelMotor& motor, int counts) noexcept {
  if (counts == 0) return 0.0;
  const MotorDirection& direction = counts > 0 ? motor.forward : motor.reverse;
  const double magnitude = std::abs(static_cast<double>(counts));
  if (magnitude <= direction.deadband) return 0.0;  // stalls
  const double sign = counts > 0 ? 1.0 : -1.0;
  return sign * (magnitude - direction.deadband) / direction.slope;
}

WheelSpeeds constrained_wheel_speeds(const MotorModel& motor, int cmd_left,
                                     int cmd_right) noexcept {
  return WheelSpeeds{to_speed(motor.left, cmd_left), to_speed(motor.right, cmd_right)};
}

std::optional<MotorDirectionProblem> check_motor_direction(const MotorDirection& direction) {
  std::ostringstream message;
  if (!std::isfinite(direction.slope) || direction.slope <= 0.0) {
    message << "slope must be positive [counts per rad/s], got " << direction.slope;
    return MotorDirectionProblem{"slope", message.str()};
  }
  if (!std::isfinite(direction.deadband) || direction.deadband < 0.0 ||
      direction.deadband >= kMaxCommand) {
    message << "deadband must be in [0, 255) [counts], got " << direction.deadband;
    return MotorDirectionProblem{"deadband", message.str()};
  }
  return std::nullopt;
}

}  // namespace ddrive
