#include "ddrive/core/simulation.h"

#include <chrono>

namespace ddrive {

std::optional<Frame> step_simulation(Controller& controller, SimulatedPlant& plant,
                                     double* controller_time) noexcept {
  if (controller.stop_reason() != StopReason::kNone) return std::nullopt;
  std::optional<Pose> true_pose;
  if (plant.realistic()) true_pose = plant.true_pose();
  using Clock = std::chrono::steady_clock;
  const Clock::time_point start = controller_time ? Clock::now() : Clock::time_point{};
  Frame frame = controller.update(plant.measured_pose(), true_pose);
  if (controller_time) {
    *controller_time += std::chrono::duration<double>(Clock::now() - start).count();
  }
  if (controller.faulted()) return std::nullopt;
  const WheelSpeeds& measured = plant.measured_wheel_speeds();
  frame.measured_left = measured.left;
  frame.measured_right = measured.right;
  plant.apply(frame, controller.config());
  return frame;
}

Simulation::Simulation(const RunConfig& config)
    : controller_(config), plant_(controller_.config()) {}

std::optional<Frame> Simulation::step() noexcept { return step_simulation(controller_, plant_); }

std::vector<Frame> run_to_end(Simulation& simulation) {
  std::vector<Frame> frames;
  frames.reserve(static_cast<std::size_t>(simulation.controller().total_steps()));
  while (std::optional<Frame> frame = simulation.step()) frames.push_back(*frame);
  return frames;
}

}  // namespace ddrive
