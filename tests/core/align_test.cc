// The start's turn in place (trajectory.align): the reference waits at tau = 0 while the robot
// turns to the curve's initial heading.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "ddrive/core/angle.h"
#include "ddrive/core/scenarios.h"
#include "ddrive/core/simulation.h"
#include "ddrive/core/time_scaling.h"

namespace ddrive {
namespace {

// The figure-8 preset (facing 0 where the curve leaves at atan2(1, 1) = pi/4) on the lab
// motor map, two loops of its own time, time-scaled.
RunConfig two_loops(TimeScalingMode mode, bool align) {
  RunConfig config = figure_eight_scenario();
  config.duration = 4.0 * kPi;
  config.constraints.enabled = true;
  config.trajectory.time_scaling = {mode, 0.85, 0.5};
  if (align) config.trajectory.align = AlignConfig{};
  return config;
}

long held_steps(const std::vector<Frame>& frames) {
  long held = 0;
  while (held < static_cast<long>(frames.size()) && frames[held].tau == 0.0 &&
         frames[held].v == 0.0) {
    ++held;
  }
  return held;
}

TEST(Align, TurnsInPlaceWhileTheReferenceWaits) {
  Simulation simulation(two_loops(TimeScalingMode::kAuto, true));
  const std::vector<Frame> frames = run_to_end(simulation);
  // omega = -clamp(4 e, +-2) from e = -pi/4: three steps at the clamp (the motor map's
  // counts make 1.98 rad/s of it, 0.099 rad a step) to e = 0.49, then e shrinks by about
  // 1 - 4 dt = 0.8 a step: 11 more to 0.05 rad. About 14 steps, 0.7 s.
  const long held = held_steps(frames);
  EXPECT_GE(held, 10);
  EXPECT_LE(held, 20);
  for (long k = 0; k < held; ++k) {
    const Frame& frame = frames[static_cast<std::size_t>(k)];
    // In place: equal and opposite wheel counts, so the robot never leaves the start.
    EXPECT_EQ(frame.x, 0.0);
    EXPECT_EQ(frame.y, 0.0);
    EXPECT_EQ(frame.cmd_left, -frame.cmd_right);
    EXPECT_GT(frame.omega, 0.0);  // towards pi/4, the short way
    EXPECT_NEAR(frame.theta_ref, kPi / 4.0, 1e-3);
  }
  const Frame& start = frames[static_cast<std::size_t>(held)];
  EXPECT_LE(std::abs(wrap_angle(start.theta - kPi / 4.0)), 0.05);
  EXPECT_EQ(start.tau, 0.0);  // the reference's first moving step
  EXPECT_GT(frames[static_cast<std::size_t>(held) + 1].tau, 0.0);
  // The run's clock counts the turn: it ends when tau reaches the duration, later by the turn.
  EXPECT_EQ(simulation.controller().total_steps(), static_cast<long>(frames.size()));
  ASSERT_TRUE(simulation.metrics().time_to_finish.has_value());
  EXPECT_DOUBLE_EQ(*simulation.metrics().time_to_finish, static_cast<double>(frames.size()) * 0.05);
}

TEST(Align, TracksThePresetFigureEightWithinThreeMillimetres) {
  // Issue goal: time scaling auto on the lab motors, two loops, margin 0.85, max_accel 0.5,
  // from the preset's start 45 degrees off. Without the turn, the reference runs off at once
  // and the sideways error of that start takes Q = I, R = I about 5 s to mend (7.6 mm mean
  // after 2 s); with it, the tracking starts aligned.
  Simulation unaligned(two_loops(TimeScalingMode::kAuto, false));
  run_to_end(unaligned);
  Simulation aligned(two_loops(TimeScalingMode::kAuto, true));
  run_to_end(aligned);
  const RunMetrics metrics = aligned.metrics();
  EXPECT_LT(metrics.mean_error_after_2s, 0.003);
  EXPECT_LT(metrics.mean_error_after_2s, 0.5 * unaligned.metrics().mean_error_after_2s);
  EXPECT_LE(metrics.saturated_fraction, 0.01);
  // And it still finishes in under 0.85 x the time a uniform scaling needs.
  const RunConfig uniform = two_loops(TimeScalingMode::kUniform, false);
  const double uniform_time =
      static_cast<double>(make_timing(uniform).steps_to(uniform.duration, 100000)) * 0.05;
  ASSERT_TRUE(metrics.time_to_finish.has_value());
  EXPECT_LE(*metrics.time_to_finish, 0.85 * uniform_time);
}

TEST(Align, AStartWithinTheToleranceRunsAsWithoutIt) {
  RunConfig config = two_loops(TimeScalingMode::kAuto, false);
  config.initial_pose.theta = kPi / 4.0 - 0.04;  // within 0.05 rad of the curve's heading
  Simulation plain(config);
  const std::vector<Frame> expected = run_to_end(plain);
  config.trajectory.align = AlignConfig{};
  Simulation with_align(config);
  const std::vector<Frame> frames = run_to_end(with_align);
  ASSERT_EQ(frames.size(), expected.size());
  for (std::size_t i = 0; i < frames.size(); ++i) {
    EXPECT_EQ(frames[i].x, expected[i].x) << i;
    EXPECT_EQ(frames[i].theta, expected[i].theta) << i;
    EXPECT_EQ(frames[i].tau, expected[i].tau) << i;
  }
}

TEST(Align, FacingAwayItTurnsToDriveBackwards) {
  // 2.5 rad anticlockwise of the curve's heading is 0.64 rad clockwise of its reverse: the
  // tracker would drive backwards from there, so the turn goes to the reverse
  // (choose_direction), anticlockwise, 0.64 rad rather than 2.5 the other way.
  RunConfig config = two_loops(TimeScalingMode::kAuto, true);
  config.initial_pose.theta = wrap_angle(kPi / 4.0 + 2.5);
  Simulation simulation(config);
  const std::vector<Frame> frames = run_to_end(simulation);
  const long held = held_steps(frames);
  ASSERT_GT(held, 0);
  EXPECT_GT(frames[0].omega, 0.0);
  EXPECT_LT(held, 14);  // less than the preset's 0.79 rad took
  EXPECT_NEAR(frames[0].theta_ref, wrap_angle(kPi / 4.0 + kPi), 1e-3);
  const Frame& start = frames[static_cast<std::size_t>(held)];
  EXPECT_LE(std::abs(wrap_angle(start.theta - (kPi / 4.0 + kPi))), 0.05);
}

TEST(Align, TheReferenceStartsAtTheTimeoutWhateverTheHeading) {
  // A turn too slow to finish: 1e-3 rad/s from 0.785 rad. The timeout 0.5 s = 10 steps.
  RunConfig config = two_loops(TimeScalingMode::kAuto, true);
  config.constraints.enabled = false;  // the ideal plant turns at any rate asked
  config.trajectory.align->max_omega = 1e-3;
  config.trajectory.align->timeout = 0.5;
  Simulation simulation(config);
  const std::vector<Frame> frames = run_to_end(simulation);
  EXPECT_EQ(held_steps(frames), 10);
  EXPECT_GT(frames[11].tau, 0.0);
}

TEST(Align, APointHasNoHeadingToTurnTo) {
  RunConfig config;
  config.trajectory.x = {Curve::kConstant, 1.0, 1.0};
  config.trajectory.y = {Curve::kConstant, 1.0, 1.0};
  config.trajectory.align = AlignConfig{};
  Simulation simulation(config);
  const std::optional<Frame> first = simulation.step();
  ASSERT_TRUE(first.has_value());
  EXPECT_GT(first->v, 0.0);  // heads for the point at once
}

TEST(Align, ARejectedFieldNamesItself) {
  RunConfig config = two_loops(TimeScalingMode::kAuto, true);
  config.trajectory.align->gain = 1.0 / 0.05 + 1.0;  // above 1 / dt
  try {
    validate(config);
    ADD_FAILURE() << "accepted";
  } catch (const ConfigError& error) {
    EXPECT_EQ(error.pointer(), "/trajectory/align/gain");
  }
  config.trajectory.align->gain = 4.0;
  config.trajectory.align->tolerance = std::nan("");
  EXPECT_THROW(validate(config), ConfigError);
}

}  // namespace
}  // namespace ddrive
