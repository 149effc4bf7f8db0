// The one control step that a simulation and a server session both take: what it reads of the
// plant, what it hands back, and that a stopped or faulted controller applies nothing.
#include "ddrive/core/control_step.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "ddrive/core/scenarios.h"
#include "ddrive/core/simulation.h"

namespace ddrive {
namespace {

// A plant that reports a fixed reading and keeps what it was given.
struct RecordingPlant {
  PlantReading next;
  std::vector<Frame> applied;
  std::vector<double> applied_dt;  // [s], the config's dt each frame was applied under

  PlantReading reading() const { return next; }
  void apply(const Frame& frame, const RunConfig& config) {
    applied.push_back(frame);
    applied_dt.push_back(config.dt);
  }
};

static_assert(ControlledPlant<RecordingPlant>);
static_assert(ControlledPlant<SimulatedPlant>);

TEST(ControlStep, TheFrameIsTheControllersUpdateWithTheMeasuredWheelSpeedsAndIsApplied) {
  const RunConfig config = figure_eight_scenario();
  Controller stepped(config);
  Controller direct(config);
  RecordingPlant plant;
  plant.next.pose = Pose{0.01, -0.02, 0.03};
  plant.next.wheel_speeds = WheelSpeeds{1.5, -2.5};
  RunConfig plant_config = config;
  plant_config.dt = 0.5 * config.dt;  // the plant steps under the config it is handed

  const std::optional<Frame> frame = control_step(stepped, plant, plant_config);
  ASSERT_TRUE(frame.has_value());
  const Frame expected = direct.update(plant.next.pose);
  EXPECT_EQ(frame->step, 0);
  EXPECT_EQ(frame->v, expected.v);  // bit for bit: the same update
  EXPECT_EQ(frame->omega, expected.omega);
  EXPECT_EQ(frame->cmd_left, expected.cmd_left);
  EXPECT_EQ(frame->cmd_right, expected.cmd_right);
  EXPECT_EQ(frame->measured_left, 1.5);
  EXPECT_EQ(frame->measured_right, -2.5);
  ASSERT_EQ(plant.applied.size(), 1u);
  EXPECT_EQ(plant.applied[0].v, frame->v);
  EXPECT_EQ(plant.applied[0].measured_left, 1.5);
  EXPECT_EQ(plant.applied_dt[0], plant_config.dt);
  EXPECT_EQ(stepped.step(), 1);
}

TEST(ControlStep, TheTruePoseGivesTheFramesError) {
  const RunConfig config = figure_eight_scenario();
  Controller controller(config);
  RecordingPlant plant;
  plant.next.pose = Pose{0.0, 0.0, 0.0};
  plant.next.true_pose = Pose{0.3, 0.4, 0.0};
  const std::optional<Frame> frame = control_step(controller, plant, config);
  ASSERT_TRUE(frame.has_value());
  ASSERT_TRUE(frame->true_pose.has_value());
  // The error is the true pose's distance to the reference, not the measured pose's.
  EXPECT_DOUBLE_EQ(frame->error, std::hypot(0.3 - frame->x_ref, 0.4 - frame->y_ref));
  EXPECT_EQ(frame->x, 0.0);  // the controller saw the measured pose
}

TEST(ControlStep, ANonFinitePoseFaultsTheControllerAndNothingIsApplied) {
  Controller controller(figure_eight_scenario());
  RecordingPlant plant;
  plant.next.pose = Pose{std::numeric_limits<double>::quiet_NaN(), 0.0, 0.0};
  EXPECT_FALSE(control_step(controller, plant, controller.config()).has_value());
  EXPECT_TRUE(controller.faulted());
  EXPECT_TRUE(plant.applied.empty());
  // Once faulted, the step neither updates nor applies.
  plant.next.pose = Pose{};
  EXPECT_FALSE(control_step(controller, plant, controller.config()).has_value());
  EXPECT_TRUE(plant.applied.empty());
}

TEST(ControlStep, AStoppedControllerAppliesNothing) {
  RunConfig config = figure_eight_scenario();
  config.duration = 3.0 * config.dt;  // three steps
  Controller controller(config);
  RecordingPlant plant;
  int frames = 0;
  while (control_step(controller, plant, config)) ++frames;
  EXPECT_EQ(frames, 3);
  EXPECT_EQ(plant.applied.size(), 3u);
  EXPECT_EQ(controller.stop_reason(), StopReason::kDuration);
}

TEST(ControlStep, ASimulationsStepIsTheControlStepOnItsPlant) {
  const RunConfig config = figure_eight_scenario();
  Simulation simulation(config);
  Controller controller(config);
  SimulatedPlant plant(config);
  for (int k = 0; k < 50; ++k) {
    const std::optional<Frame> a = simulation.step();
    const std::optional<Frame> b = control_step(controller, plant, controller.config());
    ASSERT_TRUE(a && b);
    EXPECT_EQ(a->v, b->v);
    EXPECT_EQ(a->omega, b->omega);
    EXPECT_EQ(a->measured_left, b->measured_left);
    EXPECT_EQ(a->measured_right, b->measured_right);
  }
  EXPECT_EQ(simulation.pose().x, plant.true_pose().x);
  EXPECT_EQ(simulation.pose().y, plant.true_pose().y);
}

}  // namespace
}  // namespace ddrive
