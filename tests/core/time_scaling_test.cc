// Feasibility of a reference against the wheel limits, and its time scaling.
#include "ddrive/core/time_scaling.h"

#include <gtest/gtest.h>

#include <cmath>

#include "ddrive/core/angle.h"
#include "ddrive/core/feasibility.h"
#include "ddrive/core/reference.h"
#include "ddrive/core/scenarios.h"
#include "ddrive/core/simulation.h"

namespace ddrive {
namespace {

// The report's lab motors: omega_255 = (255 - 100) / 13 = 11.923 rad/s each way.
constexpr double kLimit = 155.0 / 13.0;

RunConfig line(double speed) {
  RunConfig config;
  config.trajectory.x = {Curve::kLinear, speed, 1.0};
  config.trajectory.y = {Curve::kConstant, 0.0, 1.0};
  return config;
}

// The figure-8 preset on the lab motor map, two loops of its own time (4 pi s).
RunConfig two_loops(TimeScalingMode mode) {
  RunConfig config = figure_eight_scenario();
  config.duration = 4.0 * kPi;
  config.constraints.enabled = true;
  config.trajectory.time_scaling = {mode, 0.85, 0.5};
  return config;
}

TEST(Feasibility, AStraightLineAsksForItsSpeedOverTheRadiusOfEachWheel) {
  // 0.2 m/s: both wheels at 0.2 / 0.0325 = 6.154 rad/s, 0.516 of 11.923.
  Feasibility report = check_feasibility(line(0.2));
  EXPECT_TRUE(report.feasible);
  EXPECT_NEAR(report.peak_ratio, 0.2 / 0.0325 / kLimit, 1e-9);
  EXPECT_EQ(report.infeasible_fraction, 0.0);
  EXPECT_EQ(report.uniform_time_scale, 1.0);  // no slow-down needed
  // 0.6 m/s: 1.548 of the limit at every step; a uniform scaling to 0.85 of it needs 1.821.
  report = check_feasibility(line(0.6));
  EXPECT_FALSE(report.feasible);
  EXPECT_NEAR(report.peak_ratio, 0.6 / 0.0325 / kLimit, 1e-9);
  EXPECT_EQ(report.infeasible_fraction, 1.0);
  EXPECT_NEAR(report.uniform_time_scale, report.peak_ratio / 0.85, 1e-12);
  EXPECT_NEAR(report.worst_limit, kLimit, 1e-12);
}

TEST(Feasibility, ACirclesWheelsAskForVOverRPlusAndMinusOmegaBOverR) {
  // x = 0.5 cos 0.5t, y = 0.5 sin 0.5t: V = 0.25 m/s, omega = 0.5 rad/s, counter-clockwise:
  // right (0.25 + 0.063 * 0.5) / 0.0325 = 8.662 rad/s, left (0.25 - 0.0315) / 0.0325 = 6.723.
  RunConfig config;
  config.trajectory.x = {Curve::kCos, 0.5, 0.5};
  config.trajectory.y = {Curve::kSin, 0.5, 0.5};
  const Feasibility report = check_feasibility(config);
  EXPECT_EQ(report.worst_wheel, 1);
  // The reference's V_d is a chord per step: 2 A sin(w dt / 2) / dt, (w dt)^2 / 24 below A w.
  EXPECT_NEAR(report.worst_demand, (0.25 + 0.063 * 0.5) / 0.0325, 1e-3);
  EXPECT_NEAR(report.peak_ratio, report.worst_demand / kLimit, 1e-12);
  EXPECT_TRUE(report.feasible);
}

TEST(Feasibility, TheFigureEightAsksTheLabRobotForThreeAndAHalfTimesItsLimit) {
  const Feasibility report = check_feasibility(two_loops(TimeScalingMode::kNone));
  // At t = 0 the curve runs at sqrt(1 + 1) = 1.414 m/s in a straight line (no curvature
  // there): both wheels ask 1.414 / 0.0325 = 43.5 rad/s.
  EXPECT_NEAR(report.worst_t, 0.0, 1e-12);
  EXPECT_NEAR(report.worst_demand, 43.5, 0.3);
  EXPECT_NEAR(report.peak_ratio, 3.65, 0.02);
  EXPECT_GT(report.infeasible_fraction, 0.9);
}

TEST(TimeScaling, UniformIsTheClosedFormFactor) {
  const RunConfig config = two_loops(TimeScalingMode::kUniform);
  const Feasibility raw = check_feasibility(config);
  const ReferenceTiming timing = make_timing(config);
  // tau = t / s with s = peak / margin, so the scaled peak is margin x the limit.
  EXPECT_NEAR(timing.tau(100), 100 * 0.05 / (raw.peak_ratio / 0.85), 1e-12);
  // (to the sampling: the slower reference's steps fall elsewhere on the curve)
  EXPECT_NEAR(raw.scaled_peak_ratio, 0.85, 2e-3);
  EXPECT_LE(raw.scaled_peak_ratio, 0.85 + 1e-9);
  // A line within the limits is not slowed, nor sped up.
  EXPECT_FALSE(make_timing(line(0.2)).scaled());
  RunConfig slow = line(0.2);
  slow.trajectory.time_scaling.mode = TimeScalingMode::kUniform;
  EXPECT_EQ(make_timing(slow).tau(40), 40 * 0.05);
}

TEST(TimeScaling, AutoKeepsEveryDemandWithinTheMarginAndTheAccelerationBound) {
  const RunConfig config = two_loops(TimeScalingMode::kAuto);
  const ReferenceTiming timing = make_timing(config);
  TrajectoryReference reference(config.trajectory.x, config.trajectory.y, timing);
  const WheelLimits limits = wheel_limits(config.constraints.motor);
  const long steps = timing.steps_to(config.duration, 100000);
  double previous_v = 0.0;
  for (long k = 0; k < steps; ++k) {
    // Never faster than the curve's own timing.
    EXPECT_LE(timing.tau(k + 1) - timing.tau(k), config.dt + 1e-12) << k;
    const DesiredState d = reference.at(k);
    const double right = (d.v + 0.063 * d.omega) / 0.0325;
    const double left = (d.v - 0.063 * d.omega) / 0.0325;
    // Within margin x limit, to the 1 % the step's chord differs from the sampled curve.
    EXPECT_LE(std::abs(right), 0.85 * limits.of(1, right) * 1.01) << k;
    EXPECT_LE(std::abs(left), 0.85 * limits.of(0, left) * 1.01) << k;
    if (k > 0) {
      EXPECT_LE(std::abs(d.v - previous_v) / config.dt, 0.5 * 1.05) << "k = " << k;
    }
    previous_v = d.v;
  }
  EXPECT_LE(check_feasibility(config).scaled_peak_ratio, 0.85 * 1.01);
  // And it finishes well before the uniform scaling does.
  const long uniform_steps =
      make_timing(two_loops(TimeScalingMode::kUniform)).steps_to(config.duration, 100000);
  EXPECT_LT(static_cast<double>(steps), 0.85 * static_cast<double>(uniform_steps));
}

TEST(TimeScaling, ARunEndsWhenTauReachesTheDurationAndFramesCarryTau) {
  Simulation simulation(two_loops(TimeScalingMode::kAuto));
  const std::vector<Frame> frames = run_to_end(simulation);
  ASSERT_FALSE(frames.empty());
  for (std::size_t i = 1; i < frames.size(); ++i) {
    EXPECT_GE(frames[i].tau, frames[i - 1].tau);
    EXPECT_LE(frames[i].tau, frames[i].t + 1e-12);
  }
  EXPECT_LT(frames.back().tau, 4.0 * kPi);
  const RunMetrics metrics = simulation.metrics();
  EXPECT_EQ(metrics.stop_reason, StopReason::kDuration);
  ASSERT_TRUE(metrics.time_to_finish.has_value());
  EXPECT_DOUBLE_EQ(*metrics.time_to_finish, static_cast<double>(frames.size()) * 0.05);
  // Without time scaling tau is t, and a trajectory has nothing to finish.
  Simulation plain(figure_eight_scenario());
  plain.step();
  const std::optional<Frame> second = plain.step();
  EXPECT_EQ(second->tau, second->t);
  run_to_end(plain);
  EXPECT_FALSE(plain.metrics().time_to_finish.has_value());
}

TEST(TimeScaling, AutoTracksTheFigureEightOnTheLabMotorsWithoutSaturating) {
  // Without scaling 90 % of the steps saturate and the robot falls 0.6 m behind.
  Simulation unscaled(two_loops(TimeScalingMode::kNone));
  run_to_end(unscaled);
  EXPECT_GT(unscaled.metrics().saturated_fraction, 0.8);
  EXPECT_GT(unscaled.metrics().mean_error_after_2s, 0.3);
  // Scaled, from a start that faces along the curve (the preset starts 45 degrees off, and
  // the transient of Q = I, R = I at 0.33 m/s then lasts about 5 s), it tracks to 1-2 mm.
  RunConfig config = two_loops(TimeScalingMode::kAuto);
  config.initial_pose.theta = kPi / 4.0;
  Simulation scaled(config);
  run_to_end(scaled);
  EXPECT_EQ(scaled.metrics().saturated_fraction, 0.0);
  EXPECT_LT(scaled.metrics().mean_error_after_2s, 0.002);
}

// The figure-8 for 4 pi s of its own time on the lab motors: in every mode the run stops at
// the first step whose tau reaches the duration, so that tau(steps) >= 4 pi > tau(steps - 1),
// and a scaled run reports when it finished.
TEST(TimeScaling, TheLastTauOfEveryModeReachesTheDuration) {
  for (const TimeScalingMode mode :
       {TimeScalingMode::kNone, TimeScalingMode::kUniform, TimeScalingMode::kAuto}) {
    RunConfig config = figure_eight_scenario();
    config.constraints.enabled = true;
    config.duration = 4.0 * kPi;
    config.trajectory.time_scaling.mode = mode;
    const ReferenceTiming timing = make_timing(config);
    Simulation simulation(config);
    const std::vector<Frame> frames = run_to_end(simulation);
    ASSERT_FALSE(frames.empty());
    const long steps = static_cast<long>(frames.size());
    EXPECT_GE(timing.tau(steps), config.duration - 1e-9) << static_cast<int>(mode);
    EXPECT_LT(timing.tau(steps - 1), config.duration) << static_cast<int>(mode);
    EXPECT_EQ(frames.back().tau, timing.tau(steps - 1));
    if (mode != TimeScalingMode::kNone) {
      EXPECT_TRUE(simulation.metrics().time_to_finish.has_value()) << static_cast<int>(mode);
    }
  }
}

}  // namespace
}  // namespace ddrive
