// MPC with integral action (control.law "mpc" with lqr.integral): the plan's state gains LQI's
// integrals, in the kinematic and the lag- and latency-aware condensation.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <random>
#include <sstream>
#include <stdexcept>

#include "ddrive/core/angle.h"
#include "ddrive/core/config.h"
#include "ddrive/core/feedback_law.h"
#include "ddrive/core/lag_lqr.h"
#include "ddrive/core/lqi.h"
#include "ddrive/core/lqr.h"
#include "ddrive/core/mpc.h"
#include "ddrive/core/mpc_model_law.h"
#include "ddrive/core/scenarios.h"
#include "ddrive/core/simulation.h"
#include "mpc_test_stages.h"

namespace ddrive {
namespace {

constexpr double kDt = 0.05;  // [s]

using IntegralState = MpcSolver::IntegralState;
using IntegralMatrix = MpcSolver::IntegralMatrix;
using LagIntegralState = MpcSolver::LagIntegralState;
using LagIntegralMatrix = MpcSolver::LagIntegralMatrix;

using mpc_testing::expect_command;
using mpc_testing::lab_limits;

std::vector<MpcStage> random_stages(std::mt19937& rng, int count) {
  return mpc_testing::random_stages(rng, count, kDt);
}

double log_uniform(std::mt19937& rng) {
  std::uniform_real_distribution<double> exponent(-1.0, 2.0);
  return std::pow(10.0, exponent(rng));
}

// blockdiag(Q, Q_z, 0) over `size` states: the stage weight of x = [e; z] (5) or [e; z; d] (7).
Eigen::MatrixXd integral_stage_weight(const StateMatrix& q, const std::array<double, 2>& q_z,
                                      int size) {
  Eigen::MatrixXd weight = Eigen::MatrixXd::Zero(size, size);
  weight.topLeftCorner<3, 3>() = q;
  weight(3, 3) = q_z[0];
  weight(4, 4) = q_z[1];
  return weight;
}

// The finite-horizon LQ problem of an affine time-varying system x' = A[k] x + B[k] du + c[k]
// with stage weight Q on x[1..N-1], P on x[N] and R on du, by the backward recursion from
// V_N(x) = x^T P x: with V_{k+1}(x) = x^T P x + 2 s^T x,
//   S = R + B^T P B,  K = S^{-1} B^T P A,  kff = S^{-1} B^T (P c + s),  du = -K x - kff,
//   P_k = Q + A^T P (A - B K),
//   s_k = K^T R kff + (A - B K)^T (P (c - B kff) + s);
// the answer is du_0 at x_0. With c = 0 it is the backward Riccati recursion of the
// finite-horizon LQR (LQI on x = [e; z]).
struct StageModel {
  Eigen::MatrixXd a, b;
  Eigen::VectorXd c;
};

Input finite_horizon_du(const std::vector<StageModel>& models, const Eigen::MatrixXd& q,
                        const InputWeight& r, const Eigen::MatrixXd& p_terminal,
                        const Eigen::VectorXd& x0) {
  Eigen::MatrixXd p = p_terminal;
  Eigen::VectorXd s = Eigen::VectorXd::Zero(x0.size());
  Eigen::MatrixXd k;
  Input kff = Input::Zero();
  for (int stage = static_cast<int>(models.size()) - 1; stage >= 0; --stage) {
    const StageModel& m = models[static_cast<std::size_t>(stage)];
    const Eigen::Matrix2d s_matrix = r + m.b.transpose() * p * m.b;
    k = s_matrix.llt().solve(m.b.transpose() * p * m.a);
    kff = s_matrix.llt().solve(m.b.transpose() * (p * m.c + s));
    const Eigen::MatrixXd closed = m.a - m.b * k;
    const Eigen::VectorXd s_next =
        k.transpose() * r * kff + closed.transpose() * (p * (m.c - m.b * kff) + s);
    p = q + m.a.transpose() * p * closed;
    s = s_next;
  }
  return -k * x0 - kff;
}

// The lag-aware stages' models over `horizon` stages (lag_model() with integrals or without:
// x = [e; z; d] or [e; d]): c[k] is the lead through B, B[k] l[k] (none without one), plus the
// reference's speed change on d, u_d[k] - u_d[k+1].
std::vector<StageModel> lag_stage_models(const std::vector<MpcStage>& stages, int horizon,
                                         double lag, bool integral) {
  std::vector<StageModel> models;
  for (int k = 0; k < horizon; ++k) {
    const MpcStage& now = stages[static_cast<std::size_t>(k)];
    const MpcStage& next = stages[static_cast<std::size_t>(k + 1)];
    StageModel m;
    lag_model(now.v_d, now.theta_d, kDt, lag, integral, m.a, m.b);
    m.c = m.b * Input(now.v_lead, now.omega_lead);
    const Eigen::Index n = m.c.size();
    m.c(n - 2) += now.v_d - next.v_d;
    m.c(n - 1) += now.omega_d - next.omega_d;
    models.push_back(m);
  }
  return models;
}

// With integral action, no lag and no active bound, the first command is the finite-horizon
// LQI's (the backward Riccati recursion of x = [e; z] over the stages' augmented_model(),
// terminal cost LqiSolver's P at the last stage) to 1e-9: random references, errors,
// integrals, weights (Q, R and Q_z) and horizons 1 to 40.
TEST(MpcWithIntegrals, UnboundedEqualsTheFiniteHorizonLqi) {
  std::mt19937 rng(2001);
  std::uniform_real_distribution<double> err(-0.2, 0.2);
  for (int trial = 0; trial < 200; ++trial) {
    const int horizon = 1 + trial % 40;
    const StateMatrix q = State(log_uniform(rng), log_uniform(rng), log_uniform(rng)).asDiagonal();
    const InputWeight r = Input(log_uniform(rng), log_uniform(rng)).asDiagonal();
    const std::array<double, 2> q_z{log_uniform(rng), log_uniform(rng)};
    const std::vector<MpcStage> stages = random_stages(rng, horizon);
    const LqiSolver lqi(q, r, q_z, kDt);
    const LqiSolution terminal = lqi.solve(stages.back().v_d, stages.back().theta_d);
    ASSERT_TRUE(terminal.converged);
    IntegralState x0;
    x0 << err(rng), err(rng), 5.0 * err(rng), 0.5 * err(rng), 0.5 * err(rng);
    MpcSolver mpc(q, r, kDt, RobotGeometry{}, lab_limits(), false, horizon, 30, std::nullopt, q_z);
    ASSERT_EQ(mpc.state_size(), 5);
    const MpcStep step = mpc.solve_integral(x0, stages, terminal.p);
    SCOPED_TRACE("trial " + std::to_string(trial) + ", horizon " + std::to_string(horizon));
    ASSERT_TRUE(step.converged);
    EXPECT_EQ(step.active_count, 0);

    std::vector<StageModel> models;
    for (const MpcStage& stage : stages) {
      AugmentedMatrix a;
      Eigen::Matrix<double, 5, 2> b;
      augmented_model(stage.v_d, stage.theta_d, kDt, a, b);
      models.push_back({a, b, Eigen::VectorXd::Zero(5)});
    }
    const Input du = finite_horizon_du(models, integral_stage_weight(q, q_z, 5), r, terminal.p, x0);
    expect_command(step, stages[0], du, 1e-9);
  }
}

// Horizon 1 with P LQI's DARE solution at the stage is one LQI step, u = -K [e; z] + u_d with
// LqiSolver's K: K = (R + B_5^T P B_5)^{-1} B_5^T P A_5 is the DARE's own gain.
TEST(MpcWithIntegrals, HorizonOneIsOneLqiStep) {
  std::mt19937 rng(2002);
  std::uniform_real_distribution<double> err(-0.1, 0.1);
  const StateMatrix q = State(10.0, 10.0, 1.0).asDiagonal();
  const InputWeight r = Input(1.0, 0.5).asDiagonal();
  const std::array<double, 2> q_z{2.0, 2.0};
  const LqiSolver lqi(q, r, q_z, kDt);
  for (int trial = 0; trial < 100; ++trial) {
    const std::vector<MpcStage> stages = random_stages(rng, 1);
    const LqiSolution solution = lqi.solve(stages[0].v_d, stages[0].theta_d);
    IntegralState x0;
    x0 << err(rng), err(rng), err(rng), err(rng), err(rng);
    MpcSolver mpc(q, r, kDt, RobotGeometry{}, lab_limits(), false, 1, 30, std::nullopt, q_z);
    const MpcStep step = mpc.solve_integral(x0, stages, solution.p);
    ASSERT_TRUE(step.converged);
    const Input u = -solution.k * x0;
    expect_command(step, stages[0], u, 1e-9);
  }
}

// With the lag and integral action, x = [e; z; d] (lag_model() with integrals) and the affine
// term c[k] on d: no active bound gives the finite-horizon LQ answer to 1e-9, with the
// 7-state DARE's P as terminal cost.
TEST(MpcWithIntegrals, WithTheLagUnboundedEqualsTheFiniteHorizonLqi) {
  std::mt19937 rng(2003);
  std::uniform_real_distribution<double> err(-0.2, 0.2), lag_of(0.0, 0.5);
  for (int trial = 0; trial < 200; ++trial) {
    const int horizon = 1 + trial % 40;
    const double lag = trial % 10 == 0 ? 0.0 : lag_of(rng);
    const StateMatrix q = State(log_uniform(rng), log_uniform(rng), log_uniform(rng)).asDiagonal();
    const InputWeight r = Input(log_uniform(rng), log_uniform(rng)).asDiagonal();
    const std::array<double, 2> q_z{log_uniform(rng), log_uniform(rng)};
    const std::vector<MpcStage> stages = random_stages(rng, horizon + 1);
    Eigen::MatrixXd a_dynamic, b_dynamic;
    const MpcStage& last = stages[static_cast<std::size_t>(horizon - 1)];
    lag_model(last.v_d, last.theta_d, kDt, lag, true, a_dynamic, b_dynamic);
    const LagIntegralMatrix p = lag_integral_terminal_weight(a_dynamic, b_dynamic, q, r, q_z);
    ASSERT_TRUE(p.allFinite());
    LagIntegralState x0;
    x0 << err(rng), err(rng), 5.0 * err(rng), 0.5 * err(rng), 0.5 * err(rng), err(rng),
        5.0 * err(rng);
    MpcSolver mpc(q, r, kDt, RobotGeometry{}, lab_limits(), false, horizon, 30, lag, q_z);
    ASSERT_EQ(mpc.state_size(), 7);
    const MpcStep step = mpc.solve_lagged_integral(x0, stages, p);
    SCOPED_TRACE("trial " + std::to_string(trial) + ", horizon " + std::to_string(horizon) +
                 ", lag " + std::to_string(lag));
    ASSERT_TRUE(step.converged);
    EXPECT_EQ(step.active_count, 0);

    const Input du = finite_horizon_du(lag_stage_models(stages, horizon, lag, true),
                                       integral_stage_weight(q, q_z, 7), r, p, x0);
    expect_command(step, stages[0], du, 1e-9);
  }
}

// Each stage's input taken about u_ref = u_d + l (MpcStage::v_lead, omega_lead) with a trim t
// on its omega outside the prediction: the decision is du = u - u_ref, so the LQ problem is the
// one above with c[k] + B[k] l[k] for c[k], and the command u_ref[0] + t[0] + du_0 with no
// active bound, to 1e-9, with the lag and without it (x = [e; d]: 5 states, and x = [e; z; d]:
// 7), horizons 1 to 40. With l = t = 0 it is the test above.
TEST(MpcWithIntegrals, ALeadAndATrimAreTheFiniteHorizonLqiAboutThem) {
  std::mt19937 rng(2005);
  std::uniform_real_distribution<double> err(-0.2, 0.2), lag_of(0.05, 0.5), lead(-0.1, 0.1);
  for (int trial = 0; trial < 160; ++trial) {
    const int horizon = 1 + trial % 40;
    const bool integral = trial % 2 == 0;
    const int n = integral ? 7 : 5;
    const double lag = lag_of(rng);
    const StateMatrix q = State(log_uniform(rng), log_uniform(rng), log_uniform(rng)).asDiagonal();
    const InputWeight r = Input(log_uniform(rng), log_uniform(rng)).asDiagonal();
    const std::array<double, 2> q_z{log_uniform(rng), log_uniform(rng)};
    std::vector<MpcStage> stages = random_stages(rng, horizon + 1);
    for (MpcStage& stage : stages) {
      stage.v_lead = lead(rng);
      stage.omega_lead = 5.0 * lead(rng);
      stage.omega_trim = lead(rng);
    }
    Eigen::MatrixXd a_last, b_last;
    const MpcStage& last = stages[static_cast<std::size_t>(horizon - 1)];
    lag_model(last.v_d, last.theta_d, kDt, lag, integral, a_last, b_last);
    Eigen::VectorXd x0(n);
    for (int i = 0; i < n; ++i) x0(i) = err(rng);
    SCOPED_TRACE("trial " + std::to_string(trial) + ", horizon " + std::to_string(horizon) +
                 (integral ? ", x = [e; z; d]" : ", x = [e; d]"));
    MpcStep step;
    Eigen::MatrixXd p;
    Eigen::MatrixXd q_n = Eigen::MatrixXd::Zero(n, n);
    q_n.topLeftCorner<3, 3>() = q;
    if (integral) {
      const LagIntegralMatrix p7 = lag_integral_terminal_weight(a_last, b_last, q, r, q_z);
      MpcSolver mpc(q, r, kDt, RobotGeometry{}, lab_limits(), false, horizon, 30, lag, q_z);
      step = mpc.solve_lagged_integral(LagIntegralState(x0), stages, p7);
      p = p7;
      q_n(3, 3) = q_z[0];
      q_n(4, 4) = q_z[1];
    } else {
      const MpcSolver::LagMatrix p5 = lag_terminal_weight(a_last, b_last, q, r);
      MpcSolver mpc(q, r, kDt, RobotGeometry{}, lab_limits(), false, horizon, 30, lag);
      step = mpc.solve_lagged(MpcSolver::LagState(x0), stages, p5);
      p = p5;
    }
    ASSERT_TRUE(p.allFinite());
    ASSERT_TRUE(step.converged);
    EXPECT_EQ(step.active_count, 0);
    const Input du =
        finite_horizon_du(lag_stage_models(stages, horizon, lag, integral), q_n, r, p, x0);
    // The command about u_ref[0] + t[0]: u_d[0] plus the lead, the trim and du_0.
    const MpcStage& first = stages[0];
    expect_command(step, first, du + Input(first.v_lead, first.omega_lead + first.omega_trim),
                   1e-9);
  }
}

// The 7-state terminal weight solves the DARE, and horizon 1 with it is one step of the lag-
// aware LQI (LagLqrSolver with integrals: K_error e + K_integral z + K_speed d) where the
// reference's speed does not change (c = 0).
TEST(MpcWithIntegrals, WithTheLagHorizonOneIsTheLagAwareLqiStep) {
  std::mt19937 rng(2004);
  std::uniform_real_distribution<double> err(-0.1, 0.1);
  const StateMatrix q = State(10.0, 10.0, 1.0).asDiagonal();
  const InputWeight r = Input(1.0, 0.5).asDiagonal();
  const std::array<double, 2> q_z{2.0, 2.0};
  const double lag = 0.25;
  const LagLqrSolver lag_lqi(q, r, kDt, lag, q_z);
  for (int trial = 0; trial < 50; ++trial) {
    std::vector<MpcStage> stages = random_stages(rng, 1);
    stages.push_back(stages[0]);
    Eigen::MatrixXd a_dynamic, b_dynamic;
    lag_model(stages[0].v_d, stages[0].theta_d, kDt, lag, true, a_dynamic, b_dynamic);
    const LagIntegralMatrix a = a_dynamic;
    const Eigen::Matrix<double, 7, 2> b = b_dynamic;
    const LagIntegralMatrix p = lag_integral_terminal_weight(a, b, q, r, q_z);
    const LagIntegralMatrix q7 = integral_stage_weight(q, q_z, 7);
    const InputWeight s_matrix = r + b.transpose() * p * b;
    const LagIntegralMatrix residual =
        a.transpose() * p * a -
        a.transpose() * p * b * s_matrix.llt().solve(b.transpose() * p * a) + q7 - p;
    EXPECT_LT(residual.norm(), 1e-9 * std::max(1.0, p.norm()));
    LagIntegralState x0;
    for (int i = 0; i < 7; ++i) x0(i) = err(rng);
    MpcSolver mpc(q, r, kDt, RobotGeometry{}, lab_limits(), false, 1, 30, lag, q_z);
    const MpcStep step = mpc.solve_lagged_integral(x0, stages, p);
    ASSERT_TRUE(step.converged);
    const LagLqrSolution gain = lag_lqi.solve(stages[0].v_d, stages[0].theta_d);
    const Input du = -gain.k_error * x0.head<3>() - gain.k_integral * x0.segment<2>(3) -
                     gain.k_speed * x0.tail<2>();
    expect_command(step, stages[0], du, 1e-8);
  }
}

// Each call answers for its own state only; integral weights must be finite and positive.
TEST(MpcWithIntegrals, TheStateSizeMustMatch) {
  const std::vector<MpcStage> stages(6, MpcStage{0.2, 0.0, 0.0});
  const std::array<double, 2> q_z{1.0, 1.0};
  MpcSolver kinematic(StateMatrix::Identity(), InputWeight::Identity(), kDt, RobotGeometry{},
                      lab_limits(), true, 5, 30, std::nullopt, q_z);
  MpcSolver lagged(StateMatrix::Identity(), InputWeight::Identity(), kDt, RobotGeometry{},
                   lab_limits(), true, 5, 30, 0.25, q_z);
  EXPECT_EQ(lagged.state_size(), 7);
  EXPECT_FALSE(kinematic.solve(State(State::Zero()), stages, StateMatrix(StateMatrix::Identity()))
                   .converged);
  EXPECT_FALSE(kinematic
                   .solve_lagged(MpcSolver::LagState::Zero(), stages,
                                 MpcSolver::LagMatrix(MpcSolver::LagMatrix::Identity()))
                   .converged);
  EXPECT_FALSE(
      lagged.solve_integral(IntegralState::Zero(), stages, IntegralMatrix::Identity()).converged);
  EXPECT_FALSE(
      kinematic
          .solve_lagged_integral(LagIntegralState::Zero(), stages, LagIntegralMatrix::Identity())
          .converged);
  EXPECT_TRUE(kinematic.solve_integral(IntegralState::Zero(), stages, IntegralMatrix::Identity())
                  .converged);
  EXPECT_TRUE(
      lagged.solve_lagged_integral(LagIntegralState::Zero(), stages, LagIntegralMatrix::Identity())
          .converged);
  EXPECT_THROW(MpcSolver(StateMatrix::Identity(), InputWeight::Identity(), kDt, RobotGeometry{},
                         lab_limits(), true, 5, 30, std::nullopt, std::array<double, 2>{0.0, 1.0}),
               std::invalid_argument);
  EXPECT_THROW(MpcSolver(StateMatrix::Identity(), InputWeight::Identity(), kDt, RobotGeometry{},
                         lab_limits(), true, 5, 30, 0.25, std::array<double, 2>{1.0, std::nan("")}),
               std::invalid_argument);
}

// The law a config asks for: MPC with lqr.integral integrates, kinematic or with the model.
TEST(MpcWithIntegrals, TheConfigGetsTheIntegratingMpc) {
  RunConfig config;
  config.control.law = ControlLaw::kMpc;
  config.integral = IntegralConfig{};
  EXPECT_NO_THROW(validate(config));
  const std::unique_ptr<FeedbackLaw> kinematic = make_feedback_law(config);
  ASSERT_NE(dynamic_cast<MpcLaw*>(kinematic.get()), nullptr);
  EXPECT_TRUE(kinematic->integrates());
  config.control.model = ControlModel{0.25, 0.15};
  const std::unique_ptr<FeedbackLaw> model = make_feedback_law(config);
  ASSERT_NE(dynamic_cast<ModelMpcLaw*>(model.get()), nullptr);
  EXPECT_TRUE(model->integrates());
  config.integral.reset();
  EXPECT_FALSE(make_feedback_law(config)->integrates());
}

// x = 0.2 t along y = 0, the right motor 5 % weak, exact odometry, no wheel limits.
RunConfig weak_motor_line(ControlLaw law, bool integral) {
  RunConfig config;
  config.duration = 25.0;
  config.trajectory.x = {Curve::kLinear, 0.2, 1.0};
  config.trajectory.y = {Curve::kConstant, 0.0, 1.0};
  PlantConfig plant;
  plant.motor_gain = {1.0, 0.95};
  config.plant = plant;
  config.control.law = law;
  if (integral) config.integral = IntegralConfig{};
  return config;
}

// The steady offset a law without integral action keeps on the weak-motor line. The stages
// are all alike (V_d = 0.2, theta_d = 0) and P solves their DARE, so the unbounded MPC's
// command is the LQR's, u = u_d - K e. At rest in the reference's frame e_theta = 0 (else
// e_y drifts), and the wheels, w_L = (V - omega R) / r, w_R = (V + omega R) / r, the right one
// made 0.95 w_R, drive straight at V_d:
//   omega_true = r (0.95 w_R - w_L) / (2 R) = 0  =>  omega R = 0.05 V / 1.95,
//   V_true = r (w_L + 0.95 w_R) / 2 = (1.95 V - 0.05 omega R) / 2 = V_d,
// and -K[:, x, y] (e_x, e_y) = (V - V_d, omega) gives the offset.
double weak_motor_offset(const RunConfig& config) {
  const double v_d = 0.2;
  const double half_track = config.robot.half_track;
  const double v = 2.0 * v_d / (1.95 - 0.05 * 0.05 / 1.95);
  const double omega = 0.05 * v / (1.95 * half_track);
  const Gain k = LqrSolver(config.q, config.r, config.dt).solve(v_d, 0.0).k;
  const Eigen::Matrix2d k_xy = k.leftCols<2>();
  const Eigen::Vector2d e_xy = k_xy.lu().solve(-Eigen::Vector2d(v - v_d, omega));
  return e_xy.norm();
}

// The weak motor's steady offset: the MPC without integrals settles on the worked-out offset
// above (to 1 %); with lqr.integral it is gone (under 1 % of it by the end), and the run is LQI's
// frame for frame (an LTI reference with no bound: the MPC is the LQI law).
TEST(MpcWithIntegrals, RemovesTheWeakMotorsSteadyOffset) {
  const RunConfig blind_config = weak_motor_line(ControlLaw::kMpc, false);
  const double offset = weak_motor_offset(blind_config);
  ASSERT_GT(offset, 0.005);  // [m], several millimetres: worth removing
  Simulation blind(blind_config);
  const std::vector<Frame> blind_frames = run_to_end(blind);
  EXPECT_NEAR(blind_frames.back().error, offset, 0.01 * offset);

  Simulation integrating(weak_motor_line(ControlLaw::kMpc, true));
  const std::vector<Frame> frames = run_to_end(integrating);
  EXPECT_LT(frames.back().error, 0.01 * offset);
  RecordProperty("offset_mm", std::to_string(1e3 * offset));
  RecordProperty("final_mm", std::to_string(1e3 * frames.back().error));

  Simulation lqi(weak_motor_line(ControlLaw::kLqr, true));
  const std::vector<Frame> lqi_frames = run_to_end(lqi);
  ASSERT_EQ(frames.size(), lqi_frames.size());
  for (std::size_t i = 0; i < frames.size(); ++i) {
    ASSERT_TRUE(frames[i].mpc.has_value());
    EXPECT_FALSE(frames[i].mpc->fallback);
    EXPECT_NEAR(frames[i].v, lqi_frames[i].v, 1e-8);
    EXPECT_NEAR(frames[i].omega, lqi_frames[i].omega, 1e-8);
  }
}

// A circle of our own, `radius` [m] at `speed` [m/s] for 30 s from (radius, 0) facing along
// it, by bounded MPC (turn first) on `plant` with its left or right motor 5 % weak.
RunConfig weak_motor_circle(double radius, double speed, bool weak_left, PlantConfig plant) {
  RunConfig config;
  config.duration = 30.0;
  const double rate = speed / radius;  // [rad/s]
  config.initial_pose = {radius, 0.0, kPi / 2.0};
  config.trajectory.x = {Curve::kCos, radius, rate};
  config.trajectory.y = {Curve::kSin, radius, rate};
  config.constraints.enabled = true;
  config.constraints.allocation = Allocation::kTurnFirst;
  plant.motor_gain =
      weak_left ? std::array<double, 2>{0.95, 1.0} : std::array<double, 2>{1.0, 0.95};
  config.plant = plant;
  config.control.law = ControlLaw::kMpc;
  return config;
}

// Instances of our own: circles of other radii and speeds on the lab motors (bounded MPC),
// the weak motor on either side, by exact odometry with wheel-speed noise of several seeds.
// Integral action takes most of the weak motor's offset away: MPC with lqr.integral has under
// half the mean error after 2 s of MPC without, every step within the wheels' limits.
TEST(MpcWithIntegrals, WeakMotorCirclesOfOurOwn) {
  struct Instance {
    double radius;  // [m]
    double speed;   // [m/s]
    bool weak_left;
    std::uint64_t seed;
  };
  const Instance instances[] = {
      {0.6, 0.15, false, 7}, {1.5, 0.25, true, 8}, {0.8, 0.3, true, 9}, {2.0, 0.1, false, 10}};
  for (const Instance& instance : instances) {
    auto run = [&instance](bool integral) {
      PlantConfig plant;
      plant.wheel_speed_noise = 0.05;
      plant.seed = instance.seed;
      RunConfig config =
          weak_motor_circle(instance.radius, instance.speed, instance.weak_left, plant);
      if (integral) config.integral = IntegralConfig{};
      Simulation simulation(config);
      for (const Frame& frame : run_to_end(simulation)) EXPECT_FALSE(frame.saturated);
      return simulation.controller().metrics().mean_error_after_2s;
    };
    SCOPED_TRACE("radius " + std::to_string(instance.radius) + ", speed " +
                 std::to_string(instance.speed));
    const double without = run(false);
    const double with = run(true);
    EXPECT_LT(with, 0.5 * without);
  }
}

// The slow lab robot (lag 0.25 s, latency 0.15 s, believed exactly) with its 5 % weak motor on
// circles of our own: MPC with the model and integral action has under half the mean error
// after 2 s of MPC with the model alone.
TEST(MpcWithIntegrals, WithTheModelTheWeakMotorsOffsetGoes) {
  struct Instance {
    double radius;  // [m]
    double speed;   // [m/s]
    bool weak_left;
  };
  const Instance instances[] = {{1.0, 0.2, false}, {0.7, 0.15, true}};
  for (const Instance& instance : instances) {
    auto run = [&instance](bool integral) {
      PlantConfig plant = lab_robot_plant();
      plant.motor_lag = {0.25, 0.25};
      plant.latency = 0.15;
      RunConfig config =
          weak_motor_circle(instance.radius, instance.speed, instance.weak_left, plant);
      config.control.model = ControlModel{0.25, 0.15};
      if (integral) config.integral = IntegralConfig{};
      Simulation simulation(config);
      run_to_end(simulation);
      return simulation.controller().metrics().mean_error_after_2s;
    };
    SCOPED_TRACE("radius " + std::to_string(instance.radius));
    const double without = run(false);
    const double with = run(true);
    RecordProperty("without_mm", std::to_string(1e3 * without));
    RecordProperty("with_mm", std::to_string(1e3 * with));
    EXPECT_LT(with, 0.5 * without);
  }
}

}  // namespace
}  // namespace ddrive

