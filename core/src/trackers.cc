#include "ddrive/core/trackers.h"

#include <algorithm>
#include <cmath>

#include "ddrive/core/angle.h"
#include "ddrive/core/path_follower.h"
#include "ddrive/core/polyline.h"

namespace ddrive {

std::unique_ptr<Tracker> make_tracker(const RunConfig& config, const ReferenceTiming& timing) {
  if (config.mode == Mode::kPath && config.path.follower == PathFollower::kCrosstrack &&
      has_two_distinct_waypoints(config.path.waypoints)) {
    return std::make_unique<CrosstrackFollower>(
        config, make_feedback_law(config, FollowerKind::kCrosstrack));
  }
  if (config.mode == Mode::kPath) {
    return std::make_unique<PathTracker>(config.path.waypoints, config.path.speed, config.tolerance,
                                         make_feedback_law(config, FollowerKind::kHeading));
  }
  const bool point = config.trajectory.x.curve == Curve::kConstant &&
                     config.trajectory.y.curve == Curve::kConstant;
  return std::make_unique<TrajectoryTracker>(
      config.trajectory, timing, config.tolerance,
      make_feedback_law(config, point ? FollowerKind::kPoint : FollowerKind::kTrajectory));
}

void tell_law(FeedbackLaw& law, LastCommand& last, AppliedCommand command) noexcept {
  if (last == LastCommand::kNone) return;
  command.from_law = last == LastCommand::kLaw;
  law.applied(command);
  last = LastCommand::kNone;
}

Eigen::Vector2d offset_from_leg(const Waypoint& from, const Waypoint& to,
                                const Pose& pose) noexcept {
  const SegmentProjection projection = project_onto_segment(from, to, pose.x, pose.y);
  if (projection.length == 0.0) return Eigen::Vector2d::Zero();
  // lateral x the left normal (-u_y, u_x) of the unit direction u from `from` to `to`.
  const double ux = (to.x - from.x) / projection.length;
  const double uy = (to.y - from.y) / projection.length;
  return projection.lateral * Eigen::Vector2d(-uy, ux);
}

Eigen::Vector2d leg_integrand(const Waypoint& from, const Waypoint& to, const Pose& pose,
                              double theta_d, double heading_error, double tolerance) noexcept {
  const Eigen::Vector2d offset = offset_from_leg(from, to, pose);
  if (std::abs(heading_error) > kIntegratingHeadingError ||
      offset.norm() > kIntegratingOffset * tolerance) {
    return Eigen::Vector2d::Zero();
  }
  const Eigen::Vector2d normal(-std::sin(theta_d), std::cos(theta_d));
  return offset.dot(normal) * normal;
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

WaypointCursor::WaypointCursor(std::vector<Waypoint> waypoints, double tolerance)
    : waypoints_(std::move(waypoints)), tolerance_(tolerance) {}

double WaypointCursor::distance(const Pose& pose) const noexcept {
  const Waypoint& w = target();
  return std::hypot(w.x - pose.x, w.y - pose.y);
}

ControlStep WaypointCursor::finished_step(const Pose& pose) const noexcept {
  return path_finished(waypoints_, pose);
}

HeadingApproach approach(const Waypoint& target, const Pose& pose) noexcept {
  HeadingApproach out;
  out.theta_d = std::atan2(target.y - pose.y, target.x - pose.x);
  out.distance = std::hypot(target.x - pose.x, target.y - pose.y);
  out.error << 0.0, 0.0, wrap_angle(pose.theta - out.theta_d);
  return out;
}

TrajectoryTracker::TrajectoryTracker(const TrajectoryConfig& reference, const StateMatrix& q,
                                     const InputWeight& r, double dt, double tolerance)
    : TrajectoryTracker(reference, q, r, ReferenceTiming(dt), tolerance) {}

TrajectoryTracker::TrajectoryTracker(const TrajectoryConfig& reference, const StateMatrix& q,
                                     const InputWeight& r, const ReferenceTiming& timing,
                                     double tolerance,
                                     const std::optional<IntegralConfig>& integral)
    : TrajectoryTracker(
          reference, timing, tolerance,
          integral
              ? std::unique_ptr<FeedbackLaw>(std::make_unique<LqiLaw>(q, r, *integral, timing.dt()))
              : std::unique_ptr<FeedbackLaw>(std::make_unique<LqrLaw>(q, r, timing.dt()))) {}

TrajectoryTracker::TrajectoryTracker(const TrajectoryConfig& reference,
                                     const ReferenceTiming& timing, double tolerance,
                                     std::unique_ptr<FeedbackLaw> law)
    : reference_(reference.x, reference.y, timing),
      law_(std::move(law)),
      point_speed_(reference.point_speed),
      tolerance_(tolerance) {
  if (reference.align && !reference_.is_point()) {
    start_heading_ = reference_.start_heading();
    if (start_heading_) align_ = reference.align;
  }
}

DesiredState TrajectoryTracker::Ahead::at(int steps) noexcept {
  if (!copy_) copy_.emplace(*reference_);
  return copy_->at(step_ + steps);
}

void TrajectoryTracker::applied(const AppliedCommand& command) noexcept {
  tell_law(*law_, last_, command);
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
  last_ = LastCommand::kNone;
  const DesiredState desired = reference_.at(step);
  ControlStep out;
  out.desired = desired.pose;
  const double dx = pose.x - desired.pose.x;
  const double dy = pose.y - desired.pose.y;
  out.distance = std::hypot(dx, dy);
  if (align_ && turn_in_place(pose, out)) {
    last_ = LastCommand::kFollower;
    return out;
  }

  LawInput input;
  input.step = step;
  input.pose = pose;
  if (reference_.is_point()) {
    if (out.distance <= tolerance_) {
      reached_ = true;
      out.done = true;
      out.desired.theta = pose.theta;
      out.error.setZero();
      return out;
    }
    // The reference does not move: head for the point at the configured speed.
    const Waypoint point{desired.pose.x, desired.pose.y};
    const HeadingApproach heading = approach(point, pose);
    if (!start_) start_ = Waypoint{pose.x, pose.y};
    double theta_d = heading.theta_d;
    double v_d = point_speed_;
    out.reversed = choose_direction(pose.theta, theta_d, v_d);
    out.desired.theta = theta_d;
    out.error << 0.0, 0.0, wrap_angle(pose.theta - theta_d);
    input.error = out.error;
    input.v_d = v_d;
    input.omega_d = 0.0;
    input.theta_d = theta_d;
    input.heading = true;
    input.integrand = leg_integrand(*start_, point, pose, theta_d, out.error(2), tolerance_);
    ConstantAhead ahead(DesiredState{out.desired, v_d, 0.0});
    input.ahead = &ahead;
    out.command = law_->control(input, out.lqr);
    out.mpc = law_->mpc_report();
    last_ = LastCommand::kLaw;
    return out;
  }

  double theta_d = desired.pose.theta;
  double v_d = desired.v;
  out.reversed = choose_direction(pose.theta, theta_d, v_d);
  out.desired.theta = theta_d;
  out.error << dx, dy, wrap_angle(pose.theta - theta_d);
  input.error = out.error;
  input.v_d = v_d;
  input.omega_d = desired.omega;
  input.theta_d = theta_d;
  Ahead ahead(reference_, step);
  input.ahead = &ahead;
  out.command = law_->control(input, out.lqr);
  out.mpc = law_->mpc_report();
  last_ = LastCommand::kLaw;
  return out;
}

TrackerProgress TrajectoryTracker::progress() const noexcept {
  if (!is_point()) return {};
  return {reached_ ? 1 : 0, 1};
}

PathTracker::PathTracker(std::vector<Waypoint> waypoints, double speed, double tolerance,
                         std::unique_ptr<FeedbackLaw> law)
    : cursor_(std::move(waypoints), tolerance), law_(std::move(law)), speed_(speed) {}

PathTracker::PathTracker(std::vector<Waypoint> waypoints, double speed, const StateMatrix& q,
                         const InputWeight& r, double dt, double tolerance)
    : PathTracker(std::move(waypoints), speed, tolerance, std::make_unique<LqrLaw>(q, r, dt)) {}

void PathTracker::applied(const AppliedCommand& command) noexcept {
  tell_law(*law_, last_, command);
}

ControlStep PathTracker::update(long step, const Pose& pose) noexcept {
  last_ = LastCommand::kNone;
  cursor_.advance(pose);
  if (cursor_.finished()) return cursor_.finished_step(pose);
  const Waypoint& target = cursor_.target();
  const HeadingApproach heading = approach(target, pose);
  ControlStep out;
  out.waypoint = cursor_.next();
  out.desired = Pose{target.x, target.y, heading.theta_d};
  out.distance = heading.distance;
  out.error = heading.error;
  LawInput input;
  input.step = step;
  input.pose = pose;
  input.error = out.error;
  input.v_d = speed_;
  // An integrating law's gain turns harder on e_theta than the report's LQR, and at the
  // report's constant speed it saturates a wheel and circles a waypoint it comes within a
  // few tolerances of while facing past it (the lab motors, a ring or square entered from
  // off it). It slows there as the cross-track follower does, x cos^2 e_theta, so that it
  // spirals onto the waypoint. The report's LQR keeps the report's constant speed.
  if (law_->integrates() && heading.distance <= kSlowingDistance * cursor_.tolerance()) {
    const double facing = std::max(0.0, std::cos(heading.error(2)));
    input.v_d = std::max(kMinReferenceSpeed, speed_ * facing * facing);
  }
  input.omega_d = 0.0;
  input.theta_d = heading.theta_d;
  input.heading = true;
  // The leg into the waypoint: from the one before, or from where the robot started.
  if (!start_) start_ = Waypoint{pose.x, pose.y};
  const int next = cursor_.next();
  const Waypoint& from =
      next > 0 ? cursor_.waypoints()[static_cast<std::size_t>(next - 1)] : *start_;
  input.integrand =
      leg_integrand(from, target, pose, heading.theta_d, out.error(2), cursor_.tolerance());
  ConstantAhead ahead(DesiredState{out.desired, input.v_d, 0.0});
  input.ahead = &ahead;
  out.command = law_->control(input, out.lqr);
  out.mpc = law_->mpc_report();
  last_ = LastCommand::kLaw;
  return out;
}

}  // namespace ddrive
