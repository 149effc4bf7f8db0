// A warm-started LQR gain for the benchmarks: Newton (Hewer) iterations from the previous
// step's P, set against LqrSolver::solve()'s cold doubling.
#pragma once

#include "ddrive/core/lqr.h"

namespace ddrive::bench {

// As solver.solve(v_d [m/s], theta_d [rad]), starting from a previous solution's P with Newton
// (Hewer) iterations: each one solves the Stein equation P = (A-BK)^T P (A-BK) + Q + K^T R K.
// Falls back to solver.solve() when the previous gain does not stabilize the new (A, B).
LqrSolution solve_warm(const LqrSolver& solver, double v_d, double theta_d,
                       const StateMatrix& p_previous) noexcept;

}  // namespace ddrive::bench
