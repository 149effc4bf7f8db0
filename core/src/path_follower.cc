#include "ddrive/core/path_follower.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "ddrive/core/angle.h"
#include "ddrive/core/reference.h"
#include "ddrive/core/speed_profile.h"

namespace ddrive {
namespace {

constexpr double kMinRadius = 1e-4;       // [m], of a fillet at a turn of nearly pi
constexpr double kMaxTurnPerStep = 0.25;  // [rad]: a fillet spans several control steps
constexpr std::size_t kMaxProfileSamples = 200000;
constexpr std::size_t kProjectionWindow = 4;  // elements ahead of the last projection
// On the path the follower steers for it at atan(lateral offset / lookahead) from its tangent
// (kLookahead tolerances; with a law that does not integrate, down to kMinLookahead tolerances
// ahead of the waypoint approached). The LQR's own pull across the path is weak when omega is
// expensive: with R = diag(1, 10), K_omega,y = 0.31 per metre at 0.3 m/s, so a 5 % weak motor
// (0.12 rad/s) held the robot 0.38 m off. Steering for the path adds K_omega,theta / lookahead
// (0.54 / 0.2 m = 2.7 per metre), and the offset a bias leaves scales with the lookahead.
constexpr double kLookahead = 4.0;     // tolerances
constexpr double kMinLookahead = 1.0;  // tolerances
// Off the path by more than half the tolerance, the speed comes down in proportion, to at
// least this share: a weak motor's turn grows with the speed, and so does the offset it holds.
constexpr double kMinOffPathSpeedShare = 0.25;

// The heading to steer for the path from `pose` off its point `point`: theta_s - atan(n / L),
// n the offset left of the path [m], L the lookahead [m].
double steered_heading(const SmoothedPath::Point& point, const Pose& pose, double lookahead) {
  const double lateral =
      -(pose.x - point.x) * std::sin(point.heading) + (pose.y - point.y) * std::cos(point.heading);
  return wrap_angle(point.heading - std::atan(lateral / lookahead));
}

// V_d towards a waypoint `distance` [m] away at heading error `e_theta` [rad], from the
// speed `v_d` [m/s] (its sign kept, at least kMinReferenceSpeed): at the speed while it faces
// the waypoint within pi/2, turning on the spot beyond: a robot that turns as it drives
// towards the path gets there sooner (the way in from a ring's centre is most of its RMS
// distance), one facing away would drive off. And no faster than the last command's turn
// `last_omega` [rad/s] lets it reach the waypoint: the circle tangent to the heading through
// the waypoint has radius d / (2 |sin e_theta|), the robot turns on one of radius |V / omega|.
// Faster, it circles the waypoint (the report's Fig. 5; with omega expensive,
// R = diag(1, 10), it circled a waypoint of the lab sine path for 250 steps at 6 cm).
double waypoint_speed(double v_d, double e_theta, double last_omega, double distance) noexcept {
  double reach_speed = std::abs(e_theta) <= 0.5 * kPi ? std::abs(v_d) : 0.0;
  const double sine = std::abs(std::sin(e_theta));
  if (sine > 1e-9) {
    reach_speed = std::min(reach_speed, std::abs(last_omega) * distance / (2.0 * sine));
  }
  return std::copysign(std::max(kMinReferenceSpeed, reach_speed), v_d);
}

}  // namespace

SmoothedPath::SmoothedPath(const std::vector<Waypoint>& input, double corner_tolerance) {
  // Consecutive duplicates make no segment.
  std::vector<Waypoint> points;
  std::vector<std::size_t> index_of;  // input index -> points index
  for (const Waypoint& w : input) {
    if (points.empty() || std::hypot(w.x - points.back().x, w.y - points.back().y) > 1e-9) {
      points.push_back(w);
    }
    index_of.push_back(points.size() - 1);
  }
  if (points.size() < 2) throw std::invalid_argument("a path needs two distinct waypoints");
  const std::size_t n = points.size();
  std::vector<double> heading(n - 1), length(n - 1);
  for (std::size_t i = 0; i + 1 < n; ++i) {
    heading[i] = std::atan2(points[i + 1].y - points[i].y, points[i + 1].x - points[i].x);
    length[i] = std::hypot(points[i + 1].x - points[i].x, points[i + 1].y - points[i].y);
  }
  // Each interior corner's fillet: the tangent length it takes from both of its segments.
  std::vector<double> cut(n, 0.0), radius(n, 0.0), turn(n, 0.0);
  for (std::size_t i = 1; i + 1 < n; ++i) {
    turn[i] = wrap_angle(heading[i] - heading[i - 1]);
    const double half = 0.5 * std::abs(turn[i]);
    if (half < 1e-9) continue;
    const double tangent = std::tan(half);
    // The fillet passes the corner at rho (1 / cos(half) - 1): within the tolerance.
    double rho = corner_tolerance / (1.0 / std::cos(half) - 1.0);
    rho = std::min({rho, 0.5 * length[i - 1] / tangent, 0.5 * length[i] / tangent});
    radius[i] = std::max(rho, kMinRadius);
    cut[i] = radius[i] * tangent;
  }
  double s = 0.0;
  const auto add = [&](double x, double y, double h, double curvature, double len) {
    if (len <= 0.0) return;
    elements_.push_back(Element{x, y, h, curvature, len, s});
    s += len;
  };
  std::vector<double> corner_s(n, 0.0);
  for (std::size_t i = 0; i + 1 < n; ++i) {
    const double c = std::cos(heading[i]);
    const double sn = std::sin(heading[i]);
    const double start = cut[i];
    const double end = length[i] - cut[i + 1];
    add(points[i].x + c * start, points[i].y + sn * start, heading[i], 0.0, end - start);
    if (i + 2 < n && radius[i + 1] > 0.0) {
      const double curvature = (turn[i + 1] > 0.0 ? 1.0 : -1.0) / radius[i + 1];
      const double arc = radius[i + 1] * std::abs(turn[i + 1]);
      corner_s[i + 1] = s + 0.5 * arc;
      add(points[i].x + c * end, points[i].y + sn * end, heading[i], curvature, arc);
    } else if (i + 2 < n) {
      corner_s[i + 1] = s;  // a corner without a turn
    }
  }
  length_ = s;
  corner_s[n - 1] = length_;
  waypoint_s_.reserve(input.size());
  for (std::size_t index : index_of) waypoint_s_.push_back(corner_s[index]);
}

SmoothedPath::Point SmoothedPath::point_on(const Element& element, double along) const {
  if (element.curvature == 0.0) {
    return Point{element.x + along * std::cos(element.heading),
                 element.y + along * std::sin(element.heading), element.heading, 0.0};
  }
  // Centre c = start + (1 / kappa) (-sin h, cos h); p(psi) = c + (1 / kappa) (sin psi, -cos psi).
  const double inverse = 1.0 / element.curvature;
  const double cx = element.x - inverse * std::sin(element.heading);
  const double cy = element.y + inverse * std::cos(element.heading);
  const double psi = element.heading + element.curvature * along;
  return Point{cx + inverse * std::sin(psi), cy - inverse * std::cos(psi), wrap_angle(psi),
               element.curvature};
}

double SmoothedPath::project_on(const Element& element, double x, double y) const {
  if (element.curvature == 0.0) {
    const double along =
        (x - element.x) * std::cos(element.heading) + (y - element.y) * std::sin(element.heading);
    return std::clamp(along, 0.0, element.length);
  }
  const double inverse = 1.0 / element.curvature;
  const double cx = element.x - inverse * std::sin(element.heading);
  const double cy = element.y + inverse * std::cos(element.heading);
  const double vx = x - cx;
  const double vy = y - cy;
  // The tangent heading psi of the point nearest (x, y): (sin psi, -cos psi) along
  // kappa (x - c).
  const double psi = element.curvature > 0.0 ? std::atan2(vx, -vy) : std::atan2(-vx, vy);
  const double along = wrap_angle(psi - element.heading) / element.curvature;
  return std::clamp(along, 0.0, element.length);
}

SmoothedPath::Point SmoothedPath::at(double s) const {
  s = std::clamp(s, 0.0, length_);
  auto it = std::upper_bound(elements_.begin(), elements_.end(), s,
                             [](double value, const Element& e) { return value < e.s; });
  const Element& element = it == elements_.begin() ? elements_.front() : *std::prev(it);
  return point_on(element, s - element.s);
}

SmoothedPath::Projection SmoothedPath::project(double x, double y, std::size_t first,
                                               std::size_t window) const {
  Projection best;
  best.distance = std::numeric_limits<double>::infinity();
  const std::size_t last = std::min(elements_.size(), first + window);
  for (std::size_t i = std::min(first, elements_.size() - 1); i < last; ++i) {
    const Element& element = elements_[i];
    const double along = project_on(element, x, y);
    const Point point = point_on(element, along);
    const double distance = std::hypot(x - point.x, y - point.y);
    if (distance <= best.distance) {  // ties go to the element further on
      best = Projection{i, element.s + along, distance, point};
    }
  }
  return best;
}

CrosstrackFollower::CrosstrackFollower(const RunConfig& config)
    : CrosstrackFollower(config, make_feedback_law(config, FollowerKind::kCrosstrack)) {}

CrosstrackFollower::CrosstrackFollower(const RunConfig& config, std::unique_ptr<FeedbackLaw> law)
    : cursor_(config.path.waypoints, config.tolerance),
      path_(config.path.waypoints, 0.5 * config.tolerance),
      law_(std::move(law)),
      end_law_(config.q, config.r, config.dt),
      tolerance_(config.tolerance),
      dt_(config.dt),
      max_accel_(config.path.max_accel) {
  // The speed profile: at most the path's speed; on a fillet of curvature kappa, within
  // margin x each wheel's limit (constraints on: v (1 +- R kappa) / r within it) and turning at
  // most kMaxTurnPerStep per step; then |dv/dt| <= max_accel out of each turn and into the next.
  const double length = path_.length();
  profile_step_ = std::max(0.01, length / static_cast<double>(kMaxProfileSamples));
  const std::size_t samples = static_cast<std::size_t>(std::ceil(length / profile_step_)) + 1;
  const WheelLimits limits = wheel_limits(config.constraints.motor);
  const RobotGeometry& robot = config.robot;
  profile_.assign(samples, config.path.speed);
  for (std::size_t i = 0; i < samples; ++i) {
    const double kappa = path_.at(static_cast<double>(i) * profile_step_).curvature;
    double v = config.path.speed;
    if (kappa != 0.0) v = std::min(v, kMaxTurnPerStep / (std::abs(kappa) * config.dt));
    if (config.constraints.enabled) {
      // Each wheel turns at V (1 -+ R kappa) / r.
      const WheelSpeeds per_speed{1.0 - robot.half_track * kappa, 1.0 + robot.half_track * kappa};
      v = wheel_limited_scale(limits, config.path.margin, per_speed, robot.wheel_radius, v);
    }
    profile_[i] = v;
  }
  // No start from rest: the profile is a function of where the robot is, and a robot at
  // rest where the profile is zero would stay there.
  limit_acceleration(profile_, profile_step_, config.path.max_accel);
}

double CrosstrackFollower::speed_at(double s) const noexcept {
  const double position =
      std::clamp(s / profile_step_, 0.0, static_cast<double>(profile_.size() - 1));
  const std::size_t i = std::min(static_cast<std::size_t>(position), profile_.size() - 1);
  const std::size_t j = std::min(i + 1, profile_.size() - 1);
  const double share = position - static_cast<double>(i);
  return (1.0 - share) * profile_[i] + share * profile_[j];
}

void CrosstrackFollower::applied(const AppliedCommand& command) noexcept {
  last_omega_ = command.command.omega;
  tell_law(*law_, last_, command);
}

DesiredState CrosstrackFollower::Ahead::at(int steps) noexcept {
  steps = std::max(steps, 0);
  if (steps < done_) {  // asked out of order: again from the current step
    s_ = s0_;
    v_ = v0_;
    done_ = 0;
  }
  while (done_ < steps) {
    s_ += v_ * follower_->dt_;
    v_ = std::max(follower_->speed_at(s_), kMinReferenceSpeed);
    ++done_;
  }
  const SmoothedPath::Point point = follower_->path_.at(s_);
  DesiredState desired;
  desired.pose = Pose{point.x, point.y, point.heading};
  desired.v = v_;
  desired.omega = v_ * point.curvature;
  return desired;
}

bool CrosstrackFollower::Ahead::nearest(const Pose& pose, DesiredState& at,
                                        DesiredState& next) noexcept {
  const SmoothedPath& path = follower_->path_;
  const SmoothedPath::Projection here =
      path.project(pose.x, pose.y, follower_->element_, kProjectionWindow);
  const SmoothedPath::Point ahead = path.at(here.s + v0_ * follower_->dt_);
  // Steering for the path from `pose` as the follower's own step does.
  const double lookahead = follower_->lookahead_;
  at = DesiredState{Pose{here.point.x, here.point.y, steered_heading(here.point, pose, lookahead)},
                    v0_, v0_ * here.point.curvature};
  next = DesiredState{Pose{ahead.x, ahead.y, steered_heading(ahead, pose, lookahead)}, v0_,
                      v0_ * ahead.curvature};
  return true;
}

ControlStep CrosstrackFollower::update(long step, const Pose& pose) noexcept {
  last_ = LastCommand::kNone;
  const SmoothedPath::Projection here = path_.project(pose.x, pose.y, element_, kProjectionWindow);
  // Waypoints in order, each reached within the tolerance: none is left behind.
  cursor_.advance(pose);
  if (cursor_.finished()) return cursor_.finished_step(pose);
  ControlStep out;
  out.waypoint = cursor_.next();
  out.distance = cursor_.distance(pose);
  if (recovering_ && recovering_for_ != cursor_.next()) recovering_ = false;
  const double target_s = path_.waypoint_s()[static_cast<std::size_t>(cursor_.next())];
  // Off the path (further than twice the tolerance: a start away from it, or thrown off) or
  // past the waypoint it approaches without having come within the tolerance of it (a cut
  // corner): the projection would leave the waypoint behind. Head for the waypoint instead,
  // until it is reached, then follow the path on from there.
  if (!recovering_ && !approaching_end_ &&
      (here.distance > 2.0 * tolerance_ || here.s > target_s + tolerance_)) {
    recovering_ = true;
    recovering_for_ = cursor_.next();
  }
  if (!recovering_) element_ = here.element;
  if (recovering_ || approaching_end_ ||
      (here.s >= path_.length() - 1e-9 && cursor_.next() + 1 == cursor_.count())) {
    // Past the path's end (not at the last waypoint) there is nothing more to follow: so from
    // then on.
    if (!recovering_) approaching_end_ = true;
    head_for_waypoint(step, pose, target_s, out);
  } else {
    follow_path(step, pose, here, target_s, out);
  }
  return out;
}

void CrosstrackFollower::head_for_waypoint(long step, const Pose& pose, double target_s,
                                           ControlStep& out) noexcept {
  // Heading for the waypoint as the report's follower does, e = [0, 0, theta - theta_d],
  // slowing as it comes closer to the last (0.5 m/s per metre left), turning on the spot
  // while it faces away and never faster than its turn reaches the waypoint (below), so
  // that it comes onto the waypoint rather than circling it as in the report's Fig. 5.
  const Waypoint& target = cursor_.target();
  const HeadingApproach heading = approach(target, pose);
  // Only the last waypoint is slowed for by distance: the robot stops there.
  const double speed =
      approaching_end_ ? std::min(speed_at(target_s), 0.5 * out.distance) : speed_at(target_s);
  double theta_d = heading.theta_d;
  double v_d = speed;
  // A waypoint just passed (within 4 tolerances, behind the robot) is backed onto, as
  // choose_direction drives a point behind: turning round for it costs the most.
  if (recovering_ && out.distance <= 4.0 * tolerance_) {
    out.reversed = choose_direction(pose.theta, theta_d, v_d);
  }
  out.error << 0.0, 0.0, wrap_angle(pose.theta - theta_d);
  v_d = waypoint_speed(v_d, out.error(2), last_omega_, out.distance);
  out.desired = Pose{target.x, target.y, theta_d};
  LawInput input;
  input.step = step;
  input.pose = pose;
  input.error = out.error;
  input.v_d = v_d;
  input.omega_d = 0.0;
  input.theta_d = theta_d;
  input.heading = true;
  ConstantAhead ahead(DesiredState{out.desired, v_d, 0.0});
  input.ahead = &ahead;
  if (approaching_end_) {
    out.command = end_law_.control(input, out.lqr);
    last_ = LastCommand::kFollower;  // the law keeps the commands in flight
    return;
  }
  // Back onto the path with the follower's own law, as the heading follower heads for a
  // waypoint: an integrating law integrates the offset from the leg into it.
  const int next = cursor_.next();
  const Waypoint& from =
      next > 0 ? cursor_.waypoints()[static_cast<std::size_t>(next - 1)] : target;
  input.integrand = offset_from_leg(from, target, pose);
  out.command = law_->control(input, out.lqr);
  out.mpc = law_->mpc_report();
  last_ = LastCommand::kLaw;
}

void CrosstrackFollower::follow_path(long step, const Pose& pose,
                                     const SmoothedPath::Projection& here, double target_s,
                                     ControlStep& out) noexcept {
  const SmoothedPath::Point& point = here.point;
  out.desired = Pose{point.x, point.y, point.heading};
  // Steering for the path: theta_ref = theta_s - atan(n / L), n the offset left of the path
  // [m], L the lookahead (kLookahead). A law without integral action has only this to hold a
  // bias off the waypoints, so L shortens to the distance left to the waypoint approached
  // (kMinLookahead at least), as the heading follower's aim does; an integrating law removes
  // the bias itself, and that stiffer pull, with a lagging robot, makes it swing about the
  // path (lag 0.25 s, latency 0.15 s: 30.7 against 16.8 mm on the lab sine path).
  lookahead_ = kLookahead * tolerance_;
  if (!law_->integrates()) {
    lookahead_ = std::clamp(target_s - here.s, kMinLookahead * tolerance_, lookahead_);
  }
  const double theta_ref = steered_heading(point, pose, lookahead_);
  out.error << pose.x - point.x, pose.y - point.y, wrap_angle(pose.theta - theta_ref);
  // From rest at max_accel: the robot starts still, and a start off the path's heading is
  // then mended at low speed.
  const double start_ramp = max_accel_ * static_cast<double>(step + 1) * dt_;
  // Slower while facing off the path's heading (x cos^2 e_theta, as in the end approach):
  // a robot that drives on at full speed while it turns carries its lateral error into the
  // next corner.
  const double facing = std::max(0.0, std::cos(out.error(2)));
  const double off_path =
      std::clamp(0.5 * tolerance_ / std::max(here.distance, 1e-9), kMinOffPathSpeedShare, 1.0);
  const double v_d = std::max(std::min(speed_at(here.s), start_ramp) * facing * facing * off_path,
                              kMinReferenceSpeed);
  // The turn the path makes over the step ahead, as the trajectory reference's omega_d is
  // its chords' turn: a curvature that starts mid-step is felt in that step, not the next.
  const double heading_ahead = path_.at(here.s + v_d * dt_).heading;
  const double omega_d = wrap_angle(heading_ahead - point.heading) / dt_;
  LawInput input;
  input.step = step;
  input.pose = pose;
  input.error = out.error;
  input.v_d = v_d;
  input.omega_d = omega_d;
  input.theta_d = point.heading;
  Ahead ahead(*this, here.s, v_d);
  input.ahead = &ahead;
  out.command = law_->control(input, out.lqr);
  out.mpc = law_->mpc_report();
  last_ = LastCommand::kLaw;
}

}  // namespace ddrive
