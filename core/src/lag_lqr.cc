#include "ddrive/core/lag_lqr.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

#include "ddrive/core/linearization.h"
#include "ddrive/core/predictor.h"
#include "doubling.h"
#include "gain_common.h"

namespace ddrive {
namespace {

template <int N>
using Square = Eigen::Matrix<double, N, N>;

template <int N>
double spectral_radius_of(const Square<N>& m) {
  if (!m.allFinite()) return std::nan("");
  // Closed forms up to 3 x 3 (an eigensolver costs more than the rest of a small gain).
  if constexpr (N == 2) return detail::spectral_radius_2x2(m);
  if constexpr (N == 3) return detail::spectral_radius_3x3(m);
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

// The block omega drives at V_d (decoupled weights, theta_d = 0), with the lag's a and beta:
// (b_d = dt beta, b_e = dt (1 - beta): the travel of d and of du within the step)
//   y' = y + V_d dt theta,  theta' = theta + b_d d_omega + b_e du,  z' = z + dt y (integrals),
//   d_omega' = a d_omega + (1 - a) du.
template <int N>
void cross_model(double v_d, double dt, double a, double beta, Square<N>& a_n,
                 Eigen::Matrix<double, N, 1>& b_n) {
  a_n.setZero();
  b_n.setZero();
  const int d = N - 1;
  a_n(0, 0) = 1.0;
  a_n(0, 1) = v_d * dt;
  a_n(1, 1) = 1.0;
  a_n(1, d) = dt * beta;
  if constexpr (N == 4) {
    a_n(2, 0) = dt;
    a_n(2, 2) = 1.0;
  }
  a_n(d, d) = a;
  b_n(1) = dt * (1.0 - beta);
  b_n(d) = 1.0 - a;
}

// X = A_K^T X A_K + C for symmetric C (the Stein equation), on the N (N + 1) / 2 entries
// X_kl, k <= l: the equation of entry (i, j) is X_ij - sum_{k,l} A_K(k,i) X_kl A_K(l,j) = C_ij.
// False when the answer is not finite (A_K has eigenvalues with lambda_i lambda_j = 1); the
// caller checks the closed loop it leads to.
template <int N>
bool solve_stein(const Square<N>& a_k, const Square<N>& c, Square<N>& x) {
  constexpr int kM = N * (N + 1) / 2;
  Eigen::Matrix<double, kM, kM> m;
  Eigen::Matrix<double, kM, 1> rhs;
  std::array<std::array<int, N>, N> index{};
  int next = 0;
  for (int k = 0; k < N; ++k) {
    for (int l = k; l < N; ++l) {
      index[static_cast<std::size_t>(k)][static_cast<std::size_t>(l)] = next;
      index[static_cast<std::size_t>(l)][static_cast<std::size_t>(k)] = next;
      ++next;
    }
  }
  for (int i = 0; i < N; ++i) {
    for (int j = i; j < N; ++j) {
      const int row = index[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)];
      m.row(row).setZero();
      m(row, row) = 1.0;
      rhs(row) = c(i, j);
      for (int k = 0; k < N; ++k) {
        for (int l = 0; l < N; ++l) {
          m(row, index[static_cast<std::size_t>(k)][static_cast<std::size_t>(l)]) -=
              a_k(k, i) * a_k(l, j);
        }
      }
    }
  }
  const Eigen::PartialPivLU<Eigen::Matrix<double, kM, kM>> lu(m);
  const Eigen::Matrix<double, kM, 1> entries = lu.solve(rhs);
  for (int k = 0; k < N; ++k) {
    for (int l = 0; l < N; ++l) {
      x(k, l) = entries(index[static_cast<std::size_t>(k)][static_cast<std::size_t>(l)]);
    }
  }
  return x.allFinite();
}

// Newton's method for the DARE of a single-input pair from P (Hewer 1971): K = (r + b^T P b)^{-1}
// b^T P A, then P from the Stein equation of A - b K with C = Q + K^T r K. From a stabilizing
// K each step's K stabilizes and P decreases to the stabilizing solution, quadratically near
// it. True with P, K, the steps taken, the residual and the spectral radius when the result
// stabilizes and reaches `tolerance` in residual.
template <int N>
bool newton_dare(const Square<N>& a, const Eigen::Matrix<double, N, 1>& b, const Square<N>& q,
                 double r, int max_steps, double tolerance, Square<N>& p,
                 Eigen::Matrix<double, 1, N>& k, int& steps, double& residual, double& radius) {
  const auto gain = [&a, &b, r](const Square<N>& x) {
    const Eigen::Matrix<double, N, 1> x_b = x * b;
    const double s = r + b.dot(x_b);
    const Eigen::Matrix<double, 1, N> out = (x_b.transpose() * a) / s;
    return out;
  };
  // Residual of P = A^T P A - A^T P b (r + b^T P b)^{-1} b^T P A + Q, with K from P.
  const auto residual_of = [&a, &b, &q](const Square<N>& x, const Eigen::Matrix<double, 1, N>& kx) {
    const Eigen::Matrix<double, 1, N> bt_x_a = b.transpose() * x * a;
    Square<N> rhs = q;
    rhs.noalias() += a.transpose() * x * a;
    rhs.noalias() -= bt_x_a.transpose() * kx;
    return (rhs - x).norm() / std::max(1.0, x.norm());
  };
  steps = 0;
  k = gain(p);
  residual = residual_of(p, k);
  // Each step squares the residual near the solution: from a close warm start, two steps.
  while (!(residual <= tolerance) && steps < max_steps) {
    Square<N> a_k = a;
    a_k.noalias() -= b * k;
    Square<N> c = q;
    c.noalias() += r * (k.transpose() * k);
    Square<N> next;
    if (!solve_stein<N>(a_k, c, next)) return false;
    p = 0.5 * (next + next.transpose());
    ++steps;
    k = gain(p);
    residual = residual_of(p, k);
  }
  Square<N> closed_loop = a;
  closed_loop.noalias() -= b * k;
  radius = spectral_radius_of<N>(closed_loop);
  return std::isfinite(residual) && residual <= tolerance && radius < 1.0;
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
  if (!decoupled_) return;
  // The block V drives: (x, z_along, d_V) with integrals, else (x, d_V); V_d leaves it alone.
  const double b_e = dt * (1.0 - beta_);  // the travel of du within the step
  const double b_d = dt * beta_;          // the travel of d
  const Eigen::Matrix<double, 1, 1> r_v(r(0, 0));
  if (q_integral_) {
    Square<3> a3;
    a3 << 1.0, 0.0, b_d,  //
        dt, 1.0, 0.0,     //
        0.0, 0.0, a_;
    const Eigen::Vector3d b3(b_e, 0.0, 1.0 - a_);
    const Square<3> q3 = Eigen::Vector3d(q(0, 0), (*q_integral_)[0], 0.0).asDiagonal();
    const Solved<3, 1> along = solve_block<3, 1>(a3, b3, q3, r_v, options_);
    along_k_ = along.k;
    along_converged_ = along.converged;
    along_iterations_ = along.iterations;
    along_residual_ = along.residual;
    along_spectral_radius_ = along.spectral_radius;
  } else {
    Square<2> a2;
    a2 << 1.0, b_d,  //
        0.0, a_;
    const Eigen::Vector2d b2(b_e, 1.0 - a_);
    const Square<2> q2 = Eigen::Vector2d(q(0, 0), 0.0).asDiagonal();
    const Solved<2, 1> along = solve_block<2, 1>(a2, b2, q2, r_v, options_);
    along_k_ << along.k(0), 0.0, along.k(1);
    along_converged_ = along.converged;
    along_iterations_ = along.iterations;
    along_residual_ = along.residual;
    along_spectral_radius_ = along.spectral_radius;
  }
}

LagLqrSolution LagLqrSolver::solve(double v_d, double theta_d) const noexcept {
  if (!rotation_invariant_) return solve_general(v_d, theta_d);
  LagLqrSolution out = decoupled_ ? solve_decoupled(v_d) : solve_general(v_d, 0.0);
  if (theta_d != 0.0) rotate_gain(out.k_error, theta_d);
  return out;
}

LagLqrSolution LagLqrSolver::solve_warm(double v_d, double theta_d) noexcept {
  if (!decoupled_) return solve(v_d, theta_d);
  // The same V_d: the same block, to the bit.
  if (!warm_valid_ || v_d != warm_v_) {
    CrossBlock block = warm_;
    if (!(warm_valid_ && cross_warm(v_d, block))) {
      block = cross_cold(v_d);
      ++cold_solves_;
    }
    warm_ = block;
    warm_v_ = v_d;
    warm_valid_ = warm_.converged;
  }
  LagLqrSolution out = combine(warm_);
  if (theta_d != 0.0) rotate_gain(out.k_error, theta_d);
  return out;
}

LagLqrSolution LagLqrSolver::solve_general(double v_d, double theta_d) const noexcept {
  if (q_integral_) {
    return solve_full<7>(v_d, theta_d, dt_, motor_lag_, q_, r_, q_integral_, options_);
  }
  return solve_full<5>(v_d, theta_d, dt_, motor_lag_, q_, r_, q_integral_, options_);
}

LagLqrSolver::CrossBlock LagLqrSolver::cross_cold(double v_d) const noexcept {
  CrossBlock out;
  const Eigen::Matrix<double, 1, 1> r_w(r_(1, 1));
  if (q_integral_) {
    Square<4> a4;
    Eigen::Vector4d b4;
    cross_model<4>(v_d, dt_, a_, beta_, a4, b4);
    const Square<4> q4 = Eigen::Vector4d(q_(1, 1), q_(2, 2), (*q_integral_)[1], 0.0).asDiagonal();
    const Solved<4, 1> cross = solve_block<4, 1>(a4, b4, q4, r_w, options_);
    out.p = cross.p;
    out.k = cross.k;
    out.converged = cross.converged;
    out.iterations = cross.iterations;
    out.residual = cross.residual;
    out.spectral_radius = cross.spectral_radius;
    return out;
  }
  Square<3> a3;
  Eigen::Vector3d b3;
  cross_model<3>(v_d, dt_, a_, beta_, a3, b3);
  const Square<3> q3 = Eigen::Vector3d(q_(1, 1), q_(2, 2), 0.0).asDiagonal();
  const Solved<3, 1> cross = solve_block<3, 1>(a3, b3, q3, r_w, options_);
  out.p.topLeftCorner<3, 3>() = cross.p;
  out.k.head<3>() = cross.k;
  out.converged = cross.converged;
  out.iterations = cross.iterations;
  out.residual = cross.residual;
  out.spectral_radius = cross.spectral_radius;
  return out;
}

bool LagLqrSolver::cross_warm(double v_d, CrossBlock& block) const noexcept {
  const double r_w = r_(1, 1);
  bool ok = false;
  if (q_integral_) {
    Square<4> a4;
    Eigen::Vector4d b4;
    cross_model<4>(v_d, dt_, a_, beta_, a4, b4);
    const Square<4> q4 = Eigen::Vector4d(q_(1, 1), q_(2, 2), (*q_integral_)[1], 0.0).asDiagonal();
    Square<4> p = block.p;
    Eigen::RowVector4d k;
    ok = newton_dare<4>(a4, b4, q4, r_w, kWarmIterations, kWarmResidual, p, k, block.iterations,
                        block.residual, block.spectral_radius);
    block.p = p;
    block.k = k;
  } else {
    Square<3> a3;
    Eigen::Vector3d b3;
    cross_model<3>(v_d, dt_, a_, beta_, a3, b3);
    const Square<3> q3 = Eigen::Vector3d(q_(1, 1), q_(2, 2), 0.0).asDiagonal();
    Square<3> p = block.p.topLeftCorner<3, 3>();
    Eigen::RowVector3d k;
    ok = newton_dare<3>(a3, b3, q3, r_w, kWarmIterations, kWarmResidual, p, k, block.iterations,
                        block.residual, block.spectral_radius);
    block.p.topLeftCorner<3, 3>() = p;
    block.k.head<3>() = k;
  }
  block.converged = ok;
  return ok;
}

LagLqrSolution LagLqrSolver::combine(const CrossBlock& cross) const noexcept {
  LagLqrSolution out;
  out.k_error << along_k_(0), 0.0, 0.0,  //
      0.0, cross.k(0), cross.k(1);
  if (q_integral_) {
    out.k_integral << along_k_(1), 0.0,  //
        0.0, cross.k(2);
    out.k_speed << along_k_(2), 0.0,  //
        0.0, cross.k(3);
  } else {
    out.k_speed << along_k_(2), 0.0,  //
        0.0, cross.k(2);
  }
  out.converged = along_converged_ && cross.converged;
  out.iterations = std::max(along_iterations_, cross.iterations);
  out.residual = std::max(along_residual_, cross.residual);
  out.spectral_radius = std::max(along_spectral_radius_, cross.spectral_radius);
  return out;
}

LagLqrSolution LagLqrSolver::solve_decoupled(double v_d) const noexcept {
  return combine(cross_cold(v_d));
}

}  // namespace ddrive
