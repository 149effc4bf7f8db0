// The report's figures (§6) as scenario tests of the whole loop: tracker, LQR and plant.
#include "ddrive/core/scenarios.h"

#include <gtest/gtest.h>

#include <set>

#include "ddrive/core/angle.h"
#include "ddrive/core/controller.h"
#include "ddrive/core/simulation.h"

namespace ddrive {
namespace {

TEST(Scenarios, FigureEightTracksWithinOneCentimetre) {
  Simulation simulation(figure_eight_scenario());
  double late_error = 0.0;
  int late_steps = 0;
  for (const Frame& frame : run_to_end(simulation)) {
    if (frame.t >= 10.0) {
      late_error += frame.error;
      ++late_steps;
    }
    EXPECT_LT(frame.spectral_radius, 1.0);
  }
  ASSERT_EQ(late_steps, 200);  // t in [10, 20) at 20 Hz
  EXPECT_LT(late_error / late_steps, 0.01);
  EXPECT_EQ(simulation.stop_reason(), StopReason::kDuration);
  EXPECT_EQ(simulation.metrics().steps, 400);
}

TEST(Scenarios, ForwardAndBackwardDrivesBackwardsInsteadOfTurningRound) {
  Simulation simulation(forward_backward_scenario(false));
  int backwards = 0;
  double max_heading = 0.0;
  for (const Frame& frame : run_to_end(simulation)) {
    if (frame.v < 0.0) ++backwards;
    max_heading = std::max(max_heading, std::abs(frame.theta));
  }
  EXPECT_GT(backwards, 100);        // about half of the 400 steps run in reverse
  EXPECT_LT(max_heading, kPi / 4);  // it never turns round
  EXPECT_LT(simulation.metrics().mean_error_after_2s, 0.02);
}

TEST(Scenarios, ForwardAndBackwardSaturatesUnderConstraints) {
  // x = sin t asks for up to 1 m/s; the robot tops out at 0.388 m/s (report Fig. 3).
  Simulation simulation(forward_backward_scenario(true));
  run_to_end(simulation);
  const RunMetrics metrics = simulation.metrics();
  EXPECT_GT(metrics.saturated_fraction, 0.3);
  EXPECT_GT(metrics.mean_error_after_2s, 0.1);  // and falls behind
}

TEST(Scenarios, SinusoidalPathUnderConstraintsReachesEveryWaypoint) {
  Simulation simulation(sine_path_scenario());
  int last_waypoint = -1;
  int cmd_max = 0;
  for (const Frame& frame : run_to_end(simulation)) {
    EXPECT_GE(frame.waypoint, last_waypoint);  // waypoints in order
    last_waypoint = frame.waypoint;
    cmd_max = std::max({cmd_max, std::abs(frame.cmd_left), std::abs(frame.cmd_right)});
  }
  const RunMetrics metrics = simulation.metrics();
  EXPECT_EQ(metrics.stop_reason, StopReason::kReached);
  EXPECT_EQ(metrics.waypoints_reached, 21);
  EXPECT_LE(metrics.final_error, 0.05);
  EXPECT_LE(cmd_max, 255);
  // The last frame, at the last waypoint, keeps the gain of the step before it.
  Simulation again(sine_path_scenario());
  const std::vector<Frame> frames = run_to_end(again);
  ASSERT_GE(frames.size(), 2u);
  EXPECT_EQ(frames.back().k, frames[frames.size() - 2].k);
  EXPECT_GT(frames.back().spectral_radius, 0.0);
  EXPECT_LT(metrics.saturated_fraction, 0.05);
}

TEST(Scenarios, FastCircleNeverReachesItsSecondWaypoint) {
  Simulation simulation(fast_circle_scenario());
  run_to_end(simulation);
  const RunMetrics metrics = simulation.metrics();
  EXPECT_EQ(metrics.waypoints_reached, 1);  // the first is where it starts
  EXPECT_EQ(metrics.stop_reason, StopReason::kDuration);
  EXPECT_GT(metrics.mean_error_after_2s, 0.05);  // it circles outside the tolerance
}

TEST(Scenarios, ConstantPointIsReached) {
  Simulation simulation(constant_point_scenario());
  run_to_end(simulation);
  const RunMetrics metrics = simulation.metrics();
  EXPECT_EQ(metrics.stop_reason, StopReason::kReached);
  EXPECT_LE(metrics.final_error, 0.05);
  EXPECT_EQ(metrics.waypoints_reached, 1);
  // It stops 5 cm short of sqrt(5^2 + 2^2) = 5.385 m: 5.335 m at 0.3 m/s is 17.78 s, plus the
  // initial turn towards the point.
  ASSERT_TRUE(metrics.time_to_finish.has_value());
  EXPECT_GT(*metrics.time_to_finish, 17.75);
  EXPECT_LT(*metrics.time_to_finish, 20.0);
}

TEST(Scenarios, DeterministicFrames) {
  Simulation a(sine_path_scenario()), b(sine_path_scenario());
  const std::vector<Frame> fa = run_to_end(a), fb = run_to_end(b);
  ASSERT_EQ(fa.size(), fb.size());
  for (std::size_t i = 0; i < fa.size(); ++i) {
    EXPECT_EQ(fa[i].x, fb[i].x);
    EXPECT_EQ(fa[i].cmd_left, fb[i].cmd_left);
  }
}

TEST(Scenarios, NeverEmitsNonFiniteFrames) {
  // A huge weight ratio and the fastest allowed reference still give finite frames or stop.
  RunConfig config;
  config.q = State(1e6, 1e6, 1e-6).asDiagonal();
  config.r = Input(1e-6, 1e6).asDiagonal();
  config.trajectory.x = {Curve::kSin, 1e3, 100.0};
  Simulation simulation(config);
  for (const Frame& frame : run_to_end(simulation)) {
    ASSERT_TRUE(std::isfinite(frame.x) && std::isfinite(frame.v) && std::isfinite(frame.omega));
    ASSERT_TRUE(frame.k.allFinite());
  }
}

TEST(Controller, FaultsOnANonFinitePoseWithAZeroCommand) {
  Controller controller(figure_eight_scenario());
  const Frame frame = controller.update(Pose{std::nan(""), 0.0, 0.0});
  EXPECT_TRUE(controller.faulted());
  EXPECT_EQ(controller.stop_reason(), StopReason::kFault);
  EXPECT_EQ(frame.cmd_left, 0);
  EXPECT_EQ(frame.v, 0.0);
  EXPECT_TRUE(std::isfinite(frame.x));
  // Once stopped, it keeps commanding zero.
  EXPECT_EQ(controller.update(Pose{}).cmd_right, 0);
}

TEST(Scenarios, EveryScenarioIsValidWithAUniqueId) {
  std::set<std::string_view> ids;
  for (const Scenario& scenario : report_scenarios()) {
    EXPECT_NO_THROW(validate(scenario.config)) << scenario.id;
    EXPECT_TRUE(ids.insert(scenario.id).second) << scenario.id;
  }
  EXPECT_EQ(ids.size(), 5u);
}

TEST(Controller, RejectsAnInvalidConfig) {
  RunConfig config;
  config.dt = 0.0;
  EXPECT_THROW(Controller{config}, ConfigError);
}

}  // namespace
}  // namespace ddrive
