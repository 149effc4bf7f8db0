#include "ddrive/core/feedback_law.h"

#include <gtest/gtest.h>

#include "ddrive/core/model_law.h"
#include "ddrive/core/path_follower.h"
#include "ddrive/core/scenarios.h"
#include "ddrive/core/simulation.h"
#include "ddrive/core/trackers.h"

namespace ddrive {
namespace {

// A law that records what it was given and answers u = [V_d, omega_d].
class RecordingLaw final : public FeedbackLaw {
 public:
  struct Log {
    int controls = 0;
    int applied = 0;
    int resets = 0;
    LawInput last;
    std::vector<DesiredState> ahead;  // of the last step, 3 steps
    AppliedCommand last_applied;
  };
  explicit RecordingLaw(Log& log) : log_(&log) {}
  UnicycleInput control(const LawInput& input, LqrSolution& report) noexcept override {
    ++log_->controls;
    log_->last = input;
    log_->ahead.clear();
    for (int i = 0; i < 3; ++i) log_->ahead.push_back(input.ahead->at(i));
    report.spectral_radius = 0.5;
    return UnicycleInput{input.v_d, input.omega_d};
  }
  void applied(const AppliedCommand& command) noexcept override {
    ++log_->applied;
    log_->last_applied = command;
  }
  void reset() noexcept override { ++log_->resets; }

