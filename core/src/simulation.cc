#include "ddrive/core/simulation.h"

#include <cmath>

#include "ddrive/core/model.h"

namespace ddrive {
namespace {

constexpr double kLateErrorStart = 2.0;  // [s], where "mean error after the start" begins

std::variant<TrajectoryTracker, PathTracker> make_tracker(const RunConfig& config) {
  if (config.mode == Mode::kPath) {
    return PathTracker(config.path.waypoints, config.path.speed, config.q, config.r, config.dt,
                       config.tolerance);
  }
  return TrajectoryTracker(config.trajectory, config.q, config.r, config.dt, config.tolerance);
}

const RunConfig& validated(const RunConfig& config) {
  validate(config);
  return config;
}

bool finite(const Pose& pose) {
  return std::isfinite(pose.x) && std::isfinite(pose.y) && std::isfinite(pose.theta);
}

}  // namespace

std::string_view stop_reason_name(StopReason reason) {
  switch (reason) {
    case StopReason::kNone:
      return "none";
    case StopReason::kDuration:
      return "duration";
    case StopReason::kReached:
      return "reached";
    case StopReason::kFault:
      return "fault";
  }
  return "none";
}

void MetricsAccumulator::add(const Frame& frame) {
  ++steps_;
  error_sum_ += frame.error;
  max_error_ = std::max(max_error_, frame.error);
  final_error_ = frame.error;
  if (frame.saturated) ++saturated_;
  if (frame.t >= kLateErrorStart - 1e-9) {
    ++late_steps_;
    late_error_sum_ += frame.error;
  }
}

RunMetrics MetricsAccumulator::finish(StopReason reason, int waypoints_reached, int waypoint_count,
                                      std::optional<double> time_to_finish) const {
  RunMetrics metrics;
  metrics.steps = steps_;
  const double steps = static_cast<double>(std::max(steps_, 1L));
  metrics.mean_error = error_sum_ / steps;
  metrics.max_error = max_error_;
  metrics.mean_error_after_2s =
      late_steps_ > 0 ? late_error_sum_ / static_cast<double>(late_steps_) : 0.0;
  metrics.final_error = final_error_;
  metrics.saturated_fraction = static_cast<double>(saturated_) / steps;
  metrics.waypoints_reached = waypoints_reached;
  metrics.waypoint_count = waypoint_count;
  metrics.time_to_finish = time_to_finish;
  metrics.stop_reason = reason;
  return metrics;
}

Controller::Controller(const RunConfig& config)
    : config_(validated(config)),
      tracker_(make_tracker(config_)),
      total_steps_(std::max(1L, std::lround(config_.duration / config_.dt))) {}

StopReason Controller::stop_reason() const {
  if (faulted_) return StopReason::kFault;
  if (finished()) return StopReason::kReached;
  if (out_of_time()) return StopReason::kDuration;
  return StopReason::kNone;
}

Frame Controller::update(const Pose& pose) noexcept {
  Frame frame;
  frame.step = step_;
  frame.t = static_cast<double>(step_) * config_.dt;
  if (stop_reason() != StopReason::kNone) return frame;  // zero command once stopped
  if (!finite(pose)) {
    faulted_ = true;
    return frame;
  }
  frame.x = pose.x;
  frame.y = pose.y;
  frame.theta = pose.theta;

  const ControlStep control = std::visit(
      [&](auto& tracker) {
        if constexpr (std::is_same_v<std::decay_t<decltype(tracker)>, PathTracker>) {
          return tracker.update(pose);
        } else {
          return tracker.update(step_, pose);
        }
      },
      tracker_);

  frame.x_ref = control.desired.x;
  frame.y_ref = control.desired.y;
  frame.theta_ref = control.desired.theta;
  frame.error = control.distance;
  frame.waypoint = control.waypoint;
  if (control.done) {
    // No gain is solved once there: the frame keeps the last one so plots stay continuous.
    frame.k = last_gain_;
    frame.spectral_radius = last_spectral_radius_;
    finished_at_ = frame.t;
  } else {
    frame.k = control.lqr.k;
    frame.spectral_radius = control.lqr.spectral_radius;
    const UnicycleInput& u = control.command;
    const WheelSpeeds wheels = to_wheel_speeds(u, config_.robot);
    if (!std::isfinite(u.v) || !std::isfinite(u.omega) || !std::isfinite(wheels.left) ||
        !std::isfinite(wheels.right) || !control.lqr.k.allFinite()) {
      faulted_ = true;
      frame.k.setZero();
      frame.spectral_radius = 0.0;
      return frame;
    }
    frame.v = u.v;
    frame.omega = u.omega;
    frame.omega_left = wheels.left;
    frame.omega_right = wheels.right;
    const WheelCommand left = to_command(config_.constraints.motor.left, wheels.left);
    const WheelCommand right = to_command(config_.constraints.motor.right, wheels.right);
    frame.cmd_left = left.counts;
    frame.cmd_right = right.counts;
    frame.saturated = config_.constraints.enabled && (left.saturated || right.saturated);
    last_gain_ = frame.k;
    last_spectral_radius_ = frame.spectral_radius;
  }
  metrics_.add(frame);
  ++step_;
  return frame;
}

RunMetrics Controller::metrics() const {
  int reached = 0;
  int count = 0;
  if (const auto* path = std::get_if<PathTracker>(&tracker_)) {
    reached = path->reached();
    count = path->waypoint_count();
  } else if (std::get<TrajectoryTracker>(tracker_).is_point()) {
    reached = finished() ? 1 : 0;
    count = 1;
  }
  return metrics_.finish(stop_reason(), reached, count, finished_at_);
}

WheelSpeeds constrained_wheel_speeds(const MotorModel& motor, int cmd_left,
                                     int cmd_right) noexcept {
  return WheelSpeeds{to_speed(motor.left, cmd_left), to_speed(motor.right, cmd_right)};
}

Simulation::Simulation(const RunConfig& config)
    : controller_(config), pose_(controller_.config().initial_pose) {}

std::optional<Frame> Simulation::step() noexcept {
  if (stopped()) return std::nullopt;
  Frame frame = controller_.update(pose_);
  if (controller_.faulted()) return std::nullopt;
  frame.measured_left = wheels_.left;
  frame.measured_right = wheels_.right;
  const RunConfig& config = controller_.config();
  UnicycleInput applied{frame.v, frame.omega};
  wheels_ = WheelSpeeds{frame.omega_left, frame.omega_right};
  if (config.constraints.enabled) {
    wheels_ = constrained_wheel_speeds(config.constraints.motor, frame.cmd_left, frame.cmd_right);
    applied = to_unicycle(wheels_, config.robot);
  }
  pose_ = step_unicycle(pose_, applied, config.dt);
  return frame;
}

std::vector<Frame> run_to_end(Simulation& simulation) {
  std::vector<Frame> frames;
  frames.reserve(static_cast<std::size_t>(simulation.controller().total_steps()));
  while (std::optional<Frame> frame = simulation.step()) frames.push_back(*frame);
  return frames;
}

}  // namespace ddrive
