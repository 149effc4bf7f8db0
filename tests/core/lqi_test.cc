// Integral action: the 5-state DARE against SciPy and its own equation, and what the integrals
// do in the loop (a constant disturbance removed, anti-windup, resets).
#include "ddrive/core/lqi.h"

#include <gtest/gtest.h>

#include <Eigen/LU>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "ddrive/core/angle.h"
#include "ddrive/core/model.h"
#include "ddrive/core/simulation.h"
#include "ddrive/core/trackers.h"

namespace ddrive {
namespace {

using InputMatrix5 = Eigen::Matrix<double, 5, 2>;

// ||A^T P A - A^T P B (R + B^T P B)^{-1} B^T P A + Q - P|| / max(1, ||P||) for the 5 states.
double residual(const AugmentedMatrix& a, const InputMatrix5& b, const AugmentedMatrix& q,
                const InputWeight& r, const AugmentedMatrix& p) {
  const InputWeight s = r + b.transpose() * p * b;
  const Eigen::Matrix<double, 2, 5> bt_p_a = b.transpose() * p * a;
  const AugmentedMatrix rhs =
      a.transpose() * p * a - bt_p_a.transpose() * s.partialPivLu().solve(bt_p_a) + q;
  return (rhs - p).norm() / std::max(1.0, p.norm());
}

AugmentedMatrix augmented_q(const StateMatrix& q, const std::array<double, 2>& q_integral) {
  AugmentedMatrix out = AugmentedMatrix::Zero();
  out.topLeftCorner<3, 3>() = q;
  out(3, 3) = q_integral[0];
  out(4, 4) = q_integral[1];
  return out;
}

TEST(Lqi, AgreesWithScipyOnTheAugmentedModel) {
  std::ifstream table(DDRIVE_TEST_DATA_DIR "/lqi_scipy.csv");
  ASSERT_TRUE(table) << "missing lqi_scipy.csv";
  std::string line;
  int rows = 0;
  while (std::getline(table, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::vector<double> v;
    std::stringstream stream(line);
    for (std::string cell; std::getline(stream, cell, ',');) v.push_back(std::stod(cell));
    ASSERT_EQ(v.size(), 3u + 9 + 4 + 2 + 10 + 25);
    const StateMatrix q = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(&v[3]);
    const InputWeight r = Eigen::Map<const Eigen::Matrix<double, 2, 2, Eigen::RowMajor>>(&v[12]);
    const std::array<double, 2> q_integral{v[16], v[17]};
    const AugmentedGain k_scipy =
        Eigen::Map<const Eigen::Matrix<double, 2, 5, Eigen::RowMajor>>(&v[18]);
    const AugmentedMatrix p_scipy =
        Eigen::Map<const Eigen::Matrix<double, 5, 5, Eigen::RowMajor>>(&v[28]);
    const LqiSolver solver(q, r, q_integral, v[2]);
    const LqiSolution solution = solver.solve(v[0], v[1]);
    SCOPED_TRACE("row " + std::to_string(rows) + (solver.decoupled() ? " (decoupled)" : ""));
    EXPECT_TRUE(solution.converged);
    EXPECT_LT((solution.k - k_scipy).norm(), 1e-7 * k_scipy.norm());
    EXPECT_LT((solution.p - p_scipy).norm(), 1e-7 * p_scipy.norm());
    ++rows;
  }
  EXPECT_EQ(rows, 40);
}

TEST(Lqi, SolvesItsOwnEquationWithAStableClosedLoopEverywhere) {
  std::mt19937_64 random(7);
  std::uniform_real_distribution<double> speed(-2.0, 2.0), angle(-kPi, kPi), weight(-1.0, 2.0);
  for (int i = 0; i < 200; ++i) {
    const double v = i % 10 == 0 ? 1e-5 : speed(random);
    const double theta = angle(random);
    StateMatrix q = State(std::pow(10.0, weight(random)), std::pow(10.0, weight(random)),
                          std::pow(10.0, weight(random)))
                        .asDiagonal();
    if (i % 2 == 0) q(1, 1) = q(0, 0);  // half of them on the decoupled path
    const InputWeight r =
        Input(std::pow(10.0, weight(random)), std::pow(10.0, weight(random))).asDiagonal();
    const std::array<double, 2> q_integral{std::pow(10.0, weight(random)),
                                           std::pow(10.0, weight(random))};
    const LqiSolver solver(q, r, q_integral, 0.05);
    const LqiSolution solution = solver.solve(v, theta);
    SCOPED_TRACE("v = " + std::to_string(v) + ", theta = " + std::to_string(theta));
    ASSERT_TRUE(solution.converged);
    AugmentedMatrix a;
    InputMatrix5 b;
    augmented_model(v, theta, 0.05, a, b);
    EXPECT_LT(residual(a, b, augmented_q(q, q_integral), r, solution.p), 1e-9);
    EXPECT_LT((solution.p - solution.p.transpose()).norm(), 1e-9 * solution.p.norm());
    EXPECT_LT(solution.spectral_radius, 1.0);
  }
}

TEST(Lqi, TheDecoupledSolveIsTheGeneralOne) {
  // Q weighs x and y alike: the decoupled 2x2 + 3x3 solve; a hair apart: the general 5x5.
  const StateMatrix alike = State(2.0, 2.0, 1.0).asDiagonal();
  const StateMatrix apart = State(2.0, 2.0 + 1e-12, 1.0).asDiagonal();
  const InputWeight r = Input(1.0, 3.0).asDiagonal();
  const LqiSolver fast(alike, r, {0.5, 2.0}, 0.05);
  const LqiSolver general(apart, r, {0.5, 2.0}, 0.05);
  ASSERT_TRUE(fast.decoupled());
  ASSERT_FALSE(general.decoupled());
  for (double theta : {0.0, 0.7, -2.5}) {
    const LqiSolution a = fast.solve(0.3, theta);
    const LqiSolution b = general.solve(0.3, theta);
    EXPECT_LT((a.k - b.k).norm(), 1e-8 * b.k.norm()) << theta;
    EXPECT_NEAR(a.spectral_radius, b.spectral_radius, 1e-9);
  }
}

// A straight line along +x at 0.2 m/s with a constant disturbance d added to the command the
// unicycle gets. At rest on the line (theta_d = 0, e = [e_x, e_y, e_theta]), the error model
// e[k+1] = A e[k] + B (-K e[k] + d) settles at e* = (I - A + B K)^{-1} B d with plain LQR;
// with the integrals, z settles only where e_x = e_y = 0.
TEST(Lqi, RemovesAConstantInputDisturbanceOnAStraightLine) {
  TrajectoryConfig line;
  line.x = {Curve::kLinear, 0.2, 1.0};
  line.y = {Curve::kConstant, 0.0, 1.0};
  const UnicycleInput disturbance{-0.01, 0.02};  // [m/s, rad/s]
  const auto settle = [&](const std::optional<IntegralConfig>& integral) {
    TrajectoryTracker tracker(line, StateMatrix::Identity(), InputWeight::Identity(),
                              ReferenceTiming(0.05), 0.05, integral);
    Pose pose;
    ControlStep step;
    for (long k = 0; k < 2000; ++k) {  // 100 s
      step = tracker.update(k, pose);
      tracker.applied(AppliedCommand{});
      const UnicycleInput u{step.command.v + disturbance.v, step.command.omega + disturbance.omega};
      pose = step_unicycle(pose, u, 0.05);
    }
    return step;
  };
  const ControlStep lqr = settle(std::nullopt);
  const LqrSolution gain =
      LqrSolver(StateMatrix::Identity(), InputWeight::Identity(), 0.05).solve(0.2, 0.0);
  AugmentedMatrix unused_a;
  InputMatrix5 b5;
  augmented_model(0.2, 0.0, 0.05, unused_a, b5);
  const InputMatrix b = b5.topRows<3>();
  const StateMatrix a = unused_a.topLeftCorner<3, 3>();
  const State expected = (StateMatrix::Identity() - a + b * gain.k)
                             .partialPivLu()
                             .solve(b * Input(disturbance.v, disturbance.omega));
  EXPECT_LT((lqr.error - expected).norm(), 1e-9) << lqr.error.transpose();
  EXPECT_GT(std::hypot(expected(0), expected(1)), 0.005);  // a centimetre-sized offset
  const ControlStep lqi = settle(IntegralConfig{{2.0, 2.0}, 10.0, AntiWindup::kClamp});
  EXPECT_LT(std::hypot(lqi.error(0), lqi.error(1)), 1e-9) << lqi.error.transpose();
}

TEST(Lqi, ConditionalIntegrationHoldsWhileSaturatedAndTheClampBounds) {
  const StateMatrix q = StateMatrix::Identity();
  const InputWeight r = InputWeight::Identity();
  IntegralAction conditional(q, r, IntegralConfig{{1.0, 1.0}, 0.05, AntiWindup::kConditional},
                             0.05);
  LqrSolution lqr;
  // 0.1 m along, 0.2 m across at theta_d = 0: dz = 0.05 [0.1, 0.2] = [0.005, 0.01] per step.
  conditional.control(State(0.1, 0.2, 0.0), 0.3, 0.0, 0.0, lqr);
  conditional.applied(true);  // a wheel saturated: nothing integrates
  EXPECT_EQ(conditional.integrals(), Eigen::Vector2d::Zero());
  conditional.control(State(0.1, 0.2, 0.0), 0.3, 0.0, 0.0, lqr);
  conditional.applied(false);
  EXPECT_NEAR(conditional.integrals()(0), 0.005, 1e-15);
  EXPECT_NEAR(conditional.integrals()(1), 0.01, 1e-15);
  for (int i = 0; i < 10; ++i) {
    conditional.control(State(0.1, 0.2, 0.0), 0.3, 0.0, 0.0, lqr);
    conditional.applied(false);
  }
  EXPECT_NEAR(conditional.integrals()(1), 0.05, 1e-15);  // clamped at the limit
  // In the desired frame: at theta_d = pi/2 an error along +y is along-track.
  IntegralAction none(q, r, IntegralConfig{{1.0, 1.0}, 0.05, AntiWindup::kNone}, 0.05);
  for (int i = 0; i < 20; ++i) {
    none.control(State(0.0, 0.2, 0.0), 0.3, 0.0, kPi / 2.0, lqr);
    none.applied(true);  // none integrates through saturation, unbounded
  }
  EXPECT_NEAR(none.integrals()(0), 20 * 0.05 * 0.2, 1e-12);
  EXPECT_NEAR(none.integrals()(1), 0.0, 1e-12);
  // The desired frame turning round (a reversal) starts the integrals again.
  none.control(State(0.0, 0.2, 0.0), 0.3, 0.0, -kPi / 2.0, lqr);
  EXPECT_EQ(none.integrals(), Eigen::Vector2d::Zero());
}

TEST(Lqi, TheLoopWithIntegralActionNeverEmitsANonFiniteCommand) {
  RunConfig config;
  config.duration = 10.0;
  config.constraints.enabled = true;
  config.integral = IntegralConfig{{1e6, 1e-6}, 1e3, AntiWindup::kNone};
  config.plant = PlantConfig{};
  config.plant->motor_gain = {0.0, 2.0};
  Simulation simulation(config);
  for (const Frame& frame : run_to_end(simulation)) {
    EXPECT_TRUE(std::isfinite(frame.v) && std::isfinite(frame.omega));
  }
  EXPECT_NE(simulation.stop_reason(), StopReason::kFault);
}

}  // namespace
}  // namespace ddrive
