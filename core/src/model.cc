#include "ddrive/core/model.h"

#include <cmath>

#include "ddrive/core/angle.h"

namespace ddrive {

Pose step_unicycle(const Pose& pose, const UnicycleInput& input, double dt) {
  return Pose{pose.x + input.v * std::cos(pose.theta) * dt,
              pose.y + input.v * std::sin(pose.theta) * dt,
              wrap_angle(pose.theta + input.omega * dt)};
}

WheelSpeeds to_wheel_speeds(const UnicycleInput& input, const RobotGeometry& geometry) {
  const double forward = input.v / geometry.wheel_radius;                         // V / r
  const double turn = geometry.half_track * input.omega / geometry.wheel_radius;  // R omega / r
  return WheelSpeeds{forward - turn, forward + turn};
}

UnicycleInput to_unicycle(const WheelSpeeds& wheels, const RobotGeometry& geometry) {
  const double r = geometry.wheel_radius;
  return UnicycleInput{0.5 * r * (wheels.left + wheels.right),
                       r * (wheels.right - wheels.left) / (2.0 * geometry.half_track)};
}

}  // namespace ddrive