 private:
  Log* log_;
};

TEST(LqrLaw, IsTheReportsFeedbackAroundTheFeedforward) {
  const LqrSolver solver(StateMatrix::Identity(), InputWeight::Identity(), 0.05);
  LqrLaw law(StateMatrix::Identity(), InputWeight::Identity(), 0.05);
  LawInput input;
  input.error = State(0.1, -0.2, 0.3);
  input.v_d = 0.25;
  input.omega_d = 0.4;
  input.theta_d = 0.7;
  ConstantAhead ahead(DesiredState{});
  input.ahead = &ahead;
  LqrSolution report;
  const UnicycleInput u = law.control(input, report);
  const LqrSolution expected = solver.solve(0.25, 0.7);
  // u = -K e + [V_d, omega_d], K at (V_d, theta_d).
  const Input want = -expected.k * input.error + Input(0.25, 0.4);
  EXPECT_EQ(u.v, want(0));
  EXPECT_EQ(u.omega, want(1));
  EXPECT_EQ(report.k, expected.k);
  EXPECT_EQ(report.spectral_radius, expected.spectral_radius);
}

TEST(MakeFeedbackLaw, TakesLqiWhenTheConfigAsksForIntegralAction) {
  RunConfig config;
  EXPECT_NE(dynamic_cast<LqrLaw*>(make_feedback_law(config).get()), nullptr);
  config.integral = IntegralConfig{};
  EXPECT_NE(dynamic_cast<LqiLaw*>(make_feedback_law(config).get()), nullptr);
  config.r(1, 1) = -1.0;
  EXPECT_THROW(make_feedback_law(config), std::invalid_argument);
}

TEST(MakeFeedbackLaw, BuildsTheModelAndMpcLawsBehindTheSameSeam) {
  RunConfig config;
  config.control.law = ControlLaw::kMpc;
  // Every follower plans along its own reference ahead: none falls back to the LQR.
  for (const FollowerKind kind : {FollowerKind::kTrajectory, FollowerKind::kPoint,
                                  FollowerKind::kHeading, FollowerKind::kCrosstrack}) {
    EXPECT_NE(dynamic_cast<MpcLaw*>(make_feedback_law(config, kind).get()), nullptr);
  }
  config = {};
  config.control.model = ControlModel{0.25, 0.15};
  for (const FollowerKind kind : {FollowerKind::kTrajectory, FollowerKind::kPoint,
                                  FollowerKind::kHeading, FollowerKind::kCrosstrack}) {
    EXPECT_NE(dynamic_cast<ModelLaw*>(make_feedback_law(config, kind).get()), nullptr);
  }
  config.control.model = ControlModel{0.0, 0.0};  // a zero model is the report's law
  EXPECT_NE(dynamic_cast<LqrLaw*>(make_feedback_law(config).get()), nullptr);
}

TEST(LqiLaw, IntegratesOnlyOnceTheCommandWentOutUnsaturated) {
  LqiLaw law(StateMatrix::Identity(), InputWeight::Identity(),
             IntegralConfig{{1.0, 1.0}, 1.0, AntiWindup::kConditional}, 0.05);
  LawInput input;
  input.error = State(0.0, 0.2, 0.0);  // 0.2 m left of the reference at theta_d = 0
  input.v_d = 0.3;
  ConstantAhead ahead(DesiredState{});
  input.ahead = &ahead;
  LqrSolution report;
  law.control(input, report);
  law.applied(AppliedCommand{{}, {}, true});
  EXPECT_EQ(law.integral().integrals()(1), 0.0);
  law.control(input, report);
  law.applied(AppliedCommand{});
  EXPECT_NEAR(law.integral().integrals()(1), 0.05 * 0.2, 1e-15);  // dz = dt e_cross
  law.reset();
  EXPECT_EQ(law.integral().integrals()(1), 0.0);
}

TEST(TrajectoryTracker, HandsItsLawTheErrorTheReferenceAndTheStepsAhead) {
  // x = 0.2 t, y = 0: at step 4 (t = 0.2 s) the reference is at x = 0.04 m, heading 0,
  // V_d = 0.2 m/s.
  TrajectoryConfig line;
  line.x = {Curve::kLinear, 0.2, 1.0};
  line.y = {Curve::kConstant, 0.0, 1.0};
  RecordingLaw::Log log;
  TrajectoryTracker tracker(line, ReferenceTiming(0.05), 0.05, std::make_unique<RecordingLaw>(log));
  for (long k = 0; k < 4; ++k) {
    tracker.update(k, Pose{0.01 * static_cast<double>(k), 0.0, 0.0});
    tracker.applied(AppliedCommand{});
  }
  const ControlStep step = tracker.update(4, Pose{0.1, 0.05, 0.1});
  EXPECT_EQ(log.controls, 5);
  EXPECT_EQ(log.applied, 4);
  EXPECT_EQ(log.last.step, 4);
  EXPECT_NEAR(log.last.error(0), 0.1 - 0.04, 1e-12);
  EXPECT_NEAR(log.last.error(1), 0.05, 1e-15);
  EXPECT_NEAR(log.last.error(2), 0.1, 1e-15);
  EXPECT_NEAR(log.last.v_d, 0.2, 1e-12);
  EXPECT_EQ(step.lqr.spectral_radius, 0.5);
  // Ahead: the reference at steps 4, 5, 6: x = 0.04, 0.05, 0.06.
  ASSERT_EQ(log.ahead.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(log.ahead[static_cast<std::size_t>(i)].pose.x, 0.04 + 0.01 * i, 1e-12);
  }
  // The preview does not disturb the reference: the next step is the same as without it.
  TrajectoryReference plain(line.x, line.y, 0.05);
  EXPECT_NEAR(tracker.update(5, Pose{}).desired.x, plain.at(5).pose.x, 1e-15);
}

TEST(PathTracker, TellsItsLawOnlyOfCommandsItComputed) {
  RecordingLaw::Log log;
  PathTracker tracker({{1.0, 0.0}}, 0.3, 0.05, std::make_unique<RecordingLaw>(log));
  tracker.update(0, Pose{});
  tracker.applied(AppliedCommand{{0.3, 0.0}, {9.2, 9.2}, false});
  EXPECT_EQ(log.applied, 1);
  EXPECT_EQ(log.last_applied.command.v, 0.3);
  EXPECT_TRUE(tracker.update(1, Pose{0.99, 0.0, 0.0}).done);
  tracker.applied(AppliedCommand{});  // nothing computed: the law is not told
  EXPECT_EQ(log.controls, 1);
  EXPECT_EQ(log.applied, 1);
}

TEST(CrosstrackFollower, ItsStepsAheadMoveAlongThePathAtTheProfilesSpeed) {
  RunConfig config;
  config.mode = Mode::kPath;
  config.path.follower = PathFollower::kCrosstrack;
  config.path.waypoints = {{0.0, 0.0}, {2.0, 0.0}};
  RecordingLaw::Log log;
  CrosstrackFollower follower(config, std::make_unique<RecordingLaw>(log));
  // The first waypoint reached at the start, then on the line at x = 0.5 m.
  follower.update(0, Pose{});
  for (long k = 1; k < 40; ++k) follower.update(k, Pose{0.5, 0.0, 0.0});
  // On a straight line at its top speed of 0.3 m/s: 15 mm a step ahead.
  ASSERT_EQ(log.ahead.size(), 3u);
  EXPECT_NEAR(log.ahead[0].pose.x, 0.5, 1e-12);
  EXPECT_NEAR(log.ahead[1].pose.x - log.ahead[0].pose.x, 0.3 * 0.05, 1e-12);
  EXPECT_NEAR(log.ahead[2].pose.x - log.ahead[1].pose.x, 0.3 * 0.05, 1e-12);
  EXPECT_EQ(log.ahead[2].omega, 0.0);
}

// MPC on a path plans along the cross-track follower's path ahead: every step of the run
// reports its QP (none silently the LQR), and it still reaches every waypoint of the report's
// sine path, on the ideal and on the constrained plant.
TEST(MpcLaw, RunsOnTheCrosstrackFollowersPath) {
  for (const bool constrained : {false, true}) {
    RunConfig config = sine_path_scenario();
    config.constraints.enabled = constrained;
    config.path.follower = PathFollower::kCrosstrack;
    config.control.law = ControlLaw::kMpc;
    Simulation simulation(config);
    const std::vector<Frame> frames = run_to_end(simulation);
    ASSERT_FALSE(frames.empty());
    int planned = 0;
    for (const Frame& frame : frames) planned += frame.mpc ? 1 : 0;
    // The steps that run the law: all but the end's approach (the follower's own LQR).
    EXPECT_GT(planned, static_cast<int>(frames.size()) / 2) << constrained;
    const RunMetrics m = simulation.metrics();
    EXPECT_EQ(m.stop_reason, StopReason::kReached) << constrained;
    EXPECT_EQ(m.waypoints_reached, m.waypoint_count) << constrained;
  }
}

// The heading follower under MPC: its horizon stands still at the waypoint (ConstantAhead);
// it still reaches every waypoint of the sine path.
TEST(MpcLaw, RunsOnTheHeadingFollower) {
  RunConfig config = sine_path_scenario();
  config.control.law = ControlLaw::kMpc;
  Simulation simulation(config);
  const std::vector<Frame> frames = run_to_end(simulation);
  ASSERT_FALSE(frames.empty());
  EXPECT_TRUE(frames.front().mpc.has_value());
  const RunMetrics m = simulation.metrics();
  EXPECT_EQ(m.waypoints_reached, m.waypoint_count);
}

}  // namespace
}  // namespace ddrive
