#include "ddrive/core/trackers.h"

#include <algorithm>
#include <cmath>

#include "ddrive/core/angle.h"
#include "ddrive/core/path_follower.h"

namespace ddrive {
namespace {

// The LQR feedback around a feedforward: u = -K e + u_d.
// The trajectory's desired states ahead of a step, from a copy of the reference (whose
// heading hold wants its steps in order).
class TrajectoryPreview final : public ReferencePreview {
 public:
  TrajectoryPreview(const TrajectoryReference& reference, long step)
      : reference_(reference), step_(step) {}
  DesiredState at(int steps) noexcept override { return reference_.at(step_ + steps); }

 private:
  TrajectoryReference reference_;
  long step_;
};

// A point or waypoint: the same desired state at every step ahead.
class ConstantPreview final : public ReferencePreview {
 public:
  explicit ConstantPreview(const DesiredState& desired) : desired_(desired) {}
  DesiredState at(int /*steps*/) noexcept override { return desired_; }

 private:
  DesiredState desired_;
};

UnicycleInput feedback(const LqrSolution& lqr, const State& error, double v_d, double omega_d) {
  Input u;
  u.noalias() = -lqr.k * error;
  return UnicycleInput{u(0) + v_d, u(1) + omega_d};
}

}  // namespace

std::unique_ptr<Tracker> make_tracker(const RunConfig& config, const ReferenceTiming& timing) {
  const bool model = ModelLaw::wanted(config);
  if (config.mode == Mode::kPath && config.path.follower == PathFollower::kCrosstrack &&
      has_two_distinct_waypoints(config.path.waypoints)) {
    auto follower = std::make_unique<CrosstrackFollower>(config);
    if (model) follower->set_model_law(std::make_unique<ModelLaw>(config, true));
    return follower;
  }
  if (config.mode == Mode::kPath) {
    auto follower = std::make_unique<PathTracker>(config.path.waypoints, config.path.speed,
                                                  config.q, config.r, config.dt, config.tolerance);
    if (model) follower->set_model_law(std::make_unique<ModelLaw>(config, false));
    return follower;
  }
  std::optional<MpcSettings> mpc;
  if (config.control.law == ControlLaw::kMpc) {
    mpc = MpcSettings{config.control.horizon, config.control.max_iterations, config.robot,
                      wheel_limits(config.constraints.motor), config.constraints.enabled};
  }
  auto tracker = std::make_unique<TrajectoryTracker>(config.trajectory, config.q, config.r, timing,
                                                     config.tolerance, config.integral, mpc);
  if (model) tracker->set_model_law(std::make_unique<ModelLaw>(config, !tracker->is_point()));
  return tracker;
}

bool has_two_distinct_waypoints(const std::vector<Waypoint>& waypoints) {
  for (const Waypoint& w : waypoints) {
    if (std::hypot(w.x - waypoints.front().x, w.y - waypoints.front().y) > 1e-9) return true;
  }
  return false;
}

ControlStep path_finished(const std::vector<Waypoint>& waypoints, const Pose& pose) noexcept {
  const Waypoint& last = waypoints.back();
  ControlStep out;
  out.done = true;
  out.waypoint = static_cast<int>(waypoints.size()) - 1;
  out.desired = Pose{last.x, last.y, pose.theta};
  out.distance = std::hypot(last.x - pose.x, last.y - pose.y);
  out.error.setZero();
  return out;
}

bool choose_direction(double theta, double& theta_d, double& v_d) noexcept {
  if (std::abs(wrap_angle(theta_d - theta)) <= 0.5 * kPi) return false;
  theta_d = wrap_angle(theta_d + kPi);
  v_d = -v_d;
  return true;
}

TrajectoryTracker::TrajectoryTracker(const TrajectoryConfig& reference, const StateMatrix& q,
                                     const InputWeight& r, double dt, double tolerance)
    : TrajectoryTracker(reference, q, r, ReferenceTiming(dt), tolerance) {}

TrajectoryTracker::TrajectoryTracker(const TrajectoryConfig& reference, const StateMatrix& q,
                                     const InputWeight& r, const ReferenceTiming& timing,
                                     double tolerance,
                                     const std::optional<IntegralConfig>& integral,
                                     const std::optional<MpcSettings>& mpc)
    : reference_(reference.x, reference.y, timing),
      solver_(q, r, timing.dt()),
      point_speed_(reference.point_speed),
      tolerance_(tolerance) {
  if (integral && !reference_.is_point()) integral_.emplace(q, r, *integral, timing.dt());
  if (reference.align && !reference_.is_point()) {
    start_heading_ = reference_.start_heading();
    if (start_heading_) align_ = reference.align;
  }
  if (mpc && !integral && !reference_.is_point()) {
    mpc_.emplace(q, r, timing.dt(), mpc->robot, mpc->limits, mpc->bounded, mpc->horizon,
                 mpc->max_iterations);
    preview_.emplace(reference.x, reference.y, timing);
    ahead_.resize(static_cast<std::size_t>(mpc->horizon) + 1);
    stages_.resize(static_cast<std::size_t>(mpc->horizon));
  }
}

const DesiredState& TrajectoryTracker::ahead(long step) noexcept {
  const long size = static_cast<long>(ahead_.size());
  while (ahead_next_ <= step) {
    ahead_[static_cast<std::size_t>(ahead_next_ % size)] = preview_->at(ahead_next_);
    ++ahead_next_;
  }
  return ahead_[static_cast<std::size_t>(step % size)];
}

void TrajectoryTracker::mpc_control(long step, double v_d, double omega_d,
                                    ControlStep& out) noexcept {
  // The horizon's reference: the step's own, then each step ahead with its direction of
  // travel chosen against the one before it, as the robot would meet it.
  const int horizon = mpc_->horizon();
  stages_[0] = MpcStage{v_d, out.desired.theta, omega_d};
  for (int j = 1; j < horizon; ++j) {
    const DesiredState& desired = ahead(step + j);
    MpcStage& stage = stages_[static_cast<std::size_t>(j)];
    stage = MpcStage{desired.v, desired.pose.theta, desired.omega};
    choose_direction(stages_[static_cast<std::size_t>(j - 1)].theta_d, stage.theta_d, stage.v_d);
  }
  const MpcStage& last = stages_.back();
  const StateMatrix p = horizon == 1 ? out.lqr.p : solver_.solve(last.v_d, last.theta_d).p;
  const MpcStep answer = mpc_->solve(out.error, stages_, p);
  out.mpc = Frame::Mpc{answer.iterations, !answer.converged};
  out.command = answer.converged ? answer.command : feedback(out.lqr, out.error, v_d, omega_d);
}

void TrajectoryTracker::applied(bool saturated) noexcept {
  if (integral_ && !held_ && !model_) integral_->applied(saturated);
}

void TrajectoryTracker::sent(const WheelSpeeds& wheels, bool saturated) noexcept {
  if (model_) model_->applied(wheels, saturated);
}

void PathTracker::sent(const WheelSpeeds& wheels, bool saturated) noexcept {
  if (model_) model_->applied(wheels, saturated);
}

bool TrajectoryTracker::turn_in_place(const Pose& pose, ControlStep& out) noexcept {
  double theta_d = *start_heading_;
  double v_d = 0.0;
  out.reversed = choose_direction(pose.theta, theta_d, v_d);
  const double heading_error = wrap_angle(pose.theta - theta_d);
  const double held_time = static_cast<double>(held_steps_) * reference_.dt();  // [s]
  if (std::abs(heading_error) <= align_->tolerance || held_time >= align_->timeout) {
    align_.reset();  // the reference starts now, at this step
    return false;
  }
  ++held_steps_;
  out.holding = true;
  out.desired.theta = theta_d;
  out.error << pose.x - out.desired.x, pose.y - out.desired.y, heading_error;
  out.command = UnicycleInput{
      0.0, -std::clamp(align_->gain * heading_error, -align_->max_omega, align_->max_omega)};
  return true;
}

ControlStep TrajectoryTracker::update(long step, const Pose& pose) noexcept {
  const DesiredState desired = reference_.at(step);
  ControlStep out;
  out.desired = desired.pose;
  const double dx = pose.x - desired.pose.x;
  const double dy = pose.y - desired.pose.y;
  out.distance = std::hypot(dx, dy);
  held_ = align_ && turn_in_place(pose, out);
  if (held_) return out;

  if (reference_.is_point()) {
    if (out.distance <= tolerance_) {
      reached_ = true;
      out.done = true;
      out.desired.theta = pose.theta;
      out.error.setZero();
      return out;
    }
    // The reference does not move: head for the point at the configured speed.
    double theta_d = std::atan2(-dy, -dx);
    double v_d = point_speed_;
    out.reversed = choose_direction(pose.theta, theta_d, v_d);
    out.desired.theta = theta_d;
    out.error << 0.0, 0.0, wrap_angle(pose.theta - theta_d);
    if (model_) {
      ConstantPreview ahead(DesiredState{out.desired, v_d, 0.0});
      out.command =
          model_->control(ModelLawInput{pose, out.error, v_d, 0.0, theta_d, true, &ahead}, out.lqr);
      return out;
    }
    out.lqr = solver_.solve(v_d, theta_d);
    out.command = feedback(out.lqr, out.error, v_d, 0.0);
    return out;
  }

  double theta_d = desired.pose.theta;
  double v_d = desired.v;
  out.reversed = choose_direction(pose.theta, theta_d, v_d);
  out.desired.theta = theta_d;
  out.error << dx, dy, wrap_angle(pose.theta - theta_d);
  if (model_) {
    TrajectoryPreview ahead(reference_, step);
    out.command = model_->control(
        ModelLawInput{pose, out.error, v_d, desired.omega, theta_d, false, &ahead}, out.lqr);
    return out;
  }
  if (integral_) {
    out.command = integral_->control(out.error, v_d, desired.omega, theta_d, out.lqr);
    return out;
  }
  out.lqr = solver_.solve(v_d, theta_d);
  if (mpc_) {
    mpc_control(step, v_d, desired.omega, out);
    return out;
  }
  out.command = feedback(out.lqr, out.error, v_d, desired.omega);
  return out;
}

TrackerProgress TrajectoryTracker::progress() const noexcept {
  if (!is_point()) return {};
  return {reached_ ? 1 : 0, 1};
}

PathTracker::PathTracker(std::vector<Waypoint> waypoints, double speed, const StateMatrix& q,
                         const InputWeight& r, double dt, double tolerance)
    : waypoints_(std::move(waypoints)), solver_(q, r, dt), speed_(speed), tolerance_(tolerance) {}

ControlStep PathTracker::update(long /*step*/, const Pose& pose) noexcept {
  // Several waypoints may lie within the tolerance at once: pass all of them.
  while (next_ < waypoint_count()) {
    const Waypoint& target = waypoints_[static_cast<std::size_t>(next_)];
    if (std::hypot(target.x - pose.x, target.y - pose.y) > tolerance_) break;
    ++next_;
  }
  if (next_ >= waypoint_count()) return path_finished(waypoints_, pose);
  const Waypoint& target = waypoints_[static_cast<std::size_t>(next_)];
  const double theta_d = std::atan2(target.y - pose.y, target.x - pose.x);
  ControlStep out;
  out.waypoint = next_;
  out.desired = Pose{target.x, target.y, theta_d};
  out.distance = std::hypot(target.x - pose.x, target.y - pose.y);
  out.error << 0.0, 0.0, wrap_angle(pose.theta - theta_d);
  if (model_) {
    ConstantPreview ahead(DesiredState{out.desired, speed_, 0.0});
    out.command = model_->control(
        ModelLawInput{pose, out.error, speed_, 0.0, theta_d, true, &ahead}, out.lqr);
    return out;
  }
  out.lqr = solver_.solve(speed_, theta_d);
  out.command = feedback(out.lqr, out.error, speed_, 0.0);
  return out;
}

}  // namespace ddrive
