#include "ddrive/core/mpc.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <random>
#include <stdexcept>

#include "ddrive/core/config.h"
#include "ddrive/core/linearization.h"
#include "ddrive/core/lqr.h"
#include "ddrive/core/model.h"
#include "ddrive/core/scenarios.h"
#include "ddrive/core/simulation.h"

namespace ddrive {
namespace {

constexpr double kDt = 0.05;  // [s]

std::vector<MpcStage> random_stages(std::mt19937& rng, int count) {
  std::uniform_real_distribution<double> speed(-0.35, 0.35), angle(-3.1, 3.1), turn(-1.0, 1.0);
  std::vector<MpcStage> stages;
  MpcStage stage{speed(rng), angle(rng), turn(rng)};
  for (int k = 0; k < count; ++k) {
    stages.push_back(stage);
    stage.theta_d += stage.omega_d * kDt;
    stage.v_d += 0.01 * turn(rng);
    stage.omega_d += 0.05 * turn(rng);
  }
  return stages;
}

// The finite-horizon LQR of the same problem, by the backward Riccati recursion from
// P[N] = P:  K[k] = (R + B^T P[k+1] B)^{-1} B^T P[k+1] A,
//            P[k] = Q + A^T P[k+1] (A - B K[k]),  and u_0 = u_d[0] - K[0] e_0.
UnicycleInput finite_horizon_lqr(const std::vector<MpcStage>& stages, const StateMatrix& q,
                                 const InputWeight& r, const StateMatrix& p_terminal,
                                 const State& e0) {
  StateMatrix p = p_terminal;
  Gain k = Gain::Zero();
  for (int stage = static_cast<int>(stages.size()) - 1; stage >= 0; --stage) {
    const MpcStage& s = stages[static_cast<std::size_t>(stage)];
    const Linearization lin = linearize(s.v_d, s.theta_d, kDt);
    const InputWeight s_matrix = r + lin.b.transpose() * p * lin.b;
    k = s_matrix.llt().solve(lin.b.transpose() * p * lin.a);
    p = q + lin.a.transpose() * p * (lin.a - lin.b * k);
  }
  const Input u = -k * e0;
  return UnicycleInput{stages[0].v_d + u(0), stages[0].omega_d + u(1)};
}

WheelLimits lab_limits() { return wheel_limits(MotorModel{}); }

// With no bound, the MPC is the finite-horizon LQR with terminal cost P: the same first
// command to 1e-9, over random references, errors and weights, horizons 1 to 40.
TEST(Mpc, UnboundedEqualsTheFiniteHorizonLqr) {
  std::mt19937 rng(20);
  std::uniform_real_distribution<double> err(-0.2, 0.2), log_weight(-1.0, 2.0);
  for (int trial = 0; trial < 200; ++trial) {
    const int horizon = 1 + trial % 40;
    const StateMatrix q = State(std::pow(10.0, log_weight(rng)), std::pow(10.0, log_weight(rng)),
                                std::pow(10.0, log_weight(rng)))
                              .asDiagonal();
    const InputWeight r =
        Input(std::pow(10.0, log_weight(rng)), std::pow(10.0, log_weight(rng))).asDiagonal();
    const std::vector<MpcStage> stages = random_stages(rng, horizon);
    const LqrSolver lqr(q, r, kDt);
    const StateMatrix p = lqr.solve(stages.back().v_d, stages.back().theta_d).p;
    const State e0(err(rng), err(rng), 5.0 * err(rng));
    MpcSolver mpc(q, r, kDt, RobotGeometry{}, lab_limits(), false, horizon, 30);
    const MpcStep step = mpc.solve(e0, stages, p);
    SCOPED_TRACE("trial " + std::to_string(trial) + ", horizon " + std::to_string(horizon));
    ASSERT_TRUE(step.converged);
    EXPECT_EQ(step.active_count, 0);
    const UnicycleInput expected = finite_horizon_lqr(stages, q, r, p, e0);
    EXPECT_NEAR(step.command.v, expected.v, 1e-9);
    EXPECT_NEAR(step.command.omega, expected.omega, 1e-9);
  }
}

// The lab's limits (11.9 rad/s each way) with an error small enough that no wheel reaches
// them: the same command as without bounds, and no active bound.
TEST(Mpc, InactiveBoundsChangeNothing) {
  std::mt19937 rng(21);
  const StateMatrix q = StateMatrix::Identity();
  const InputWeight r = InputWeight::Identity();
  for (int trial = 0; trial < 50; ++trial) {
    std::vector<MpcStage> stages = random_stages(rng, 20);
    for (MpcStage& s : stages) {
      s.v_d *= 0.5;
      s.omega_d *= 0.5;
    }
    const StateMatrix p = LqrSolver(q, r, kDt).solve(stages.back().v_d, stages.back().theta_d).p;
    const State e0(0.01, -0.01, 0.05);
    MpcSolver bounded(q, r, kDt, RobotGeometry{}, lab_limits(), true, 20, 30);
    const MpcStep step = bounded.solve(e0, stages, p);
    ASSERT_TRUE(step.converged);
    ASSERT_EQ(step.active_count, 0);
    const UnicycleInput expected = finite_horizon_lqr(stages, q, r, p, e0);
    EXPECT_NEAR(step.command.v, expected.v, 1e-9);
    EXPECT_NEAR(step.command.omega, expected.omega, 1e-9);
  }
}

// Horizon 1 with P the DARE's solution at the stage is one LQR step: u = -K e + u_d with the
// LqrSolver's K, since K = (R + B^T P B)^{-1} B^T P A is the DARE's gain.
TEST(Mpc, HorizonOneIsTheLqrLaw) {
  std::mt19937 rng(22);
  std::uniform_real_distribution<double> err(-0.1, 0.1);
  const StateMatrix q = State(10.0, 10.0, 1.0).asDiagonal();
  const InputWeight r = Input(1.0, 0.5).asDiagonal();
  const LqrSolver lqr(q, r, kDt);
  for (int trial = 0; trial < 100; ++trial) {
    const std::vector<MpcStage> stages = random_stages(rng, 1);
    const LqrSolution solution = lqr.solve(stages[0].v_d, stages[0].theta_d);
    const State e0(err(rng), err(rng), err(rng));
    MpcSolver mpc(q, r, kDt, RobotGeometry{}, lab_limits(), false, 1, 30);
    const MpcStep step = mpc.solve(e0, stages, solution.p);
    ASSERT_TRUE(step.converged);
    const Input u = -solution.k * e0;
    EXPECT_NEAR(step.command.v, stages[0].v_d + u(0), 1e-9);
    EXPECT_NEAR(step.command.omega, stages[0].omega_d + u(1), 1e-9);
  }
}

// A large error asks the wheels for more than they have: every planned wheel speed stays
// within its limit, some are at it, and the warm start from the shifted answer takes no more
// iterations than the cold one on the next, overlapping horizon.
TEST(Mpc, RespectsTheLimitsAndWarmStarts) {
  const StateMatrix q = State(10.0, 10.0, 1.0).asDiagonal();
  const InputWeight r = InputWeight::Identity();
  const WheelLimits limits = lab_limits();
  MpcSolver warm(q, r, kDt, RobotGeometry{}, limits, true, 20, 30);
  MpcSolver cold(q, r, kDt, RobotGeometry{}, limits, true, 20, 30);
  std::vector<MpcStage> all;
  for (int k = 0; k < 40; ++k) all.push_back(MpcStage{0.3, 0.02 * k, 0.4});
  const StateMatrix p = LqrSolver(q, r, kDt).solve(0.3, 0.0).p;
  int warm_total = 0, cold_total = 0;
  State e0(-0.3, 0.2, 0.5);
  for (int step = 0; step < 10; ++step) {
    const std::vector<MpcStage> stages(all.begin() + step, all.begin() + step + 20);
    const MpcStep answer = warm.solve(e0, stages, p);
    cold.reset();
    const MpcStep reference = cold.solve(e0, stages, p);
    ASSERT_TRUE(answer.converged);
    ASSERT_TRUE(reference.converged);
    EXPECT_NEAR(answer.command.v, reference.command.v, 1e-9);
    if (step == 0) {
      EXPECT_GT(answer.active_count, 0);
    } else {
      warm_total += answer.iterations;
      cold_total += reference.iterations;
    }
    for (Eigen::Index i = 0; i < 40; i += 2) {
      EXPECT_LE(warm.wheel_speeds()(i), limits.left_forward + 1e-12);
      EXPECT_GE(warm.wheel_speeds()(i), -limits.left_reverse - 1e-12);
      EXPECT_LE(warm.wheel_speeds()(i + 1), limits.right_forward + 1e-12);
      EXPECT_GE(warm.wheel_speeds()(i + 1), -limits.right_reverse - 1e-12);
    }
    e0 = warm.predicted_errors().head<3>();  // the plant follows the prediction
  }
  EXPECT_LE(warm_total, cold_total);
  RecordProperty("warm_iterations", warm_total);
  RecordProperty("cold_iterations", cold_total);
}

TEST(Mpc, RejectsABadHorizonOrIterationBound) {
  const StateMatrix q = StateMatrix::Identity();
  const InputWeight r = InputWeight::Identity();
  EXPECT_THROW(MpcSolver(q, r, kDt, RobotGeometry{}, lab_limits(), true, 0, 30),
               std::invalid_argument);
  EXPECT_THROW(MpcSolver(q, r, kDt, RobotGeometry{}, lab_limits(), true, 101, 30),
               std::invalid_argument);
  EXPECT_THROW(MpcSolver(q, r, kDt, RobotGeometry{}, lab_limits(), true, 20, 0),
               std::invalid_argument);
}

// A non-finite error reports no convergence instead of a command.
TEST(Mpc, NonFiniteInputIsNotConverged) {
  MpcSolver mpc(StateMatrix::Identity(), InputWeight::Identity(), kDt, RobotGeometry{},
                lab_limits(), true, 5, 30);
  const std::vector<MpcStage> stages(5, MpcStage{0.2, 0.0, 0.0});
  const MpcStep step = mpc.solve(State(std::nan(""), 0.0, 0.0), stages, StateMatrix::Identity());
  EXPECT_FALSE(step.converged);
}

}  // namespace
}  // namespace ddrive

