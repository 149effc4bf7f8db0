#include "ddrive/core/lqi.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "ddrive/core/angle.h"
#include "ddrive/core/linearization.h"
#include "doubling.h"
#include "gain_common.h"

namespace ddrive {
namespace {

using InputMatrix5 = Eigen::Matrix<double, 5, 2>;

// K = (R + B^T P B)^{-1} B^T P A by a Cholesky solve, and the DARE's relative residual.
template <int N, int M>
void gain_and_residual(const Eigen::Matrix<double, N, N>& a, const Eigen::Matrix<double, N, M>& b,
                       const Eigen::Matrix<double, N, N>& q, const Eigen::Matrix<double, M, M>& r,
                       const Eigen::Matrix<double, N, N>& p, Eigen::Matrix<double, M, N>& k,
                       double& residual) {
  Eigen::Matrix<double, M, M> s = r;
  s.noalias() += b.transpose() * p * b;
  Eigen::Matrix<double, M, N> bt_p_a;
  bt_p_a.noalias() = b.transpose() * p * a;
  k = s.llt().solve(bt_p_a);
  Eigen::Matrix<double, N, N> rhs = q;
  rhs.noalias() += a.transpose() * p * a;
  rhs.noalias() -= bt_p_a.transpose() * k;
  residual = (rhs - p).norm() / std::max(1.0, p.norm());
}

template <int N>
double spectral_radius_of(const Eigen::Matrix<double, N, N>& m) {
  if (!m.allFinite()) return std::nan("");
  const Eigen::EigenSolver<Eigen::Matrix<double, N, N>> solver(m, false);
  return solver.eigenvalues().cwiseAbs().maxCoeff();
}

}  // namespace

void augmented_model(double v_d, double theta_d, double dt, AugmentedMatrix& a,
                     Eigen::Matrix<double, 5, 2>& b) {
  const Linearization lin = linearize(v_d, theta_d, dt);
  a.setZero();
  a.topLeftCorner<3, 3>() = lin.a;
  const double c = std::cos(theta_d);
  const double s = std::sin(theta_d);
  // z_along += dt (c e_x + s e_y), z_cross += dt (-s e_x + c e_y).
  a(3, 0) = dt * c;
  a(3, 1) = dt * s;
  a(4, 0) = -dt * s;
  a(4, 1) = dt * c;
  a(3, 3) = 1.0;
  a(4, 4) = 1.0;
  b.setZero();
  b.topRows<3>() = lin.b;
}

LqiSolver::LqiSolver(const StateMatrix& q, const InputWeight& r,
                     const std::array<double, 2>& q_integral, double dt, DareOptions options)
    : q_(q), r_(r), q_integral_(q_integral), dt_(dt), options_(options) {
  detail::check_weights_and_period(q, r, dt);
  for (double weight : q_integral) {
    if (!std::isfinite(weight) || weight <= 0.0) {
      throw std::invalid_argument("the integral weights must be finite and positive");
    }
  }
  rotation_invariant_ = detail::rotation_invariant(q);
  decoupled_ = detail::decoupled(q, r);
}

LqiSolution LqiSolver::solve(double v_d, double theta_d) const noexcept {
  if (!rotation_invariant_) return solve_general(v_d, theta_d);
  LqiSolution at_zero = decoupled_ ? solve_decoupled(v_d) : solve_general(v_d, 0.0);
  if (theta_d == 0.0) return at_zero;
  // P(theta) = T P(0) T^T, K(theta) = K(0) T^T; A - B K is similar to its value at 0.
  const AugmentedMatrix t = detail::frame_rotation<5>(theta_d);
  LqiSolution rotated = at_zero;
  rotated.p.noalias() = t * at_zero.p * t.transpose();
  rotated.k.noalias() = at_zero.k * t.transpose();
  return rotated;
}

LqiSolution LqiSolver::solve_general(double v_d, double theta_d) const noexcept {
  AugmentedMatrix a;
  InputMatrix5 b;
  augmented_model(v_d, theta_d, dt_, a, b);
  AugmentedMatrix q = AugmentedMatrix::Zero();
  q.topLeftCorner<3, 3>() = q_;
  q(3, 3) = q_integral_[0];
  q(4, 4) = q_integral_[1];
  // G = B R^{-1} B^T by a Cholesky solve of R X = B^T.
  const Eigen::Matrix<double, 2, 5> r_inv_bt = r_.llt().solve(b.transpose());
  AugmentedMatrix g;
  g.noalias() = b * r_inv_bt;
  const detail::DoublingResult<5> doubling = detail::structured_doubling<5>(a, g, q, options_);
  LqiSolution solution;
  solution.p = doubling.h;
  solution.converged = doubling.converged;
  solution.iterations = doubling.iterations;
  gain_and_residual<5, 2>(a, b, q, r_, solution.p, solution.k, solution.residual);
  AugmentedMatrix closed_loop = a;
  closed_loop.noalias() -= b * solution.k;
  solution.spectral_radius = spectral_radius_of<5>(closed_loop);
  if (!std::isfinite(solution.residual) || !std::isfinite(solution.spectral_radius)) {
    solution.converged = false;
  }
  return solution;
}

LqiSolution LqiSolver::solve_decoupled(double v_d) const noexcept {
  const double dt = dt_;
  // (x, z_along) by V: A = [[1, 0], [dt, 1]], B = [dt, 0]^T, Q = diag(q_x, q_za), R = r_v.
  Eigen::Matrix2d a2;
  a2 << 1.0, 0.0, dt, 1.0;
  Eigen::Matrix<double, 2, 1> b2(dt, 0.0);
  const Eigen::Matrix2d q2 = Eigen::Vector2d(q_(0, 0), q_integral_[0]).asDiagonal();
  Eigen::Matrix2d g2 = Eigen::Matrix2d::Zero();
  g2(0, 0) = dt * dt / r_(0, 0);
  const detail::DoublingResult<2> along = detail::structured_doubling<2>(a2, g2, q2, options_);
  Eigen::Matrix<double, 1, 2> k2;
  double residual2 = 0.0;
  gain_and_residual<2, 1>(a2, b2, q2, Eigen::Matrix<double, 1, 1>(r_(0, 0)), along.h, k2,
                          residual2);

  // (y, theta, z_cross) by omega: A = [[1, V dt, 0], [0, 1, 0], [dt, 0, 1]], B = [0, dt, 0]^T.
  Eigen::Matrix3d a3;
  a3 << 1.0, v_d * dt, 0.0,  //
      0.0, 1.0, 0.0,         //
      dt, 0.0, 1.0;
  Eigen::Matrix<double, 3, 1> b3(0.0, dt, 0.0);
  const Eigen::Matrix3d q3 = Eigen::Vector3d(q_(1, 1), q_(2, 2), q_integral_[1]).asDiagonal();
  Eigen::Matrix3d g3 = Eigen::Matrix3d::Zero();
  g3(1, 1) = dt * dt / r_(1, 1);
  const detail::DoublingResult<3> cross = detail::structured_doubling<3>(a3, g3, q3, options_);
  Eigen::Matrix<double, 1, 3> k3;
  double residual3 = 0.0;
  gain_and_residual<3, 1>(a3, b3, q3, Eigen::Matrix<double, 1, 1>(r_(1, 1)), cross.h, k3,
                          residual3);

  // Back in the order [x, y, theta, z_along, z_cross].
  LqiSolution solution;
  solution.k << k2(0), 0.0, 0.0, k2(1), 0.0,  //
      0.0, k3(0), k3(1), 0.0, k3(2);
  solution.p.setZero();
  const int along_index[2] = {0, 3};
  const int cross_index[3] = {1, 2, 4};
  for (int i = 0; i < 2; ++i) {
    for (int j = 0; j < 2; ++j) solution.p(along_index[i], along_index[j]) = along.h(i, j);
  }
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) solution.p(cross_index[i], cross_index[j]) = cross.h(i, j);
  }
  solution.converged = along.converged && cross.converged;
  solution.iterations = std::max(along.iterations, cross.iterations);
  solution.residual = std::max(residual2, residual3);
  Eigen::Matrix2d closed2 = a2;
  closed2.noalias() -= b2 * k2;
  Eigen::Matrix3d closed3 = a3;
  closed3.noalias() -= b3 * k3;
  solution.spectral_radius =
      std::max(detail::spectral_radius_2x2(closed2), detail::spectral_radius_3x3(closed3));
  if (!std::isfinite(solution.residual) || !std::isfinite(solution.spectral_radius)) {
    solution.converged = false;
  }
  return solution;
}

