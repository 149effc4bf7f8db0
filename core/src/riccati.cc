// Structure-preserving doubling algorithm (SDA) for the discrete algebraic Riccati equation.
//
// E. K.-W. Chu, H.-Y. Fan, W.-W. Lin, "A structure-preserving doubling algorithm for
// continuous-time algebraic Riccati equations", Linear Algebra Appl. 396 (2005), and its
// discrete-time form (Chu, Fan, Lin, Wang, Int. J. Control 77, 2004). With
//   A_0 = A,  G_0 = B R^{-1} B^T,  H_0 = Q
// each step doubles the horizon of the underlying Riccati recursion:
//   W       = I + G_k H_k
//   A_{k+1} = A_k W^{-1} A_k
//   G_{k+1} = G_k + A_k W^{-1} G_k A_k^T
//   H_{k+1} = H_k + A_k^T H_k W^{-1} A_k
// and H_k converges quadratically to the stabilizing P when (A, B) is stabilizable and
// (A, Q^{1/2}) detectable. Plain Riccati iteration converges linearly with the square of the
// closed-loop spectral radius, which is close to 1 at small V_d: hundreds to millions of steps.
#include "ddrive/core/riccati.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "doubling.h"

namespace ddrive {
namespace {

template <typename Matrix>
bool all_finite(const Matrix& m) {
  return m.allFinite();
}

template <typename Matrix>
bool is_symmetric(const Matrix& m) {
  const double scale = std::max(1.0, m.cwiseAbs().maxCoeff());
  return (m - m.transpose()).cwiseAbs().maxCoeff() <= 1e-12 * scale;
}

}  // namespace

std::optional<std::string> check_state_weight(const StateMatrix& q) {
  if (!all_finite(q)) return "Q must have finite entries";
  if (!is_symmetric(q)) return "Q must be symmetric";
  for (int i = 0; i < 3; ++i) {
    if (!(q(i, i) > 0.0)) {
      std::ostringstream message;
      message << "Q must have a positive diagonal: Q(" << i << "," << i << ") = " << q(i, i);
      return message.str();
    }
  }
  const Eigen::SelfAdjointEigenSolver<StateMatrix> eigen(q, Eigen::EigenvaluesOnly);
  const double smallest = eigen.eigenvalues()(0);
  if (smallest < -1e-12 * eigen.eigenvalues()(2)) {
    std::ostringstream message;
    message << "Q must be positive semidefinite: its smallest eigenvalue is " << smallest;
    return message.str();
  }
  return std::nullopt;
}

std::optional<std::string> check_input_weight(const InputWeight& r) {
  if (!all_finite(r)) return "R must have finite entries";
  if (!is_symmetric(r)) return "R must be symmetric";
  // A symmetric 2x2 matrix is positive definite iff r11 > 0 and det > 0 (Sylvester).
  const double det = r(0, 0) * r(1, 1) - r(0, 1) * r(1, 0);
  if (!(r(0, 0) > 0.0) || !(r(1, 1) > 0.0) || !(det > 0.0)) {
    std::ostringstream message;
    message << "R must be positive definite: diagonal (" << r(0, 0) << ", " << r(1, 1)
            << "), determinant " << det;
    return message.str();
  }
  return std::nullopt;
}

DareSolution solve_dare(const StateMatrix& a, const InputMatrix& b, const StateMatrix& q,
                        const InputWeight& r, const DareOptions& options) {
  if (!all_finite(a) || !all_finite(b)) throw std::invalid_argument("A and B must be finite");
  if (auto problem = check_state_weight(q)) throw std::invalid_argument(*problem);
  if (auto problem = check_input_weight(r)) throw std::invalid_argument(*problem);
  return solve_dare_unchecked(a, b, q, r, options);
}

DareSolution solve_dare_unchecked(const StateMatrix& a, const InputMatrix& b, const StateMatrix& q,
                                  const InputWeight& r, const DareOptions& options) noexcept {
  // G_0 = B R^{-1} B^T, by a Cholesky solve of R X = B^T.
  const Eigen::LLT<InputWeight> r_llt(r);
  const Eigen::Matrix<double, 2, 3> r_inv_bt = r_llt.solve(b.transpose());
  StateMatrix g;
  g.noalias() = b * r_inv_bt;
  const detail::DoublingResult<3> doubling = detail::structured_doubling<3>(a, g, q, options);

  DareSolution solution;
  solution.converged = doubling.converged;
  solution.iterations = doubling.iterations;
  solution.p = doubling.h;
  solution.residual = dare_residual(a, b, q, r, solution.p);
  if (!std::isfinite(solution.residual)) solution.converged = false;
  return solution;
}

double dare_residual(const StateMatrix& a, const InputMatrix& b, const StateMatrix& q,
                     const InputWeight& r, const StateMatrix& p) noexcept {
  InputWeight s = r;
  s.noalias() += b.transpose() * p * b;  // R + B^T P B
  Eigen::Matrix<double, 2, 3> bt_p_a;
  bt_p_a.noalias() = b.transpose() * p * a;
  const Eigen::Matrix<double, 2, 3> k = s.llt().solve(bt_p_a);
  StateMatrix rhs = q;
  rhs.noalias() += a.transpose() * p * a;
  rhs.noalias() -= bt_p_a.transpose() * k;  // A^T P B (R + B^T P B)^{-1} B^T P A
  return (rhs - p).norm() / std::max(1.0, p.norm());
}

Gain lqr_gain_from_p(const StateMatrix& a, const InputMatrix& b, const InputWeight& r,
                     const StateMatrix& p) noexcept {
  InputWeight s = r;
  s.noalias() += b.transpose() * p * b;
  Eigen::Matrix<double, 2, 3> bt_p_a;
  bt_p_a.noalias() = b.transpose() * p * a;
  return s.llt().solve(bt_p_a);  // solve (R + B^T P B) K = B^T P A, no inverse
}

}  // namespace ddrive
