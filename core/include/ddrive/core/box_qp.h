// A dense quadratic program with bounds on every variable, the problem each MPC step solves.
#pragma once

#include <Eigen/Core>
#include <limits>

namespace ddrive {

// Where a variable sits at the solution: at its lower bound, free, or at its upper bound.
enum BoxBound : int { kAtLower = -1, kFree = 0, kAtUpper = 1 };

struct BoxQpOptions {
  int max_iterations = 30;   // projected Newton steps; each one factors the free block of H
  double tolerance = 1e-10;  // on the KKT residual, see box_qp_kkt_residual()
};

struct BoxQpResult {
  bool converged = false;  // the KKT residual reached `tolerance` within `max_iterations`
  int iterations = 0;      // Newton steps taken (0 when the starting point already solves it)
  double kkt_residual = std::numeric_limits<double>::infinity();
  int active_count = 0;  // variables at a bound in the answer
};

// Solves
//
//   minimize    0.5 x^T H x + g^T x
//   subject to  lo <= x <= hi
//
// with H n x n symmetric positive definite, g, lo, hi and x of size n, 1 <= n <= max_size. Its
// solution is the unique x that satisfies the KKT conditions
//
//   H x + g = mu,   lo <= x <= hi,   mu_i >= 0 where x_i = lo_i,   mu_i <= 0 where x_i = hi_i,
//   mu_i = 0 where lo_i < x_i < hi_i,
//
// which hold exactly when x = clamp(x - (H x + g), lo, hi); the KKT residual is
// ||x - clamp(x - (H x + g), lo, hi)||_inf.
//
// `x` and `active` are read as the warm start and written with the answer: each variable whose
// `active` entry is kAtLower or kAtUpper starts at that bound, the others at `x` clamped into the
// box. On return `active(i)` says whether x(i) is at its lower bound, free, or at its upper one.
//
// The solver allocates its workspace once, for problems of up to `max_size` variables.
class BoxQpSolver {
 public:
  static constexpr int kMaxSize = 1000;

  // @throws std::invalid_argument if max_size < 1 or max_size > kMaxSize.
  explicit BoxQpSolver(int max_size);

  // @throws std::invalid_argument if H is not square, or g, lo, hi, x or active is not of H's size.
  // @throws std::invalid_argument if the size is 0 or exceeds max_size().
  // @throws std::invalid_argument if any entry of H, g, lo, hi or x is not finite.
  // @throws std::invalid_argument if H is not symmetric.
  // @throws std::invalid_argument if H is not positive definite.
  // @throws std::invalid_argument if lo(i) > hi(i) for some i.
  // @throws std::invalid_argument if an entry of active is not -1, 0 or 1.
  // @throws std::invalid_argument if options.max_iterations < 1 or options.tolerance <= 0.
  BoxQpResult solve(const Eigen::Ref<const Eigen::MatrixXd>& h,
                    const Eigen::Ref<const Eigen::VectorXd>& g,
                    const Eigen::Ref<const Eigen::VectorXd>& lo,
                    const Eigen::Ref<const Eigen::VectorXd>& hi, Eigen::Ref<Eigen::VectorXd> x,
                    Eigen::Ref<Eigen::VectorXi> active, const BoxQpOptions& options = {});

  // As solve(), for a problem that meets its preconditions: it never throws and never
  // allocates, and reports a numerical failure (H not positive definite on a free block, a
  // non-finite iterate) as converged = false, with x the last finite iterate.
  BoxQpResult solve_unchecked(const Eigen::Ref<const Eigen::MatrixXd>& h,
                              const Eigen::Ref<const Eigen::VectorXd>& g,
                              const Eigen::Ref<const Eigen::VectorXd>& lo,
                              const Eigen::Ref<const Eigen::VectorXd>& hi,
                              Eigen::Ref<Eigen::VectorXd> x, Eigen::Ref<Eigen::VectorXi> active,
                              const BoxQpOptions& options = {}) noexcept;

  int max_size() const noexcept { return max_size_; }

 private:
  int max_size_;
  Eigen::MatrixXd factor_;    // the free block H_FF and its Cholesky factor
  Eigen::VectorXd gradient_;  // H x + g
  Eigen::VectorXd step_;      // the Newton direction
  Eigen::VectorXd trial_;     // clamp(x + alpha step, lo, hi)
  Eigen::VectorXd reduced_;   // right-hand side and solution on the free set
  Eigen::VectorXi free_;      // indices of the free set
};

// ||x - clamp(x - (H x + g), lo, hi)||_inf: zero exactly at the solution. Sizes as in
// BoxQpSolver::solve(); not checked.
double box_qp_kkt_residual(const Eigen::Ref<const Eigen::MatrixXd>& h,
                           const Eigen::Ref<const Eigen::VectorXd>& g,
                           const Eigen::Ref<const Eigen::VectorXd>& lo,
                           const Eigen::Ref<const Eigen::VectorXd>& hi,
                           const Eigen::Ref<const Eigen::VectorXd>& x) noexcept;

}  // namespace ddrive