IntegralAction::IntegralAction(const StateMatrix& q, const InputWeight& r,
                               const IntegralConfig& config, double dt)
    : solver_(q, r, config.q, dt), config_(config), dt_(dt) {}

UnicycleInput IntegralAction::control(const State& error, double v_d, double omega_d,
                                      double theta_d, LqrSolution& lqr,
                                      const Eigen::Vector2d* integrand) noexcept {
  if (has_last_ && std::abs(wrap_angle(theta_d - last_theta_)) > 0.5 * kPi) reset();
  last_theta_ = theta_d;
  has_last_ = true;
  const LqiSolution solution = solver_.solve(v_d, theta_d);
  AugmentedState state;
  state << error, z_;
  Input u;
  u.noalias() = -solution.k * state;
  lqr.k = solution.k.leftCols<3>();
  lqr.spectral_radius = solution.spectral_radius;
  lqr.converged = solution.converged;
  lqr.iterations = solution.iterations;
  lqr.residual = solution.residual;
  // The position error in the desired frame: along and across the direction of travel.
  const double c = std::cos(theta_d);
  const double s = std::sin(theta_d);
  const double ex = integrand ? (*integrand)(0) : error(0);
  const double ey = integrand ? (*integrand)(1) : error(1);
  pending_ = dt_ * Eigen::Vector2d(c * ex + s * ey, -s * ex + c * ey);
  has_pending_ = true;
  return UnicycleInput{u(0) + v_d, u(1) + omega_d};
}

void IntegralAction::applied(bool saturated) noexcept {
  if (!has_pending_) return;
  has_pending_ = false;
  if (config_.anti_windup == AntiWindup::kConditional && saturated) return;
  z_ += pending_;
  if (config_.anti_windup != AntiWindup::kNone) {
    z_ = z_.cwiseMax(-config_.limit).cwiseMin(config_.limit);
  }
}

void IntegralAction::reset() noexcept {
  z_.setZero();
  has_pending_ = false;
}

}  // namespace ddrive
