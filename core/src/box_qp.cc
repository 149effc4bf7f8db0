// Projected Newton for the box-constrained QP (D. P. Bertsekas, "Projected Newton methods for
// optimization problems with simple constraints", SIAM J. Control Optim. 20(2), 1982).
//
// Each iteration splits the variables into a binding set B, those within eps of a bound whose
// gradient pushes them out of the box, and the free set F. It takes the Newton step on F,
// d_F = -H_FF^{-1} (H x + g)_F, a scaled gradient step on B, d_B = -(H x + g)_B / diag(H)_B, and
// searches along the projection arc x(alpha) = clamp(x + alpha d) with the Armijo rule. On a
// quadratic, once B is the solution's active set the full step lands on the solution, so the
// count of iterations is that of active-set changes plus one.
#include "ddrive/core/box_qp.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace ddrive {
namespace {

constexpr double kArmijo = 1e-4;        // sufficient-decrease fraction
constexpr int kMaxBacktracks = 40;      // halvings of alpha before the step counts as stalled
constexpr double kBindingWidth = 1e-3;  // eps <= this fraction of the box's width

double clamp(double value, double lo, double hi) { return std::min(std::max(value, lo), hi); }

// 0.5 x^T H x + g^T x.
double objective(const Eigen::Ref<const Eigen::MatrixXd>& h,
                 const Eigen::Ref<const Eigen::VectorXd>& g,
                 const Eigen::Ref<const Eigen::VectorXd>& x) {
  return 0.5 * x.dot(h.selfadjointView<Eigen::Lower>() * x) + g.dot(x);
}

void require(bool condition, const std::string& message) {
  if (!condition) throw std::invalid_argument("box QP: " + message);
}

// The warm start: the given bounds, and the given point clamped into the box (0 for a point
// that is not finite). Returns whether any bound was given.
bool warm_start(const Eigen::Ref<const Eigen::VectorXd>& lo,
                const Eigen::Ref<const Eigen::VectorXd>& hi, Eigen::Ref<Eigen::VectorXd> x,
                const Eigen::Ref<const Eigen::VectorXi>& active) noexcept {
  bool warm_set = false;
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    warm_set = warm_set || active(i) != kFree;
    if (active(i) == kAtLower)
      x(i) = lo(i);
    else if (active(i) == kAtUpper)
      x(i) = hi(i);
    else
      x(i) = clamp(std::isfinite(x(i)) ? x(i) : 0.0, lo(i), hi(i));
  }
  return warm_set;
}

// grad = H x + g into `gradient`; returns the KKT residual ||x - clamp(x - grad, lo, hi)||_inf.
double gradient_and_residual(const Eigen::Ref<const Eigen::MatrixXd>& h,
                             const Eigen::Ref<const Eigen::VectorXd>& g,
                             const Eigen::Ref<const Eigen::VectorXd>& lo,
                             const Eigen::Ref<const Eigen::VectorXd>& hi,
                             const Eigen::Ref<const Eigen::VectorXd>& x,
                             Eigen::Ref<Eigen::VectorXd> gradient) noexcept {
  gradient.noalias() = h.selfadjointView<Eigen::Lower>() * x;
  gradient += g;
  double residual = 0.0;
  for (Eigen::Index i = 0; i < x.size(); ++i)
    residual = std::max(residual, std::abs(x(i) - clamp(x(i) - gradient(i), lo(i), hi(i))));
  return residual;
}

// The direction on the binding set B into `step`, the free set F into `free`; returns |F|.
// A face step takes B = {i : active(i) != 0} and stays on its face, d_B = 0; the others take
// B = {i : x_i within eps of a bound and grad_i pushing it out}, eps = min(residual, ..), with
// the scaled gradient step d_B = -grad_B / diag(H)_B. A fixed variable (lo = hi) is always in B.
Eigen::Index binding_step(const Eigen::Ref<const Eigen::MatrixXd>& h,
                          const Eigen::Ref<const Eigen::VectorXd>& lo,
                          const Eigen::Ref<const Eigen::VectorXd>& hi,
                          const Eigen::Ref<const Eigen::VectorXd>& x,
                          const Eigen::Ref<const Eigen::VectorXd>& gradient,
                          const Eigen::Ref<const Eigen::VectorXi>& active, double residual,
                          bool face_step, Eigen::Ref<Eigen::VectorXd> step,
                          Eigen::VectorXi& free) noexcept {
  Eigen::Index free_count = 0;
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    const double eps = std::min(residual, kBindingWidth * (hi(i) - lo(i)));
    const bool binding = face_step
                             ? active(i) != kFree || lo(i) == hi(i)
                             : (x(i) - lo(i) <= eps && gradient(i) > 0.0) ||
                                   (hi(i) - x(i) <= eps && gradient(i) < 0.0) || lo(i) == hi(i);
    if (face_step && binding)
      step(i) = 0.0;  // d_B = 0: stay on the face
    else if (binding)
      step(i) = -gradient(i) / h(i, i);  // d_B = -grad_B / diag(H)_B
    else
      free(free_count++) = static_cast<int>(i);
  }
  return free_count;
}

