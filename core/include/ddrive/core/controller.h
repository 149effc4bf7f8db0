// The control law of one run (Controller) and the figures it keeps of the run (RunMetrics). It
// serves a simulated robot (simulation.h) and a real one (the server's sessions) alike.
#pragma once

#include <memory>
#include <optional>

#include "ddrive/core/config.h"
#include "ddrive/core/feasibility.h"
#include "ddrive/core/frame.h"
#include "ddrive/core/trackers.h"

namespace ddrive {

struct RunMetrics {
  long steps = 0;
  double mean_error = 0.0;           // [m]
  double rms_error = 0.0;            // [m]
  double max_error = 0.0;            // [m]
  double mean_error_after_2s = 0.0;  // [m], over t >= 2 s (0 when the run is shorter)
  double final_error = 0.0;          // [m]
  double saturated_fraction = 0.0;   // of the steps
  double effort = 0.0;               // [SI], mean of V^2 + omega^2 over the commanded steps
  double smoothness = 0.0;           // [rad/s^2], mean |omega[k] - omega[k-1]| / dt
  // Path mode: the RMS distance [m] from the robot to the polyline of the waypoints (the
  // segments into and out of the waypoint tracked), over the steps before the goal.
  std::optional<double> path_deviation_rms;
  int waypoints_reached = 0;  // path: waypoints; point: 1 when reached
  int waypoint_count = 0;
  // [s], when the point or last waypoint was reached, or a time-scaled reference's tau
  // reached the duration
  std::optional<double> time_to_finish;
  StopReason stop_reason = StopReason::kNone;
  // Under the MPC law: the steps whose QP did not converge, commanded by the LQR law instead.
  long mpc_fallbacks = 0;
  // With the robot's twin (a robot-bound session): the mean and the largest twin_error [m].
  std::optional<double> twin_error_mean;
  std::optional<double> twin_error_max;
};

// Accumulates RunMetrics frame by frame.
class MetricsAccumulator {
 public:
  explicit MetricsAccumulator(double dt) : dt_(dt) {}

  // A step's frame; `commanded` when it carries a command (not the zero of the step that
  // reaches the goal), which is what effort and smoothness measure; the distance to the
  // path's polyline [m] in path mode.
  void add(const Frame& frame, bool commanded, std::optional<double> path_deviation);
  RunMetrics finish(StopReason reason, const TrackerProgress& progress,
                    std::optional<double> time_to_finish) const;

 private:
  double dt_;  // [s]
  long steps_ = 0;
  long saturated_ = 0;
  long mpc_fallbacks_ = 0;
  long late_steps_ = 0;
  long commanded_ = 0;
  double error_sum_ = 0.0;
  double squared_error_sum_ = 0.0;
  double late_error_sum_ = 0.0;
  double max_error_ = 0.0;
  double final_error_ = 0.0;
  double effort_sum_ = 0.0;
  double omega_change_sum_ = 0.0;
  long path_steps_ = 0;
  double squared_deviation_sum_ = 0.0;
  std::optional<double> last_omega_;  // [rad/s]
};

// The control law of one run: the configured tracker and the motor map. It turns a measured
// pose into a frame holding the command, whatever the robot is (simulated or real).
class Controller {
 public:
  // @throws ConfigError for a config validate() rejects.
  explicit Controller(const RunConfig& config);

  // The control step k = step() for the measured pose, and the true pose when the plant
  // knows it apart (the frame's error and the metrics are taken on it). Never throws. When
  // the pose or the command is not finite the frame's command is zero and faulted() turns
  // true; when the point or the last waypoint is reached the command is zero and finished()
  // turns true.
  Frame update(const Pose& pose, const std::optional<Pose>& true_pose = std::nullopt) noexcept;

  long step() const { return step_; }
  // duration / dt, rounded; with time scaling, the steps until tau reaches the duration; and
  // the steps the reference has waited so far (the start's turn in place, AlignConfig).
  long total_steps() const { return total_steps_ + held_steps_; }
  bool finished() const { return finished_at_.has_value(); }
  bool faulted() const { return faulted_; }
  bool out_of_time() const { return step_ >= total_steps(); }
  StopReason stop_reason() const;
  RunMetrics metrics() const;
  const RunConfig& config() const { return config_; }

 private:
  RunConfig config_;
  ReferenceTiming timing_;
  WheelLimits limits_;  // of the motor map, for the allocation
  std::unique_ptr<Tracker> tracker_;
  long step_ = 0;        // of the clock, t = step_ dt
  long held_steps_ = 0;  // the reference waited; its step is step_ - held_steps_
  long total_steps_;
  bool faulted_ = false;
  std::optional<double> finished_at_;
  Gain last_gain_ = Gain::Zero();
  double last_spectral_radius_ = 0.0;
  MetricsAccumulator metrics_;
};

}  // namespace ddrive
