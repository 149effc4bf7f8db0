#include "ddrive/core/lqr.h"

#include <gtest/gtest.h>

#include <random>

#include "ddrive/core/linearization.h"
#include "warm_start.h"

namespace ddrive {
namespace {

StateMatrix rotation(double theta) {
  StateMatrix t = StateMatrix::Identity();
  t.topLeftCorner<2, 2>() << std::cos(theta), -std::sin(theta), std::sin(theta), std::cos(theta);
  return t;
}

TEST(LqrSolver, RotationShortcutMatchesTheDirectSolve) {
  // Q weighs x and y alike, so K(theta) = K(0) T^T; a Q that does not (q_x != q_y) forces the
  // direct solve. Both must agree with an independent direct solve at the same theta.
  const StateMatrix q = State(2.0, 2.0, 0.5).asDiagonal();
  const InputWeight r = Input(1.0, 4.0).asDiagonal();
  const LqrSolver solver(q, r, 0.05);
  ASSERT_TRUE(solver.rotation_invariant());
  for (double theta : {-3.0, -1.2, 0.0, 0.4, 2.9}) {
    const LqrSolution shortcut = solver.solve(0.6, theta);
    const Linearization lin = linearize(0.6, theta, 0.05);
    const DareSolution direct = solve_dare(lin.a, lin.b, q, r);
    const Gain k_direct = lqr_gain_from_p(lin.a, lin.b, r, direct.p);
    EXPECT_LT((shortcut.k - k_direct).norm(), 1e-10 * k_direct.norm()) << theta;
    EXPECT_LT((shortcut.p - direct.p).norm(), 1e-10 * direct.p.norm()) << theta;
    EXPECT_LT(dare_residual(lin.a, lin.b, q, r, shortcut.p), 1e-9);
  }
}

TEST(LqrSolver, RotationWithoutTheSplitForAFullR) {
  // R with a cross term couples x and (y, theta) at theta = 0: rotation still applies.
  InputWeight r;
  r << 2.0, 0.5, 0.5, 1.0;
  const LqrSolver solver(StateMatrix::Identity(), r, 0.05);
  ASSERT_TRUE(solver.rotation_invariant());
  ASSERT_FALSE(solver.decoupled());
  const Linearization lin = linearize(-0.4, 2.2, 0.05);
  const DareSolution direct = solve_dare(lin.a, lin.b, StateMatrix::Identity(), r);
  const LqrSolution shortcut = solver.solve(-0.4, 2.2);
  EXPECT_LT((shortcut.p - direct.p).norm(), 1e-10 * direct.p.norm());
}

TEST(LqrSolver, SplitEigenvaluesMatchTheGeneralSolver) {
  const LqrSolver solver(State(3.0, 3.0, 0.2).asDiagonal(), Input(0.5, 7.0).asDiagonal(), 0.05);
  ASSERT_TRUE(solver.decoupled());
  for (double v : {1e-5, 0.3, -1.5}) {
    const LqrSolution solution = solver.solve(v, 0.9);
    const Linearization lin = linearize(v, 0.9, 0.05);
    const auto general = closed_loop_eigenvalues(lin.a, lin.b, solution.k);
    double largest = 0.0;
    for (const auto& value : general) largest = std::max(largest, std::abs(value));
    EXPECT_NEAR(solution.spectral_radius, largest, 1e-9) << v;
  }
}

TEST(LqrSolver, GainDependsOnSpeedAloneUpToRotation) {
  const LqrSolver solver(StateMatrix::Identity(), InputWeight::Identity(), 0.05);
  const LqrSolution at_zero = solver.solve(0.3, 0.0);
  const LqrSolution turned = solver.solve(0.3, 1.0);
  EXPECT_LT((turned.k - at_zero.k * rotation(1.0).transpose()).norm(), 1e-12);
  EXPECT_NEAR(turned.spectral_radius, at_zero.spectral_radius, 1e-12);
}

TEST(LqrSolver, DecoupledStructureAtThetaZero) {
  // At theta = 0 with diagonal weights, x is steered by V only, and y, theta by omega only.
  const LqrSolver solver(StateMatrix::Identity(), InputWeight::Identity(), 0.05);
  const Gain k = solver.solve(0.3, 0.0).k;
  EXPECT_NEAR(k(0, 1), 0.0, 1e-12);
  EXPECT_NEAR(k(0, 2), 0.0, 1e-12);
  EXPECT_NEAR(k(1, 0), 0.0, 1e-12);
  // The scalar x loop: k = dt p / (1 + dt^2 p) with p = 20.5125 (riccati_test), k = 0.9756.
  const double p = (0.0025 + std::sqrt(0.0025 * 0.0025 + 4 * 0.0025)) / (2 * 0.0025);
  EXPECT_NEAR(k(0, 0), 0.05 * p / (1 + 0.0025 * p), 1e-10);
  // e_y > 0 (left of the reference) turns right, towards it: omega = -k22 e_y < 0.
  EXPECT_GT(k(1, 1), 0.0);
  EXPECT_GT(k(1, 2), 0.0);
}

TEST(LqrSolver, ConvergesAtTheSpeedFloorAndBackwards) {
  const LqrSolver solver(StateMatrix::Identity(), InputWeight::Identity(), 0.05);
  for (double v : {1e-5, -1e-5, -0.5, -2.0}) {
    const LqrSolution solution = solver.solve(v, 0.7);
    EXPECT_TRUE(solution.converged) << v;
    EXPECT_LT(solution.residual, 1e-9) << v;
    EXPECT_LT(solution.spectral_radius, 1.0) << v;
    EXPECT_LE(solution.iterations, 40) << v;
  }
}

TEST(LqrSolver, WarmStartAgreesWithTheColdSolve) {
  const StateMatrix q = State(1.0, 3.0, 1.0).asDiagonal();  // not rotation invariant
  const LqrSolver solver(q, Input(1.0, 2.0).asDiagonal(), 0.05);
  ASSERT_FALSE(solver.rotation_invariant());
  const LqrSolution previous = solver.solve(0.50, 0.30);
  const LqrSolution warm = bench::solve_warm(solver, 0.52, 0.33, previous.p);
  const LqrSolution cold = solver.solve(0.52, 0.33);
  EXPECT_TRUE(warm.converged);
  EXPECT_LE(warm.iterations, 6);
  EXPECT_LT((warm.k - cold.k).norm(), 1e-9 * cold.k.norm());
  EXPECT_LT(warm.residual, 1e-9);
}

TEST(LqrSolver, WarmStartFallsBackWhenThePreviousGainDoesNotStabilize) {
  const LqrSolver solver(StateMatrix::Identity(), InputWeight::Identity(), 0.05);
  const LqrSolution warm = bench::solve_warm(solver, 0.5, 0.0, StateMatrix::Zero());  // K = 0
  EXPECT_TRUE(warm.converged);
  EXPECT_LT(warm.spectral_radius, 1.0);
}

TEST(LqrSolver, RejectsBadWeightsAndPeriod) {
  StateMatrix bad_q = StateMatrix::Identity();
  bad_q(0, 0) = -1.0;
  EXPECT_THROW(LqrSolver(bad_q, InputWeight::Identity(), 0.05), std::invalid_argument);
  EXPECT_THROW(LqrSolver(StateMatrix::Identity(), InputWeight::Zero(), 0.05),
               std::invalid_argument);
  EXPECT_THROW(LqrSolver(StateMatrix::Identity(), InputWeight::Identity(), 0.0),
               std::invalid_argument);
}

}  // namespace
}  // namespace ddrive