// H_FF d_F = -grad_F into `step` on the free set's first `free_count` indices, by a Cholesky
// factorization in place in `factor` (and `reduced`, the right-hand side), so that nothing is
// allocated. Returns false when H_FF is not numerically positive definite.
bool free_newton_step(const Eigen::Ref<const Eigen::MatrixXd>& h,
                      const Eigen::Ref<const Eigen::VectorXd>& gradient,
                      const Eigen::VectorXi& free, Eigen::Index free_count, Eigen::MatrixXd& factor,
                      Eigen::VectorXd& reduced, Eigen::Ref<Eigen::VectorXd> step) noexcept {
  for (Eigen::Index a = 0; a < free_count; ++a) {
    for (Eigen::Index b = 0; b <= a; ++b) factor(a, b) = h(free(a), free(b));
    reduced(a) = -gradient(free(a));
  }
  Eigen::Ref<Eigen::MatrixXd> block = factor.topLeftCorner(free_count, free_count);
  Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> llt(block);
  if (llt.info() != Eigen::Success) return false;
  Eigen::Ref<Eigen::VectorXd> rhs = reduced.head(free_count);
  llt.solveInPlace(rhs);
  for (Eigen::Index a = 0; a < free_count; ++a) step(free(a)) = reduced(a);
  return true;
}

// Armijo along the projection arc: f(x(alpha)) <= f(x) + sigma grad^T (x(alpha) - x), alpha
// halved from 1. Returns whether some x(alpha) passed, left in `trial`.
bool armijo_search(
    const Eigen::Ref<const Eigen::MatrixXd>& h, const Eigen::Ref<const Eigen::VectorXd>& g,
    const Eigen::Ref<const Eigen::VectorXd>& lo, const Eigen::Ref<const Eigen::VectorXd>& hi,
    const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& gradient,
    const Eigen::Ref<const Eigen::VectorXd>& step, Eigen::Ref<Eigen::VectorXd> trial) noexcept {
  const double value = objective(h, g, x);
  double alpha = 1.0;
  for (int backtrack = 0; backtrack < kMaxBacktracks; ++backtrack, alpha *= 0.5) {
    for (Eigen::Index i = 0; i < x.size(); ++i)
      trial(i) = clamp(x(i) + alpha * step(i), lo(i), hi(i));
    const double predicted = gradient.dot(trial - x);
    if (objective(h, g, trial) <= value + kArmijo * predicted) return true;
  }
  return false;
}

// Where each variable of the answer sits, into `active`; returns how many are at a bound.
int read_active_set(const Eigen::Ref<const Eigen::VectorXd>& lo,
                    const Eigen::Ref<const Eigen::VectorXd>& hi,
                    const Eigen::Ref<const Eigen::VectorXd>& x,
                    Eigen::Ref<Eigen::VectorXi> active) noexcept {
  int count = 0;
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    active(i) = x(i) == lo(i) ? kAtLower : (x(i) == hi(i) ? kAtUpper : kFree);
    if (active(i) != kFree) ++count;
  }
  return count;
}

}  // namespace

BoxQpSolver::BoxQpSolver(int max_size) : max_size_(max_size) {
  if (max_size < 1 || max_size > kMaxSize)
    throw std::invalid_argument("box QP: max_size must be in [1, " + std::to_string(kMaxSize) +
                                "], got " + std::to_string(max_size));
  factor_.resize(max_size, max_size);
  gradient_.resize(max_size);
  step_.resize(max_size);
  trial_.resize(max_size);
  reduced_.resize(max_size);
  free_.resize(max_size);
}

