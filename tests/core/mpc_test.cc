#include "ddrive/core/mpc.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <random>
#include <stdexcept>

#include "ddrive/core/config.h"
#include "ddrive/core/linearization.h"
#include "ddrive/core/lqr.h"
#include "ddrive/core/model.h"
#include "ddrive/core/scenarios.h"
#include "ddrive/core/simulation.h"
#include "mpc_test_stages.h"

namespace ddrive {
namespace {

constexpr double kDt = 0.05;  // [s]

using mpc_testing::expect_command;
using mpc_testing::lab_limits;

std::vector<MpcStage> random_stages(std::mt19937& rng, int count) {
  return mpc_testing::random_stages(rng, count, kDt);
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
    expect_command(step, stages[0], u, 1e-9);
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

#include "ddrive/core/lag_lqr.h"
#include "ddrive/core/mpc_model_law.h"

namespace ddrive {
namespace {

using LagState = MpcSolver::LagState;
using LagMatrix = MpcSolver::LagMatrix;
using LagInput = Eigen::Matrix<double, 5, 2>;

// The finite-horizon LQR of the augmented system x = [e; d] (lag_model()), with the affine
// term c[k] = [0, 0, 0, u_d[k] - u_d[k+1]], by the backward recursion from V_N = x^T P x:
// with V_{k+1}(x) = x^T P x + 2 s^T x and x' = A x + B du + c,
//   S = R + B^T P B,  K = S^{-1} B^T P A,  kff = S^{-1} B^T (P c + s),  du = -K x - kff,
//   P_k = Q_5 + A^T P (A - B K),
//   s_k = K^T R kff + (A - B K)^T (P (c - B kff) + s),
// and u_0 = u_d[0] + du_0 at x_0.
UnicycleInput lagged_finite_horizon_lqr(const std::vector<MpcStage>& stages, double lag,
                                        const StateMatrix& q, const InputWeight& r,
                                        const LagMatrix& p_terminal, const LagState& x0) {
  const int horizon = static_cast<int>(stages.size()) - 1;
  LagMatrix q5 = LagMatrix::Zero();
  q5.topLeftCorner<3, 3>() = q;
  LagMatrix p = p_terminal;
  LagState s = LagState::Zero();
  Eigen::Matrix<double, 2, 5> k = Eigen::Matrix<double, 2, 5>::Zero();
  Input kff = Input::Zero();
  for (int stage = horizon - 1; stage >= 0; --stage) {
    const MpcStage& now = stages[static_cast<std::size_t>(stage)];
    const MpcStage& next = stages[static_cast<std::size_t>(stage + 1)];
    Eigen::MatrixXd a_dynamic, b_dynamic;
    lag_model(now.v_d, now.theta_d, kDt, lag, false, a_dynamic, b_dynamic);
    const LagMatrix a = a_dynamic;
    const LagInput b = b_dynamic;
    LagState c = LagState::Zero();
    c(3) = now.v_d - next.v_d;
    c(4) = now.omega_d - next.omega_d;
    const InputWeight s_matrix = r + b.transpose() * p * b;
    k = s_matrix.llt().solve(b.transpose() * p * a);
    kff = s_matrix.llt().solve(b.transpose() * (p * c + s));
    const LagMatrix closed = a - b * k;
    const LagState s_next = k.transpose() * r * kff + closed.transpose() * (p * (c - b * kff) + s);
    p = q5 + a.transpose() * p * closed;
    s = s_next;
  }
  const Input du = -k * x0 - kff;
  return UnicycleInput{stages[0].v_d + du(0), stages[0].omega_d + du(1)};
}

// With the lag in the model and no active bound, the first command is the finite-horizon LQR
// of the augmented (affine) system x = [e; d] with terminal cost P, to 1e-9: over random
// references (whose speed changes give c), landing states, weights, lags and horizons 1 to 40.
TEST(MpcWithTheModel, UnboundedEqualsTheAugmentedFiniteHorizonLqr) {
  std::mt19937 rng(23);
  std::uniform_real_distribution<double> err(-0.2, 0.2), log_weight(-1.0, 2.0), lag_of(0.0, 0.5);
  for (int trial = 0; trial < 200; ++trial) {
    const int horizon = 1 + trial % 40;
    const double lag = trial % 10 == 0 ? 0.0 : lag_of(rng);  // a = beta = 0 among them
    const StateMatrix q = State(std::pow(10.0, log_weight(rng)), std::pow(10.0, log_weight(rng)),
                                std::pow(10.0, log_weight(rng)))
                              .asDiagonal();
    const InputWeight r =
        Input(std::pow(10.0, log_weight(rng)), std::pow(10.0, log_weight(rng))).asDiagonal();
    const std::vector<MpcStage> stages = random_stages(rng, horizon + 1);
    Eigen::MatrixXd a_dynamic, b_dynamic;
    const MpcStage& last = stages[static_cast<std::size_t>(horizon - 1)];
    lag_model(last.v_d, last.theta_d, kDt, lag, false, a_dynamic, b_dynamic);
    const LagMatrix p = lag_terminal_weight(a_dynamic, b_dynamic, q, r);
    ASSERT_TRUE(p.allFinite());
    LagState x0;
    x0 << err(rng), err(rng), 5.0 * err(rng), err(rng), 5.0 * err(rng);
    MpcSolver mpc(q, r, kDt, RobotGeometry{}, lab_limits(), false, horizon, 30, lag);
    ASSERT_EQ(mpc.state_size(), 5);
    const MpcStep step = mpc.solve_lagged(x0, stages, p);
    SCOPED_TRACE("trial " + std::to_string(trial) + ", horizon " + std::to_string(horizon) +
                 ", lag " + std::to_string(lag));
    ASSERT_TRUE(step.converged);
    EXPECT_EQ(step.active_count, 0);
    const UnicycleInput expected = lagged_finite_horizon_lqr(stages, lag, q, r, p, x0);
    EXPECT_NEAR(step.command.v, expected.v, 1e-9);
    EXPECT_NEAR(step.command.omega, expected.omega, 1e-9);
  }
}

// The terminal weight solves the 5-state DARE: P = A^T P A - A^T P B S^{-1} B^T P A + Q_5, and
// horizon 1 with it is one step of the lag-aware LQR (LagLqrSolver's K on [e; d]) where the
// reference's speed does not change (c = 0).
TEST(MpcWithTheModel, HorizonOneIsTheLagAwareLqrStep) {
  std::mt19937 rng(24);
  std::uniform_real_distribution<double> err(-0.1, 0.1);
  const StateMatrix q = State(10.0, 10.0, 1.0).asDiagonal();
  const InputWeight r = Input(1.0, 0.5).asDiagonal();
  const double lag = 0.25;
  const LagLqrSolver lag_lqr(q, r, kDt, lag);
  for (int trial = 0; trial < 50; ++trial) {
    std::vector<MpcStage> stages = random_stages(rng, 1);
    stages.push_back(stages[0]);
    Eigen::MatrixXd a_dynamic, b_dynamic;
    lag_model(stages[0].v_d, stages[0].theta_d, kDt, lag, false, a_dynamic, b_dynamic);
    const LagMatrix a = a_dynamic;
    const LagInput b = b_dynamic;
    const LagMatrix p = lag_terminal_weight(a, b, q, r);
    LagMatrix q5 = LagMatrix::Zero();
    q5.topLeftCorner<3, 3>() = q;
    const InputWeight s_matrix = r + b.transpose() * p * b;
    const LagMatrix residual = a.transpose() * p * a -
                               a.transpose() * p * b * s_matrix.llt().solve(b.transpose() * p * a) +
                               q5 - p;
    EXPECT_LT(residual.norm(), 1e-9 * std::max(1.0, p.norm()));
    LagState x0;
    x0 << err(rng), err(rng), err(rng), err(rng), err(rng);
    MpcSolver mpc(q, r, kDt, RobotGeometry{}, lab_limits(), false, 1, 30, lag);
    const MpcStep step = mpc.solve_lagged(x0, stages, p);
    ASSERT_TRUE(step.converged);
    const LagLqrSolution gain = lag_lqr.solve(stages[0].v_d, stages[0].theta_d);
    const Input du = -gain.k_error * x0.head<3>() - gain.k_speed * x0.tail<2>();
    expect_command(step, stages[0], du, 1e-8);
  }
}

// The 3-state and the 5-state calls do not mix: each answers not converged for the other.
TEST(MpcWithTheModel, TheStateSizeMustMatch) {
  const std::vector<MpcStage> stages(6, MpcStage{0.2, 0.0, 0.0});
  MpcSolver kinematic(StateMatrix::Identity(), InputWeight::Identity(), kDt, RobotGeometry{},
                      lab_limits(), true, 5, 30);
  MpcSolver lagged(StateMatrix::Identity(), InputWeight::Identity(), kDt, RobotGeometry{},
                   lab_limits(), true, 5, 30, 0.25);
  EXPECT_FALSE(kinematic.solve_lagged(LagState::Zero(), stages, LagMatrix::Identity()).converged);
  EXPECT_FALSE(
      lagged.solve(State(State::Zero()), stages, StateMatrix(StateMatrix::Identity())).converged);
  EXPECT_TRUE(lagged.solve_lagged(LagState::Zero(), stages, LagMatrix::Identity()).converged);
  EXPECT_THROW(MpcSolver(StateMatrix::Identity(), InputWeight::Identity(), kDt, RobotGeometry{},
                         lab_limits(), true, 5, 30, -0.1),
               std::invalid_argument);
  EXPECT_THROW(MpcSolver(StateMatrix::Identity(), InputWeight::Identity(), kDt, RobotGeometry{},
                         lab_limits(), true, 5, 30, 1.5),
               std::invalid_argument);
}

// The figure-8 on the lab motors, time-scaled to the wheels and aligned first, with the slow
// robot's lag (0.25 s) and latency (0.15 s, three steps) and nothing else wrong: with the model
// in its prediction MPC tracks to a small fraction of the blind MPC's error (the scorecard's
// suite measured 12.0 against 89.9 mm). Every step converges or falls back to the model law,
// a converged step carries the plan's path, and no wheel command is capped.
TEST(MpcLaw, TheModelInThePredictionPays) {
  auto run = [](bool with_model) {
    RunConfig config = figure_eight_scenario();
    config.constraints.enabled = true;
    config.constraints.allocation = Allocation::kTurnFirst;
    config.trajectory.time_scaling.mode = TimeScalingMode::kAuto;
    config.trajectory.align = AlignConfig{};
    config.control.law = ControlLaw::kMpc;
    PlantConfig plant;
    plant.motor_lag = {0.25, 0.25};
    plant.latency = 0.15;
    config.plant = plant;
    if (with_model) config.control.model = ControlModel{0.25, 0.15};
    Simulation simulation(config);
    const std::vector<Frame> frames = run_to_end(simulation);
    for (const Frame& frame : frames) {
      if (!frame.mpc) continue;  // the align's turn in place is the follower's own
      EXPECT_FALSE(frame.saturated);
      if (!frame.mpc->fallback) {
        EXPECT_GT(frame.mpc->path_points, 0);
      }
    }
    return simulation.controller().metrics().mean_error_after_2s;
  };
  const double blind = run(false);
  const double aware = run(true);
  RecordProperty("blind_mm", std::to_string(1e3 * blind));
  RecordProperty("aware_mm", std::to_string(1e3 * aware));
  EXPECT_LT(aware, 0.25 * blind);
}

// A model of zero is no model: the kinematic MPC, frame for frame.
TEST(MpcLaw, AZeroModelIsTheKinematicMpc) {
  RunConfig config = slow_figure_eight(ControlLaw::kMpc);
  Simulation plain(config);
  config.control.model = ControlModel{0.0, 0.0};
  Simulation zero(config);
  const std::vector<Frame> a = run_to_end(plain);
  const std::vector<Frame> b = run_to_end(zero);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].v, b[i].v);
    EXPECT_EQ(a[i].omega, b[i].omega);
  }
}

// The plan's path: at most kMaxPathPoints, every 4th stage and the last at horizon 20, and
// with no lag the positions of the planned wheel speeds' arcs: straight ahead at V for equal
// wheels.
TEST(MpcPlanPath, DecimatesTheHorizonAlongThePlannedArcs) {
  const RobotGeometry robot;
  Eigen::VectorXd planned = Eigen::VectorXd::Constant(40, 8.0);  // [rad/s], both wheels
  Frame::Mpc out;
  mpc_plan_path(Pose{1.0, 2.0, 0.0}, WheelSpeeds{}, planned, kDt, robot, LagDiscretization{}, out);
  ASSERT_EQ(out.path_points, 5);  // stages 4, 8, 12, 16, 20
  for (int i = 0; i < out.path_points; ++i) {
    const double travelled = 8.0 * robot.wheel_radius * kDt * 4.0 * (i + 1);  // [m]
    EXPECT_NEAR(out.path[static_cast<std::size_t>(i)][0], 1.0 + travelled, 1e-6);
    EXPECT_NEAR(out.path[static_cast<std::size_t>(i)][1], 2.0, 1e-6);
  }
  // Horizon 100: stride ceil(100 / 8) = 13, stages 13, 26, ..., 91 (7 points) and the last.
  mpc_plan_path(Pose{}, WheelSpeeds{}, Eigen::VectorXd::Constant(200, 1.0), kDt, robot,
                LagDiscretization{}, out);
  EXPECT_EQ(out.path_points, 8);
  EXPECT_LE(out.path_points, Frame::Mpc::kMaxPathPoints);
  // With the lag the wheels start at rest and the robot falls behind the lag-free plan.
  Frame::Mpc lagged;
  mpc_plan_path(Pose{}, WheelSpeeds{}, planned, kDt, robot, discretize_lag(0.25, kDt), lagged);
  mpc_plan_path(Pose{}, WheelSpeeds{}, planned, kDt, robot, LagDiscretization{}, out);
  EXPECT_LT(lagged.path[4][0], out.path[4][0]);
  EXPECT_GT(lagged.path[4][0], 0.0);
}

// The least mean error any robot can have after 2 s on the forward-backward reference
// (x_ref = sin t, y_ref = 0) when its speed is at most v_max: the error is at least |x - x_ref|
// and |dx/dt| <= |V|, so no such robot has a smaller mean of |x - x_ref| over the frames at
// t >= 2 s. That least mean is a dynamic program over x on a grid of h from x = 0 at frame 0,
// each step at most floor((v_max dt + h) / h) cells, so that every motion within v_max, rounded
// to the grid, is among those searched; less h / 2 for the rounding.
double least_mean_error(const std::vector<Frame>& frames, double v_max, double h) {
  double extent = 0.3;  // [m], beyond the reference's reach
  for (const Frame& frame : frames) extent = std::max(extent, std::abs(frame.x_ref) + 0.3);
  const long cells = 2 * std::lround(extent / h) + 1;
  const long reach = static_cast<long>(std::floor((v_max * kDt + h) / h + 1e-12));
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> cost(static_cast<std::size_t>(cells), inf);
  cost[static_cast<std::size_t>(cells / 2)] = 0.0;  // x = 0
  std::vector<double> next(cost.size());
  std::deque<long> window;  // the indices of the running minimum over [i - reach, i + reach]
  int counted = 0;
  for (std::size_t k = 1; k < frames.size(); ++k) {
    const bool late = frames[k].t >= 2.0 - 1e-9;
    counted += late ? 1 : 0;
    window.clear();
    long j = 0;
    for (long i = 0; i < cells; ++i) {
      for (; j <= std::min(cells - 1, i + reach); ++j) {
        while (!window.empty() &&
               cost[static_cast<std::size_t>(window.back())] >= cost[static_cast<std::size_t>(j)]) {
          window.pop_back();
        }
        window.push_back(j);
      }
      while (window.front() < i - reach) window.pop_front();
      const double x = -extent + h * static_cast<double>(i);
      next[static_cast<std::size_t>(i)] = cost[static_cast<std::size_t>(window.front())] +
                                          (late ? std::abs(x - frames[k].x_ref) : 0.0);
    }
    cost.swap(next);
  }
  return *std::min_element(cost.begin(), cost.end()) / counted - 0.5 * h;
}

// Where the wheels bind the whole run, MPC is near the best any controller can do, and the
// 30 % over turn first that issue 20 hoped for is out of reach for every controller: on the
// report's constrained forward-backward reference (x = sin t at up to 1 m/s, the wheels at most
// (255 - 100) / 13 rad/s, 0.388 m/s) no robot's mean error after 2 s is below the bound above,
// about 323 mm, while turn first's is about 365 mm (30 % lower: 255 mm) and MPC's 348 mm.
TEST(MpcLaw, IsNearTheLeastErrorWhereTheWheelsBindThroughout) {
  RunConfig config = forward_backward_scenario(true);
  config.constraints.allocation = Allocation::kTurnFirst;
  Simulation turn_first_run(config);
  run_to_end(turn_first_run);
  config.control.law = ControlLaw::kMpc;
  Simulation mpc_run(config);
  const std::vector<Frame> frames = run_to_end(mpc_run);
  ASSERT_GT(frames.size(), 100u);
  for (std::size_t k = 0; k < frames.size(); ++k) {
    ASSERT_EQ(frames[k].step, static_cast<long>(k));
    ASSERT_NEAR(frames[k].y_ref, 0.0, 1e-12);
  }
  const WheelLimits limits = wheel_limits(config.constraints.motor);
  const double v_max =
      config.robot.wheel_radius * std::max({limits.left_forward, limits.left_reverse,
                                            limits.right_forward, limits.right_reverse});
  const double bound = least_mean_error(frames, v_max, 0.0005);
  const double mpc = mpc_run.controller().metrics().mean_error_after_2s;
  const double turn_first = turn_first_run.controller().metrics().mean_error_after_2s;
  EXPECT_GE(mpc, bound);  // a bound: nothing is below it
  EXPECT_LE(mpc, 1.1 * bound);
  EXPECT_LT(mpc, turn_first);
  EXPECT_LT(0.7 * turn_first, bound);
}

// Forward-backward references of our own, x = A sin(w t), each beyond the wheels for most of
// the run (peak speeds 0.75 to 0.96 m/s against 0.388): MPC is below turn first and, like
// every controller, above the least error; 30 % under turn first is below that least error on
// each. Measured: A, w = 0.5 m, 1.5 rad/s: least 109.6 mm, MPC 121.6, turn first 132.5;
// 1.5, 0.6: 419.4, 518.8, 533.9; 0.8, 1.2: 246.3, 267.5, 283.2.
TEST(MpcLaw, BeatsTurnFirstButNotTheFloorOnOtherForwardBackwardReferences) {
  const double cases[][2] = {{0.5, 1.5}, {1.5, 0.6}, {0.8, 1.2}};  // A [m], w [rad/s]
  for (const auto& amplitude_frequency : cases) {
    RunConfig config = forward_backward_scenario(true);
    config.trajectory.x = {Curve::kSin, amplitude_frequency[0], amplitude_frequency[1]};
    config.constraints.allocation = Allocation::kTurnFirst;
    Simulation turn_first_run(config);
    run_to_end(turn_first_run);
    config.control.law = ControlLaw::kMpc;
    Simulation mpc_run(config);
    const std::vector<Frame> frames = run_to_end(mpc_run);
    const WheelLimits limits = wheel_limits(config.constraints.motor);
    const double v_max =
        config.robot.wheel_radius * std::max({limits.left_forward, limits.left_reverse,
                                              limits.right_forward, limits.right_reverse});
    const double bound = least_mean_error(frames, v_max, 0.0005);
    const double mpc = mpc_run.controller().metrics().mean_error_after_2s;
    const double turn_first = turn_first_run.controller().metrics().mean_error_after_2s;
    EXPECT_GE(mpc, bound) << amplitude_frequency[0];
    EXPECT_LT(mpc, turn_first) << amplitude_frequency[0];
    EXPECT_LT(0.7 * turn_first, bound) << amplitude_frequency[0];
  }
}

}  // namespace
}  // namespace ddrive
