// Basic quantities of the unicycle model (report §2). SI units throughout.
#pragma once

#include <Eigen/Core>

namespace ddrive {

// Error state e = q - q_d and pose q = [x, y, theta].
using State = Eigen::Vector3d;
// Unicycle input u = [V, omega].
using Input = Eigen::Vector2d;
// A[k], 3x3.
using StateMatrix = Eigen::Matrix3d;
// B[k], 3x2.
using InputMatrix = Eigen::Matrix<double, 3, 2>;
// R, 2x2.
using InputWeight = Eigen::Matrix2d;
// K, 2x3, with u = -K e.
using Gain = Eigen::Matrix<double, 2, 3>;

struct Pose {
  double x = 0.0;      // [m]
  double y = 0.0;      // [m]
  double theta = 0.0;  // [rad], counter-clockwise from +x, in [-pi, pi]
};

struct UnicycleInput {
  double v = 0.0;      // [m/s], forward speed of the chassis centre
  double omega = 0.0;  // [rad/s], counter-clockwise yaw rate
};

struct WheelSpeeds {
  double left = 0.0;   // [rad/s]
  double right = 0.0;  // [rad/s]
};

struct RobotGeometry {
  double wheel_radius = 0.0325;  // [m], report §5.2: 65 mm wheel diameter
  double half_track = 0.063;     // [m], report §5.2: 126 mm chassis width
};

}  // namespace ddrive
