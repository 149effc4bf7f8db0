#include "ddrive/core/lag_lqr.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "ddrive/core/linearization.h"
#include "ddrive/core/predictor.h"
#include "doubling.h"

namespace ddrive {
namespace {

template <int N>
using Square = Eigen::Matrix<double, N, N>;

template <int N>
double spectral_radius_of(const Square<N>& m) {
  if (!m.allFinite()) return std::nan("");
  const Eigen::EigenSolver<Square<N>> solver(m, /*computeEigenvectors=*/false);
  return solver.eigenvalues().cwiseAbs().maxCoeff();
}

// One DARE by doubling, then K = (R + B^T P B)^{-1} B^T P A by a Cholesky solve, the relative
// residual and the closed loop's spectral radius.
template <int N, int M>
struct Solved {
  Square<N> p;
  Eigen::Matrix<double, M, N> k;
  bool converged = false;
  int iterations = 0;
  double residual = 0.0;
  double spectral_radius = 0.0;
};

template <int N, int M>
Solved<N, M> solve_block(const Square<N>& a, const Eigen::Matrix<double, N, M>& b,
                         const Square<N>& q, const Square<M>& r, const DareOptions& options) {
  // G = B R^{-1} B^T.
  const Eigen::Matrix<double, M, N> r_inv_bt = r.llt().solve(b.transpose());
  Square<N> g;
  g.noalias() = b * r_inv_bt;
  const detail::DoublingResult<N> doubling = detail::structured_doubling<N>(a, g, q, options);
  Solved<N, M> out;
  out.p = doubling.h;
  out.converged = doubling.converged;
  out.iterations = doubling.iterations;
  Square<M> s = r;
  s.noalias() += b.transpose() * out.p * b;
  Eigen::Matrix<double, M, N> bt_p_a;
  bt_p_a.noalias() = b.transpose() * out.p * a;
  out.k = s.llt().solve(bt_p_a);
  // Residual of P = A^T P A - (B^T P A)^T K + Q.
  Square<N> rhs = q;
  rhs.noalias() += a.transpose() * out.p * a;
  rhs.noalias() -= bt_p_a.transpose() * out.k;
  out.residual = (rhs - out.p).norm() / std::max(1.0, out.p.norm());
  Square<N> closed_loop = a;
  closed_loop.noalias() -= b * out.k;
  out.spectral_radius = spectral_radius_of<N>(closed_loop);
  if (!std::isfinite(out.residual) || !std::isfinite(out.spectral_radius)) out.converged = false;
  return out;
}

// blockdiag(R(theta), 1, I): K(theta) = K(0) T^T moves only the e_x, e_y columns.
void rotate_gain(Gain& k, double theta) {
  const double c = std::cos(theta);
  const double s = std::sin(theta);
  for (int row = 0; row < 2; ++row) {
    const double kx = k(row, 0);
    const double ky = k(row, 1);
    k(row, 0) = c * kx - s * ky;
    k(row, 1) = s * kx + c * ky;
  }
}

template <int N>
LagLqrSolution solve_full(double v_d, double theta_d, double dt, double motor_lag,
                          const StateMatrix& q3, const InputWeight& r,
                          const std::optional<std::array<double, 2>>& q_integral,
                          const DareOptions& options) {
  Eigen::MatrixXd a_dynamic;
  Eigen::MatrixXd b_dynamic;
  lag_model(v_d, theta_d, dt, motor_lag, q_integral.has_value(), a_dynamic, b_dynamic);
  const Square<N> a = a_dynamic;
  const Eigen::Matrix<double, N, 2> b = b_dynamic;
  Square<N> q = Square<N>::Zero();
  q.template topLeftCorner<3, 3>() = q3;
  if (q_integral) {
    q(3, 3) = (*q_integral)[0];
    q(4, 4) = (*q_integral)[1];
  }
  const Solved<N, 2> solved = solve_block<N, 2>(a, b, q, r, options);
  LagLqrSolution out;
  out.k_error = solved.k.template leftCols<3>();
  if (q_integral) out.k_integral = solved.k.template block<2, 2>(0, 3);
  out.k_speed = solved.k.template rightCols<2>();
  out.converged = solved.converged;
  out.iterations = solved.iterations;
  out.residual = solved.residual;
  out.spectral_radius = solved.spectral_radius;
  return out;
}

}  // namespace

void lag_model(double v_d, double theta_d, double dt, double motor_lag, bool integral,
               Eigen::MatrixXd& a, Eigen::MatrixXd& b) {
  const LagDiscretization lag = discretize_lag(motor_lag, dt);
  const Linearization lin = linearize(v_d, theta_d, dt);
  const int n = integral ? 7 : 5;
  const int d = n - 2;  // where d = [d_V, d_omega] starts
  a = Eigen::MatrixXd::Zero(n, n);
  b = Eigen::MatrixXd::Zero(n, 2);
  a.topLeftCorner(3, 3) = lin.a;
  a.block(0, d, 3, 2) = lag.beta * lin.b;   // e += B beta d
  b.topRows(3) = (1.0 - lag.beta) * lin.b;  // e += B (1 - beta) du
  if (integral) {
    const double c = std::cos(theta_d);
    const double s = std::sin(theta_d);
    // z_along += dt (c e_x + s e_y), z_cross += dt (-s e_x + c e_y).
    a(3, 0) = dt * c;
    a(3, 1) = dt * s;
    a(4, 0) = -dt * s;
    a(4, 1) = dt * c;
    a(3, 3) = 1.0;
    a(4, 4) = 1.0;
  }
  // d = a d + (1 - a) du.
  a(d, d) = lag.a;
  a(d + 1, d + 1) = lag.a;
  b(d, 0) = 1.0 - lag.a;
  b(d + 1, 1) = 1.0 - lag.a;
}

LagLqrSolver::LagLqrSolver(const StateMatrix& q, const InputWeight& r, double dt, double motor_lag,
                           const std::optional<std::array<double, 2>>& q_integral,
                           DareOptions options)
    : q_(q), r_(r), dt_(dt), motor_lag_(motor_lag), q_integral_(q_integral), options_(options) {
  if (auto problem = check_state_weight(q)) throw std::invalid_argument(*problem);
  if (auto problem = check_input_weight(r)) throw std::invalid_argument(*problem);
  if (q_integral) {
    for (double weight : *q_integral) {
      if (!std::isfinite(weight) || weight <= 0.0) {
        throw std::invalid_argument("the integral weights must be finite and positive");
      }
    }
  }
  if (!std::isfinite(dt) || dt <= 0.0)
    throw std::invalid_argument("dt must be finite and positive");
  if (!std::isfinite(motor_lag) || motor_lag < 0.0)
    throw std::invalid_argument("the motor lag must be finite and non-negative");
  const LagDiscretization lag = discretize_lag(motor_lag, dt);
  a_ = lag.a;
  beta_ = lag.beta;
  rotation_invariant_ = q(0, 0) == q(1, 1) && q(0, 1) == 0.0 && q(0, 2) == 0.0 && q(1, 2) == 0.0;
  decoupled_ = rotation_invariant_ && r(0, 1) == 0.0;
}

LagLqrSolution LagLqrSolver::solve(double v_d, double theta_d) const noexcept {
  if (!rotation_invariant_) return solve_general(v_d, theta_d);
  LagLqrSolution out = decoupled_ ? solve_decoupled(v_d) : solve_general(v_d, 0.0);
  if (theta_d != 0.0) rotate_gain(out.k_error, theta_d);
  return out;
}

LagLqrSolution LagLqrSolver::solve_general(double v_d, double theta_d) const noexcept {
  if (q_integral_) {
    return solve_full<7>(v_d, theta_d, dt_, motor_lag_, q_, r_, q_integral_, options_);
  }
  return solve_full<5>(v_d, theta_d, dt_, motor_lag_, q_, r_, q_integral_, options_);
}

LagLqrSolution LagLqrSolver::solve_decoupled(double v_d) const noexcept {
  const double dt = dt_;
  const double a = a_;
  const double b_e = dt * (1.0 - beta_);  // the travel of du within the step
  const double b_d = dt * beta_;          // the travel of d
  const Eigen::Matrix<double, 1, 1> r_v(r_(0, 0));
  const Eigen::Matrix<double, 1, 1> r_w(r_(1, 1));
  LagLqrSolution out;
  if (q_integral_) {
    // (x, z_along, d_V) by V.
    Square<3> a3;
    a3 << 1.0, 0.0, b_d,  //
        dt, 1.0, 0.0,     //
        0.0, 0.0, a;
    const Eigen::Vector3d b3(b_e, 0.0, 1.0 - a);
    const Square<3> q3 = Eigen::Vector3d(q_(0, 0), (*q_integral_)[0], 0.0).asDiagonal();
    const Solved<3, 1> along = solve_block<3, 1>(a3, b3, q3, r_v, options_);
    // (y, theta, z_cross, d_omega) by omega.
    Square<4> a4;
    a4 << 1.0, v_d * dt, 0.0, 0.0,  //
        0.0, 1.0, 0.0, b_d,         //
        dt, 0.0, 1.0, 0.0,          //
        0.0, 0.0, 0.0, a;
    const Eigen::Vector4d b4(0.0, b_e, 0.0, 1.0 - a);
    const Square<4> q4 = Eigen::Vector4d(q_(1, 1), q_(2, 2), (*q_integral_)[1], 0.0).asDiagonal();
    const Solved<4, 1> cross = solve_block<4, 1>(a4, b4, q4, r_w, options_);
    out.k_error << along.k(0), 0.0, 0.0,  //
        0.0, cross.k(0), cross.k(1);
    out.k_integral << along.k(1), 0.0,  //
        0.0, cross.k(2);
    out.k_speed << along.k(2), 0.0,  //
        0.0, cross.k(3);
    out.converged = along.converged && cross.converged;
    out.iterations = std::max(along.iterations, cross.iterations);
    out.residual = std::max(along.residual, cross.residual);
    out.spectral_radius = std::max(along.spectral_radius, cross.spectral_radius);
    return out;
  }
  // (x, d_V) by V.
  Square<2> a2;
  a2 << 1.0, b_d,  //
      0.0, a;
  const Eigen::Vector2d b2(b_e, 1.0 - a);
  const Square<2> q2 = Eigen::Vector2d(q_(0, 0), 0.0).asDiagonal();
  const Solved<2, 1> along = solve_block<2, 1>(a2, b2, q2, r_v, options_);
  // (y, theta, d_omega) by omega.
  Square<3> a3;
  a3 << 1.0, v_d * dt, 0.0,  //
      0.0, 1.0, b_d,         //
      0.0, 0.0, a;
  const Eigen::Vector3d b3(0.0, b_e, 1.0 - a);
  const Square<3> q3 = Eigen::Vector3d(q_(1, 1), q_(2, 2), 0.0).asDiagonal();
  const Solved<3, 1> cross = solve_block<3, 1>(a3, b3, q3, r_w, options_);
  out.k_error << along.k(0), 0.0, 0.0,  //
      0.0, cross.k(0), cross.k(1);
  out.k_speed << along.k(1), 0.0,  //
      0.0, cross.k(2);
  out.converged = along.converged && cross.converged;
  out.iterations = std::max(along.iterations, cross.iterations);
  out.residual = std::max(along.residual, cross.residual);
  out.spectral_radius = std::max(along.spectral_radius, cross.spectral_radius);
  return out;
}

}  // namespace ddrive