namespace ddrive {
namespace {

// law mpc with lqr.integral on the cross-track follower (the combination validate() once
// refused): the lab robot's sine path (5 % weak motor, lag, latency, encoders), the MPC
// planning along the path ahead with the integrals of the offset in its state. It reaches
// every waypoint, with a lower RMS distance to the path than MPC without integral action
// (50.5 mm against 138.9 mm, as the suite's "MPC + all" and "MPC + auto + align", whose time
// scaling and align a path does not use), and no step falls back or saturates.
TEST(MpcWithIntegrals, FollowsTheCrosstrackPathOnTheLabRobot) {
  auto run = [](bool integral) {
    RunConfig config = sine_path_scenario();
    config.constraints.enabled = true;
    config.constraints.allocation = Allocation::kTurnFirst;
    config.plant = lab_robot_plant();
    config.path.follower = PathFollower::kCrosstrack;
    config.control.law = ControlLaw::kMpc;
    if (integral) config.integral = IntegralConfig{{2.0, 2.0}};
    validate(config);
    Simulation simulation(config);
    for (const Frame& frame : run_to_end(simulation)) EXPECT_FALSE(frame.saturated);
    EXPECT_EQ(simulation.controller().metrics().mpc_fallbacks, 0);
    return simulation.controller().metrics();
  };
  const RunMetrics without = run(false);
  const RunMetrics with = run(true);
  ASSERT_TRUE(with.path_deviation_rms.has_value() && without.path_deviation_rms.has_value());
  EXPECT_EQ(with.waypoints_reached, with.waypoint_count);
  EXPECT_LT(*with.path_deviation_rms, *without.path_deviation_rms);
  RecordProperty("with_mm", std::to_string(1e3 * *with.path_deviation_rms));
  RecordProperty("without_mm", std::to_string(1e3 * *without.path_deviation_rms));
}

}  // namespace
}  // namespace ddrive

