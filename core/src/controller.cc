#include "ddrive/core/controller.h"

#include <algorithm>
#include <cmath>

#include "ddrive/core/allocation.h"
#include "ddrive/core/model.h"
#include "ddrive/core/polyline.h"

namespace ddrive {
namespace {

constexpr double kLateErrorStart = 2.0;  // [s], where "mean error after the start" begins

const RunConfig& validated(const RunConfig& config) {
  validate(config);
  return config;
}

// duration / dt rounded, and one more when that stops short of the duration.
long unscaled_steps(double duration, double dt) {
  long steps = std::max(1L, std::lround(duration / dt));
  if (static_cast<double>(steps) * dt < duration - 1e-9) ++steps;
  return steps;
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

void MetricsAccumulator::add(const Frame& frame, bool commanded,
                             std::optional<double> path_deviation) {
  ++steps_;
  error_sum_ += frame.error;
  squared_error_sum_ += frame.error * frame.error;
  max_error_ = std::max(max_error_, frame.error);
  final_error_ = frame.error;
  if (frame.saturated) ++saturated_;
  if (frame.mpc && frame.mpc->fallback) ++mpc_fallbacks_;
  if (frame.t >= kLateErrorStart - 1e-9) {
    ++late_steps_;
    late_error_sum_ += frame.error;
  }
  if (!commanded) return;
  if (path_deviation) {
    ++path_steps_;
    squared_deviation_sum_ += *path_deviation * *path_deviation;
  }
  ++commanded_;
  effort_sum_ += frame.v * frame.v + frame.omega * frame.omega;
  if (last_omega_) omega_change_sum_ += std::abs(frame.omega - *last_omega_) / dt_;
  last_omega_ = frame.omega;
}

RunMetrics MetricsAccumulator::finish(StopReason reason, const TrackerProgress& progress,
                                      std::optional<double> time_to_finish) const {
  RunMetrics metrics;
  metrics.steps = steps_;
  const double steps = static_cast<double>(std::max(steps_, 1L));
  metrics.mean_error = error_sum_ / steps;
  metrics.rms_error = std::sqrt(squared_error_sum_ / steps);
  metrics.max_error = max_error_;
  metrics.mean_error_after_2s =
      late_steps_ > 0 ? late_error_sum_ / static_cast<double>(late_steps_) : 0.0;
  metrics.final_error = final_error_;
  metrics.saturated_fraction = static_cast<double>(saturated_) / steps;
  if (commanded_ > 0) {
    metrics.effort = effort_sum_ / static_cast<double>(commanded_);
    if (commanded_ > 1)
      metrics.smoothness = omega_change_sum_ / static_cast<double>(commanded_ - 1);
  }
  if (path_steps_ > 0) {
    metrics.path_deviation_rms =
        std::sqrt(squared_deviation_sum_ / static_cast<double>(path_steps_));
  }
  metrics.waypoints_reached = progress.reached;
  metrics.waypoint_count = progress.count;
  metrics.time_to_finish = time_to_finish;
  metrics.stop_reason = reason;
  metrics.mpc_fallbacks = mpc_fallbacks_;
  return metrics;
}

Controller::Controller(const RunConfig& config)
    : config_(validated(config)),
      timing_(make_timing(config_)),
      limits_(wheel_limits(config_.constraints.motor)),
      tracker_(make_tracker(config_, timing_)),
      total_steps_(timing_.scaled()
                       ? timing_.steps_to(config_.duration,
                                          std::lround(ConfigLimits::kMaxDuration / config_.dt))
                       : unscaled_steps(config_.duration, config_.dt)),
      metrics_(config_.dt) {}

StopReason Controller::stop_reason() const {
  if (faulted_) return StopReason::kFault;
  if (finished()) return StopReason::kReached;
  if (out_of_time()) return StopReason::kDuration;
  return StopReason::kNone;
}

Frame Controller::update(const Pose& pose, const std::optional<Pose>& true_pose) noexcept {
  Frame frame;
  frame.step = step_;
  frame.t = static_cast<double>(step_) * config_.dt;
  const long reference_step = step_ - held_steps_;
  frame.tau = timing_.tau(reference_step);
  if (stop_reason() != StopReason::kNone) return frame;  // zero command once stopped
  if (!finite(pose) || (true_pose && !finite(*true_pose))) {
    faulted_ = true;
    return frame;
  }
  frame.x = pose.x;
  frame.y = pose.y;
  frame.theta = pose.theta;
  frame.true_pose = true_pose;

  const ControlStep control = tracker_->update(reference_step, pose);
  if (control.holding) ++held_steps_;
  frame.x_ref = control.desired.x;
  frame.y_ref = control.desired.y;
  frame.theta_ref = control.desired.theta;
  // The tracker measures from the pose it was given; the record measures from the truth.
  frame.error = true_pose ? std::hypot(true_pose->x - frame.x_ref, true_pose->y - frame.y_ref)
                          : control.distance;
  frame.waypoint = control.waypoint;
  frame.mpc = control.mpc;
  if (control.done) {
    // No gain is solved once there: the frame keeps the last one so plots stay continuous.
    frame.k = last_gain_;
    frame.spectral_radius = last_spectral_radius_;
    finished_at_ = frame.t;
  } else {
    frame.k = control.lqr.k;
    frame.spectral_radius = control.lqr.spectral_radius;
    UnicycleInput u = control.command;
    WheelSpeeds wheels = to_wheel_speeds(u, config_.robot);
    if (!std::isfinite(u.v) || !std::isfinite(u.omega) || !std::isfinite(wheels.left) ||
        !std::isfinite(wheels.right) || !control.lqr.k.allFinite()) {
      faulted_ = true;
      frame.k.setZero();
      frame.spectral_radius = 0.0;
      return frame;
    }
    bool limited = false;
    if (config_.constraints.enabled && config_.constraints.allocation != Allocation::kClip) {
      // What is sent is the allocated command: the frame shows it.
      const Allocated allocated = allocate(wheels, limits_, config_.constraints.allocation);
      limited = allocated.limited;
      if (limited) {
        wheels = allocated.wheels;
        u = to_unicycle(wheels, config_.robot);
      }
    }
    frame.v = u.v;
    frame.omega = u.omega;
    frame.omega_left = wheels.left;
    frame.omega_right = wheels.right;
    const WheelCommand left = to_command(config_.constraints.motor.left, wheels.left);
    const WheelCommand right = to_command(config_.constraints.motor.right, wheels.right);
    frame.cmd_left = left.counts;
    frame.cmd_right = right.counts;
    frame.saturated = config_.constraints.enabled && (limited || left.saturated || right.saturated);
    tracker_->applied(AppliedCommand{u, wheels, frame.saturated});
    last_gain_ = frame.k;
    last_spectral_radius_ = frame.spectral_radius;
  }
  std::optional<double> deviation;
  if (config_.mode == Mode::kPath && !control.done) {
    const Pose& truth = true_pose ? *true_pose : pose;
    deviation = distance_near_waypoint(config_.path.waypoints, frame.waypoint, truth.x, truth.y);
  }
  metrics_.add(frame, !control.done, deviation);
  ++step_;
  return frame;
}

RunMetrics Controller::metrics() const {
  std::optional<double> finished_at = finished_at_;
  if (!finished_at && timing_.scaled() && out_of_time() &&
      timing_.tau(total_steps_) >= config_.duration - 1e-9) {
    finished_at = static_cast<double>(total_steps()) * config_.dt;  // tau reached the duration
  }
  return metrics_.finish(stop_reason(), tracker_->progress(), finished_at);
}

}  // namespace ddrive
