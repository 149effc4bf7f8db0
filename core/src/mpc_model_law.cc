#include "ddrive/core/mpc_model_law.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>

#include "ddrive/core/angle.h"
#include "ddrive/core/feasibility.h"
#include "ddrive/core/lag_lqr.h"
#include "ddrive/core/landing_reference.h"
#include "ddrive/core/model.h"
#include "ddrive/core/predictor.h"
#include "doubling.h"

namespace ddrive {
namespace {

const ControlModel& model_of(const RunConfig& config) {
  static const ControlModel kNone{};
  return config.control.model ? *config.control.model : kNone;
}

std::optional<std::array<double, 2>> integral_weights(const RunConfig& config) {
  if (!config.integral) return std::nullopt;
  return config.integral->q;
}

}  // namespace

namespace {

// A point or waypoint to head for: every stage stands still, at the heading towards it from
// the landing pose `q`. Returns the landing's error e = [0, 0, theta - theta_d].
State heading_stages(const LawInput& input, const Pose& q, std::vector<MpcStage>& stages) noexcept {
  State error = State::Zero();
  const DesiredState goal = input.ahead->at(0);
  double theta_d = std::atan2(goal.pose.y - q.y, goal.pose.x - q.x);
  if (input.v_d < 0.0) theta_d = wrap_angle(theta_d + kPi);
  for (MpcStage& stage : stages) stage = MpcStage{input.v_d, theta_d, 0.0};
  error << 0.0, 0.0, wrap_angle(q.theta - theta_d);
  return error;
}

// The stages from the follower's steps ahead (into `ahead`, each oriented against the one
// before it): stage k at t + L + k dt lies between the steps whole + k and whole + k + 1,
// whole + share = `lead_steps` (L / dt). Returns the landing pose `q`'s error at stage 0.
State reference_stages(const LawInput& input, const Pose& q, double lead_steps,
                       std::vector<DesiredState>& ahead, std::vector<MpcStage>& stages) noexcept {
  State error = State::Zero();
  const long whole = static_cast<long>(std::floor(lead_steps + 1e-9));
  const double share = std::max(0.0, lead_steps - static_cast<double>(whole));
  const int first = static_cast<int>(whole);
  double theta = input.theta_d;
  for (std::size_t i = 0; i < ahead.size(); ++i) {
    ahead[i] = oriented_like(input.ahead->at(first + static_cast<int>(i)), theta);
    theta = ahead[i].pose.theta;
  }
  for (std::size_t k = 0; k < stages.size(); ++k) {
    const DesiredState desired = interpolated(ahead[k], ahead[k + 1], share);
    stages[k] = MpcStage{desired.v, desired.pose.theta, desired.omega};
    if (k == 0) {
      error << q.x - desired.pose.x, q.y - desired.pose.y, wrap_angle(q.theta - desired.pose.theta);
    }
  }
  return error;
}

// Each stage but the last taken about the model law's feedforward: the lead s tau du_d/dt
// (lead = tau / dt, s within the wheels when `constrained`) and the weak motor's turn
// cancelled, omega_trim = -speed_bias()(1) (V_d + v_lead).
void lead_stages(const ModelLaw& fallback, double lead, bool constrained,
                 std::vector<MpcStage>& stages) noexcept {
  const double turn_bias = fallback.speed_bias()(1);
  for (std::size_t k = 0; k + 1 < stages.size(); ++k) {
    MpcStage& stage = stages[k];
    const MpcStage& next = stages[k + 1];
    double lead_v = lead * (next.v_d - stage.v_d);
    double lead_omega = lead * (next.omega_d - stage.omega_d);
    if (constrained) {
      const double s = fallback.lead_share(UnicycleInput{stage.v_d, stage.omega_d},
                                           UnicycleInput{lead_v, lead_omega});
      lead_v *= s;
      lead_omega *= s;
    }
    stage.v_lead = lead_v;
    stage.omega_lead = lead_omega;
    stage.omega_trim = -turn_bias * (stage.v_d + lead_v);
  }
}

// G = B R^{-1} B^T, then the doubling iteration of riccati.cc; NaN when it did not converge.
template <int N>
Eigen::Matrix<double, N, N> doubling_weight(const Eigen::Matrix<double, N, N>& a,
                                            const Eigen::Matrix<double, N, 2>& b,
                                            const Eigen::Matrix<double, N, N>& q,
                                            const InputWeight& r) noexcept {
  const Eigen::Matrix<double, 2, N> r_inv_bt = r.llt().solve(b.transpose());
  Eigen::Matrix<double, N, N> g;
  g.noalias() = b * r_inv_bt;
  const detail::DoublingResult<N> doubling = detail::structured_doubling<N>(a, g, q, {});
  if (!doubling.converged) {
    return Eigen::Matrix<double, N, N>::Constant(std::numeric_limits<double>::quiet_NaN());
  }
  return doubling.h;
}

}  // namespace

MpcSolver::LagMatrix lag_terminal_weight(const MpcSolver::LagMatrix& a,
                                         const Eigen::Matrix<double, 5, 2>& b, const StateMatrix& q,
                                         const InputWeight& r) noexcept {
  MpcSolver::LagMatrix q5 = MpcSolver::LagMatrix::Zero();
  q5.topLeftCorner<3, 3>() = q;
  return doubling_weight<5>(a, b, q5, r);
}

MpcSolver::LagIntegralMatrix lag_integral_terminal_weight(
    const MpcSolver::LagIntegralMatrix& a, const Eigen::Matrix<double, 7, 2>& b,
    const StateMatrix& q, const InputWeight& r, const std::array<double, 2>& q_integral) noexcept {
  MpcSolver::LagIntegralMatrix q7 = MpcSolver::LagIntegralMatrix::Zero();
  q7.topLeftCorner<3, 3>() = q;
  q7(3, 3) = q_integral[0];
  q7(4, 4) = q_integral[1];
  return doubling_weight<7>(a, b, q7, r);
}

ModelMpcLaw::ModelMpcLaw(const RunConfig& config)
    : fallback_(config, config.integral.has_value()),
      mpc_(config.q, config.r, config.dt, config.robot, wheel_limits(config.constraints.motor),
           config.constraints.enabled, config.control.horizon, config.control.max_iterations,
           model_of(config).motor_lag, integral_weights(config)),
      q_(config.q),
      r_(config.r),
      dt_(config.dt),
      motor_lag_(model_of(config).motor_lag),
      lead_steps_(model_of(config).latency / config.dt),
      robot_(config.robot),
      constrained_(config.constraints.enabled),
      lag_a_(Eigen::MatrixXd::Zero(config.integral ? 7 : 5, config.integral ? 7 : 5)),
      lag_b_(Eigen::MatrixXd::Zero(config.integral ? 7 : 5, 2)),
      ahead_(static_cast<std::size_t>(config.control.horizon + 2)),
      stages_(static_cast<std::size_t>(config.control.horizon + 1)),
      q_integral_(integral_weights(config)) {}

void ModelMpcLaw::reset() noexcept {
  fallback_.reset();
  mpc_.reset();
  report_.reset();
}

UnicycleInput ModelMpcLaw::control(const LawInput& input, LqrSolution& report) noexcept {
  // The fallback's command (and the frame's gain): the lag- and latency-aware LQR law.
  const UnicycleInput fallback = fallback_.control(input, report);

  // 1. Where the command lands.
  const Landing landing = fallback_.predictor().predict(input.pose);
  const Pose& q = landing.pose;
  const int horizon = mpc_.horizon();

  // 2. The reference from then on, and 3. the landing state.
  State error = State::Zero();
  if (input.heading) {
    error = heading_stages(input, q, stages_);
  } else {
    error = reference_stages(input, q, lead_steps_, ahead_, stages_);
    // The input each stage is taken about, as the model law's feedforward: u_d led by
    // s tau du_d/dt (s within the wheels under constraints), with the weak motor's estimated
    // turn cancelled. About u_d alone the QP pays R for the lead the lag needs and leads it
    // partly (horizon 1: the LQR step without its lead), and the plan, whose lag model has no
    // weak motor, drifts by its turn: the slow lab figure-8 26.0 mm, against 5.7 mm for the
    // model law. On a path (the follower's nearest point) neither: there the stages are the
    // follower's speed profile, and on the standard suite cancelling the turn there lost the
    // ideal fast circle (104 -> 324 mm, 2 of 9 waypoints) and the zigzag (42 -> 244 mm).
    DesiredState nearest;
    DesiredState nearest_next;
    const bool on_path = input.ahead->nearest(q, nearest, nearest_next);
    if (!on_path) lead_stages(fallback_, motor_lag_ / dt_, constrained_, stages_);
    MpcStage& now = stages_[0];
    if (std::abs(now.v_d) < kMinReferenceSpeed) {
      now.v_d = std::copysign(kMinReferenceSpeed, now.v_d);
    }
  }
  x0_.head<3>() = error;
  x0_(3) = landing.velocity.v - stages_[0].v_d;
  x0_(4) = landing.velocity.omega - stages_[0].omega_d;

  const MpcStage& last = stages_[static_cast<std::size_t>(horizon - 1)];
  // The terminal weight at the last stage (V_d floored as the LQR's).
  double v_last = last.v_d;
  if (std::abs(v_last) < kMinReferenceSpeed) v_last = std::copysign(kMinReferenceSpeed, v_last);
  lag_model(v_last, last.theta_d, dt_, motor_lag_, q_integral_.has_value(), lag_a_, lag_b_);
  MpcStep answer;
  if (q_integral_) {
    // x = [e; z; d], the fallback's state where the command lands, so that z is the integral
    // of the very e the plan starts from: its landing (with the weak motor's speed bias), its
    // reference there (on a path the point nearest the landing), its integrals before this
    // step's increment.
    x0_integral_ << fallback_.landing_error(), fallback_.integrals(),
        fallback_.landing_speed_deviation();
    p_integral_ = lag_integral_terminal_weight(lag_a_, lag_b_, q_, r_, *q_integral_);
    answer = mpc_.solve_lagged_integral(x0_integral_, stages_, p_integral_);
  } else {
    p_ = lag_terminal_weight(lag_a_, lag_b_, q_, r_);
    answer = mpc_.solve_lagged(x0_, stages_, p_);
  }
  report_ = Frame::Mpc{answer.iterations, !answer.converged};
  if (!answer.converged) return fallback;
  const Landing& start = q_integral_ ? fallback_.landing() : landing;
  mpc_plan_path(start.pose, start.wheels, mpc_.wheel_speeds(), dt_, robot_,
                discretize_lag(motor_lag_, dt_), *report_);
  return answer.command;
}

}  // namespace ddrive