BoxQpResult BoxQpSolver::solve(const Eigen::Ref<const Eigen::MatrixXd>& h,
                               const Eigen::Ref<const Eigen::VectorXd>& g,
                               const Eigen::Ref<const Eigen::VectorXd>& lo,
                               const Eigen::Ref<const Eigen::VectorXd>& hi,
                               Eigen::Ref<Eigen::VectorXd> x, Eigen::Ref<Eigen::VectorXi> active,
                               const BoxQpOptions& options) {
  const Eigen::Index n = h.rows();
  require(h.cols() == n,
          "H must be square, got " + std::to_string(h.rows()) + "x" + std::to_string(h.cols()));
  require(g.size() == n && lo.size() == n && hi.size() == n && x.size() == n && active.size() == n,
          "g, lo, hi, x and active must all have H's size " + std::to_string(n));
  require(n >= 1 && n <= max_size_,
          "the size must be in [1, " + std::to_string(max_size_) + "], got " + std::to_string(n));
  require(h.allFinite() && g.allFinite() && lo.allFinite() && hi.allFinite() && x.allFinite(),
          "every entry of H, g, lo, hi and x must be finite");
  require(
      (h - h.transpose()).cwiseAbs().maxCoeff() <= 1e-12 * std::max(1.0, h.cwiseAbs().maxCoeff()),
      "H must be symmetric");
  const Eigen::LLT<Eigen::MatrixXd> llt(h);
  require(llt.info() == Eigen::Success, "H must be positive definite");
  for (Eigen::Index i = 0; i < n; ++i) {
    require(lo(i) <= hi(i),
            "lo(" + std::to_string(i) + ") must not exceed hi(" + std::to_string(i) + ")");
    require(active(i) >= -1 && active(i) <= 1,
            "active(" + std::to_string(i) + ") must be -1, 0 or 1");
  }
  require(options.max_iterations >= 1, "max_iterations must be at least 1");
  require(options.tolerance > 0.0, "tolerance must be positive");
  return solve_unchecked(h, g, lo, hi, x, active, options);
}

BoxQpResult BoxQpSolver::solve_unchecked(const Eigen::Ref<const Eigen::MatrixXd>& h,
                                         const Eigen::Ref<const Eigen::VectorXd>& g,
                                         const Eigen::Ref<const Eigen::VectorXd>& lo,
                                         const Eigen::Ref<const Eigen::VectorXd>& hi,
                                         Eigen::Ref<Eigen::VectorXd> x,
                                         Eigen::Ref<Eigen::VectorXi> active,
                                         const BoxQpOptions& options) noexcept {
  const Eigen::Index n = g.size();
  BoxQpResult result;
  const bool warm_set = warm_start(lo, hi, x, active);
  Eigen::Ref<Eigen::VectorXd> gradient = gradient_.head(n);
  Eigen::Ref<Eigen::VectorXd> step = step_.head(n);
  Eigen::Ref<Eigen::VectorXd> trial = trial_.head(n);
  for (int iteration = 0;; ++iteration) {
    const double residual = gradient_and_residual(h, g, lo, hi, x, gradient);
    result.iterations = iteration;
    result.kkt_residual = residual;
    if (!gradient.allFinite()) {
      result.kkt_residual = std::numeric_limits<double>::infinity();
      break;
    }
    if (residual <= options.tolerance) {
      result.converged = true;
      break;
    }
    if (iteration >= options.max_iterations) break;

    // The first step from a warm start keeps the given active set and goes to the minimizer
    // on its face (one step when the set is the solution's); the others take the binding set.
    const bool face_step = iteration == 0 && warm_set;
    const Eigen::Index free_count =
        binding_step(h, lo, hi, x, gradient, active, residual, face_step, step, free_);
    if (free_count > 0 &&
        !free_newton_step(h, gradient, free_, free_count, factor_, reduced_, step)) {
      break;
    }
    const bool accepted = armijo_search(h, g, lo, hi, x, gradient, step, trial);
    if (face_step && !accepted) continue;  // the face's minimizer left the box: plain steps
    if (!accepted || !trial.allFinite()) break;
    x = trial;
  }
  result.active_count = read_active_set(lo, hi, x, active);
  return result;
}

double box_qp_kkt_residual(const Eigen::Ref<const Eigen::MatrixXd>& h,
                           const Eigen::Ref<const Eigen::VectorXd>& g,
                           const Eigen::Ref<const Eigen::VectorXd>& lo,
                           const Eigen::Ref<const Eigen::VectorXd>& hi,
                           const Eigen::Ref<const Eigen::VectorXd>& x) noexcept {
  double residual = 0.0;
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    double gradient = g(i);
    for (Eigen::Index j = 0; j < x.size(); ++j) gradient += h(i, j) * x(j);
    residual = std::max(residual, std::abs(x(i) - clamp(x(i) - gradient, lo(i), hi(i))));
  }
  return residual;
}

}  // namespace ddrive
