#include "ddrive/core/model.h"

#include <cmath>

#include "ddrive/core/angle.h"

namespace ddrive {

Pose step_unicycle(const Pose& pose, const UnicycleInput& input, double dt) {
  return Pose{pose.x + input.v * std::cos(pose.theta) * dt,
              pose.y + input.v * std::sin(pose.theta) * dt,
              wrap_angle(pose.theta + input.omega * dt)};
}

Pose integrate_odometry(const Pose& pose, double d_left, double d_right,
                        const RobotGeometry& geometry) {
  const double r = geometry.wheel_radius;
  const double ds = r * (d_left + d_right) / 2.0;
  const double dtheta = r * (d_right - d_left) / (2.0 * geometry.half_track);
  const double heading = pose.theta + dtheta / 2.0;
  return Pose{pose.x + ds * std::cos(heading), pose.y + ds * std::sin(heading),
              wrap_angle(pose.theta + dtheta)};
}

Pose integrate_arc(const Pose& pose, double s_left, double s_right, double half_track) {
  const double ds = 0.5 * (s_left + s_right);
  const double dtheta = (s_right - s_left) / (2.0 * half_track);
  const double half = 0.5 * dtheta;
  // The chord of an arc of length ds turning by dtheta is ds sin(dtheta/2) / (dtheta/2).
  const double chord =
      std::abs(half) < 1e-6 ? ds * (1.0 - half * half / 6.0) : ds * std::sin(half) / half;
  const double heading = pose.theta + half;
  return Pose{pose.x + chord * std::cos(heading), pose.y + chord * std::sin(heading),
              wrap_angle(pose.theta + dtheta)};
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
