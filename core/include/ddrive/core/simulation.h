// A tracker driving a simulated robot, one frame per control step.
#pragma once

#include <optional>
#include <string_view>
#include <variant>
#include <vector>

#include "ddrive/core/config.h"
#include "ddrive/core/trackers.h"

namespace ddrive {

// One control step as recorded and streamed. The names are the contract shared by the
// REST API, the WebSocket streams and the CSV export.
struct Frame {
  long step = 0;
  double t = 0.0;                // [s]
  double x = 0.0;                // [m]
  double y = 0.0;                // [m]
  double theta = 0.0;            // [rad]
  double x_ref = 0.0;            // [m]
  double y_ref = 0.0;            // [m]
  double theta_ref = 0.0;        // [rad]
  double error = 0.0;            // [m], distance to the reference or the current waypoint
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
  // and capped under constraints), or a real robot's from its encoders.
  double measured_left = 0.0;   // [rad/s]
  double measured_right = 0.0;  // [rad/s]
};

enum class StopReason { kNone, kDuration, kReached, kFault };
std::string_view stop_reason_name(StopReason reason);

struct RunMetrics {
  long steps = 0;
  double mean_error = 0.0;           // [m]
  double max_error = 0.0;            // [m]
  double mean_error_after_2s = 0.0;  // [m], over t >= 2 s (0 when the run is shorter)
  double final_error = 0.0;          // [m]
  double saturated_fraction = 0.0;   // of the steps
  int waypoints_reached = 0;         // path: waypoints; point: 1 when reached
  int waypoint_count = 0;
  std::optional<double> time_to_finish;  // [s], when the point or last waypoint was reached
  StopReason stop_reason = StopReason::kNone;
};

// Accumulates RunMetrics frame by frame.
class MetricsAccumulator {
 public:
  void add(const Frame& frame);
  RunMetrics finish(StopReason reason, int waypoints_reached, int waypoint_count,
                    std::optional<double> time_to_finish) const;

 private:
  long steps_ = 0;
  long saturated_ = 0;
  long late_steps_ = 0;
  double error_sum_ = 0.0;
  double late_error_sum_ = 0.0;
  double max_error_ = 0.0;
  double final_error_ = 0.0;
};

// The control law of one run: the configured tracker and the motor map. It turns a measured
// pose into a frame holding the command, whatever the robot is (simulated or real).
class Controller {
 public:
  // @throws ConfigError for a config validate() rejects.
  explicit Controller(const RunConfig& config);

  // The control step k = step() for the measured pose. Never throws. When the pose or the
  // command is not finite the frame's command is zero and faulted() turns true; when the
  // point or the last waypoint is reached the command is zero and finished() turns true.
  Frame update(const Pose& pose) noexcept;

  long step() const { return step_; }
  long total_steps() const { return total_steps_; }  // duration / dt, rounded
  bool finished() const { return finished_at_.has_value(); }
  bool faulted() const { return faulted_; }
  bool out_of_time() const { return step_ >= total_steps_; }
  StopReason stop_reason() const;
  RunMetrics metrics() const;
  const RunConfig& config() const { return config_; }

 private:
  RunConfig config_;
  std::variant<TrajectoryTracker, PathTracker> tracker_;
  long step_ = 0;
  long total_steps_;
  bool faulted_ = false;
  std::optional<double> finished_at_;
  Gain last_gain_ = Gain::Zero();
  double last_spectral_radius_ = 0.0;
  MetricsAccumulator metrics_;
};

// The constrained plant's response: the wheel speeds [rad/s] the commands actually produce.
WheelSpeeds constrained_wheel_speeds(const MotorModel& motor, int cmd_left, int cmd_right) noexcept;

// A controller driving a simulated robot: ideal (the unicycle takes u as it is) or constrained
// (u goes through the motor map to integer commands, stalls in the deadband, caps at +-255).
class Simulation {
 public:
  // @throws ConfigError for a config validate() rejects.
  explicit Simulation(const RunConfig& config);

  // Runs one control step and returns its frame, or nothing once the run has stopped
  // (duration over, point or last waypoint reached, numerical fault). Never throws and
  // never returns a frame with a non-finite value.
  std::optional<Frame> step() noexcept;

  bool stopped() const { return controller_.stop_reason() != StopReason::kNone; }
  StopReason stop_reason() const { return controller_.stop_reason(); }
  const Pose& pose() const { return pose_; }
  RunMetrics metrics() const { return controller_.metrics(); }
  const Controller& controller() const { return controller_; }

 private:
  Controller controller_;
  Pose pose_;
  WheelSpeeds wheels_;  // [rad/s], applied over the last step
};

// Runs a whole simulation and returns every frame.
std::vector<Frame> run_to_end(Simulation& simulation);

}  // namespace ddrive