namespace ddrive {
namespace {

// `config` on the slow lab robot (lag 0.25 s, latency 0.15 s: lab_robot_plant() otherwise)
// under `law`, with the model believed exactly and integral action of q_z = [2, 2].
void on_the_slow_lab_robot(RunConfig& config, ControlLaw law) {
  PlantConfig plant = lab_robot_plant();
  plant.motor_lag = {0.25, 0.25};
  plant.latency = 0.15;
  config.plant = plant;
  config.integral = IntegralConfig{{2.0, 2.0}};
  config.control.model = ControlModel{0.25, 0.15};
  config.control.law = law;
}

// The slow lab robot of the standard suite (lag 0.25 s, latency 0.15 s, 1440-tick encoders
// and odometry, 5 % weak right motor) with "all + model"'s options (time scaling auto, align,
// turn first, LQI with q_z = [2, 2], the model believed exactly), the law lqr against mpc.
// About u_d the MPC left the lag's lead to the QP, which pays R for it, and its plan drifted
// by the weak motor's turn; taken about the model law's feedforward it tracks as that law
// does (the standard suite, every seed alike: the figure-8 5.70 mm for the model law and
// 6.90 mm for MPC, which was 26.02 mm; forward-backward 5.25 against 4.07 mm, which was
// 10.9 mm). So MPC is within 1.5x the model law's error on the figure-8 (8.55 mm; it was 4.6x)
// and within 0.5 mm of it or below on forward-backward, and it never saturates a wheel.
TEST(MpcWithIntegrals, WithTheModelTracksAsTheModelLawOnTheSlowLabRobot) {
  auto run = [](RunConfig config, ControlLaw law) {
    config.constraints.enabled = true;
    config.constraints.allocation = Allocation::kTurnFirst;
    config.trajectory.time_scaling.mode = TimeScalingMode::kAuto;
    config.trajectory.align = AlignConfig{};
    on_the_slow_lab_robot(config, law);
    validate(config);
    Simulation simulation(config);
    const std::vector<Frame> frames = run_to_end(simulation);
    if (law == ControlLaw::kMpc) {
      for (const Frame& frame : frames) EXPECT_FALSE(frame.saturated);
    }
    return simulation.controller().metrics().mean_error_after_2s;
  };
  const double figure_eight_lqr = run(figure_eight_scenario(), ControlLaw::kLqr);
  const double figure_eight_mpc = run(figure_eight_scenario(), ControlLaw::kMpc);
  RecordProperty("figure_eight_model_law_mm", std::to_string(1e3 * figure_eight_lqr));
  RecordProperty("figure_eight_mpc_mm", std::to_string(1e3 * figure_eight_mpc));
  EXPECT_LT(figure_eight_mpc, 1.5 * figure_eight_lqr);

  const double back_and_forth_lqr = run(forward_backward_scenario(true), ControlLaw::kLqr);
  const double back_and_forth_mpc = run(forward_backward_scenario(true), ControlLaw::kMpc);
  RecordProperty("forward_backward_model_law_mm", std::to_string(1e3 * back_and_forth_lqr));
  RecordProperty("forward_backward_mpc_mm", std::to_string(1e3 * back_and_forth_mpc));
  EXPECT_LT(back_and_forth_mpc, back_and_forth_lqr + 0.5e-3);
}

}  // namespace
}  // namespace ddrive

