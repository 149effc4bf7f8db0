// The kinematic unicycle model of a differential-drive robot (report §2 and §4.3).
#pragma once

#include "ddrive/core/types.h"

namespace ddrive {

// The discrete nonlinear step with a zero-order hold over `dt` [s]:
//   x[k+1] = x[k] + V cos(theta[k]) dt
//   y[k+1] = y[k] + V sin(theta[k]) dt
//   theta[k+1] = wrap(theta[k] + omega dt)
Pose step_unicycle(const Pose& pose, const UnicycleInput& input, double dt);

// Dead reckoning over one interval in which the wheels turned by `d_left` and `d_right` [rad]
// (from encoders), with the midpoint heading, second-order accurate for arcs:
//   ds = r (d_L + d_R) / 2,  dtheta = r (d_R - d_L) / (2 R)
//   x += ds cos(theta + dtheta / 2),  y += ds sin(theta + dtheta / 2),  theta = wrap(theta +
//   dtheta)
Pose integrate_odometry(const Pose& pose, double d_left, double d_right,
                        const RobotGeometry& geometry);

// The exact motion along the arc the chassis centre follows when the wheels cover
// `s_left` and `s_right` [m] with a constant ratio (a straight line when they are equal):
//   ds = (s_L + s_R) / 2,  dtheta = (s_R - s_L) / (2 R)
//   x += ds sinc(dtheta / 2) cos(theta + dtheta / 2),  y likewise with sin
Pose integrate_arc(const Pose& pose, double s_left, double s_right, double half_track);

// Unicycle -> wheel speeds (report §4.3):
//   omega_R = V/r + R omega / r,  omega_L = V/r - R omega / r
WheelSpeeds to_wheel_speeds(const UnicycleInput& input, const RobotGeometry& geometry);

// Wheel speeds -> unicycle (report §2):
//   V = r (omega_L + omega_R) / 2,  omega = r (omega_R - omega_L) / (2 R)
UnicycleInput to_unicycle(const WheelSpeeds& wheels, const RobotGeometry& geometry);

}  // namespace ddrive
