#include "warm_start.h"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>

#include "ddrive/core/linearization.h"
#include "ddrive/core/riccati.h"

namespace ddrive::bench {
namespace {

double largest_magnitude(const std::array<std::complex<double>, 3>& values) {
  double largest = 0.0;
  for (const std::complex<double>& value : values) largest = std::max(largest, std::abs(value));
  return largest;
}

}  // namespace

LqrSolution solve_warm(const LqrSolver& solver, double v_d, double theta_d,
                       const StateMatrix& p_previous) noexcept {
  const Linearization lin = linearize(v_d, theta_d, solver.dt());
  const StateMatrix& q = solver.q();
  const InputWeight& r = solver.r();
  Gain k = lqr_gain_from_p(lin.a, lin.b, r, p_previous);
  if (largest_magnitude(closed_loop_eigenvalues(lin.a, lin.b, k)) >= 1.0) {
    return solver.solve(v_d, theta_d);
  }
  // Hewer's iteration: P_i solves the Stein equation P = Acl^T P Acl + Q + K_i^T R K_i, written
  // as (I - Acl^T (x) Acl^T) vec(P) = vec(Q + K_i^T R K_i); then K_{i+1} from P_i.
  using Matrix9 = Eigen::Matrix<double, 9, 9>;
  using Vector9 = Eigen::Matrix<double, 9, 1>;
  StateMatrix p = p_previous;
  LqrSolution solution;
  for (int iteration = 1; iteration <= solver.options().max_iterations; ++iteration) {
    StateMatrix closed_loop = lin.a;
    closed_loop.noalias() -= lin.b * k;
    StateMatrix stage = q;
    stage.noalias() += k.transpose() * r * k;
    Matrix9 stein = Matrix9::Identity();
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) {
        stein.block<3, 3>(3 * j, 3 * i) -= closed_loop(i, j) * closed_loop.transpose();
      }
    }
    const Vector9 vec_p = stein.partialPivLu().solve(Eigen::Map<const Vector9>(stage.data()));
    StateMatrix p_next = Eigen::Map<const StateMatrix>(vec_p.data());
    p_next = 0.5 * (p_next + p_next.transpose());
    const double change = (p_next - p).norm();
    p = p_next;
    k = lqr_gain_from_p(lin.a, lin.b, r, p);
    solution.iterations = iteration;
    if (!p.allFinite()) break;
    if (change <= 1e-12 * p.norm()) {
      solution.converged = true;
      break;
    }
  }
  solution.p = p;
  solution.k = k;
  solution.residual = dare_residual(lin.a, lin.b, q, r, p);
  solution.eigenvalues = closed_loop_eigenvalues(lin.a, lin.b, k);
  solution.spectral_radius = largest_magnitude(solution.eigenvalues);
  if (!std::isfinite(solution.residual)) solution.converged = false;
  return solution;
}

}  // namespace ddrive::bench