namespace ddrive {
namespace {

// Horizon 1 with the model and integral action is the model law's step: at a constant V_d and
// omega_d (a circle of our own, 1 m at 0.2 m/s) there is no lead and c = 0, so the one-stage
// QP without bounds answers u_d - K [e; z; d] with K of the 7-state DARE (LagLqrSolver's, the
// test above) and the weak motor's estimated turn cancelled as the model law cancels it; the
// slow lab robot with its 5 % weak motor, constraints off. The two runs' commands agree step
// for step to 1e-9 (7e-15 measured: the closed loop does not grow the difference); without
// the turn cancelled in the MPC's input they part by up to 0.024 rad/s.
TEST(MpcWithIntegrals, WithTheModelHorizonOneIsTheModelLawsStep) {
  auto run = [](ControlLaw law) {
    RunConfig config;
    config.duration = 20.0;
    config.initial_pose = {1.0, 0.0, kPi / 2.0};
    config.trajectory.x = {Curve::kCos, 1.0, 0.2};
    config.trajectory.y = {Curve::kSin, 1.0, 0.2};
    config.constraints.enabled = false;
    on_the_slow_lab_robot(config, law);
    config.control.horizon = 1;
    validate(config);
    Simulation simulation(config);
    return run_to_end(simulation);
  };
  const std::vector<Frame> model_law = run(ControlLaw::kLqr);
  const std::vector<Frame> mpc = run(ControlLaw::kMpc);
  ASSERT_EQ(model_law.size(), mpc.size());
  ASSERT_GT(mpc.size(), 300u);
  double largest = 0.0;
  for (std::size_t i = 0; i < mpc.size(); ++i) {
    ASSERT_TRUE(mpc[i].mpc.has_value());
    EXPECT_FALSE(mpc[i].mpc->fallback);
    largest = std::max({largest, std::abs(mpc[i].v - model_law[i].v),
                        std::abs(mpc[i].omega - model_law[i].omega)});
  }
  std::ostringstream largest_text;
  largest_text << largest;
  RecordProperty("largest_difference", largest_text.str());
  EXPECT_LT(largest, 1e-9);
}

}  // namespace
}  // namespace ddrive
