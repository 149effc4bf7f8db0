// One control step as recorded and streamed, and why a run stopped.
#pragma once

#include <array>
#include <optional>
#include <string_view>

#include "ddrive/core/types.h"

namespace ddrive {

// The names are the contract shared by the REST API, the WebSocket streams and the CSV export.
struct Frame {
  long step = 0;
  double t = 0.0;                // [s]
  double x = 0.0;                // [m], the pose the controller used (measured)
  double y = 0.0;                // [m]
  double theta = 0.0;            // [rad]
  double x_ref = 0.0;            // [m]
  double y_ref = 0.0;            // [m]
  double theta_ref = 0.0;        // [rad]
  double error = 0.0;            // [m], from the true pose to the reference or current waypoint
  double v = 0.0;                // [m/s], commanded
  double omega = 0.0;            // [rad/s], commanded
  double omega_left = 0.0;       // [rad/s], commanded
  double omega_right = 0.0;      // [rad/s], commanded
  int cmd_left = 0;              // [counts], in [-255, 255]
  int cmd_right = 0;             // [counts]
  bool saturated = false;        // a wheel command was capped (constrained plant only)
  int waypoint = -1;             // index of the waypoint being tracked, -1 for trajectories
  Gain k = Gain::Zero();         // the step's LQR gain
  double spectral_radius = 0.0;  // of A - B K
  // Wheel speeds that moved the robot into this step's pose: the simulated plant's (stalled
  // and capped under constraints), its encoders' on the realistic plant, or a real robot's.
  double measured_left = 0.0;   // [rad/s]
  double measured_right = 0.0;  // [rad/s]
  double tau = 0.0;             // [s], the reference curve's own time (t without time scaling)
  // Where the robot truly was, when that differs from what the controller measured (the
  // realistic plant): x_true, y_true, theta_true [m, m, rad].
  std::optional<Pose> true_pose;
  // Under the MPC law (control.law "mpc"): the step's QP iterations, and whether the QP missed
  // its bound or its answer was not finite, so that the LQR law (with the configured
  // allocation) gave the command: mpc_iterations, mpc_fallback.
  struct Mpc {
    static constexpr int kMaxPathPoints = 8;  // 64 B in every frame kept in a window
    int iterations = 0;
    bool fallback = false;
    // The plan's path ahead, for drawing: the positions [m] the planned wheel speeds lead to
    // (mpc.h, MpcPlanPath), every `stride`-th step of the horizon and its last; none on a
    // fallback step. mpc_path, JSON only.
    int path_points = 0;
    std::array<std::array<float, 2>, kMaxPathPoints> path{};
  };
  std::optional<Mpc> mpc;
  // When the session runs the robot's twin: the twin's pose for this step (before it is put
  // back on the measured pose) and twin_error, the distance [m] from the measured pose to it:
  // x_twin, y_twin, theta_twin, twin_error.
  struct Twin {
    Pose pose;
    double error = 0.0;  // [m]
  };
  std::optional<Twin> twin;
};

enum class StopReason { kNone, kDuration, kReached, kFault };
std::string_view stop_reason_name(StopReason reason);

}  // namespace ddrive
