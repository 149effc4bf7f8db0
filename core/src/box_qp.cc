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
  // The warm start: the given bounds, and the given point clamped into the box.
  bool warm_set = false;
  for (Eigen::Index i = 0; i < n; ++i) {
    warm_set = warm_set || active(i) != kFree;
    if (active(i) == kAtLower)
      x(i) = lo(i);
    else if (active(i) == kAtUpper)
      x(i) = hi(i);
    else
      x(i) = clamp(std::isfinite(x(i)) ? x(i) : 0.0, lo(i), hi(i));
  }
  Eigen::Ref<Eigen::VectorXd> gradient = gradient_.head(n);
  Eigen::Ref<Eigen::VectorXd> step = step_.head(n);
  Eigen::Ref<Eigen::VectorXd> trial = trial_.head(n);
  for (int iteration = 0;; ++iteration) {
    // grad = H x + g
    gradient.noalias() = h.selfadjointView<Eigen::Lower>() * x;
    gradient += g;
    double residual = 0.0;
    for (Eigen::Index i = 0; i < n; ++i)
      residual = std::max(residual, std::abs(x(i) - clamp(x(i) - gradient(i), lo(i), hi(i))));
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

    // The first step from a warm start keeps the given active set, B = {i : active(i) != 0}, and
    // goes to the minimizer on its face (one step when the set is the solution's). The others
    // take B = {i : x_i within eps of a bound and grad_i pushing it out}, eps = min(residual, ..).
    const bool face_step = iteration == 0 && warm_set;
    Eigen::Index free_count = 0;
    for (Eigen::Index i = 0; i < n; ++i) {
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
        free_(free_count++) = static_cast<int>(i);
    }
    // H_FF d_F = -grad_F, by a Cholesky factorization in place in the workspace.
    if (free_count > 0) {
      for (Eigen::Index a = 0; a < free_count; ++a) {
        for (Eigen::Index b = 0; b <= a; ++b) factor_(a, b) = h(free_(a), free_(b));
        reduced_(a) = -gradient(free_(a));
      }
      Eigen::Ref<Eigen::MatrixXd> block = factor_.topLeftCorner(free_count, free_count);
      Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> llt(block);
      if (llt.info() != Eigen::Success) break;
      Eigen::Ref<Eigen::VectorXd> rhs = reduced_.head(free_count);
      llt.solveInPlace(rhs);
      for (Eigen::Index a = 0; a < free_count; ++a) step(free_(a)) = reduced_(a);
    }

    // Armijo along the projection arc: f(x(alpha)) <= f(x) + sigma grad^T (x(alpha) - x).
    const double value = objective(h, g, x);
    double alpha = 1.0;
    bool accepted = false;
    for (int backtrack = 0; backtrack < kMaxBacktracks; ++backtrack, alpha *= 0.5) {
      for (Eigen::Index i = 0; i < n; ++i) trial(i) = clamp(x(i) + alpha * step(i), lo(i), hi(i));
      const double predicted = gradient.dot(trial - x);
      if (objective(h, g, trial) <= value + kArmijo * predicted) {
        accepted = true;
        break;
      }
    }
    if (face_step && !accepted) continue;  // the face's minimizer left the box: plain steps
    if (!accepted || !trial.allFinite()) break;
    x = trial;
  }
  result.active_count = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    active(i) = x(i) == lo(i) ? kAtLower : (x(i) == hi(i) ? kAtUpper : kFree);
    if (active(i) != kFree) ++result.active_count;
  }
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
