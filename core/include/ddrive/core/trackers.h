// The trajectory tracker (report §4.1) and the path tracker (report §4.2).
#pragma once

#include <vector>

#include "ddrive/core/config.h"
#include "ddrive/core/lqr.h"
#include "ddrive/core/reference.h"

namespace ddrive {

// What a tracker decides at one control step.
struct ControlStep {
  UnicycleInput command;  // u = -K e + u_d
  Pose desired;           // q_d (or the current waypoint with theta_d towards it)
  State error;            // e = q - q_d, angle wrapped; what multiplies K
  double distance = 0.0;  // [m] to the reference point or current waypoint
  int waypoint = -1;      // index of the waypoint being tracked, -1 for trajectories
  bool done = false;      // the point or the last waypoint is reached: command is zero
  bool reversed = false;  // the tracker chose to drive backwards (trajectory only)
  LqrSolution lqr;
};

// GetInput (report §4.1): when theta_d is more than pi/2 from theta, driving backwards is
// shorter: theta_d turns by pi and V_d changes sign. Returns true when it flipped.
bool choose_direction(double theta, double& theta_d, double& v_d) noexcept;

class TrajectoryTracker {
 public:
  // @throws std::invalid_argument for weights LqrSolver rejects.
  TrajectoryTracker(const TrajectoryConfig& reference, const StateMatrix& q, const InputWeight& r,
                    double dt, double tolerance);

  // The control at step k for the measured pose. A moving reference:
  //   e = q - q_d (angle wrapped), u = -K e + [V_d, omega_d].
  // A constant point: V_d = point_speed, omega_d = 0, theta_d towards the point, and the
  // tracker steers its heading as the path tracker does, e = [0, 0, theta - theta_d].
  ControlStep update(long step, const Pose& pose) noexcept;

  bool is_point() const { return reference_.is_point(); }

 private:
  TrajectoryReference reference_;
  LqrSolver solver_;
  double point_speed_;  // [m/s]
  double tolerance_;    // [m]
};

class PathTracker {
 public:
  // @throws std::invalid_argument for weights LqrSolver rejects.
  PathTracker(std::vector<Waypoint> waypoints, double speed, const StateMatrix& q,
              const InputWeight& r, double dt, double tolerance);

  // theta_d = atan2(y_d - y, x_d - x) towards the current waypoint, e = [0, 0, theta - theta_d],
  // u = -K e + [V_d, 0]; the next waypoint once within the tolerance, done after the last.
  ControlStep update(const Pose& pose) noexcept;

  int reached() const { return next_; }  // waypoints reached so far
  int waypoint_count() const { return static_cast<int>(waypoints_.size()); }

 private:
  std::vector<Waypoint> waypoints_;
  LqrSolver solver_;
  double speed_;      // [m/s]
  double tolerance_;  // [m]
  int next_ = 0;      // index of the waypoint being tracked
};

}  // namespace ddrive
