// The map between wheel speeds and the robots' integer wheel commands (report §4.3).
#pragma once

#include <optional>
#include <string>
#include <string_view>

#include "ddrive/core/types.h"

namespace ddrive {

inline constexpr int kMaxCommand = 255;  // [counts]

// One wheel turning one way. The report's lab figures: slope 13, deadband 100, so
// 255 counts <-> (255 - 100) / 13 = 11.9 rad/s <-> 11.9 * 0.0325 = 0.388 m/s.
struct MotorDirection {
  double slope = 13.0;      // [counts per rad/s]
  double deadband = 100.0;  // L [counts]: the largest command that still stalls

  // omega_255 = (255 - L) / slope [rad/s]: the speed at full command.
  double omega_255() const { return (kMaxCommand - deadband) / slope; }
};

struct WheelMotor {
  MotorDirection forward;  // omega > 0
  MotorDirection reverse;  // omega < 0
};

struct MotorModel {
  WheelMotor left;
  WheelMotor right;
};

struct WheelCommand {
  int counts = 0;          // in [-255, 255]
  bool saturated = false;  // the uncapped command exceeded +-255
};

// n = round(omega * slope + sign(omega) * L), capped to +-255; omega = 0 gives 0.
// The slope and L are those of the direction omega asks for.
WheelCommand to_command(const WheelMotor& motor, double omega) noexcept;

// The constrained plant: |n| <= L stalls, otherwise the wheel turns at (n - sign(n) L) / slope.
double to_speed(const WheelMotor& motor, int counts) noexcept;

// The constrained plant's response: the wheel speeds [rad/s] the commands actually produce.
WheelSpeeds constrained_wheel_speeds(const MotorModel& motor, int cmd_left, int cmd_right) noexcept;

// What is wrong with a motor direction's parameters: the field ("slope" or "deadband") and
// the reason, which names the field too ("slope must be positive ...").
struct MotorDirectionProblem {
  std::string_view field;
  std::string reason;
};

// What is wrong with a motor direction (slope > 0, 0 <= L < 255, omega_255 > 0), if anything.
std::optional<MotorDirectionProblem> check_motor_direction(const MotorDirection& direction);

}  // namespace ddrive
