#include "ddrive/core/simulation.h"

#include "ddrive/core/control_step.h"

namespace ddrive {

std::optional<Frame> step_simulation(Controller& controller, SimulatedPlant& plant,
                                     double* controller_time) noexcept {
  return control_step(controller, plant, controller.config(), controller_time);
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