namespace ddrive {
namespace {

RunConfig slow_figure_eight(ControlLaw law) {
  RunConfig config = figure_eight_scenario();
  config.trajectory.x = {Curve::kSin, 1.0, 0.3};
  config.trajectory.y = {Curve::kSin, 0.5, 0.6};
  config.constraints.enabled = true;
  config.constraints.allocation = Allocation::kTurnFirst;
  config.control.law = law;
  return config;
}

// In the loop on the report's constrained plant: every step is the MPC's, none falls back,
// every wheel command is within the motor map's limits (so none is capped), and the run's
// summary counts no fallback.
TEST(MpcLaw, DrivesTheConstrainedPlantWithinItsLimits) {
  Simulation simulation(slow_figure_eight(ControlLaw::kMpc));
  const std::vector<Frame> frames = run_to_end(simulation);
  const WheelLimits limits = wheel_limits(simulation.controller().config().constraints.motor);
  ASSERT_FALSE(frames.empty());
  int most_iterations = 0;
  for (const Frame& frame : frames) {
    ASSERT_TRUE(frame.mpc.has_value());
    EXPECT_FALSE(frame.mpc->fallback);
    most_iterations = std::max(most_iterations, frame.mpc->iterations);
    EXPECT_LE(frame.omega_left, limits.left_forward + 1e-9);
    EXPECT_GE(frame.omega_left, -limits.left_reverse - 1e-9);
    EXPECT_LE(frame.omega_right, limits.right_forward + 1e-9);
    EXPECT_GE(frame.omega_right, -limits.right_reverse - 1e-9);
    EXPECT_FALSE(frame.saturated);
  }
  EXPECT_LE(most_iterations, 30);
  EXPECT_EQ(simulation.controller().metrics().mpc_fallbacks, 0);
}

// The LQR law's frames carry no MPC fields: its runs are the report's, frame for frame.
TEST(MpcLaw, TheLqrLawHasNoMpcFields) {
  Simulation simulation(slow_figure_eight(ControlLaw::kLqr));
  for (const Frame& frame : run_to_end(simulation)) EXPECT_FALSE(frame.mpc.has_value());
}

// One QP iteration a step is too few where the limits bind: those steps fall back to the LQR
// law with the configured allocation, the frames say so and the summary counts them.
TEST(MpcLaw, FallsBackToTheLqrLawAndCountsIt) {
  RunConfig config = slow_figure_eight(ControlLaw::kMpc);
  config.control.max_iterations = 1;
  config.initial_pose = {0.3, -0.2, 1.5};  // far off: the limits bind from the start
  Simulation simulation(config);
  const std::vector<Frame> frames = run_to_end(simulation);
  long fallbacks = 0;
  for (const Frame& frame : frames) {
    ASSERT_TRUE(frame.mpc.has_value());
    if (frame.mpc->fallback) ++fallbacks;
    EXPECT_TRUE(std::isfinite(frame.v) && std::isfinite(frame.omega));
  }
  EXPECT_GT(fallbacks, 0);
  EXPECT_EQ(simulation.controller().metrics().mpc_fallbacks, fallbacks);
  EXPECT_EQ(simulation.controller().stop_reason(), StopReason::kDuration);
}

}  // namespace
}  // namespace ddrive
