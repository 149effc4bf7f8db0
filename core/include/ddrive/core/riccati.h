// The discrete-time algebraic Riccati equation of the 3-state, 2-input tracking error model.
#pragma once

#include <optional>
#include <string>

#include "ddrive/core/types.h"

namespace ddrive {

struct DareOptions {
  int max_iterations = 64;   // doubling steps; each one squares the convergence factor
  double tolerance = 1e-14;  // on ||H[k+1] - H[k]||_F / ||H[k+1]||_F
};

struct DareSolution {
  StateMatrix p = StateMatrix::Zero();  // the stabilizing solution P = P^T >= 0, 3x3
  bool converged = false;
  int iterations = 0;
  double residual = 0.0;  // relative residual, see dare_residual()
};

// Solves for P in the discrete algebraic Riccati equation
//
//   P = A^T P A - A^T P B (R + B^T P B)^{-1} B^T P A + Q
//
// with A 3x3, B 3x2, Q 3x3 and R 2x2. The optimal feedback is u = -K e with
// K = (R + B^T P B)^{-1} B^T P A.
//
// @throws std::invalid_argument if Q is not symmetric.
// @throws std::invalid_argument if Q has a diagonal entry that is not positive.
// @throws std::invalid_argument if Q is not positive semidefinite.
// @throws std::invalid_argument if R is not symmetric.
// @throws std::invalid_argument if R is not positive definite.
// @throws std::invalid_argument if any entry of A, B, Q or R is not finite.
DareSolution solve_dare(const StateMatrix& a, const InputMatrix& b, const StateMatrix& q,
                        const InputWeight& r, const DareOptions& options = {});

// As solve_dare(), for weights already accepted by check_state_weight() and
// check_input_weight(): it never throws, and reports failure through `converged`.
DareSolution solve_dare_unchecked(const StateMatrix& a, const InputMatrix& b, const StateMatrix& q,
                                  const InputWeight& r, const DareOptions& options = {}) noexcept;

// ||A^T P A - A^T P B (R + B^T P B)^{-1} B^T P A + Q - P||_F / max(1, ||P||_F).
double dare_residual(const StateMatrix& a, const InputMatrix& b, const StateMatrix& q,
                     const InputWeight& r, const StateMatrix& p) noexcept;

// K = (R + B^T P B)^{-1} B^T P A, by a Cholesky solve.
Gain lqr_gain_from_p(const StateMatrix& a, const InputMatrix& b, const InputWeight& r,
                     const StateMatrix& p) noexcept;

// What is wrong with Q (state weight) or R (input weight), or nothing when it is acceptable.
std::optional<std::string> check_state_weight(const StateMatrix& q);
std::optional<std::string> check_input_weight(const InputWeight& r);

}  // namespace ddrive
