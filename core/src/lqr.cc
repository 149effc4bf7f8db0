#include "ddrive/core/lqr.h"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <cmath>
#include <stdexcept>

#include "ddrive/core/linearization.h"
#include "doubling.h"
#include "gain_common.h"

namespace ddrive {
std::array<std::complex<double>, 3> closed_loop_eigenvalues(const StateMatrix& a,
                                                            const InputMatrix& b,
                                                            const Gain& k) noexcept {
  StateMatrix closed_loop = a;
  closed_loop.noalias() -= b * k;
  std::array<std::complex<double>, 3> values{};
  if (!closed_loop.allFinite()) {
    values.fill(std::complex<double>(std::nan(""), 0.0));
    return values;
  }
  const Eigen::EigenSolver<StateMatrix> solver(closed_loop, /*computeEigenvectors=*/false);
  for (int i = 0; i < 3; ++i) values[static_cast<std::size_t>(i)] = solver.eigenvalues()(i);
  return values;
}

LqrSolver::LqrSolver(const StateMatrix& q, const InputWeight& r, double dt, DareOptions options)
    : q_(q), r_(r), dt_(dt), options_(options) {
  detail::check_weights_and_period(q, r, dt);
  rotation_invariant_ = detail::rotation_invariant(q);
  decoupled_ = detail::decoupled(q, r);
}

LqrSolution LqrSolver::solve(double v_d, double theta_d) const noexcept {
  if (decoupled_) return rotate(solve_decoupled(v_d), theta_d);
  if (rotation_invariant_) return rotate(solve_direct(v_d, 0.0), theta_d);
  return solve_direct(v_d, theta_d);
}

LqrSolution LqrSolver::solve_decoupled(double v_d) const noexcept {
  // At theta = 0: A = [[1, 0, 0], [0, 1, V dt], [0, 0, 1]], B = [[dt, 0], [0, 0], [0, dt]],
  // Q = diag(q, q, q_theta), R = diag(r_v, r_omega): x and (y, theta) do not interact.
  const double dt = dt_;
  const double b2 = dt * dt;

  // x: p = p + q - p^2 dt^2 / (r_v + dt^2 p)  <=>  dt^2 p^2 - q dt^2 p - q r_v = 0.
  const double q_x = q_(0, 0);
  const double r_v = r_(0, 0);
  const double p_x =
      (q_x * b2 + std::sqrt(q_x * q_x * b2 * b2 + 4.0 * b2 * q_x * r_v)) / (2.0 * b2);
  const double k_x = dt * p_x / (r_v + b2 * p_x);

  // (y, theta): A2 = [[1, V dt], [0, 1]], B2 = [0, dt]^T, Q2 = diag(q, q_theta), R2 = r_omega,
  // by the doubling algorithm of riccati.cc on 2x2 matrices (G = B2 B2^T / r_omega).
  const double r_w = r_(1, 1);
  using Matrix2 = Eigen::Matrix2d;
  Matrix2 a2;
  a2 << 1.0, v_d * dt, 0.0, 1.0;
  Matrix2 g2;
  g2 << 0.0, 0.0, 0.0, b2 / r_w;
  const Matrix2 q2 = Eigen::Vector2d(q_(1, 1), q_(2, 2)).asDiagonal();
  const detail::DoublingResult<2> doubling = detail::structured_doubling<2>(a2, g2, q2, options_);
  const Matrix2& hk = doubling.h;
  LqrSolution solution;
  solution.converged = doubling.converged;
  solution.iterations = doubling.iterations;
  // K2 = (r_omega + B2^T P2 B2)^{-1} B2^T P2 A2, with B2^T P2 = dt * (row 1 of P2).
  const Eigen::RowVector2d bt_p = dt * hk.row(1);
  const double s = r_w + dt * bt_p(1);
  const Eigen::RowVector2d k2 = (bt_p * a2) / s;

  solution.p << p_x, 0.0, 0.0,  //
      0.0, hk(0, 0), hk(0, 1),  //
      0.0, hk(1, 0), hk(1, 1);
  solution.k << k_x, 0.0, 0.0,  //
      0.0, k2(0), k2(1);
  // Residual of the 2x2 equation (the scalar one is solved exactly).
  const Matrix2 residual2 = a2.transpose() * hk * a2 - (bt_p * a2).transpose() * k2 + q2 - hk;
  solution.residual = residual2.norm() / std::max(1.0, solution.p.norm());
  if (!std::isfinite(solution.residual)) solution.converged = false;

  // A - B K is block diagonal: 1 - dt k_x, and [[1, V dt], [-dt k_y, 1 - dt k_theta]].
  solution.eigenvalues[0] = std::complex<double>(1.0 - dt * k_x, 0.0);
  const std::array<std::complex<double>, 2> pair =
      detail::eigenvalues_2x2(1.0, v_d * dt, -dt * k2(0), 1.0 - dt * k2(1));
  solution.eigenvalues[1] = pair[0];
  solution.eigenvalues[2] = pair[1];
  solution.spectral_radius = detail::largest_magnitude(solution.eigenvalues);
  return solution;
}

LqrSolution LqrSolver::solve_direct(double v_d, double theta_d) const noexcept {
  const Linearization lin = linearize(v_d, theta_d, dt_);
  const DareSolution dare = solve_dare_unchecked(lin.a, lin.b, q_, r_, options_);
  LqrSolution solution;
  solution.p = dare.p;
  solution.converged = dare.converged;
  solution.iterations = dare.iterations;
  solution.residual = dare.residual;
  solution.k = lqr_gain_from_p(lin.a, lin.b, r_, dare.p);
  solution.eigenvalues = closed_loop_eigenvalues(lin.a, lin.b, solution.k);
  solution.spectral_radius = detail::largest_magnitude(solution.eigenvalues);
  return solution;
}

LqrSolution LqrSolver::rotate(LqrSolution at_zero, double theta_d) const noexcept {
  if (theta_d == 0.0) return at_zero;
  // P(theta) = T P(0) T^T and K(theta) = K(0) T^T; A - B K is similar to its value at 0,
  // so the eigenvalues and the residual (rotation preserves the Frobenius norm) carry over.
  const StateMatrix t = detail::frame_rotation<3>(theta_d);
  LqrSolution rotated = at_zero;
  rotated.p.noalias() = t * at_zero.p * t.transpose();
  rotated.k.noalias() = at_zero.k * t.transpose();
  return rotated;
}

}  // namespace ddrive
