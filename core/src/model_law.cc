#include "ddrive/core/model_law.h"

#include <algorithm>
#include <cmath>

#include "ddrive/core/angle.h"
#include "ddrive/core/landing_reference.h"
#include "ddrive/core/model.h"
#include "ddrive/core/motor_map.h"

namespace ddrive {
namespace {

std::optional<std::array<double, 2>> integral_weights(const RunConfig& config, bool integral) {
  if (!integral || !config.integral) return std::nullopt;
  return config.integral->q;
}

// The chassis speeds [m/s, rad/s] the robot made over the last step beyond the model: the
// pose `measured` against the one `expected` a step of `dt` before, along the expected
// heading and in its turn.
Eigen::Vector2d seen_beyond(const Pose& measured, const Pose& expected, double dt) noexcept {
  const double c0 = std::cos(expected.theta);
  const double s0 = std::sin(expected.theta);
  const Eigen::Vector2d seen((c0 * (measured.x - expected.x) + s0 * (measured.y - expected.y)) / dt,
                             wrap_angle(measured.theta - expected.theta) / dt);
  return seen;
}

// `landing` with the speed bias `bias` (per m/s of believed speed) taken in: its travel over
// the `latency` [s] at about the landing's speed, and its chassis speeds.
Landing biased(Landing landing, double latency, const Eigen::Vector2d& bias) noexcept {
  if (latency > 0.0) {
    // Over the latency at about the landing's speed.
    const Eigen::Vector2d travel = bias * (landing.velocity.v * latency);
    const double heading = landing.pose.theta + 0.5 * travel(1);
    landing.pose.x += travel(0) * std::cos(heading);
    landing.pose.y += travel(0) * std::sin(heading);
    landing.pose.theta = wrap_angle(landing.pose.theta + travel(1));
  }
  const Eigen::Vector2d offset = bias * landing.velocity.v;
  landing.velocity.v += offset(0);
  landing.velocity.omega += offset(1);
  return landing;
}

// The reference where the command lands and the error e at it.
struct LandingTarget {
  bool on_path = false;  // the path's point nearest the landing: no error along the path
  DesiredState desired;
  DesiredState next;  // a step later, for the lead
  State error;
};

// The reference at the landing pose `q`: the heading towards a point or waypoint headed for,
// a path's nearest point, or the follower's steps ahead interpolated at `lead_steps` (L / dt).
LandingTarget landing_target(const LawInput& input, const Pose& q, double lead_steps) noexcept {
  LandingTarget target;
  if (input.heading) {
    // A point or waypoint to head for: the heading towards it from where the robot will be.
    const DesiredState goal = input.ahead->at(0);
    double theta_d = std::atan2(goal.pose.y - q.y, goal.pose.x - q.x);
    if (input.v_d < 0.0) theta_d = wrap_angle(theta_d + kPi);
    target.desired = DesiredState{Pose{goal.pose.x, goal.pose.y, theta_d}, input.v_d, 0.0};
    target.next = target.desired;
    target.error << 0.0, 0.0, wrap_angle(q.theta - theta_d);
    return target;
  }
  DesiredState& desired = target.desired;
  if (input.ahead->nearest(q, desired, target.next)) {
    // A path: its point nearest where the robot will be (no error along the path).
    target.on_path = true;
    desired = oriented_like(desired, input.theta_d);
    target.next = oriented_like(target.next, input.theta_d);
  } else {
    const long whole = static_cast<long>(std::floor(lead_steps + 1e-9));
    const double share = std::max(0.0, lead_steps - static_cast<double>(whole));
    const int first = static_cast<int>(whole);
    const DesiredState a = oriented_like(input.ahead->at(first), input.theta_d);
    const DesiredState b = oriented_like(input.ahead->at(first + 1), input.theta_d);
    const DesiredState c = oriented_like(input.ahead->at(first + 2), input.theta_d);
    desired = interpolated(a, b, share);
    target.next = interpolated(b, c, share);
  }
  target.error << q.x - desired.pose.x, q.y - desired.pose.y,
      wrap_angle(q.theta - desired.pose.theta);
  return target;
}

// The feedforward leading the lag, u_d + s tau du_d/dt with lead = tau / dt: the reference's
// own derivative over the step ahead (`desired` to `next`), V_d the floored `v_d`.
UnicycleInput led_feedforward(const ModelLaw& law, double lead, bool constrained, double v_d,
                              const DesiredState& desired, const DesiredState& next) noexcept {
  double lead_v = lead * (next.v - desired.v);
  double lead_omega = lead * (next.omega - desired.omega);
  if (constrained) {
    // No more lead than the wheels can give: a corner's step in omega_d led by tau / dt asks
    // several times the turn the wheels can make (the zigzag's corners).
    const double share =
        law.lead_share(UnicycleInput{v_d, desired.omega}, UnicycleInput{lead_v, lead_omega});
    lead_v *= share;
    lead_omega *= share;
  }
  const double v_ff = v_d + lead_v;
  const double omega_ff = desired.omega + lead_omega;
  return UnicycleInput{v_ff, omega_ff};
}

void report_gain(const LagLqrSolution& gain, LqrSolution& report) noexcept {
  report.k = gain.k_error;
  report.spectral_radius = gain.spectral_radius;
  report.converged = gain.converged;
  report.iterations = gain.iterations;
  report.residual = gain.residual;
}

// The integrals' increment over the step: dt times the position error in the desired frame at
// theta_d, along and across the direction of travel (nothing along on a path), of
// `input.integrand` in the error's place when the follower gives one.
Eigen::Vector2d integral_increment(const LawInput& input, const State& error, double theta_d,
                                   bool on_path, double dt) noexcept {
  const double ex = input.integrand ? (*input.integrand)(0) : error(0);
  const double ey = input.integrand ? (*input.integrand)(1) : error(1);
  const double c = std::cos(theta_d);
  const double s = std::sin(theta_d);
  const Eigen::Vector2d increment =
      dt * Eigen::Vector2d(on_path ? 0.0 : c * ex + s * ey, -s * ex + c * ey);
  return increment;
}

}  // namespace

ModelLaw::ModelLaw(const RunConfig& config, bool integral)
    : predictor_(config.control.model.value_or(ControlModel{}), config.dt, config.robot),
      solver_(config.q, config.r, config.dt,
              config.control.model.value_or(ControlModel{}).motor_lag,
              integral_weights(config, integral)),
      integral_(integral ? config.integral : std::nullopt),
      robot_(config.robot),
      constrained_(config.constraints.enabled),
      motor_(config.constraints.motor),
      limits_(wheel_limits(config.constraints.motor)),
      dt_(config.dt),
      motor_lag_(config.control.model.value_or(ControlModel{}).motor_lag),
      lead_steps_(config.control.model.value_or(ControlModel{}).latency / config.dt) {}

UnicycleInput ModelLaw::control(const LawInput& input, LqrSolution& report) noexcept {
  // 0. What the robot made of the last step beyond the model: along its heading and its turn.
  if (has_expected_) {
    const Eigen::Vector2d seen = seen_beyond(input.pose, expected_, dt_);
    // A weak motor's share of the speed: as large backwards as forwards, per metre driven.
    if (std::abs(expected_speed_) > kBiasMinSpeed) {
      bias_ += (dt_ / kBiasTime) * (seen / expected_speed_ - bias_);
    }
  }
  measured_ = input.pose;
  // 1. Where the command lands, the bias carried over the latency.
  const Landing predicted = predictor_.predict(input.pose);
  const Landing landing = biased(predicted, predictor_.latency(), bias_);

  // 2. The reference then, and 3. the error.
  const LandingTarget target = landing_target(input, landing.pose, lead_steps_);
  const DesiredState& desired = target.desired;
  const State& error = target.error;
  double v_d = desired.v;
  if (std::abs(v_d) < kMinReferenceSpeed) v_d = std::copysign(kMinReferenceSpeed, v_d);
  const double theta_d = desired.pose.theta;

  // The integrals are kept when the desired frame turns by pi (backing onto a waypoint): what
  // they hold is mostly a motor's gain error, whose turn flips with the direction of travel as
  // the integral's gain on the reversed frame does, so the same z asks the right correction.
  // (The unaware LQI restarts them there; on the slow lab robot's sine path the model law
  // restarting them never settled.)

  // On the path there is no error along it, so the along integral has nothing to act on: what
  // it holds was charged heading for a waypoint (the approach's distance, not a steady error).
  // Kept, it asks a speed the path does not for the rest of the run (the slow lab robot's sine
  // path believing 1.3x its lag: +0.19 m/s, about half the steps saturated, where the
  // conditional anti-windup freezes it), so it restarts at each step on the path.
  if (target.on_path) z_(0) = 0.0;

  // 4. The gain at the landing reference, and the command.
  const LagLqrSolution gain = solver_.solve_warm(v_d, theta_d);
  const Eigen::Vector2d speed_deviation(landing.velocity.v - v_d,
                                        landing.velocity.omega - desired.omega);
  landing_ = landing;
  error_ = error;
  speed_deviation_ = speed_deviation;
  Input u;
  u.noalias() = -gain.k_error * error;
  u.noalias() -= gain.k_speed * speed_deviation;
  if (integral_) u.noalias() -= gain.k_integral * z_;
  const UnicycleInput feedforward =
      led_feedforward(*this, motor_lag_ / dt_, constrained_, v_d, desired, target.next);

  report_gain(gain, report);
  if (integral_) {
    pending_ = integral_increment(input, error, theta_d, target.on_path, dt_);
    has_pending_ = true;
  }
  // The weak motor's turn, cancelled: the estimate's turn per m/s of believed speed at the
  // command's speed. Through the lagged speeds alone (K_d d) the law cancels only part of it,
  // and the 5 % weak motor of the slow lab robot's sine path turns it off by 53 mm before
  // its first waypoint (the unaware law: 48 mm). Its share along the path is left to the
  // prediction: on a plant without a weak motor, a wrong lag makes one up.
  const double turn_bias = bias_(1) * feedforward.v;
  return UnicycleInput{u(0) + feedforward.v, u(1) + feedforward.omega - turn_bias};
}

void ModelLaw::applied(const AppliedCommand& command) noexcept {
  // What the motors make of the command: the motor map's speeds for its integer counts under
  // constraints (the deadband stalls, the cap), else the wheel speeds as sent.
  WheelSpeeds target = command.wheels;
  if (constrained_) {
    const WheelCommand left = to_command(motor_.left, command.wheels.left);
    const WheelCommand right = to_command(motor_.right, command.wheels.right);
    target = constrained_wheel_speeds(motor_, left.counts, right.counts);
  }
  expected_ = predictor_.next_pose(measured_, target);
  expected_speed_ = to_unicycle(predictor_.wheels_now(), robot_).v;
  has_expected_ = true;
  predictor_.sent(target);
  if (!has_pending_ || !command.from_law) return;
  has_pending_ = false;
  if (integral_->anti_windup == AntiWindup::kConditional && command.saturated) return;
  z_ += pending_;
  if (integral_->anti_windup != AntiWindup::kNone) {
    z_ = z_.cwiseMax(-integral_->limit).cwiseMin(integral_->limit);
  }
}

double ModelLaw::lead_share(const UnicycleInput& reference,
                            const UnicycleInput& lead) const noexcept {
  const WheelSpeeds w0 = to_wheel_speeds(reference, robot_);
  const WheelSpeeds dw = to_wheel_speeds(lead, robot_);
  const double from[2] = {w0.left, w0.right};
  const double by[2] = {dw.left, dw.right};
  const double forward[2] = {limits_.left_forward, limits_.right_forward};
  const double reverse[2] = {limits_.left_reverse, limits_.right_reverse};
  double share = 1.0;
  for (int i = 0; i < 2; ++i) {
    // The reference alone beyond a wheel's limit: no lead on top of it.
    if (from[i] >= forward[i] || from[i] <= -reverse[i]) return 0.0;
    const double to = from[i] + by[i];
    if (to > forward[i]) share = std::min(share, (forward[i] - from[i]) / by[i]);
    if (to < -reverse[i]) share = std::min(share, (-reverse[i] - from[i]) / by[i]);
  }
  return std::clamp(share, 0.0, 1.0);
}

void ModelLaw::reset_integrals() noexcept {
  z_.setZero();
  has_pending_ = false;
}

void ModelLaw::reset() noexcept {
  predictor_.reset();
  solver_.reset_warm();
  bias_.setZero();
  has_expected_ = false;
  reset_integrals();
}

}  // namespace ddrive
