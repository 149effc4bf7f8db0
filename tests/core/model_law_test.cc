// The lag- and latency-aware law's parts: the landing predictor and the lag-aware gain.
#include "ddrive/core/model_law.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <vector>

#include "ddrive/core/angle.h"
#include "ddrive/core/lag_lqr.h"
#include "ddrive/core/lqi.h"
#include "ddrive/core/lqr.h"
#include "ddrive/core/model.h"
#include "ddrive/core/plant.h"
#include "ddrive/core/predictor.h"
#include "ddrive/core/scenarios.h"
#include "ddrive/core/simulation.h"

namespace ddrive {
namespace {

TEST(LagDiscretization, IsTheExactStepOfTheLag) {
  // tau = 0.25 s, dt = 0.05 s: a = e^-0.2 = 0.818731, beta = 5 (1 - a) = 0.906346.
  const LagDiscretization lag = discretize_lag(0.25, 0.05);
  EXPECT_NEAR(lag.a, 0.8187307531, 1e-10);
  EXPECT_NEAR(lag.beta, 0.9063462346, 1e-10);
  const LagDiscretization none = discretize_lag(0.0, 0.05);
  EXPECT_EQ(none.a, 0.0);
  EXPECT_EQ(none.beta, 0.0);
}

TEST(LandingPredictor, WithoutAModelIsTheMeasuredPose) {
  const LandingPredictor predictor(ControlModel{}, 0.05, RobotGeometry{});
  const Pose measured{1.0, -2.0, 0.5};
  const Landing landing = predictor.predict(measured);
  EXPECT_EQ(landing.pose.x, 1.0);
  EXPECT_EQ(landing.pose.y, -2.0);
  EXPECT_EQ(landing.pose.theta, 0.5);
}

TEST(LandingPredictor, AConstantCommandFromRestLandsWhereTheLagSays) {
  // Wheels both at W = 8 rad/s from step 0 on: command 0 reaches them at L, so at time t they
  // have been driven for t - L: omega = W (1 - e^{-(t - L) / tau}), and the wheel turned
  // W g(t - L) with g(s) = s - tau (1 - e^{-s / tau}). From k dt to k dt + L the robot goes
  // r W (g(k dt) - g(k dt - L)) straight ahead; k = 6, dt = 0.05, tau = 0.25, L = 0.15:
  // 0.0325 * 8 * (0.125297 - 0.036939) = 0.022973 m.
  const auto g = [](double s) { return s <= 0.0 ? 0.0 : s - 0.25 * (1.0 - std::exp(-s / 0.25)); };
  for (double latency : {0.0, 0.05, 0.12, 0.15, 0.195}) {
    LandingPredictor predictor(ControlModel{0.25, latency}, 0.05, RobotGeometry{});
    for (int k = 0; k < 6; ++k) {
      predictor.predict(Pose{});
      predictor.sent(WheelSpeeds{8.0, 8.0});
    }
    const Landing landing = predictor.predict(Pose{});
    const double now = 0.3;  // [s], 6 dt
    const double speed = 8.0 * (1.0 - std::exp(-now / 0.25));
    EXPECT_NEAR(landing.wheels.left, speed, 1e-12) << latency;
    EXPECT_NEAR(landing.wheels.right, speed, 1e-12) << latency;
    EXPECT_NEAR(landing.pose.x, 0.0325 * 8.0 * (g(now) - g(now - latency)), 1e-12) << latency;
    EXPECT_NEAR(landing.pose.y, 0.0, 1e-15);
    EXPECT_NEAR(landing.velocity.v, 0.0325 * speed, 1e-12);
    // The believed speeds now, at 6 dt: driven for 6 dt - L.
    const double driven_now = std::max(0.0, now - latency);
    EXPECT_NEAR(predictor.wheels_now().left, 8.0 * (1.0 - std::exp(-driven_now / 0.25)), 1e-12);
  }
}

// On the realistic plant with the same lag and a latency of whole steps, exact encoders and
// the true pose measured, the prediction at step k is the plant's pose at step k + m: the
// commands in flight are all the wheels see until then.
TEST(LandingPredictor, PredictsTheRealisticPlantsPoseOverTheLatency) {
  for (const auto& [lag, latency, dt] : {std::tuple{0.25, 0.15, 0.05}, std::tuple{0.06, 0.05, 0.05},
                                         std::tuple{0.4, 0.12, 0.04}, std::tuple{0.1, 0.0, 0.02}}) {
    RunConfig config;
    config.dt = dt;
    PlantConfig plant_config;
    plant_config.motor_lag = {lag, lag};
    plant_config.latency = latency;
    plant_config.pose_source = PoseSource::kExternal;
    config.plant = plant_config;
    SimulatedPlant plant(config);
    LandingPredictor predictor(ControlModel{lag, latency}, dt, config.robot);
    const long m = predictor.delay_steps();
    std::vector<Pose> predicted;
    std::vector<Pose> truth;
    for (int k = 0; k < 120; ++k) {
      predicted.push_back(predictor.predict(plant.measured_pose()).pose);
      truth.push_back(plant.true_pose());
      // Wheel commands that turn both ways and reverse: 6 sin(0.1 k) and 9 cos(0.07 k) rad/s.
      Frame frame;
      frame.omega_left = 6.0 * std::sin(0.1 * k);
      frame.omega_right = 9.0 * std::cos(0.07 * k);
      plant.apply(frame, config);
      predictor.sent(WheelSpeeds{frame.omega_left, frame.omega_right});
    }
    for (std::size_t k = 0; k + static_cast<std::size_t>(m) < truth.size(); ++k) {
      const Pose& p = predicted[k];
      const Pose& t = truth[k + static_cast<std::size_t>(m)];
      ASSERT_NEAR(p.x, t.x, 1e-12) << lag << " " << latency << " at " << k;
      ASSERT_NEAR(p.y, t.y, 1e-12) << lag << " " << latency << " at " << k;
      ASSERT_NEAR(std::remainder(p.theta - t.theta, 2.0 * kPi), 0.0, 1e-12);
    }
  }
}

TEST(LandingPredictor, RefusesAModelOutOfRange) {
  EXPECT_THROW(LandingPredictor(ControlModel{-0.1, 0.0}, 0.05, RobotGeometry{}),
               std::invalid_argument);
  EXPECT_THROW(LandingPredictor(ControlModel{0.1, 1.5}, 0.05, RobotGeometry{}),
               std::invalid_argument);
  EXPECT_THROW(LandingPredictor(ControlModel{0.1, 0.1}, 0.0, RobotGeometry{}),
               std::invalid_argument);
}

// A reference that stands still (the law's command is not what this test sends).
class StillAhead final : public ReferenceAhead {
 public:
  DesiredState at(int /*steps*/) noexcept override { return DesiredState{Pose{}, 0.3, 0.0}; }
};

// A 5 % weak right motor, driven straight at 8 rad/s a wheel, forwards then backwards: the right
// wheel makes 7.6 rad/s, so per m/s of the believed V = 8 r the robot makes
//   dV = r (7.6 - 8) / 2 / (8 r) = -0.025  and  d omega = r (7.6 - 8) / (2 h) / (8 r) = -0.025 / h,
// the same backwards; the estimate settles there (low-passed over kBiasTime, after 20 s
// exp(-20) of the start is left, and the plant's pose is exact).
TEST(ModelLaw, EstimatesAWeakMotorsShareOfTheSpeed) {
  RunConfig config;
  PlantConfig plant_config;
  plant_config.motor_lag = {0.25, 0.25};
  plant_config.latency = 0.15;
  plant_config.motor_gain = {1.0, 0.95};
  plant_config.pose_source = PoseSource::kExternal;
  config.plant = plant_config;
  config.control.model = ControlModel{0.25, 0.15};
  SimulatedPlant plant(config);
  ModelLaw law(config, false);
  StillAhead ahead;
  for (double wheel : {8.0, -8.0}) {
    for (int k = 0; k < 400; ++k) {
      LawInput input;
      input.step = k;
      input.pose = plant.measured_pose();
      input.v_d = 0.3;
      input.ahead = &ahead;
      LqrSolution report;
      law.control(input, report);
      Frame frame;
      frame.omega_left = wheel;
      frame.omega_right = wheel;
      plant.apply(frame, config);
      law.applied(AppliedCommand{UnicycleInput{}, WheelSpeeds{wheel, wheel}, false, true});
    }
    EXPECT_NEAR(law.speed_bias()(0), -0.025, 1e-3) << wheel;
    EXPECT_NEAR(law.speed_bias()(1), -0.025 / config.robot.half_track, 1e-2) << wheel;
  }
}

// The DARE by its plain fixed-point (value) iteration P <- A^T P A - A^T P B S^{-1} B^T P A + Q,
// which converges for a stabilizable pair from P = Q; an independent check on the doubling.
Eigen::MatrixXd gain_by_iteration(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b,
                                  const Eigen::MatrixXd& q, const Eigen::MatrixXd& r) {
  Eigen::MatrixXd p = q;
  for (int i = 0; i < 200000; ++i) {
    const Eigen::MatrixXd s = r + b.transpose() * p * b;
    const Eigen::MatrixXd k = s.ldlt().solve(b.transpose() * p * a);
    const Eigen::MatrixXd next =
        a.transpose() * p * a - (b.transpose() * p * a).transpose() * k + q;
    const double change = (next - p).norm();
    p = 0.5 * (next + next.transpose());
    if (change <= 1e-13 * p.norm()) break;
  }
  const Eigen::MatrixXd s = r + b.transpose() * p * b;
  return s.ldlt().solve(b.transpose() * p * a);
}

Eigen::MatrixXd full_gain(const LagLqrSolution& solution, bool integral) {
  Eigen::MatrixXd k(2, integral ? 7 : 5);
  if (integral) {
    k << solution.k_error, solution.k_integral, solution.k_speed;
  } else {
    k << solution.k_error, solution.k_speed;
  }
  return k;
}

TEST(LagLqr, MatchesTheRiccatiIterationAndStabilizes) {
  StateMatrix q_coupled;
  q_coupled << 2.0, 0.3, 0.0,  //
      0.3, 1.0, 0.1,           //
      0.0, 0.1, 0.5;
  const StateMatrix q_diagonal = Eigen::Vector3d(1.0, 1.0, 1.0).asDiagonal();
  const InputWeight r_diagonal = Eigen::Vector2d(1.0, 10.0).asDiagonal();
  for (const StateMatrix& q : {q_diagonal, q_coupled}) {
    for (bool integral : {false, true}) {
      for (double lag : {0.02, 0.06, 0.25, 1.0}) {
        std::optional<std::array<double, 2>> q_integral;
        if (integral) q_integral = std::array<double, 2>{2.0, 0.5};
        const LagLqrSolver solver(q, r_diagonal, 0.05, lag, q_integral);
        EXPECT_EQ(solver.decoupled(), q == q_diagonal);
        for (double v : {0.3, -0.2, 1.0}) {
          for (double theta : {0.0, 1.2, -2.5}) {
            const LagLqrSolution solution = solver.solve(v, theta);
            ASSERT_TRUE(solution.converged);
            EXPECT_LT(solution.residual, 1e-9);
            EXPECT_LT(solution.spectral_radius, 1.0);
            Eigen::MatrixXd a;
            Eigen::MatrixXd b;
            lag_model(v, theta, 0.05, lag, integral, a, b);
            Eigen::MatrixXd q_n = Eigen::MatrixXd::Zero(a.rows(), a.rows());
            q_n.topLeftCorner(3, 3) = q;
            if (integral) {
              q_n(3, 3) = 2.0;
              q_n(4, 4) = 0.5;
            }
            const Eigen::MatrixXd expected = gain_by_iteration(a, b, q_n, r_diagonal);
            const Eigen::MatrixXd k = full_gain(solution, integral);
            EXPECT_LT((k - expected).norm(), 1e-7 * std::max(1.0, expected.norm()))
                << "lag " << lag << " v " << v << " theta " << theta << "\n"
                << k << "\n"
                << expected;
            // The closed loop of the model, by an eigensolver of its own.
            const Eigen::MatrixXd closed = a - b * k;
            EXPECT_LT(closed.eigenvalues().cwiseAbs().maxCoeff(), 1.0);
          }
        }
      }
    }
  }
}

// The warm start (Newton's method from the last P) answers the cold solve's gain along a
// reference whose V_d drifts, jumps and reverses: each answer a solution of the DARE (its
// residual as the warm start's bound) whose closed loop is stable, whichever way it came.
TEST(LagLqr, WarmStartIsTheColdSolutionAlongAMovingReference) {
  const StateMatrix q = Eigen::Vector3d(1.0, 1.0, 1.0).asDiagonal();
  const InputWeight r = Eigen::Vector2d(1.0, 10.0).asDiagonal();
  std::vector<double> speeds;
  // Drifts between 0.05 and 0.3 m/s (at most 0.0063 m/s a step), then reverses through 0.
  for (int k = 0; k < 150; ++k) speeds.push_back(0.175 + 0.125 * std::sin(0.05 * k));
  for (int k = 0; k < 150; ++k) speeds.push_back(0.3 * std::sin(0.05 * k));
  for (double v : {0.3, 0.3, 1.0, -0.8, 0.05, 0.05001, 0.5}) speeds.push_back(v);  // jumps
  for (bool integral : {false, true}) {
    for (double lag : {0.06, 0.25}) {
      std::optional<std::array<double, 2>> q_integral;
      if (integral) q_integral = std::array<double, 2>{2.0, 2.0};
      LagLqrSolver solver(q, r, 0.05, lag, q_integral);
      ASSERT_TRUE(solver.decoupled());
      for (std::size_t k = 0; k < speeds.size(); ++k) {
        double v = speeds[k];
        if (std::abs(v) < kMinReferenceSpeed) v = std::copysign(kMinReferenceSpeed, v);
        const double theta = 0.01 * static_cast<double>(k);
        const LagLqrSolution cold = solver.solve(v, theta);
        const LagLqrSolution warm = solver.solve_warm(v, theta);
        ASSERT_TRUE(warm.converged) << "v " << v;
        EXPECT_LE(warm.residual, LagLqrSolver::kWarmResidual);
        EXPECT_LT(warm.spectral_radius, 1.0);
        const Eigen::MatrixXd k_cold = full_gain(cold, integral);
        const Eigen::MatrixXd k_warm = full_gain(warm, integral);
        EXPECT_LT((k_warm - k_cold).norm(), 1e-8 * k_cold.norm()) << "v " << v;
        // The closed loop of the full model by an eigensolver of its own.
        Eigen::MatrixXd a;
        Eigen::MatrixXd b;
        lag_model(v, theta, 0.05, lag, integral, a, b);
        const Eigen::MatrixXd closed = a - b * k_warm;
        EXPECT_LT(closed.eigenvalues().cwiseAbs().maxCoeff(), 1.0);
        // The drift is warm throughout: one cold solve, the first. (Through V_d = 0 and on
        // the jumps the last gain may not stabilize, A's V_d dt having flipped, and the solve
        // starts afresh; the answer is the same either way.)
        if (k < 150) {
          EXPECT_EQ(solver.cold_solves(), 1) << "step " << k;
        }
      }
      solver.reset_warm();
      const LagLqrSolution again = solver.solve_warm(0.3, 0.0);
      EXPECT_LT((full_gain(again, integral) - full_gain(solver.solve(0.3, 0.0), integral)).norm(),
                1e-12);
    }
  }
}

TEST(LagLqr, WithoutLagItsErrorGainIsTheReportsLqr) {
  // a = beta = 0: d neither moves e nor costs anything, so K on e is the 3-state LQR's.
  const StateMatrix q = Eigen::Vector3d(1.0, 1.0, 1.0).asDiagonal();
  const InputWeight r = Eigen::Vector2d(1.0, 10.0).asDiagonal();
  const LqrSolver lqr(q, r, 0.05);
  const LagLqrSolver lag(q, r, 0.05, 0.0);
  for (double v : {0.3, -0.5}) {
    const LqrSolution expected = lqr.solve(v, 0.7);
    const LagLqrSolution solution = lag.solve(v, 0.7);
    EXPECT_LT((solution.k_error - expected.k).norm(), 1e-9);
    EXPECT_LT(solution.k_speed.norm(), 1e-9);
  }
  const LqiSolver lqi(q, r, {2.0, 2.0}, 0.05);
  const LagLqrSolver lag_integral(q, r, 0.05, 0.0, std::array<double, 2>{2.0, 2.0});
  const LqiSolution expected = lqi.solve(0.3, -1.0);
  const LagLqrSolution solution = lag_integral.solve(0.3, -1.0);
  EXPECT_LT((solution.k_error - expected.k.leftCols<3>()).norm(), 1e-9);
  EXPECT_LT((solution.k_integral - expected.k.rightCols<2>()).norm(), 1e-9);
}

TEST(LagLqr, RefusesBadArguments) {
  const StateMatrix q = StateMatrix::Identity();
  const InputWeight r = InputWeight::Identity();
  EXPECT_THROW(LagLqrSolver(q, r, 0.05, -0.1), std::invalid_argument);
  EXPECT_THROW(LagLqrSolver(q, r, 0.0, 0.1), std::invalid_argument);
  EXPECT_THROW(LagLqrSolver(q, r, 0.05, 0.1, std::array<double, 2>{0.0, 1.0}),
               std::invalid_argument);
  StateMatrix bad = q;
  bad(2, 2) = 0.0;
  EXPECT_THROW(LagLqrSolver(bad, r, 0.05, 0.1), std::invalid_argument);
}

// The standard suite's "all" options: auto time scaling, align, turn first, LQI, crosstrack.
RunConfig all_options(RunConfig config) {
  config.trajectory.time_scaling.mode = TimeScalingMode::kAuto;
  config.trajectory.align = AlignConfig{};
  config.constraints.allocation = Allocation::kTurnFirst;
  IntegralConfig integral;
  integral.q = {2.0, 2.0};
  config.integral = integral;
  config.path.follower = PathFollower::kCrosstrack;
  return config;
}

// The lab robot (1440-tick encoders, a 5 % weak right motor, odometry) with lag and latency.
RunConfig on_lab_robot(RunConfig config, double lag, double latency, std::uint64_t seed) {
  config.constraints.enabled = true;
  config.plant = lab_robot_plant();
  config.plant->motor_lag = {lag, lag};
  config.plant->latency = latency;
  config.plant->seed = seed;
  return config;
}

RunMetrics run(const RunConfig& config) {
  Simulation simulation(config);
  run_to_end(simulation);
  return simulation.metrics();
}

TEST(ModelLaw, AZeroModelIsTheReportsLawFrameForFrame) {
  for (RunConfig config : {all_options(on_lab_robot(figure_eight_scenario(), 0.25, 0.15, 1)),
                           on_lab_robot(sine_path_scenario(), 0.06, 0.05, 2),
                           all_options(on_lab_robot(sine_path_scenario(), 0.06, 0.05, 2))}) {
    Simulation plain(config);
    config.control.model = ControlModel{0.0, 0.0};
    Simulation zero(config);
    const std::vector<Frame> a = run_to_end(plain);
    const std::vector<Frame> b = run_to_end(zero);
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t i = 0; i < a.size(); ++i) {
      ASSERT_EQ(a[i].v, b[i].v) << i;
      ASSERT_EQ(a[i].omega, b[i].omega) << i;
      ASSERT_EQ(a[i].cmd_left, b[i].cmd_left) << i;
      ASSERT_EQ(a[i].k, b[i].k) << i;
    }
  }
}

// x = cos 0.4 t, y = 0.6 sin 0.4 t from (1, 0) facing along it: an ellipse of our own, 25 s.
RunConfig ellipse() {
  RunConfig config;
  config.duration = 25.0;
  config.initial_pose = {1.0, 0.0, kPi / 2.0};
  config.trajectory.x = {Curve::kCos, 1.0, 0.4};
  config.trajectory.y = {Curve::kSin, 0.6, 0.4};
  return config;
}

// On the suite's trajectories and curves of our own, with lags and latencies of our own too:
// the exact model beats the unaware law by 40 % or more, and each of the 9 beliefs (lag and latency
// each at 0.7, 1 and 1.3 times the truth) neither diverges nor does worse than the unaware law in
// mean error after 2 s.
TEST(ModelLaw, EachBeliefWithin30PercentBeatsTheUnawareLaw) {
  struct Case {
    const char* name;
    RunConfig config;
    double lag;      // [s]
    double latency;  // [s]
  };
  const Case cases[] = {
      {"figure-8", figure_eight_scenario(), 0.25, 0.15},
      {"forward-backward", forward_backward_scenario(true), 0.25, 0.15},
      {"figure-8, lag 0.15, latency 0.1", figure_eight_scenario(), 0.15, 0.1},
      {"ellipse, lag 0.3, latency 0.12", ellipse(), 0.3, 0.12},
  };
  for (const Case& c : cases) {
    for (std::uint64_t seed : {1u, 7u}) {
      const RunConfig truth = all_options(on_lab_robot(c.config, c.lag, c.latency, seed));
      const RunMetrics unaware = run(truth);
      for (double lag_share : {0.7, 1.0, 1.3}) {
        for (double latency_share : {0.7, 1.0, 1.3}) {
          RunConfig believing = truth;
          believing.control.model = ControlModel{lag_share * c.lag, latency_share * c.latency};
          const RunMetrics aware = run(believing);
          const std::string what = std::string(c.name) + ", seed " + std::to_string(seed) +
                                   ", lag x" + std::to_string(lag_share) + ", latency x" +
                                   std::to_string(latency_share);
          EXPECT_NE(aware.stop_reason, StopReason::kFault) << what;
          EXPECT_LT(aware.max_error, 0.3) << what;
          EXPECT_LE(aware.mean_error_after_2s, unaware.mean_error_after_2s) << what;
          if (lag_share == 1.0 && latency_share == 1.0) {
            EXPECT_LT(aware.mean_error_after_2s, 0.6 * unaware.mean_error_after_2s) << what;
            EXPECT_LE(aware.saturated_fraction, unaware.saturated_fraction) << what;
          }
        }
      }
    }
  }
}

// The sine path on the slow lab robot (the cross-track follower), the wrong-model goal:
// no belief diverges (the error stays under 0.3 m), each reaches every waypoint, and each is
// no worse than the unaware law in mean error after 2 s. What makes it: the along integral
// held at zero on the path (believing 1.3x the lag, the charge it kept from heading for a
// waypoint saturated half the steps) and the weak motor's turn cancelled in the command.
// Measured: 7.6-12.0 mm (RMS distance to the path 15.3-18.3 mm) against 24.8 mm (28.4 mm).
TEST(ModelLaw, NoBeliefLosesTheSinePath) {
  const RunConfig truth = all_options(on_lab_robot(sine_path_scenario(), 0.25, 0.15, 3));
  const RunMetrics unaware = run(truth);
  EXPECT_EQ(unaware.stop_reason, StopReason::kReached);
  EXPECT_EQ(unaware.waypoints_reached, 21);
  for (double lag_share : {0.7, 1.0, 1.3}) {
    for (double latency_share : {0.7, 1.0, 1.3}) {
      RunConfig believing = truth;
      believing.control.model = ControlModel{lag_share * 0.25, latency_share * 0.15};
      const RunMetrics aware = run(believing);
      EXPECT_NE(aware.stop_reason, StopReason::kFault);
      if (aware.stop_reason == StopReason::kReached) {
        EXPECT_EQ(aware.waypoints_reached, aware.waypoint_count);
      }
      EXPECT_EQ(aware.waypoints_reached, 21) << lag_share << " " << latency_share;
      ASSERT_TRUE(aware.path_deviation_rms && unaware.path_deviation_rms);
      std::printf("sine path, lag %.1fx latency %.1fx: %.1f mm (path %.1f mm) against %.1f mm\n",
                  lag_share, latency_share, 1e3 * aware.mean_error_after_2s,
                  1e3 * *aware.path_deviation_rms, 1e3 * unaware.mean_error_after_2s);
      EXPECT_LE(aware.mean_error_after_2s, unaware.mean_error_after_2s)
          << lag_share << " " << latency_share;
      EXPECT_LT(aware.max_error, 0.3);
    }
  }
}

}  // namespace
}  // namespace ddrive
