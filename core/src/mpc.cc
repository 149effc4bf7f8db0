// Condensed linear time-varying MPC: the error model's prediction is folded into a dense QP
// in the wheel speeds alone (condensing), which the box-constrained solver solves each step.
#include "ddrive/core/mpc.h"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "ddrive/core/config.h"
#include "ddrive/core/lag_lqr.h"
#include "ddrive/core/linearization.h"
#include "ddrive/core/lqi.h"
#include "ddrive/core/model.h"

namespace ddrive {

MpcSolver::MpcSolver(const StateMatrix& q, const InputWeight& r, double dt,
                     const RobotGeometry& robot, const WheelLimits& limits, bool bounded,
                     int horizon, int max_iterations, std::optional<double> motor_lag,
                     std::optional<std::array<double, 2>> q_integral)
    : q_(q),
      r_(r),
      dt_(dt),
      lagged_(motor_lag.has_value()),
      motor_lag_(motor_lag.value_or(0.0)),
      integral_(q_integral.has_value()),
      horizon_(horizon),
      qp_(2 * std::max(horizon, 1)) {
  if (horizon < 1 || horizon > 100)
    throw std::invalid_argument("MPC: horizon must be in [1, 100], got " + std::to_string(horizon));
  if (max_iterations < 1)
    throw std::invalid_argument("MPC: max_iterations must be at least 1, got " +
                                std::to_string(max_iterations));
  if (!std::isfinite(motor_lag_) || motor_lag_ < 0.0 || motor_lag_ > ConfigLimits::kMaxMotorLag)
    throw std::invalid_argument("MPC: motor_lag must be in [0, 1] s");
  if (q_integral) {
    for (double weight : *q_integral) {
      if (!std::isfinite(weight) || weight <= 0.0)
        throw std::invalid_argument("MPC: the integral weights must be finite and positive");
    }
  }
  options_.max_iterations = max_iterations;
  q_lag_.setZero();
  q_lag_.topLeftCorner<3, 3>() = q;
  const std::array<double, 2> weights = q_integral.value_or(std::array<double, 2>{0.0, 0.0});
  q_integral_.setZero();
  q_integral_.topLeftCorner<3, 3>() = q;
  q_integral_(3, 3) = weights[0];
  q_integral_(4, 4) = weights[1];
  q_lag_integral_.setZero();
  q_lag_integral_.topLeftCorner<5, 5>() = q_integral_;
  const Eigen::Index lag_size = integral_ ? 7 : 5;
  lag_a_ = Eigen::MatrixXd::Zero(lag_size, lag_size);
  lag_b_ = Eigen::MatrixXd::Zero(lag_size, 2);
  // V = r (w_L + w_R) / 2, omega = r (w_R - w_L) / (2 R)
  const double radius = robot.wheel_radius;
  t_ << 0.5 * radius, 0.5 * radius, -0.5 * radius / robot.half_track,
      0.5 * radius / robot.half_track;
  t_inv_ = t_.inverse();  // 2x2 with a closed form; det = r^2 / (2 R) > 0
  r_wheels_ = t_.transpose() * r_ * t_;
  const double inf = std::numeric_limits<double>::infinity();
  // A hair inside the limits: the command goes back through V, omega to the wheels, and a
  // wheel a rounding error above its limit would count as capped.
  constexpr double kInside = 1.0 - 1e-9;
  lower_[0] = bounded ? -kInside * limits.left_reverse : -inf;
  lower_[1] = bounded ? -kInside * limits.right_reverse : -inf;
  upper_[0] = bounded ? kInside * limits.left_forward : inf;
  upper_[1] = bounded ? kInside * limits.right_forward : inf;
  const Eigen::Index n = 2 * horizon, m = state_size() * horizon;
  g_matrix_ = Eigen::MatrixXd::Zero(m, n);
  weighted_ = Eigen::MatrixXd::Zero(m, n);
  h_ = Eigen::MatrixXd::Zero(n, n);
  free_ = Eigen::VectorXd::Zero(m);
  predicted_ = Eigen::VectorXd::Zero(m);
  gradient_ = Eigen::VectorXd::Zero(n);
  lo_ = Eigen::VectorXd::Zero(n);
  hi_ = Eigen::VectorXd::Zero(n);
  z_ = Eigen::VectorXd::Zero(n);
  wheels_ = Eigen::VectorXd::Zero(n);
  w_d_ = Eigen::VectorXd::Zero(n);
  active_ = Eigen::VectorXi::Zero(n);
}

template <int N>
void MpcSolver::stack_stage(int k, const Eigen::Matrix<double, N, N>& a,
                            const Eigen::Matrix<double, N, 2>& bt,
                            const Eigen::Matrix<double, N, 1>& free,
                            const Eigen::Matrix<double, N, N>& weight) noexcept {
  const Eigen::Index row = N * k;
  free_.segment<N>(row) = free;
  // G: block (k, j) = A[k] .. A[j+1] B[j] T for j < k, B[k] T on the diagonal.
  for (int j = 0; j < k; ++j) {
    const Eigen::Matrix<double, N, 2> before = g_matrix_.block<N, 2>(row - N, 2 * j);
    g_matrix_.block<N, 2>(row, 2 * j) = a * before;
  }
  g_matrix_.block<N, 2>(row, 2 * k) = bt;
  // Qbar G, the block row weighted by Q (P on the last stage).
  weighted_.block(row, 0, N, 2 * (k + 1)).noalias() =
      weight * g_matrix_.block(row, 0, N, 2 * (k + 1));
}

MpcStep MpcSolver::solve(const State& e0, const std::vector<MpcStage>& stages,
                         const StateMatrix& p) noexcept {
  MpcStep out;
  const int n_stages = horizon_;
  if (lagged_ || integral_ || static_cast<int>(stages.size()) < n_stages) return out;
  for (int k = 0; k < n_stages; ++k) {
    const MpcStage& stage = stages[static_cast<std::size_t>(k)];
    const Linearization lin = linearize(stage.v_d, stage.theta_d, dt_);
    const Eigen::Matrix<double, 3, 2> bt = lin.b * t_;  // B[k] T: the wheels' effect on e
    // Free response F e_0: e[k+1] = A[k] e[k] with z = 0.
    const State previous = k == 0 ? e0 : State(free_.segment<3>(3 * k - 3));
    State free = lin.a * previous;
    free.noalias() += lin.b * Eigen::Vector2d(stage.v_lead, stage.omega_lead);
    stack_stage<3>(k, lin.a, bt, free, k == n_stages - 1 ? p : q_);
    set_stage_box(k, stage);
  }
  return solve_condensed(stages[0]);
}

MpcStep MpcSolver::solve_integral(const IntegralState& x0, const std::vector<MpcStage>& stages,
                                  const IntegralMatrix& p) noexcept {
  MpcStep out;
  const int n_stages = horizon_;
  if (lagged_ || !integral_ || static_cast<int>(stages.size()) < n_stages) return out;
  AugmentedMatrix a;
  Eigen::Matrix<double, 5, 2> b;
  for (int k = 0; k < n_stages; ++k) {
    const MpcStage& stage = stages[static_cast<std::size_t>(k)];
    augmented_model(stage.v_d, stage.theta_d, dt_, a, b);
    const Eigen::Matrix<double, 5, 2> bt = b * t_;
    const IntegralState previous = k == 0 ? x0 : IntegralState(free_.segment<5>(5 * k - 5));
    IntegralState free = a * previous;
    free.noalias() += b * Eigen::Vector2d(stage.v_lead, stage.omega_lead);
    stack_stage<5>(k, a, bt, free, k == n_stages - 1 ? p : q_integral_);
    set_stage_box(k, stage);
  }
  return solve_condensed(stages[0]);
}

// The box on z[k] = w[k] - w_ref[k]: the wheels' limits less the stage's reference wheel speeds.
void MpcSolver::set_stage_box(int k, const MpcStage& stage) noexcept {
  const Eigen::Vector2d w_d =
      t_inv_ * Eigen::Vector2d(stage.v_d + stage.v_lead,
                               stage.omega_d + stage.omega_lead + stage.omega_trim);
  w_d_.segment<2>(2 * k) = w_d;
  for (int wheel = 0; wheel < 2; ++wheel) {
    lo_(2 * k + wheel) = lower_[wheel] - w_d(wheel);
    hi_(2 * k + wheel) = upper_[wheel] - w_d(wheel);
  }
}

template <int N>
MpcStep MpcSolver::solve_lagged_stages(const Eigen::Matrix<double, N, 1>& x0,
                                       const std::vector<MpcStage>& stages,
                                       const Eigen::Matrix<double, N, N>& p,
                                       const Eigen::Matrix<double, N, N>& q) noexcept {
  using Vector = Eigen::Matrix<double, N, 1>;
  const int n_stages = horizon_;
  for (int k = 0; k < n_stages; ++k) {
    const MpcStage& stage = stages[static_cast<std::size_t>(k)];
    const MpcStage& next = stages[static_cast<std::size_t>(k + 1)];
    // lag_model() writes into matrices of its own size: no allocation after the first.
    lag_model(stage.v_d, stage.theta_d, dt_, motor_lag_, N == 7, lag_a_, lag_b_);
    const Eigen::Matrix<double, N, N> a = lag_a_;
    const Eigen::Matrix<double, N, 2> bt = lag_b_ * t_;  // B_N[k] T
    // Free response: x[k+1] = A x[k] + c[k] with z = 0, c[k] the reference's own change of
    // speed, on d (the last two states).
    const Vector previous = k == 0 ? x0 : Vector(free_.segment<N>(N * k - N));
    Vector free = a * previous;
    free.noalias() +=
        Eigen::Matrix<double, N, 2>(lag_b_) * Eigen::Vector2d(stage.v_lead, stage.omega_lead);
    free(N - 2) += stage.v_d - next.v_d;
    free(N - 1) += stage.omega_d - next.omega_d;
    stack_stage<N>(k, a, bt, free, k == n_stages - 1 ? p : q);
    set_stage_box(k, stage);
  }
  return solve_condensed(stages[0]);
}

MpcStep MpcSolver::solve_lagged(const LagState& x0, const std::vector<MpcStage>& stages,
                                const LagMatrix& p) noexcept {
  if (!lagged_ || integral_ || static_cast<int>(stages.size()) < horizon_ + 1) return MpcStep{};
  return solve_lagged_stages<5>(x0, stages, p, q_lag_);
}

MpcStep MpcSolver::solve_lagged_integral(const LagIntegralState& x0,
                                         const std::vector<MpcStage>& stages,
                                         const LagIntegralMatrix& p) noexcept {
  if (!lagged_ || !integral_ || static_cast<int>(stages.size()) < horizon_ + 1) return MpcStep{};
  // x = [e; z; d]: c[k] on d.
  return solve_lagged_stages<7>(x0, stages, p, q_lag_integral_);
}

MpcStep MpcSolver::solve_condensed(const MpcStage& first) noexcept {
  MpcStep out;
  const int n_stages = horizon_;
  // H = G^T Qbar G + blockdiag(T^T R T), g = G^T Qbar F e_0.
  h_.noalias() = g_matrix_.transpose() * weighted_;
  for (int k = 0; k < n_stages; ++k) h_.block<2, 2>(2 * k, 2 * k) += r_wheels_;
  gradient_.noalias() = weighted_.transpose() * free_;

  // The warm start: the last answer's wheel speeds and active set, one stage on; the last
  // stage repeats its predecessor.
  const Eigen::Index n = 2 * n_stages;
  if (warm_) {
    for (Eigen::Index i = 0; i < n; ++i) {
      const Eigen::Index from = std::min(i + 2, n - 2 + i % 2);
      z_(i) = wheels_(from) - w_d_(i);
      active_(i) = active_(from);
    }
  } else {
    z_.setZero();
    active_.setZero();
  }
  const BoxQpResult result = qp_.solve_unchecked(h_, gradient_, lo_, hi_, z_, active_, options_);
  out.iterations = result.iterations;
  out.kkt_residual = result.kkt_residual;
  out.active_count = result.active_count;
  if (!result.converged || !z_.allFinite()) {
    warm_ = false;
    return out;
  }
  wheels_ = z_ + w_d_;
  predicted_.noalias() = g_matrix_ * z_;
  predicted_ += free_;
  // u_0 = u_ref[0] + T z_0
  const Eigen::Vector2d du = t_ * z_.head<2>();
  out.command = UnicycleInput{first.v_d + first.v_lead + du(0),
                              first.omega_d + first.omega_lead + first.omega_trim + du(1)};
  out.converged = std::isfinite(out.command.v) && std::isfinite(out.command.omega);
  warm_ = out.converged;
  return out;
}

void mpc_plan_path(const Pose& start, const WheelSpeeds& wheels_now,
                   const Eigen::Ref<const Eigen::VectorXd>& planned, double dt,
                   const RobotGeometry& robot, const LagDiscretization& lag,
                   Frame::Mpc& out) noexcept {
  const int stages = static_cast<int>(planned.size() / 2);
  constexpr int kMax = Frame::Mpc::kMaxPathPoints;
  const int stride = std::max(4, (stages + kMax - 1) / kMax);
  out.path_points = 0;
  Pose pose = start;
  double left = wheels_now.left;
  double right = wheels_now.right;
  for (int k = 0; k < stages; ++k) {
    const double target_left = planned(2 * k);
    const double target_right = planned(2 * k + 1);
    // Over the step: travel dt (beta w + (1 - beta) u), then w = a w + (1 - a) u.
    const double turned_left = dt * (lag.beta * left + (1.0 - lag.beta) * target_left);
    const double turned_right = dt * (lag.beta * right + (1.0 - lag.beta) * target_right);
    left = lag.a * left + (1.0 - lag.a) * target_left;
    right = lag.a * right + (1.0 - lag.a) * target_right;
    pose = integrate_arc(pose, robot.wheel_radius * turned_left, robot.wheel_radius * turned_right,
                         robot.half_track);
    if (((k + 1) % stride == 0 || k + 1 == stages) && out.path_points < kMax) {
      auto& point = out.path[static_cast<std::size_t>(out.path_points++)];
      point = {static_cast<float>(pose.x), static_cast<float>(pose.y)};
    }
  }
}

}  // namespace ddrive
