// The per-step LQR gain along the reference: linearize, solve the DARE, form K.
#pragma once

#include <array>
#include <complex>

#include "ddrive/core/riccati.h"
#include "ddrive/core/types.h"

namespace ddrive {

struct LqrSolution {
  Gain k = Gain::Zero();                              // u = -K e, 2x3
  StateMatrix p = StateMatrix::Zero();                // DARE solution, 3x3
  std::array<std::complex<double>, 3> eigenvalues{};  // of A - B K
  double spectral_radius = 0.0;                       // max |eigenvalue|; below 1 means stable
  bool converged = false;
  int iterations = 0;
  double residual = 0.0;
};

// Solves the LQR problem for (A[k], B[k], Q, R) at any reference (V_d, theta_d).
//
// When Q weighs x and y alike with no cross terms on them (Q = [[q, 0, 0], [0, q, 0],
// [0, 0, q_theta]]), A(theta) = T A(0) T^T and B(theta) = T B(0) with
// T = blockdiag(Rot(theta), 1), hence P(theta) = T P(0) T^T and K(theta) = K(0) T^T:
// the solver then solves at theta = 0 and rotates. When R is diagonal too, the problem at
// theta = 0 splits into x driven by V (a scalar DARE with a closed form) and (y, theta) driven
// by omega (a 2x2 DARE), which is what the control loop solves for the usual diagonal weights.
class LqrSolver {
 public:
  // `dt` [s] is the control period.
  // @throws std::invalid_argument if Q or R is rejected by check_state_weight() or
  //         check_input_weight().
  // @throws std::invalid_argument if dt is not finite and positive.
  LqrSolver(const StateMatrix& q, const InputWeight& r, double dt, DareOptions options = {});

  // Gain, P, closed-loop eigenvalues and status at the reference (v_d [m/s], theta_d [rad]).
  LqrSolution solve(double v_d, double theta_d) const noexcept;

  // Whether the rotation shortcut applies to this Q, and the split at theta = 0 to Q and R.
  bool rotation_invariant() const { return rotation_invariant_; }
  bool decoupled() const { return decoupled_; }
  const StateMatrix& q() const { return q_; }
  const InputWeight& r() const { return r_; }
  double dt() const { return dt_; }
  const DareOptions& options() const { return options_; }

 private:
  LqrSolution solve_direct(double v_d, double theta_d) const noexcept;
  LqrSolution solve_decoupled(double v_d) const noexcept;
  LqrSolution rotate(LqrSolution at_zero, double theta_d) const noexcept;

  StateMatrix q_;
  InputWeight r_;
  double dt_;  // [s]
  DareOptions options_;
  bool rotation_invariant_;
  bool decoupled_;
};

// Closed-loop eigenvalues of A - B K (complex pairs adjacent) and their largest magnitude.
std::array<std::complex<double>, 3> closed_loop_eigenvalues(const StateMatrix& a,
                                                            const InputMatrix& b,
                                                            const Gain& k) noexcept;

}  // namespace ddrive
